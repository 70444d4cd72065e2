"""Linear ADRC (Gao 2003), the baseline ``control.kind = "ladrc"`` (docs/algorithm.md section 7).

Gao's bandwidth parameterisation: per channel (x, y, z, phi, theta, psi) one linear third-order ESO -- section
1's third-order ESO (:func:`.adrc.eso3_step`) with ``alpha1 = alpha2 = 1``, where fal is the identity -- with
``beta = (3 w_o, 3 w_o^2, w_o^3)``, and a PD law with ``kp = w_c^2``, ``kd = 2 w_c`` on the ESO's estimates,
the estimated total disturbance ``z3`` cancelled.  Everything else (the position references of step 1, the tilt
limit and eq 25, the attitude TDs of step 5, the thrust and the mixing, the known input terms) is section 3's,
from :mod:`.control_steps`.

Memory (a dict of arrays, like the ADRC's): the TDs of section 3 and ``eso_z1, eso_z2, eso_z3`` (6,), the
channels in the order x, y, z, phi, theta, psi.
"""

from __future__ import annotations

from typing import overload

import numpy as np
from numpy.typing import ArrayLike

from ._typing import FloatArray, Memory, Params, Record, Vector
from .adrc import eso3_step, eso_spectral_radius_3, wrap_angle
from .control_steps import (
    POSITIVE,
    attitude_references,
    controller_output,
    g1_transpose,
    known_input_terms,
    position_references,
    read_gain_section,
    reference_memory,
    thrust_and_mixing,
    tilt_limit_eq25,
)

__all__ = [
    "LADRC_FIELDS",
    "ladrc_params",
    "ladrc_betas",
    "check_ladrc_stability",
    "ladrc_reset",
    "ladrc_step",
]

#: The fields of ``control.ladrc``, all (0, inf), rad/s.
LADRC_FIELDS = {
    name: POSITIVE
    for name in (
        "omega_c_xy", "omega_o_xy", "omega_c_z", "omega_o_z",
        "omega_c_att", "omega_o_att", "omega_c_psi", "omega_o_psi",
    )
}

#: The channels' measured outputs ``y`` and their rates, as columns of the 12-vector: x y z phi theta psi.
_Y = [0, 1, 2, 6, 7, 8]
_RATE = [3, 4, 5, 9, 10, 11]

#: fal(e, 1, delta) = e for any delta > 0: the linear ESO's exponents and a (then unused) delta.
_LINEAR_ALPHA = 1.0
_LINEAR_DELTA = 1.0

#: Which bandwidth group each channel takes.
_GROUPS = ("xy", "xy", "z", "att", "att", "psi")


def ladrc_params(control: Params) -> Params:
    """``control.ladrc`` (every field required, in (0, inf)) and the per-channel gains it implies.

    Returns the fields, plus ``beta1, beta2, beta3`` (6,: the channels x y z phi theta psi) and ``kp``, ``kd``
    per group (``xy``, ``z``, ``att``, ``psi``).
    """
    values = read_gain_section(control, "ladrc", LADRC_FIELDS)
    omega_o = np.array([values[f"omega_o_{group}"] for group in _GROUPS])
    beta1, beta2, beta3 = ladrc_betas(omega_o)
    return {
        **values,
        "beta1": beta1,
        "beta2": beta2,
        "beta3": beta3,
        "kp": {group: values[f"omega_c_{group}"] ** 2 for group in ("xy", "z", "att", "psi")},
        "kd": {group: 2.0 * values[f"omega_c_{group}"] for group in ("xy", "z", "att", "psi")},
    }


@overload
def ladrc_betas(omega_o: float) -> tuple[float, float, float]: ...
@overload
def ladrc_betas(omega_o: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]: ...
def ladrc_betas(omega_o: ArrayLike) -> tuple[float, float, float] | tuple[FloatArray, FloatArray, FloatArray]:
    """Gao's observer gains ``(3 w_o, 3 w_o^2, w_o^3)``: the three poles of the observer at ``-w_o``."""
    w = np.asarray(omega_o, dtype=float)
    return 3.0 * w, 3.0 * w**2, w**3


def check_ladrc_stability(params: Params) -> dict[str, float]:
    """Spectral radius of each observer group's linearised error matrix (section 1); refuse >= 1.

    Returns ``{"xy": rho, "z": rho, "att": rho, "psi": rho}``; the ValueError names the field and ``h``.
    """
    h = params["h"]
    c = params["ladrc"]
    radii: dict[str, float] = {}
    for group in ("xy", "z", "att", "psi"):
        w_o = c[f"omega_o_{group}"]
        b1, b2, b3 = ladrc_betas(w_o)
        rho = eso_spectral_radius_3(float(b1), float(b2), float(b3), _LINEAR_ALPHA, _LINEAR_ALPHA, _LINEAR_DELTA, h)
        radii[group] = rho
        if rho >= 1.0:
            raise ValueError(
                f"linear ESO unstable at h={h}: control.ladrc.omega_o_{group}={w_o} (beta = 3 w_o, 3 w_o^2, w_o^3 "
                f"= {float(b1)}, {float(b2)}, {float(b3)}) gives spectral radius {rho:.4f} >= 1"
            )
    return radii


