"""Trajectory tracking controller of one quadrotor and Simulation 1 (paper Section IV and V).

Written from the paper and docs/algorithm.md sections 3 and 4: dynamic inversion in the outer
(position) loop, eq 21-25; back-stepping in the inner (altitude and attitude) loop, eq 26-31;
extended state observers, eq 23 and 27; tracking differentiators (eq 11) arranging every reference.

The controller is plain functions on a dict of NumPy arrays (its memory, made by
:func:`controller_reset`); the channels of one kind are stepped together as arrays:

* position TDs: x, y, z;           attitude TDs (``r_xi``) and rate TDs (``r_omega``): phi, theta, psi;
* outer ESOs (eq 23): u, v;         inner ESOs (eq 27): z, phi, theta, psi.

``control.kind`` (docs/algorithm.md section 7) selects the controller :func:`controller_reset` and
:func:`controller_step` run, and so what every :class:`~.vehicle.Vehicle` of both simulations flies: "adrc"
(the default; :func:`adrc_reset`, :func:`adrc_step`, the paper's controller above), "ladrc" (:mod:`.ladrc`) or
"pid" (:mod:`.pid`).  The steps the kinds share are written once, in :mod:`.control_steps`.

Two reference modes (docs/algorithm.md sections 3 and 5):

* setpoint mode (Simulation 1): ``setpoint = (x_sp, y_sp, z_sp, psi_sp)`` is arranged by the position
  TDs and the yaw TD of Table 1;
* feed-forward mode (Simulation 2, every vehicle of a formation): ``feedforward`` is the received
  reference packet ``(p_ref[3], v_ref[3], a_ref[3], psi_ref, r_ref, r_ref')`` and bypasses the position
  TDs (``x_d, x_d', x_d'' = p_ref, v_ref, a_ref``) and the yaw TD (``psi_d, psi_d', psi_d'' = psi_ref,
  r_ref, r_ref'``); the attitude TDs on ``phi_d, theta_d`` of eq 25 stay as in setpoint mode.

:func:`simulate_tracking` flies one :class:`~.vehicle.Vehicle` (the block Simulation 2 flies too): the
controller steps on the vehicle's sensor measurement, the true plant of docs/algorithm.md section 6 is
integrated (the nominal ``[plant]`` of section 2 unless ``[truth]``, ``[wind]``, ``[sensors]`` or
``disturbance.independent`` say otherwise; :func:`.truth.world_params`).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..scenarios import load_document
from . import ladrc, pid
from ._typing import FloatArray, Memory, Params, Record, Scenario, Vector
from .adrc import eso2_step, eso3_step, eso_spectral_radius_2, eso_spectral_radius_3, wrap_angle
from .control_steps import (
    FEEDFORWARD_SIZE,
    TILT_DIVERGED,
    attitude_references,
    controller_output,
    g1_transpose,
    known_input_terms,
    position_references,
    reference_memory,
    split_reference,
    thrust_and_mixing,
    tilt_limit_eq25,
)
from .gate import gate_params, gate_reset, gate_step, gate_thresholds, reinitialise, safe_output
from .plant import plant_params
from .truth import world_params

__all__ = [
    "load_scenario",
    "tracking_params",
    "CONTROLLER_KINDS",
    "check_observer_stability",
    "controller_reset",
    "controller_step",
    "adrc_reset",
    "adrc_step",
    "FEEDFORWARD_SIZE",
    "is_diverged",
    "simulate_tracking",
]

#: [m] a tracking error ``|position - p_sp|`` beyond which a run is diverged (section 4).
DIVERGED_TRACKING_ERROR = 1000.0

#: ``control.kind``: the tracking controller of every vehicle (docs/algorithm.md section 7).
CONTROLLER_KINDS = ("adrc", "ladrc", "pid")


def controller_kind_of(params: Params | None) -> str:
    """The kind a params dict (:func:`tracking_params`) selects: "adrc" without params or without ``kind``."""
    kind = "adrc" if params is None else params.get("kind", "adrc")
    if kind not in CONTROLLER_KINDS:
        raise ValueError(f"control.kind must be one of {', '.join(repr(k) for k in CONTROLLER_KINDS)}, got {kind!r}")
    return kind


def controller_kind(control: Params) -> str:
    """``control.kind`` of a scenario's ``[control]`` section: "adrc" when absent (section 7's default)."""
    kind = control.get("kind", "adrc")
    if not isinstance(kind, str) or kind not in CONTROLLER_KINDS:
        raise ValueError(f"control.kind must be one of {', '.join(repr(k) for k in CONTROLLER_KINDS)}, got {kind!r}")
    return kind


# --------------------------------------------------------------------------------------------
# Scenario
# --------------------------------------------------------------------------------------------


def _nest(flat: Mapping[Any, Any]) -> Params:
    """Turn ``{"plant.mass": 1.0, ...}`` into nested dicts; nested input passes through."""
    nested: Params = {}
    # Plain keys first, so that a dotted key overrides a field of a nested section.
    for key, value in sorted(flat.items(), key=lambda item: "." in str(item[0])):
        if isinstance(value, dict):
            value = _nest(value)
        parts = str(key).split(".")
        node = nested
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        if isinstance(value, dict) and isinstance(node.get(parts[-1]), dict):
            node[parts[-1]].update(value)
        else:
            node[parts[-1]] = value
    return nested


def load_scenario(scenario: Scenario) -> Params:
    """A scenario as nested dicts: from a TOML path (with its ``base`` files composed under it, the package's
    file format: quadform.scenarios.load_document), a nested dict, or a dict with dotted keys."""
    if isinstance(scenario, (str, os.PathLike)):
        return load_document(Path(scenario))
    return _nest(dict(scenario))


def tracking_params(scenario: Scenario) -> Params:
    """Everything Simulation 1 needs, in SI units and radians, as one plain dict.

    Reads the sections ``sim``, ``plant``, ``control`` (with ``td``, ``outer``, ``inner``, and the section of
    ``control.kind`` when it is "ladrc" or "pid": ``ladrc``, resp. ``pid``, every field required),
    ``disturbance``, ``initial`` and ``reference`` of a scenario shaped like
    ``presets/tracking_paper.toml``; ``*_deg`` fields are converted to radians.  ``world`` holds the
    truth world of docs/algorithm.md section 6 (``sim.seed``, ``[truth]``, ``[wind]``, ``[sensors]``,
    ``disturbance.independent``; :func:`.truth.world_params`), the nominal vehicle by default.
    """
    sc = load_scenario(scenario)
    sim = sc.get("sim", {})
    control = sc.get("control", {})
    initial = sc.get("initial", {})
    reference = sc.get("reference", {})

    params: Params = {
        "plant": plant_params(sc["plant"], sc.get("disturbance")),
        "duration": float(sim.get("duration", 30.0)),
        "h": float(sim.get("control_period", 0.01)),
        "substeps": int(sim.get("plant_substeps", 1)),
        "eso": bool(control.get("eso", True)),
        "tilt_max": math.radians(float(control.get("tilt_max_deg", 30.0))),
        # section 3 step 6: the yaw channel's r_d is clamped to +-yaw_rate_max (no limit when not given)
        "yaw_rate_max": math.radians(float(control.get("yaw_rate_max_deg", math.inf))),
        "td": {k: float(v) for k, v in control["td"].items()},
        "outer": {k: float(v) for k, v in control["outer"].items()},
        "inner": {k: float(v) for k, v in control["inner"].items()},
        "world": world_params(sc),
        "kind": controller_kind(control),
        # section 3, step 0: the measurement gate (control.gate, every field defaulted)
        "gate": gate_params(control),
        # section 4: only rows with k a multiple of sim.record_every are recorded (and the last one)
        "record_every": record_every(sim),
    }
    params["gate_thresholds"] = gate_thresholds(params["gate"], params["h"])
    # section 7: the baseline's own section, read only when it is selected; no defaults in the reference
    if params["kind"] == "ladrc":
        params["ladrc"] = ladrc.ladrc_params(control)
    elif params["kind"] == "pid":
        params["pid"] = pid.pid_params(control, params["h"])

    state0 = np.zeros(12)
    state0[0:3] = initial.get("position", [0.0, 0.0, 0.0])
    state0[3:6] = initial.get("velocity", [0.0, 0.0, 0.0])
    if "attitude_deg" in initial:
        state0[6:9] = np.radians(np.asarray(initial["attitude_deg"], dtype=float))
    else:
        state0[6:9] = initial.get("attitude", [0.0, 0.0, 0.0])
    state0[9:12] = initial.get("rates", [0.0, 0.0, 0.0])
    params["state0"] = state0

    if "psi_deg" in reference:
        psi_sp = math.radians(float(reference["psi_deg"]))
    else:
        psi_sp = float(reference.get("psi", 0.0))
    position_sp = np.asarray(reference.get("position", [0.0, 0.0, 0.0]), dtype=float)
    params["setpoint"] = np.array([position_sp[0], position_sp[1], position_sp[2], psi_sp])
    return params


def record_every(sim: Params) -> int:
    """``sim.record_every`` (section 4): an integer in [1, 1e6], default 1."""
    raw = sim.get("record_every", 1)
    if isinstance(raw, bool) or not isinstance(raw, (int, float)) or float(raw) != int(raw) \
            or not 1 <= int(raw) <= 1_000_000:
        raise ValueError(f"sim.record_every must be an integer in [1, 1e6], got {raw!r}")
    return int(raw)


def recorded_rows(n_rows: int, every: int) -> NDArray[np.int_]:
    """The rows a run of ``n_rows`` rows (``k = 0 .. n_rows - 1``; the last one is ``k = N`` or the diverged
    one) records: ``k`` a multiple of ``every``, and the last row (section 4)."""
    rows = np.arange(0, n_rows, every)
    if n_rows and rows[-1] != n_rows - 1:
        rows = np.append(rows, n_rows - 1)
    return rows


def check_observer_stability(params: Params) -> dict[str, float]:
    """Spectral radii of the linearised observers (docs/algorithm.md section 1); refuse >= 1.

    Those of the selected ``control.kind``: the ADRC's outer and inner ESOs, the linear ADRC's observers
    (:func:`.ladrc.check_ladrc_stability`); the PID cascade has none (an empty dict).
    """
    kind = params.get("kind", "adrc")
    if kind == "ladrc":
        return ladrc.check_ladrc_stability(params)
    if kind == "pid":
        return {}
    h = params["h"]
    o, i = params["outer"], params["inner"]
    radii = {
        "outer": eso_spectral_radius_2(o["beta_01"], o["beta_02"], o["alpha"], o["delta"], h),
        "inner": eso_spectral_radius_3(
            i["beta_1"], i["beta_2"], i["beta_3"], i["alpha_1"], i["alpha_2"], i["delta"], h
        ),
    }
    if radii["outer"] >= 1.0:
        raise ValueError(
            f"outer ESO unstable at h={h}: beta_01={o['beta_01']}, beta_02={o['beta_02']}, "
            f"alpha={o['alpha']}, delta={o['delta']} give spectral radius {radii['outer']:.4f} >= 1"
        )
    if radii["inner"] >= 1.0:
        raise ValueError(
            f"inner ESO unstable at h={h}: beta_1={i['beta_1']}, beta_2={i['beta_2']}, "
            f"beta_3={i['beta_3']}, alpha_1={i['alpha_1']}, alpha_2={i['alpha_2']}, "
            f"delta={i['delta']} give spectral radius {radii['inner']:.4f} >= 1"
        )
    return radii


# --------------------------------------------------------------------------------------------
# Controller
# --------------------------------------------------------------------------------------------


def kind_reset(state0: Vector, kind: str) -> Memory:
    """The initial memory of ``kind``'s own controller (TDs, observers, integrators), without the gate."""
    if kind == "ladrc":
        return ladrc.ladrc_reset(state0)
    if kind == "pid":
        return pid.pid_reset(state0)
    if kind != "adrc":
        raise ValueError(f"control.kind must be one of {', '.join(repr(k) for k in CONTROLLER_KINDS)}, got {kind!r}")
    return adrc_reset(state0)


