"""The true vehicle: what is integrated, as opposed to the nominal ``[plant]`` the controller is designed for.

docs/algorithm.md section 6, "The world the controller does not know" (not in the paper):

* :func:`truth_params` -- the ``[truth]`` section with its defaults, checked;
* :func:`draw_truth` -- vehicle i's true parameters: seven uniforms of its truth stream in the order mass,
  J_x, J_y, J_z, k_T, k_d, l, ``factor = scale (1 + spread (2 u - 1))``, true = nominal times factor
  (gravity and the rotor limits nominal);
* :func:`gust_phase` and :func:`vehicle_gust` -- ``disturbance.independent``: vehicle i's gust
  ``(a_x, a_y, a_z) sign(sin(omega t + phi_i))``, ``phi_i = 2 pi u_0`` of its gust stream;
* :class:`Motors` and :func:`motor_speed` -- the first-order motor lag, solved exactly,
  ``w(t_k + s) = w_cmd + (w_k - w_cmd) exp(-s / T_m)``;
* :func:`drag_acceleration` -- RotorPy's parasitic drag, ``a_drag = -(1/m) R (|v_b| c . v_b)``,
  ``v_b = R^T (v - w_air)``;
* :class:`TruePlant` -- one control period of the true vehicle (``dynamics = "paper"``: eq 5 with the true
  parameters; ``"rigid_body"``: :mod:`.rigid_body`), classical RK4 with the sub-steps of section 2, the
  wrench of the true mixer at the rotor speeds of each stage time.

With every field at its default the true vehicle is the nominal one and each formula reduces to section 2
exactly: factors of exactly 1, no drag term, the wrench computed once per period, nothing drawn.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from ._typing import FloatArray, Params, Vector
from .plant import derivative_floats, gust, gust_floats, mixing_matrix
from .rigid_body import (
    euler_rotation_matrix,
    normalise_quaternion,
    quaternion_rotation_matrix,
    rigid_body_derivative,
    state12_to_13,
    state13_to_12,
)
from .rng import Stream
from .sensors import sensor_params
from .wind import wind_params

__all__ = [
    "TRUTH_DEFAULTS",
    "DYNAMICS",
    "truth_params",
    "is_default_truth",
    "draw_truth",
    "gust_phase",
    "vehicle_gust",
    "motor_speed",
    "Motors",
    "drag_acceleration",
    "TruePlant",
    "world_params",
]

#: The defaults of ``[truth]`` (section 6): the true vehicle is the nominal one.
TRUTH_DEFAULTS = {
    "mass_scale": 1.0,
    "inertia_scale": [1.0, 1.0, 1.0],
    "thrust_coefficient_scale": 1.0,
    "drag_torque_coefficient_scale": 1.0,
    "arm_length_scale": 1.0,
    "spread": 0.0,
    "motor_time_constant": 0.0,
    "drag": [0.0, 0.0, 0.0],
    "dynamics": "paper",
}
DYNAMICS = ("paper", "rigid_body")
_SCALES = ("mass_scale", "thrust_coefficient_scale", "drag_torque_coefficient_scale", "arm_length_scale")


def _vec3(value: ArrayLike, name: str) -> FloatArray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(3, float(arr))
    if arr.shape != (3,):
        raise ValueError(f"truth.{name} must be 3 numbers (x, y, z), got {value!r}")
    return arr.copy()


def truth_params(truth: Params | None) -> Params:
    """The ``[truth]`` section with the defaults of section 6, converted and range-checked."""
    truth = {**TRUTH_DEFAULTS, **dict(truth or {})}
    out: Params = {name: float(truth[name]) for name in _SCALES}
    out["inertia_scale"] = _vec3(truth["inertia_scale"], "inertia_scale")
    out["spread"] = float(truth["spread"])
    out["motor_time_constant"] = float(truth["motor_time_constant"])
    out["drag"] = _vec3(truth["drag"], "drag")
    out["dynamics"] = str(truth["dynamics"])
    for name in _SCALES:
        if not 0.0 < out[name] <= 100.0:
            raise ValueError(f"truth.{name} must be in (0, 100], got {out[name]}")
    if not np.all((out["inertia_scale"] > 0.0) & (out["inertia_scale"] <= 100.0)):
        raise ValueError(f"truth.inertia_scale must be in (0, 100], got {out['inertia_scale'].tolist()}")
    if not 0.0 <= out["spread"] < 1.0:
        raise ValueError(f"truth.spread must be in [0, 1), got {out['spread']}")
    if not 0.0 <= out["motor_time_constant"] <= 1.0:
        raise ValueError(f"truth.motor_time_constant must be in [0, 1] s, got {out['motor_time_constant']}")
    if not np.all((out["drag"] >= 0.0) & (out["drag"] <= 100.0)):
        raise ValueError(f"truth.drag must be in [0, 100] N s^2/m^2, got {out['drag'].tolist()}")
    if out["dynamics"] not in DYNAMICS:
        raise ValueError(f"truth.dynamics must be one of {', '.join(DYNAMICS)}, got {out['dynamics']!r}")
    return out


def is_default_truth(tp: Params) -> bool:
    """True when ``tp`` (from :func:`truth_params`) is the nominal vehicle of section 2."""
    return (
        all(tp[name] == 1.0 for name in _SCALES)
        and bool(np.all(tp["inertia_scale"] == 1.0))
        and tp["spread"] == 0.0
        and tp["motor_time_constant"] == 0.0
        and not np.any(tp["drag"] != 0.0)
        and tp["dynamics"] == "paper"
    )


def draw_truth(nominal: Params, tp: Params, stream: Stream | None = None) -> Params:
    """Vehicle i's true plant parameters (a dict shaped like :func:`plant.plant_params`'s).

    Factors ``scale (1 + spread (2 u - 1))`` for mass, J_x, J_y, J_z, k_T, k_d, l, with seven uniforms of
    the vehicle's truth stream in that order (drawn only when ``spread > 0``; with ``spread = 0`` the factor
    is the scale itself).  Gravity, the rotor limits and the gusts are the nominal ones.  The result also
    carries ``factors`` (7,), ``drag`` (3,), ``motor_time_constant`` and ``dynamics``.
    """
    scales = np.array(
        [
            tp["mass_scale"],
            *tp["inertia_scale"],
            tp["thrust_coefficient_scale"],
            tp["drag_torque_coefficient_scale"],
            tp["arm_length_scale"],
        ]
    )
    if tp["spread"] > 0.0:
        if stream is None:
            raise ValueError("a truth spread needs the vehicle's truth stream")
        u = np.array([stream.uniform() for _ in range(7)])
        factors = scales * (1.0 + tp["spread"] * (2.0 * u - 1.0))
    else:
        factors = scales.copy()
    true = dict(nominal)
    for name, factor in zip(("m", "Ix", "Iy", "Iz", "kT", "kd", "l"), factors):
        true[name] = nominal[name] * float(factor)
    true["gust"] = np.asarray(nominal["gust"], dtype=float).copy()
    true["mixing"] = mixing_matrix(true)
    true["mixing_inverse"] = np.linalg.inv(true["mixing"])
    true["factors"] = factors
    true["drag"] = np.asarray(tp["drag"], dtype=float).copy()
    true["motor_time_constant"] = float(tp["motor_time_constant"])
    true["dynamics"] = tp["dynamics"]
    return true


# --------------------------------------------------------------------------------------------
# Gusts per vehicle
# --------------------------------------------------------------------------------------------


def gust_phase(stream: Stream) -> float:
    """``phi_i = 2 pi u_0``, the first uniform of vehicle i's gust stream."""
    return 2.0 * math.pi * stream.uniform()


