"""PX4-style PID cascade, the baseline ``control.kind = "pid"`` (docs/algorithm.md section 7).

After PX4's ``mc_pos_control`` and ``mc_rate_control``: position P -> velocity PID (derivative on the measured
velocity, low-passed) with anti-windup by conditional integration -> the acceleration command turned into
thrust and attitude by the tilt limit and eq 25 of section 3 -> attitude P -> rate PID on the measured Euler
rates ``(p, q, r)``, its output scaled by the inertia (the gains are bandwidths).  No observers:
``control.eso`` has no effect.  The position references (step 1), the tilt limit and eq 25, the thrust and
the mixing are section 3's, from :mod:`.control_steps`.

Memory (a dict of arrays): the position TDs of section 3 (``pos_td_x1, pos_td_x2``; there are no attitude
TDs), the velocity and rate integrators ``iv, iw``, the previous measured velocity and rate
``v_prev, w_prev`` and their filtered derivatives ``dv, dw`` (3 each).
"""

from __future__ import annotations

import math
from typing import overload

import numpy as np

from ._typing import FloatArray, Memory, Params, Record, Vector
from .adrc import wrap_angle
from .control_steps import (
    NON_NEGATIVE,
    POSITIVE,
    POSITIVE_OR_INF,
    controller_output,
    g1_transpose,
    position_references,
    read_gain_section,
    reference_memory,
    rotor_at_limit,
    thrust_and_mixing,
    tilt_limit_eq25,
)

__all__ = ["PID_FIELDS", "pid_params", "pid_reset", "pid_step"]

#: The fields of ``control.pid`` and their ranges (section 7's table).
PID_FIELDS = {
    "kp_pos_xy": POSITIVE,
    "kp_vel_xy": POSITIVE,
    "ki_vel_xy": NON_NEGATIVE,
    "kd_vel_xy": NON_NEGATIVE,
    "kp_pos_z": POSITIVE,
    "kp_vel_z": POSITIVE,
    "ki_vel_z": NON_NEGATIVE,
    "kd_vel_z": NON_NEGATIVE,
    "vel_int_max": NON_NEGATIVE,
    "kp_att": POSITIVE,
    "kp_yaw": POSITIVE,
    "rate_max_deg": POSITIVE_OR_INF,
    "kp_rate_rp": POSITIVE,
    "ki_rate_rp": NON_NEGATIVE,
    "kd_rate_rp": NON_NEGATIVE,
    "kp_rate_yaw": POSITIVE,
    "ki_rate_yaw": NON_NEGATIVE,
    "kd_rate_yaw": NON_NEGATIVE,
    "rate_int_max": NON_NEGATIVE,
    "d_cutoff_hz": POSITIVE,
}


def pid_params(control: Params, h: float) -> Params:
    """``control.pid`` (every field required, in its range) and the per-axis gains it implies at period ``h``.

    Returns the fields, plus per-axis arrays (x y z; p q r) ``kp_pos, kp_vel, ki_vel, kd_vel, kp_rate,
    ki_rate, kd_rate``, ``rate_max`` [rad/s] and the low-pass factor ``d_alpha = h / (h + 1 / (2 pi
    d_cutoff_hz))``.
    """
    v = read_gain_section(control, "pid", PID_FIELDS)

    def per_axis(xy_or_rp: str, z_or_yaw: str) -> FloatArray:
        return np.array([v[xy_or_rp], v[xy_or_rp], v[z_or_yaw]])

    return {
        **v,
        "kp_pos": per_axis("kp_pos_xy", "kp_pos_z"),
        "kp_vel": per_axis("kp_vel_xy", "kp_vel_z"),
        "ki_vel": per_axis("ki_vel_xy", "ki_vel_z"),
        "kd_vel": per_axis("kd_vel_xy", "kd_vel_z"),
        "kp_rate": per_axis("kp_rate_rp", "kp_rate_yaw"),
        "ki_rate": per_axis("ki_rate_rp", "ki_rate_yaw"),
        "kd_rate": per_axis("kd_rate_rp", "kd_rate_yaw"),
        "rate_max": math.radians(v["rate_max_deg"]),
        "d_alpha": h / (h + 1.0 / (2.0 * math.pi * v["d_cutoff_hz"])),
    }


def pid_reset(state0: Vector) -> Memory:
    """Initial memory (section 7): the position TDs as section 3, integrators and filtered derivatives 0,
    ``v_prev, w_prev`` the initial velocity ``(u, v, w)`` and rates ``(p, q, r)``."""
    s = np.asarray(state0, dtype=float)
    return {
        **reference_memory(s, attitude=False),
        "iv": np.zeros(3),
        "iw": np.zeros(3),
        "v_prev": s[3:6].copy(),
        "w_prev": s[9:12].copy(),
        "dv": np.zeros(3),
        "dw": np.zeros(3),
    }