def controller_reset(state0: Vector, params: Params | None = None) -> Memory:
    """Initial memory of the tracking controller of ``params["kind"]`` (docs/algorithm.md sections 3 and 7).

    ``params`` (:func:`tracking_params`) selects the kind; without it, or without ``kind``, the ADRC of
    section 3 (:func:`adrc_reset`).  "ladrc": :func:`.ladrc.ladrc_reset`; "pid": :func:`.pid.pid_reset`.
    Every kind's memory also holds the measurement gate of section 3, step 0 (:func:`.gate.gate_reset`: ``s_u =
    s0``, ``W_a = (m g, 0, 0, 0)``, every count 0) and whether ``s0`` was finite (a reset on a non-finite state
    makes every step invalid until a finite reset).
    """
    return {**kind_reset(state0, controller_kind_of(params)), **gate_reset(state0, params)}


def controller_step(memory: Memory, state: Vector, setpoint: ArrayLike | None, params: Params, eso: bool = True,
                    feedforward: ArrayLike | None = None) -> tuple[Memory, Record]:
    """One control period at ``t_k`` of the tracking controller of ``params["kind"]`` (sections 3 and 7).

    ``state`` is the measured state (12,), ``setpoint`` is ``(x_sp, y_sp, z_sp, psi_sp)``.
    ``feedforward`` (section 5, "The vehicles"), when given, is the received reference
    ``(p_ref[3], v_ref[3], a_ref[3], psi_ref, r_ref, r_ref')`` (12,); it replaces the position TDs
    and the yaw TD, and ``setpoint`` is then ignored (may be None).  ``memory`` is that of
    :func:`controller_reset` with the same ``params``.  The kinds: "adrc" (the default) :func:`adrc_step`;
    "ladrc" :func:`.ladrc.ladrc_step`; "pid" :func:`.pid.pid_step` (``eso`` has no effect on it).

    Every kind goes through the same two things here (section 3): the measurement gate of step 0
    (:func:`.gate.gate_step`; the kind steps on the gated state, and a forced acceptance re-initialises its
    observers at it first), and the validity: a non-finite measurement or reference, or a memory reset on a
    non-finite state, gives the safe command (:func:`.gate.safe_output`) and leaves the memory unchanged; a
    non-finite wrench of step 7 gives the safe command, ``reinitialised``, and re-initialises everything at
    the gated state as at reset (observers, TDs, the PID's integrators and filters, the gate).

    Returns ``(new_memory, out)`` with ``out`` holding ``rotor_speed`` (4,), ``rotor_speed_squared`` (the
    clamped squares it is the root of), ``wrench`` (the applied ``F, tau_phi, tau_theta, tau_psi``, the
    nominal forward mixing of the clamped squares), ``wrench_commanded``, ``phi_d``, ``theta_d`` (eq 25),
    ``U`` (after the tilt limit), ``tilt_limited`` (whether the tilt limit was active) and the references
    ``position_d``, ``attitude_d`` (and each kind's own diagnostics); and, from step 0 and the validity,
    ``valid`` (bool), ``rejected`` (int, the 12-bit mask: bit i for state i), ``reinitialised`` (bool: the
    gate re-initialised the observers) and ``used_state`` (12,: the gated state).
    """
    kind = controller_kind_of(params)
    sp, ff = split_reference(setpoint, feedforward)
    s = np.asarray(state, dtype=float)
    reference = sp if ff is None else ff
    # Every step stores new arrays in its memory (none is changed in place): a shallow copy leaves `memory` as it was.
    copy = dict(memory)
    if not (bool(memory["reset_finite"]) and _all_finite(s) and _all_finite(reference)):
        out = safe_output(params)
        out.update(valid=False, rejected=0, reinitialised=False, used_state=s.copy())
        return copy, out  # the internal state is left unchanged

    # 0. The measurement gate: the kind steps on the used state.
    used, rejected, reinit, count = gate_step(copy, s, params)
    if reinit:
        reinitialise(copy, used, params, "observers")
    if kind == "adrc":
        new, out = adrc_step(copy, used, sp, ff, params, eso)
    elif kind == "ladrc":
        new, out = ladrc.ladrc_step(copy, used, sp, ff, params, eso)
    else:
        new, out = pid.pid_step(copy, used, sp, ff, params)
    mask = sum(1 << i for i, rejected_i in enumerate(rejected.tolist()) if rejected_i)

    wrench = out["wrench_commanded"]
    if not (_all_finite(wrench) and not np.isnan(np.linalg.solve(params["plant"]["mixing"], wrench)).any()):
        # Validity: an internal overflow (a wrench that is not finite, or whose inverse mixing is not a
        # number); the mixer never sees it.  Everything starts afresh at the used state, as at reset.
        reinitialise(copy, used, params, "all")
        out = safe_output(params)
        out.update(valid=False, rejected=mask, reinitialised=True, used_state=used)
        return copy, out

    new["gate_s_u"] = used.copy()
    new["gate_W_a"] = np.array(out["wrench"], dtype=float)
    new["gate_count"] = count
    out.update(valid=True, rejected=mask, reinitialised=reinit, used_state=used)
    return new, out