def ladrc_reset(state0: Vector) -> Memory:
    """Initial memory (section 7): the TDs as section 3; each ESO at ``z1 = y``, ``z2 =`` the measured rate
    (``u, v, w, p, q, r``), ``z3 = 0``."""
    s = np.asarray(state0, dtype=float)
    return {
        **reference_memory(s),
        "eso_z1": s[_Y].copy(),
        "eso_z2": s[_RATE].copy(),
        "eso_z3": np.zeros(6),
    }


def ladrc_step(memory: Memory, state: Vector, sp: FloatArray, ff: FloatArray | None, params: Params,
               eso: bool = True) -> tuple[Memory, Record]:
    """One control period of the linear ADRC at ``t_k`` (section 7, in section 3's numbering).

    ``sp``, ``ff``: :func:`.control_steps.split_reference`.  The law uses the ESO estimates of ``t_{k-1}``
    (predictor form); without ESO the measurement (``z1 = y``, ``z2 =`` the measured rate, ``z3 = 0``) and the
    observers are not stepped.  Returns ``(new_memory, out)`` as :func:`.tracking.controller_step`, ``out``
    with ``eso_z1, eso_z2, eso_z3`` (the estimates the law used).
    """
    pp = params["plant"]
    c = params["ladrc"]
    kp, kd = c["kp"], c["kd"]
    h = params["h"]
    g = pp["g"]
    Ix, Iy, Iz = pp["Ix"], pp["Iy"], pp["Iz"]

    s = np.asarray(state, dtype=float)
    _, _, _, _, _, _, phi, theta, psi, p, q, r = (float(c_) for c_ in s)
    new = {key: value.copy() for key, value in memory.items()}

    if eso:
        z1, z2, z3 = memory["eso_z1"], memory["eso_z2"], memory["eso_z3"]
    else:
        z1, z2, z3 = s[_Y], s[_RATE], np.zeros(6)
    zx1, zy1, zz1, zphi1, ztheta1, zpsi1 = (float(c_) for c_ in z1)
    zx2, zy2, zz2, zphi2, ztheta2, zpsi2 = (float(c_) for c_ in z2)
    zx3, zy3, zz3, zphi3, ztheta3, zpsi3 = (float(c_) for c_ in z3)

    # 1. Position references as section 3, step 1.
    pos_d, pos_d1, pos_d2 = position_references(memory, new, sp, ff, params)
    x_d, y_d, z_d = pos_d
    x_d1, y_d1, z_d1 = pos_d1
    x_d2, y_d2, z_d2 = pos_d2

    # 2. x and y: PD on the estimates, the estimated disturbance cancelled; (U1, U2) = G1(psi)^T nu.
    nu_x = x_d2 + kp["xy"] * (x_d - zx1) + kd["xy"] * (x_d1 - zx2) - zx3
    nu_y = y_d2 + kp["xy"] * (y_d - zy1) + kd["xy"] * (y_d1 - zy2) - zy3
    U1, U2 = g1_transpose(psi, nu_x, nu_y)

    # 3. z.
    a_z = g + z_d2 + kp["z"] * (z_d - zz1) + kd["z"] * (z_d1 - zz2) - zz3

    # 4-5. Tilt limit and eq 25; attitude references (section 3, steps 4 and 5).
    U1, U2, phi_d, theta_d, limited = tilt_limit_eq25(U1, U2, a_z, params)
    ang_d, ang_d1, ang_d2 = attitude_references(memory, new, phi_d, theta_d, sp, ff, params)

    # 6. Attitude: PD on the estimates, the estimated disturbance and the modelled coupling cancelled.
    tau_phi = Ix * (ang_d2[0] + kp["att"] * (ang_d[0] - zphi1) + kd["att"] * (ang_d1[0] - zphi2) - zphi3
                    - (Iy - Iz) / Ix * q * r)
    tau_theta = Iy * (ang_d2[1] + kp["att"] * (ang_d[1] - ztheta1) + kd["att"] * (ang_d1[1] - ztheta2) - ztheta3
                      - (Iz - Ix) / Iy * p * r)
    tau_psi = Iz * (ang_d2[2] + kp["psi"] * float(wrap_angle(ang_d[2] - zpsi1)) + kd["psi"] * (ang_d1[2] - zpsi2)
                    - zpsi3 - (Ix - Iy) / Iz * p * q)

    # 7-8. Thrust and mixing (section 3, steps 7-8).
    mixed = thrust_and_mixing(a_z, tau_phi, tau_theta, tau_psi, phi, theta, params)

    # 9. Each ESO on its y and b (the known input terms of section 3, step 9, on the applied wrench).
    if eso:
        b_xy, b_inner = known_input_terms(s, mixed["wrench"], params)
        new["eso_z1"], new["eso_z2"], new["eso_z3"] = eso3_step(
            memory["eso_z1"], memory["eso_z2"], memory["eso_z3"], s[_Y], np.concatenate([b_xy, b_inner]),
            c["beta1"], c["beta2"], c["beta3"], _LINEAR_ALPHA, _LINEAR_ALPHA, _LINEAR_DELTA, h,
        )

    out = controller_output(mixed, phi_d, theta_d, pos_d, ang_d, U1, U2, tilt_limited=limited,
                            eso_z1=np.array(z1, dtype=float), eso_z2=np.array(z2, dtype=float),
                            eso_z3=np.array(z3, dtype=float))
    return new, out