def vehicle_gust(t: float, params: Params, phase: float | None = None) -> FloatArray:
    """Vehicle i's gust: ``(a_x, a_y, a_z) sign(sin(omega t + phi_i))``; section 2's :func:`plant.gust`
    (no phase added) when ``phase`` is None (``disturbance.independent = false``)."""
    if phase is None:
        return gust(t, params)
    amplitude: FloatArray = params["gust"]
    sign: float = np.sign(math.sin(params["gust_frequency"] * t + phase))
    return amplitude * sign


# --------------------------------------------------------------------------------------------
# Motors
# --------------------------------------------------------------------------------------------


def motor_speed(w_start: Vector, w_cmd: Vector, s: float, time_constant: float) -> FloatArray:
    """The exact solution of the first-order lag ``T_m w' = w_cmd - w`` at ``s`` after the start::

        w(t_k + s) = w_cmd + (w_k - w_cmd) exp(-s / T_m)

    A convex combination of ``w_k`` and ``w_cmd`` (weights ``exp(-s/T_m)`` in [0, 1]), so it stays within
    the rotor limits when both are.  ``T_m = 0``: ``w_cmd``.
    """
    w_cmd = np.asarray(w_cmd, dtype=float)
    if time_constant <= 0.0:
        return w_cmd.copy()
    w_k: FloatArray = np.asarray(w_start, dtype=float)
    return w_cmd + (w_k - w_cmd) * math.exp(-s / time_constant)