def _all_finite(values: FloatArray) -> bool:
    """``np.all(np.isfinite(values))``, on Python floats (quicker on the few numbers of a state)."""
    return all(map(math.isfinite, values.ravel().tolist()))


def adrc_reset(state0: Vector) -> Memory:
    """Initial memory of the ADRC (docs/algorithm.md section 3, "Initialisation").

    Every TD starts at the initial value of its signal with zero derivative: the position TDs at
    the measured position, the attitude TDs at the measured angles, the rate TDs at 0.  Every ESO
    starts at its measurement (``u, v`` outer; ``z, phi, theta, psi`` inner), the inner ESOs'
    ``z2`` at the measured rates (``w, p, q, r``), all disturbance estimates at 0.
    """
    s = np.asarray(state0, dtype=float)
    return {
        **reference_memory(s),
        "outer_z1": s[3:5].copy(),
        "outer_z2": np.zeros(2),
        "inner_z1": s[[2, 6, 7, 8]].copy(),
        "inner_z2": s[[5, 9, 10, 11]].copy(),
        "inner_z3": np.zeros(4),
    }


def adrc_step(memory: Memory, state: Vector, sp: FloatArray, ff: FloatArray | None, params: Params,
              eso: bool = True) -> tuple[Memory, Record]:
    """One control period of the paper's ADRC at ``t_k`` (docs/algorithm.md section 3, steps 1-9).

    ``sp``, ``ff``: :func:`.control_steps.split_reference` (``ff`` None in setpoint mode).  The attitude TDs
    on ``phi_d, theta_d`` are stepped in both modes; in feed-forward mode the yaw TDs are still stepped (on
    ``psi_ref``) but their output is not used.  Returns ``(new_memory, out)`` (:func:`controller_step`).
    """
    pp = params["plant"]
    outer, inner = params["outer"], params["inner"]
    h = params["h"]
    g = pp["g"]
    Ix, Iy, Iz = pp["Ix"], pp["Iy"], pp["Iz"]

    s = np.asarray(state, dtype=float)
    x, y, z, u, v, w, phi, theta, psi, p, q, r = s.tolist()
    # Every update below stores a new array (none is changed in place): a shallow copy leaves `memory` as it was.
    new = dict(memory)

    # Disturbance estimates from the previous step (predictor form, step 9); zero without ESO.
    if eso:
        zx2, zy2 = memory["outer_z2"].tolist()
        sigma_z, sigma_phi, sigma_theta, sigma_psi = memory["inner_z3"].tolist()
    else:
        zx2 = zy2 = sigma_z = sigma_phi = sigma_theta = sigma_psi = 0.0

    # 1. Position references: TDs of eq 11 (Table 1: r_xy for x, y; r_z for z), or the fed-forward ones.
    pos_d, pos_d1, pos_d2 = position_references(memory, new, sp, ff, params)
    x_d, y_d, z_d = pos_d
    x_d1, y_d1, z_d1 = pos_d1
    x_d2, y_d2, z_d2 = pos_d2

    # 2. Outer loop, dynamic inversion (eq 24) with G1(psi) of eq 22, G1^-1 = G1^T.
    nu_x = x_d2 - outer["k_x1"] * (u - x_d1) - outer["k_x2"] * (x - x_d)
    nu_y = y_d2 - outer["k_y1"] * (v - y_d1) - outer["k_y2"] * (y - y_d)
    U1, U2 = g1_transpose(psi, nu_x - zx2, nu_y - zy2)

    # 3. Altitude, back-stepping (eq 29-31, erratum 6): w_d is the virtual control of eq 29.
    e1_z = z - z_d
    w_d = -inner["k_z1"] * e1_z + z_d1
    a_z = g - sigma_z + z_d2 - e1_z - inner["k_z1"] * (w - z_d1) - inner["k_z2"] * (w - w_d)

    # 4. Tilt limit and the thrust used in eq 25 (erratum 7): F_att realises (U1, U2, a_att).
    U1, U2, phi_d, theta_d, limited = tilt_limit_eq25(U1, U2, a_z, params)

    # 5. Attitude references: TD_xi on the angle, then TD_omega on the rate TD_xi just produced.
    ang_d, ang_d1, ang_d2 = attitude_references(memory, new, phi_d, theta_d, sp, ff, params)

    # 6. Attitude, back-stepping (eq 29-31): e1 = angle - a_d, rate_d = -k1 e1 + a_d'; the yaw
    #    channel's r_d clamped to +-yaw_rate_max (not in the paper).
    yaw_rate_max = params.get("yaw_rate_max", math.inf)

    def attitude_torque(angle: float, rate: float, idx: int, k1: float, k2: float, inertia: float, coriolis: float,
                        sigma: float, wrap: bool = False) -> float:
        e1 = angle - ang_d[idx]
        if wrap:
            e1 = float(wrap_angle(e1))
        rate_d = -k1 * e1 + ang_d1[idx]
        if idx == 2:
            rate_d = min(yaw_rate_max, max(-yaw_rate_max, rate_d))
        torque: float = inertia * (
            coriolis - sigma + ang_d2[idx] - e1 - k1 * (rate - ang_d1[idx]) - k2 * (rate - rate_d)
        )
        return torque

    tau_phi = attitude_torque(
        phi, p, 0, inner["k_phi1"], inner["k_phi2"], Ix, (Iz - Iy) / Ix * q * r, sigma_phi
    )
    tau_theta = attitude_torque(
        theta, q, 1, inner["k_theta1"], inner["k_theta2"], Iy, (Ix - Iz) / Iy * p * r, sigma_theta
    )
    tau_psi = attitude_torque(
        psi, r, 2, inner["k_psi1"], inner["k_psi2"], Iz, (Iy - Ix) / Iz * p * q, sigma_psi, wrap=True
    )

    # 7-8. Thrust (eq 31, first row, erratum 3) with the measured angles; mixing (inverse of eq 6,
    #      erratum 1) with the rotor limits; applied = forward mixing.
    mixed = thrust_and_mixing(a_z, tau_phi, tau_theta, tau_psi, phi, theta, params)

    # 9. Observers, fed the measurement at t_k and the input actually applied.
    if eso:
        b_outer, b_inner = known_input_terms(s, mixed["wrench"], params)
        # Outer ESOs (eq 23, erratum 2), with eq 21 on the applied thrust and measured attitude.
        new["outer_z1"], new["outer_z2"] = eso2_step(
            memory["outer_z1"], memory["outer_z2"], np.array([u, v]), b_outer,
            outer["beta_01"], outer["beta_02"], outer["alpha"], outer["delta"], h,
        )
        # Inner ESOs (eq 27 with the model of eq 26; erratum 3: z input gain cos th cos ph / m).
        new["inner_z1"], new["inner_z2"], new["inner_z3"] = eso3_step(
            memory["inner_z1"], memory["inner_z2"], memory["inner_z3"],
            np.array([z, phi, theta, psi]), b_inner,
            inner["beta_1"], inner["beta_2"], inner["beta_3"],
            inner["alpha_1"], inner["alpha_2"], inner["delta"], h,
        )

    out = controller_output(mixed, phi_d, theta_d, pos_d, ang_d, U1, U2, tilt_limited=limited)
    return new, out


