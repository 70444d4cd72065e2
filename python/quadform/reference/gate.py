"""The measurement gate and the validity of a controller step (docs/algorithm.md section 3, step 0 and
"Validity"; not in the paper).

Every ``control.kind`` (section 7) goes through these, in :func:`.tracking.controller_step`, the one place where
the measured state enters a tracking controller and its applied wrench comes out:

* :func:`gate_step` -- step 0: each of the 12 measured components against a one-step prediction from the state
  the controller used at ``t_{k-1}`` (``s_u``) and the wrench it applied then (``W_a``); a component whose
  innovation exceeds its gate is replaced by its prediction; one rejected ``reinit_after`` steps in a row is
  accepted at the next step whatever its innovation, and then the observers are re-initialised at the used
  state (:func:`reinitialise`, ``what="observers"``);
* :func:`safe_output` -- the safe command of an invalid step (every rotor at the hover speed, clamped into the
  rotor limits).

The prediction uses the known-input terms of step 9 (:func:`.control_steps.known_input_terms`), evaluated on
``s_u`` and ``W_a`` whatever the kind and ``control.eso``.

Memory: the gate lives in the controller's memory (a flat dict of arrays, like the kinds' own), under the keys
``gate_s_u`` (12,), ``gate_W_a`` (4,), ``gate_count`` (12,: how many steps in a row each component has been
rejected) and ``reset_finite`` (0-d bool: the last reset was on a finite state).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ._typing import FloatArray, Memory, Params, Record, Vector
from .adrc import wrap_angle
from .control_steps import known_input_terms

__all__ = [
    "GATE_DEFAULTS",
    "GATE_KEYS",
    "OBSERVER_KEYS",
    "gate_params",
    "gate_thresholds",
    "gate_reset",
    "gate_prediction",
    "gate_step",
    "reinitialise",
    "safe_output",
    "hover_wrench",
]

#: ``control.gate`` and its defaults (section 3, step 0; both presets): [m], [deg], [m/s^2], [deg/s^2], [steps].
GATE_DEFAULTS: dict[str, float] = {
    "position": 1.0,
    "angle_deg": 20.0,
    "acceleration": 200.0,
    "angular_acceleration_deg": 50000.0,
    "reinit_after": 20,
}

#: The gate's keys in a controller's memory.
GATE_KEYS = ("gate_s_u", "gate_W_a", "gate_count")

#: Each kind's observer memory (re-initialised by the gate; the PID cascade has none).
OBSERVER_KEYS: dict[str, tuple[str, ...]] = {
    "adrc": ("outer_z1", "outer_z2", "inner_z1", "inner_z2", "inner_z3"),
    "ladrc": ("eso_z1", "eso_z2", "eso_z3"),
    "pid": (),
}

#: The yaw column of the 12-vector: its innovation is wrapped to (-pi, pi].
_PSI = 8


def gate_params(control: Params) -> dict[str, float]:
    """``control.gate`` with its defaults (a missing field takes its default; an unknown one is refused).

    The four gates are numbers in (0, inf] (``inf`` turns that gate off), ``reinit_after`` an integer >= 1.
    (The contract states neither range; these are the reference's reading.)
    """
    section = control.get("gate", {}) or {}
    if not isinstance(section, dict):
        raise ValueError(f"control.gate must be a section, got {section!r}")
    unknown = sorted(set(section) - set(GATE_DEFAULTS))
    if unknown:
        raise ValueError(f"control.gate: unknown field(s) {', '.join(unknown)} (known: {', '.join(GATE_DEFAULTS)})")
    out: dict[str, float] = {}
    for name, default in GATE_DEFAULTS.items():
        raw = section.get(name, default)
        if isinstance(raw, bool) or not isinstance(raw, (int, float)):
            raise ValueError(f"control.gate.{name} must be a number, got {raw!r}")
        if name == "reinit_after":
            if float(raw) != int(raw) or int(raw) < 1:
                raise ValueError(f"control.gate.reinit_after must be an integer >= 1, got {raw!r}")
            out[name] = int(raw)
        else:
            value = float(raw)
            if not value > 0.0:  # NaN and <= 0 refused; inf allowed (off)
                raise ValueError(f"control.gate.{name} must be in (0, inf] (inf: off), got {raw!r}")
            out[name] = value
    return out


def gate_thresholds(gate: dict[str, float], h: float) -> FloatArray:
    """The 12 thresholds on ``|measured - predicted|``: ``position`` for x, y, z; ``h acceleration`` for u, v, w;
    ``angle_deg`` for phi, theta, psi; ``h angular_acceleration_deg`` for p, q, r (SI units, rad)."""
    return np.array(
        [gate["position"]] * 3
        + [h * gate["acceleration"]] * 3
        + [math.radians(gate["angle_deg"])] * 3
        + [h * math.radians(gate["angular_acceleration_deg"])] * 3
    )


def hover_wrench(params: Params) -> FloatArray:
    """``(m g, 0, 0, 0)`` of the nominal plant: ``W_a`` at reset."""
    pp = params["plant"]
    return np.array([pp["m"] * pp["g"], 0.0, 0.0, 0.0])


def gate_reset(state0: Vector, params: Params | None = None) -> Memory:
    """The gate at ``reset(s0)``: ``s_u = s0``, ``W_a = (m g, 0, 0, 0)``, every count 0; and whether ``s0`` is
    finite.  Without ``params`` (the nominal plant unknown) ``W_a`` is NaN, read as ``(m g, 0, 0, 0)`` by
    :func:`gate_prediction`."""
    s = np.asarray(state0, dtype=float)
    return {
        "gate_s_u": s.copy(),
        "gate_W_a": hover_wrench(params) if params is not None else np.full(4, np.nan),
        "gate_count": np.zeros(12, dtype=np.int64),
        "reset_finite": np.array(bool(np.all(np.isfinite(s)))),
    }


def gate_prediction(memory: Memory, params: Params) -> FloatArray:
    """The one-step prediction of the 12 measured components from ``s_u`` and ``W_a``.

    Position ``p_u + h v_u``, velocity ``v_u + h a``, angle ``xi_u + h Omega_u``, rate ``Omega_u + h alpha``
    with ``a = (b_x, b_y, b_z)``, ``alpha = (b_phi, b_theta, b_psi)`` the known inputs of step 9.
    """
    h = params["h"]
    s_u = memory["gate_s_u"]
    W_a = memory["gate_W_a"]
    if np.isnan(W_a[0]):
        W_a = hover_wrench(params)
    b_xy, b_inner = known_input_terms(s_u, W_a, params)
    a_x, a_y = b_xy.tolist()
    a_z, alpha_phi, alpha_theta, alpha_psi = b_inner.tolist()
    x, y, z, u, v, w, phi, theta, psi, p, q, r = np.asarray(s_u, dtype=float).tolist()
    return np.array([
        x + h * u, y + h * v, z + h * w,
        u + h * a_x, v + h * a_y, w + h * a_z,
        phi + h * p, theta + h * q, psi + h * r,
        p + h * alpha_phi, q + h * alpha_theta, r + h * alpha_psi,
    ])


def gate_step(memory: Memory, measured: Vector,
              params: Params) -> tuple[FloatArray, NDArray[np.bool_], bool, NDArray[np.int64]]:
    """Step 0 on a finite measurement.  Returns ``(used, rejected, reinit, count)``.

    ``used`` (12,) is the gated state (the measurement, each rejected component replaced by its prediction);
    ``rejected`` (12,) bool; ``reinit`` whether some component beyond its gate had been rejected
    ``reinit_after`` steps in a row (accepted now: the observers are to be re-initialised at ``used``; one that
    is back within its gate is simply accepted); ``count`` the new run lengths of rejections.
    """
    s = np.asarray(measured, dtype=float)
    predicted = gate_prediction(memory, params)
    innovation = (s - predicted).tolist()
    innovation[_PSI] = wrap_angle(innovation[_PSI])
    reinit_after = params["gate"]["reinit_after"]
    used, rejected, new_count, reinit = [], [], [], False
    # component by component, on Python numbers
    for s_i, predicted_i, innovation_i, threshold_i, count_i in zip(
            s.tolist(), predicted.tolist(), innovation, params["gate_thresholds"].tolist(),
            memory["gate_count"].tolist()):
        beyond = abs(innovation_i) > threshold_i
        forced = beyond and count_i >= reinit_after
        rejected_i = beyond and not forced
        reinit = reinit or forced
        used.append(predicted_i if rejected_i else s_i)
        rejected.append(rejected_i)
        new_count.append(count_i + 1 if rejected_i else 0)
    return np.array(used), np.array(rejected, dtype=bool), reinit, np.array(new_count, dtype=np.int64)


def reinitialise(memory: Memory, state: Vector, params: Params, what: str = "observers") -> None:
    """Re-initialise, in place, parts of a controller's memory at ``state`` as at ``reset`` (section 3).

    ``what="observers"`` (the gate's re-initialisation): the kind's observers only (:data:`OBSERVER_KEYS`; the
    TDs are not, nor the PID's integrators and filters).  ``what="all"`` (an invalid step's, on a non-finite
    wrench): everything, as at reset (observers, TDs, the PID's integrators and filters, the gate).
    """
    from .tracking import controller_kind_of, kind_reset  # the kinds' resets live with their dispatch

    kind = controller_kind_of(params)
    fresh = {**kind_reset(state, kind), **gate_reset(state, params)}
    if what == "all":
        keys = list(fresh)
    elif what == "observers":
        keys = list(OBSERVER_KEYS[kind])
    else:
        raise ValueError(f"what must be 'observers' or 'all', got {what!r}")
    for key in keys:
        memory[key] = fresh[key]


def safe_output(params: Params) -> Record:
    """The safe command of an invalid step: every rotor at the hover speed ``sqrt(m g / (4 k_T))`` clamped into
    ``[rotor_speed_min, rotor_speed_max]``; the wrench the nominal forward mixing of those speeds; the desired
    angles 0 (a safe output carries no NaN); the other references NaN (diagnostics, not recorded)."""
    pp = params["plant"]
    speed = min(pp["w_max"], max(pp["w_min"], math.sqrt(pp["m"] * pp["g"] / (4.0 * pp["kT"]))))
    squared = np.full(4, speed * speed)
    wrench = pp["mixing"] @ squared
    return {
        "rotor_speed": np.full(4, speed),
        "rotor_speed_squared": squared,
        "wrench": wrench,
        "wrench_commanded": wrench.copy(),
        "phi_d": 0.0,
        "theta_d": 0.0,
        "position_d": np.full(3, np.nan),
        "attitude_d": np.full(3, np.nan),
        "U": np.full(2, np.nan),
        "tilt_limited": False,
    }