class Motors:
    """The four rotors of one true vehicle (section 6, "Motors").

    ``speed`` is ``w_k``, the speed at the start of the period; ``None`` until the first command, which the
    motors then spin at (``w_0 = w_cmd`` of row 0).  :meth:`at` gives the speeds ``s`` into the period,
    :meth:`advance` moves to ``w_{k+1} = w(t_k + h)``.
    """

    def __init__(self, time_constant: float) -> None:
        self.time_constant = float(time_constant)
        self.speed: FloatArray | None = None

    def command(self, w_cmd: Vector) -> None:
        """The command of the period; the first one also sets ``w_0``."""
        self.w_cmd: FloatArray = np.asarray(w_cmd, dtype=float).copy()
        if self.speed is None:
            self.speed = self.w_cmd.copy()

    def at(self, s: float) -> FloatArray:
        assert self.speed is not None  # set by the first command()
        return motor_speed(self.speed, self.w_cmd, s, self.time_constant)

    def advance(self, h: float) -> None:
        self.speed = self.at(h)


# --------------------------------------------------------------------------------------------
# Drag
# --------------------------------------------------------------------------------------------


def drag_acceleration(velocity: Vector, rotation: FloatArray, w_air: Vector, drag: Vector,
                      mass: float) -> FloatArray:
    """RotorPy's parasitic drag (section 6): ``v_b = R^T (v - w_air)``, ``a = -(1/m) R (|v_b| c . v_b)``.

    ``rotation`` is ``R`` (body to earth), ``drag`` the coefficients ``c`` [N s^2/m^2] of the body axes."""
    v_b = rotation.T @ (np.asarray(velocity, dtype=float) - np.asarray(w_air, dtype=float))
    speed = math.sqrt(float(v_b @ v_b))
    a_drag: FloatArray = -(1.0 / mass) * (rotation @ (speed * np.asarray(drag, dtype=float) * v_b))
    return a_drag


# --------------------------------------------------------------------------------------------
# The true plant
# --------------------------------------------------------------------------------------------