@overload
def _clamp(x: float, limit: float) -> float: ...
@overload
def _clamp(x: FloatArray, limit: float | FloatArray) -> FloatArray: ...
def _clamp(x: float | FloatArray, limit: float | FloatArray) -> float | FloatArray:
    """``clamp(x, L) = min(L, max(-L, x))`` (element-wise)."""
    return np.minimum(limit, np.maximum(-limit, x))


def pid_step(memory: Memory, state: Vector, sp: FloatArray, ff: FloatArray | None,
             params: Params) -> tuple[Memory, Record]:
    """One control period of the PID cascade at ``t_k`` (section 7, steps 1-9).

    ``sp``, ``ff``: :func:`.control_steps.split_reference`.  Returns ``(new_memory, out)`` as
    :func:`.tracking.controller_step`; ``out`` adds ``attitude_ref = (phi_d, theta_d, psi_d)`` (also as
    ``attitude_d``), ``rate_ref = (p_sp, q_sp, r_sp)``, ``rotor_limited`` and ``tilt_limited`` (what held the
    integrators) and ``ev``, ``ew`` (the velocity and rate errors).
    """
    pp = params["plant"]
    c = params["pid"]
    h = params["h"]
    g = pp["g"]
    inertia = np.array([pp["Ix"], pp["Iy"], pp["Iz"]])
    yaw_rate_max = params.get("yaw_rate_max", math.inf)

    s = np.asarray(state, dtype=float)
    _, _, _, _, _, _, phi, theta, psi, p, q, r = (float(c_) for c_ in s)
    position, velocity, rate = s[0:3], s[3:6], s[9:12]
    new = {key: value.copy() for key, value in memory.items()}

    # 1. Derivatives on the measurement, first-order low-pass: dv <- dv + a ((v - v_prev)/h - dv).
    a = c["d_alpha"]
    new["dv"] = memory["dv"] + a * ((velocity - memory["v_prev"]) / h - memory["dv"])
    new["v_prev"] = velocity.copy()
    new["dw"] = memory["dw"] + a * ((rate - memory["w_prev"]) / h - memory["dw"])
    new["w_prev"] = rate.copy()

    # 2. Position references as section 3, step 1; position P -> velocity PID.
    p_d, v_d, a_d = position_references(memory, new, sp, ff, params)
    v_sp = v_d + c["kp_pos"] * (p_d - position)
    ev = v_sp - velocity
    acc = a_d + c["kp_vel"] * ev + memory["iv"] - c["kd_vel"] * new["dv"]

    # 3. The acceleration command: (U1, U2) = G1(psi)^T (acc_x, acc_y), a_z = g + acc_z.
    U1, U2 = g1_transpose(psi, float(acc[0]), float(acc[1]))
    a_z = g + float(acc[2])

    # 4. Tilt limit and eq 25 (section 3, step 4); the yaw reference and its fed-forward rate (else 0).
    U1, U2, phi_d, theta_d, tilt_limited = tilt_limit_eq25(U1, U2, a_z, params)
    if ff is None:
        psi_d, psi_d1 = float(sp[3]), 0.0
    else:
        psi_d, psi_d1 = float(ff[9]), float(ff[10])

    # 5. Attitude P -> rate setpoints.
    p_sp = float(_clamp(c["kp_att"] * (phi_d - phi), c["rate_max"]))
    q_sp = float(_clamp(c["kp_att"] * (theta_d - theta), c["rate_max"]))
    r_sp = float(_clamp(c["kp_yaw"] * float(wrap_angle(psi_d - psi)) + psi_d1, yaw_rate_max))

    # 6. Rate PID, scaled by the inertia.
    ew = np.array([p_sp - p, q_sp - q, r_sp - r])
    tau = inertia * (c["kp_rate"] * ew + memory["iw"] - c["kd_rate"] * new["dw"])

    # 7-8. Thrust and mixing (section 3, steps 7-8).
    mixed = thrust_and_mixing(a_z, float(tau[0]), float(tau[1]), float(tau[2]), phi, theta, params)

    # 9. Anti-windup by conditional integration: each integrator is held while its loop is saturated.
    rotor_limited = rotor_at_limit(mixed["rotor_speed_squared"], params)
    if not rotor_limited and not tilt_limited:
        new["iv"] = _clamp(memory["iv"] + h * c["ki_vel"] * ev, c["vel_int_max"])
    if not rotor_limited:
        new["iw"] = _clamp(memory["iw"] + h * c["ki_rate"] * ew, c["rate_int_max"])

    attitude_ref = np.array([phi_d, theta_d, psi_d])
    out = controller_output(mixed, phi_d, theta_d, p_d, attitude_ref, U1, U2, tilt_limited=tilt_limited,
                            rotor_limited=rotor_limited, attitude_ref=attitude_ref,
                            rate_ref=np.array([p_sp, q_sp, r_sp]), ev=ev, ew=ew)
    return new, out