# --------------------------------------------------------------------------------------------
# Simulation 1
# --------------------------------------------------------------------------------------------


def is_diverged(state: Vector, position_sp: Vector | None = None) -> bool:
    """Divergence test of docs/algorithm.md section 4 (and DESIGN.md "Metrics").

    Not finite, or tilt ``acos(cos phi cos theta)`` above 80 deg, or the tracking error
    ``|position - p_sp| > 1000 m`` (``position_sp``: the position setpoint the controller was given at that
    step; without it only the first two tests).  Distance from the origin alone is no verdict.
    """
    s = np.asarray(state, dtype=float)
    if not _all_finite(s):
        return True
    tilt = math.acos(min(1.0, max(-1.0, math.cos(s[6]) * math.cos(s[7]))))
    if tilt > TILT_DIVERGED:
        return True
    if position_sp is None:
        return False
    error = s[0:3] - np.asarray(position_sp, dtype=float)[0:3]
    return math.sqrt(float(error.dot(error))) > DIVERGED_TRACKING_ERROR  # |error|, as np.linalg.norm computes it


def simulate_tracking(scenario: Scenario, eso: bool = True) -> Record:
    """Simulation 1 of the paper (Section V) on the NumPy reference (docs/algorithm.md sections 4 and 6).

    ``scenario``: a nested dict as parsed from a TOML preset (``presets/tracking_paper.toml``), a
    dict with dotted keys, or a path to a TOML file.  ``eso`` selects the two cases of Fig 2 (it
    overrides ``control.eso``).  One :class:`~.vehicle.Vehicle` (vehicle 0) flies the setpoint: rows
    ``k = 0..N``, ``N = round(duration / h)``, ``t_k = k h``; at each row its sensors measure the true
    state, its controller steps on the measurement (through the gate of section 3, step 0), the row is
    recorded, and for ``k < N`` the period's wind is taken and the true plant is integrated to ``t_{k+1}`` with
    the rotor command held (section 6, "One step").  A diverged true state (section 4: not finite, tilted
    beyond 80 deg, or more than 1000 m from the setpoint) ends the run at its row.  Only the rows with ``k`` a
    multiple of ``sim.record_every`` are kept, and the last one; the metrics are on those.

    Returns a dict of NumPy arrays: ``t`` (n,), ``state`` (n, 12, true), ``measured`` (n, 12, what the
    controller saw), ``reference`` (n, 12: ``x_sp y_sp z_sp u_sp v_sp w_sp phi_d theta_d psi_sp p_sp q_sp
    r_sp``), ``control`` (n, 4: applied ``F, tau_phi, tau_theta, tau_psi`` as the controller computes it
    with the nominal mixer), ``rotor_speed`` (n, 4, commanded), ``diverged_at`` (float or None),
    ``ground_violation_at`` (float or None, :func:`.metrics.ground_violation_at`), ``gate_rejections`` (int:
    the controller steps at which the gate rejected at least one component), ``gate_reinits`` (int: its
    re-initialisations of the observers) and ``true_params`` (the true vehicle's parameter dict).
    """
    # The vehicle block imports this module's controller: imported here, not above.
    from .metrics import ground_violation_at
    from .vehicle import Vehicle

    params = tracking_params(scenario)
    if eso:
        check_observer_stability(params)
    h = params["h"]
    n_steps = int(round(params["duration"] / h))
    setpoint = params["setpoint"]

    t_rec = np.empty(n_steps + 1)
    state_rec = np.empty((n_steps + 1, 12))
    measured_rec = np.empty((n_steps + 1, 12))
    ref_rec = np.empty((n_steps + 1, 12))
    control_rec = np.empty((n_steps + 1, 4))
    rotor_rec = np.empty((n_steps + 1, 4))

    vehicle = Vehicle(0, params, params["state0"], eso=eso)
    diverged_at = None
    n_rows = n_steps + 1
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        for k in range(n_steps + 1):
            t_k = k * h
            state = vehicle.state.copy()
            diverged = is_diverged(state, setpoint[0:3])
            measured = vehicle.measure()
            try:
                out = vehicle.control(setpoint=setpoint)
                control_k, rotor_k = out["wrench"], out["rotor_speed"]
                phi_d, theta_d = out["phi_d"], out["theta_d"]
            except (ValueError, OverflowError):  # math domain errors on a diverged state
                if not diverged:
                    raise
                control_k = rotor_k = np.full(4, np.nan)
                phi_d = theta_d = math.nan
            t_rec[k] = t_k
            state_rec[k] = state
            measured_rec[k] = measured
            ref_rec[k] = [setpoint[0], setpoint[1], setpoint[2], 0.0, 0.0, 0.0,
                          phi_d, theta_d, setpoint[3], 0.0, 0.0, 0.0]
            control_rec[k] = control_k
            rotor_rec[k] = rotor_k
            if diverged:
                diverged_at = t_k
                n_rows = k + 1
                break
            if k < n_steps:
                vehicle.advance(t_k)

    rows = recorded_rows(n_rows, params["record_every"])
    return {
        "t": t_rec[rows],
        "state": state_rec[rows],
        "measured": measured_rec[rows],
        "reference": ref_rec[rows],
        "control": control_rec[rows],
        "rotor_speed": rotor_rec[rows],
        "diverged_at": diverged_at,
        "ground_violation_at": ground_violation_at(t_rec[rows], state_rec[rows]),
        "gate_rejections": vehicle.gate_rejections,
        "gate_reinits": vehicle.gate_reinits,
        "true_params": vehicle.true_params,
    }