class TruePlant:
    """One true vehicle (section 6): its parameters, its state, its motors; :meth:`step` integrates a period.

    ``params`` from :func:`draw_truth`; ``state0`` the 12-vector of section 2; ``phase`` the gust phase
    (None: the common gust of section 2).  ``state`` is always the 12-vector (for ``rigid_body`` computed
    from the 13 integrated numbers ``body``, ``psi`` unwrapped against the previous sample).
    """

    def __init__(self, params: Params, state0: Vector, phase: float | None = None) -> None:
        self.params = params
        self.phase = phase
        self.state: FloatArray = np.asarray(state0, dtype=float).copy()
        self.rigid = params["dynamics"] == "rigid_body"
        # The 13 numbers of the rigid body; at reset from the 12-vector (the recorded row 0 is state0 itself).
        self.body = state12_to_13(self.state) if self.rigid else None
        self.motors = Motors(params["motor_time_constant"])
        self.drag_on = bool(np.any(np.asarray(params["drag"]) != 0.0))

    # -- the pieces of the right-hand side

    def disturbance(self, t: float, velocity: Vector, rotation: FloatArray | None, w_air: Vector) -> FloatArray:
        """``d = d_i(t) + a_drag``; without drag the gust alone (no zero term added; ``rotation`` may be None)."""
        d = vehicle_gust(t, self.params, self.phase)
        if self.drag_on:
            assert rotation is not None  # the callers compute it when the drag is on
            d = d + drag_acceleration(velocity, rotation, w_air, self.params["drag"], self.params["m"])
        return d

    def _wrench_at(self, s: float, squared_cmd: FloatArray) -> FloatArray:
        """The true mixer's wrench (eq 6 with the true k_T, k_d, l) at ``s`` into the period."""
        mixing: FloatArray = self.params["mixing"]
        if self.motors.time_constant <= 0.0:
            # No lag: the commanded (clamped) squared speeds, as the controller's own forward mixing.
            return mixing @ squared_cmd
        w = self.motors.at(s)
        return mixing @ (w * w)

    # -- one control period

    def step(self, t: float, h: float, substeps: int, rotor_cmd: Vector, squared_cmd: Vector,
             w_air: Vector | None) -> FloatArray:
        """Integrate from ``t`` to ``t + h`` with the rotor command held (through the motors), the vehicle's
        gust at each stage time and its drag with the period's wind ``w_air``.  Returns the new 12-vector.

        ``rotor_cmd`` are the commanded speeds (within the rotor limits) and ``squared_cmd`` their clamped
        squares as the controller computed them (the wrench without lag is computed once from them, so
        that the nominal vehicle reproduces section 2 bit for bit)."""
        n = int(substeps)
        if n < 1:
            raise ValueError(f"sim.plant_substeps must be >= 1, got {substeps}")
        self.motors.command(rotor_cmd)
        squared_cmd = np.asarray(squared_cmd, dtype=float)
        lag = self.motors.time_constant > 0.0
        fixed = None if lag else self._wrench_at(0.0, squared_cmd)
        w_air = np.zeros(3) if w_air is None else np.asarray(w_air, dtype=float)
        p = self.params

        # (fixed is None exactly when lag: the wrench is then computed at each stage time).  The integration runs
        # on Python floats (lists): the same operations, element by element, as on the arrays.
        if self.rigid:
            def deriv(x: list[float], tt: float, s: float) -> list[float]:
                wrench = self._wrench_at(s, squared_cmd) if fixed is None else fixed
                rotation = quaternion_rotation_matrix(x[6:10]) if self.drag_on else None
                xdot: list[float] = rigid_body_derivative(
                    x, wrench, p, self.disturbance(tt, x[3:6], rotation, w_air)).tolist()
                return xdot

            assert self.body is not None  # the rigid body's 13 numbers, set at reset
            x: list[float] = self.body.tolist()
        else:
            fixed_floats = None if fixed is None else fixed.tolist()

            def deriv(x: list[float], tt: float, s: float) -> list[float]:
                wrench = self._wrench_at(s, squared_cmd).tolist() if fixed_floats is None else fixed_floats
                if self.drag_on:
                    rotation = euler_rotation_matrix(x[6], x[7], x[8])
                    d = self.disturbance(tt, x[3:6], rotation, w_air).tolist()
                elif self.phase is not None:
                    d = vehicle_gust(tt, p, self.phase).tolist()
                else:
                    d = gust_floats(tt, p)  # section 2's gust
                return derivative_floats(x, wrench, d, p)

            x = self.state.tolist()

        dt = h / n
        for j in range(n):
            tj = t + j * dt
            sj = j * dt
            k1 = deriv(x, tj, sj)
            k2 = deriv([x_i + 0.5 * dt * k_i for x_i, k_i in zip(x, k1)], tj + 0.5 * dt, sj + 0.5 * dt)
            k3 = deriv([x_i + 0.5 * dt * k_i for x_i, k_i in zip(x, k2)], tj + 0.5 * dt, sj + 0.5 * dt)
            k4 = deriv([x_i + dt * k_i for x_i, k_i in zip(x, k3)], tj + dt, sj + dt)
            x = [x_i + dt / 6.0 * (k1_i + 2.0 * k2_i + 2.0 * k3_i + k4_i)
                 for x_i, k1_i, k2_i, k3_i, k4_i in zip(x, k1, k2, k3, k4)]
            if self.rigid:
                x = normalise_quaternion(x).tolist()

        if self.rigid:
            self.body = np.array(x)
            self.state = state13_to_12(self.body, psi_prev=float(self.state[8]))
        else:
            self.state = np.array(x)
        self.motors.advance(h)
        return self.state


# --------------------------------------------------------------------------------------------
# The scenario's truth world
# --------------------------------------------------------------------------------------------


def world_params(scenario: Params) -> Params:
    """Everything of section 6 a vehicle needs, from a nested scenario dict, with the defaults.

    ``seed`` (``sim.seed``, default 0), ``truth`` (:func:`truth_params`), ``wind``
    (:func:`.wind.wind_params`), ``sensors`` (:func:`.sensors.sensor_params`) and ``independent``
    (``disturbance.independent``, default false).  A scenario without these sections gets the nominal
    vehicle, no wind, perfect sensors and the common gust: sections 2-5 exactly.
    """
    sim = scenario.get("sim", {}) or {}
    disturbance = scenario.get("disturbance", {}) or {}
    independent = disturbance.get("independent", False)
    if not isinstance(independent, (bool, np.bool_)):
        raise ValueError(f"disturbance.independent must be true or false, got {independent!r}")
    return {
        "seed": int(sim.get("seed", 0)),
        "truth": truth_params(scenario.get("truth")),
        "wind": wind_params(scenario.get("wind")),
        "sensors": sensor_params(scenario.get("sensors")),
        "independent": bool(independent),
    }
