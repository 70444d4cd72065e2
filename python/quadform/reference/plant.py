"""Quadrotor plant, written from the paper (eq 5, eq 6, Section V) and docs/algorithm.md section 2.

State: a NumPy array of shape (12,), earth frame, ``x y z u v w phi theta psi p q r``.
Wrench: ``(F, tau_phi, tau_theta, tau_psi)``.  ``params`` is the plain dict made by
:func:`plant_params` (SI units, radians).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from ._typing import FloatArray, Params, Vector

__all__ = [
    "plant_params",
    "mixing_matrix",
    "mix",
    "unmix",
    "unmix_clamped",
    "clamped_squared_speeds",
    "hover_rotor_speed",
    "gust",
    "plant_derivative",
    "derivative_floats",
    "gust_floats",
    "rk4_step",
]

#: Defaults for the values the paper does not give (docs/algorithm.md section 2).
PLANT_DEFAULTS = {
    "gravity": 9.81,
    "rotor_speed_min": 0.0,
    "rotor_speed_max": 350.0,
}


def plant_params(plant: Params, disturbance: Params | None = None) -> Params:
    """Plain parameter dict from the ``[plant]`` and ``[disturbance]`` sections of a scenario."""
    plant = {**PLANT_DEFAULTS, **plant}
    disturbance = dict(disturbance or {})
    params: Params = {
        "m": float(plant["mass"]),
        "l": float(plant["arm_length"]),
        "kT": float(plant["thrust_coefficient"]),
        "kd": float(plant["drag_torque_coefficient"]),
        "Ix": float(plant["inertia_x"]),
        "Iy": float(plant["inertia_y"]),
        "Iz": float(plant["inertia_z"]),
        "g": float(plant["gravity"]),
        "w_min": float(plant["rotor_speed_min"]),
        "w_max": float(plant["rotor_speed_max"]),
        "gust": np.array(
            [
                float(disturbance.get("gust_x", 0.0)),
                float(disturbance.get("gust_y", 0.0)),
                float(disturbance.get("gust_z", 0.0)),
            ]
        ),
        "gust_frequency": float(disturbance.get("gust_frequency", 1.0)),
    }
    params["mixing"] = mixing_matrix(params)
    params["mixing_inverse"] = np.linalg.inv(params["mixing"])
    return params


def mixing_matrix(params: Params) -> FloatArray:
    """The matrix of eq 6 with erratum 1 (thrust row ``kT``, not ``l kT``)::

        F         = kT (w1^2 + w2^2 + w3^2 + w4^2)
        tau_phi   = l kT (w4^2 - w2^2)
        tau_theta = l kT (w1^2 - w3^2)
        tau_psi   = kd (w1^2 - w2^2 + w3^2 - w4^2)
    """
    kT, kd, lkT = params["kT"], params["kd"], params["l"] * params["kT"]
    return np.array(
        [
            [kT, kT, kT, kT],
            [0.0, -lkT, 0.0, lkT],
            [lkT, 0.0, -lkT, 0.0],
            [kd, -kd, kd, -kd],
        ]
    )


def mix(rotor_speed: ArrayLike, params: Params) -> FloatArray:
    """Wrench ``(F, tau_phi, tau_theta, tau_psi)`` from the four rotor speeds (rad/s), eq 6."""
    w: FloatArray = np.asarray(rotor_speed, dtype=float)
    mixing: FloatArray = params["mixing"]
    return mixing @ (w * w)


def unmix(wrench: ArrayLike, params: Params) -> FloatArray:
    """Squared rotor speeds that realise ``wrench`` exactly (inverse of eq 6), unclamped."""
    mixing_inverse: FloatArray = params["mixing_inverse"]
    w: FloatArray = np.asarray(wrench, dtype=float)
    return mixing_inverse @ w


def clamped_squared_speeds(wrench: ArrayLike, params: Params) -> FloatArray:
    """Squared rotor speeds for a commanded wrench, each clamped to ``[w_min^2, w_max^2]`` (section 2)."""
    lo: float = params["w_min"] ** 2
    hi: float = params["w_max"] ** 2
    # np.clip(unmix(wrench), lo, hi) element by element on floats (NaN kept, as np.clip keeps it)
    raised = [lo if s < lo else s for s in unmix(wrench, params).tolist()]
    return np.array([hi if s > hi else s for s in raised])


def unmix_clamped(wrench: ArrayLike, params: Params) -> tuple[FloatArray, FloatArray]:
    """Rotor speeds for a commanded wrench, with the rotor limits (docs/algorithm.md section 2).

    Each squared speed from the inverse of eq 6 is clamped to ``[w_min^2, w_max^2]``, the speed is
    its square root, and the wrench actually applied is the forward mixing of the clamped speeds.
    Returns ``(rotor_speed (4,), applied_wrench (4,))``.
    """
    squared = clamped_squared_speeds(wrench, params)
    rotor_speed = np.sqrt(squared)
    mixing: FloatArray = params["mixing"]
    return rotor_speed, mixing @ squared


def hover_rotor_speed(params: Params) -> float:
    """Rotor speed at hover, ``sqrt(m g / (4 kT))`` (about 211.2 rad/s with Table 1)."""
    return math.sqrt(params["m"] * params["g"] / (4.0 * params["kT"]))


def gust(t: float, params: Params) -> FloatArray:
    """Gust accelerations of Section V: ``(a_x, a_y, a_z) sign(sin(omega t))`` in m/s^2."""
    return np.array(gust_floats(t, params))


def gust_floats(t: float, params: Params) -> list[float]:
    """:func:`gust` as 3 Python floats: ``a_i sign(sin(omega t))`` (``np.sign`` of a finite sine is 1, -1 or 0)."""
    s = math.sin(params["gust_frequency"] * t)
    sign = 1.0 if s > 0.0 else -1.0 if s < 0.0 else 0.0 if s == 0.0 else float(np.sign(s))
    return [a * sign for a in params["gust"].tolist()]


def plant_derivative(state: Vector, wrench: Vector, t: float, params: Params,
                     disturbance: Vector | None = None) -> FloatArray:
    """Right-hand side of eq 5 (as printed, ``xi' = Omega``) with the gusts as ``Delta f``.

    ``disturbance`` (3,), when given, replaces the gusts of Section V as ``d`` (docs/algorithm.md
    section 6: the vehicle's own gust plus its drag); ``t`` is then unused.
    """
    d = gust(t, params) if disturbance is None else disturbance
    state_f, wrench_f, d_f = (np.asarray(value, dtype=float).tolist() for value in (state, wrench, d))
    derivative: FloatArray = np.array(derivative_floats(state_f, wrench_f, d_f, params))
    return derivative


def derivative_floats(state: list[float], wrench: list[float], disturbance: list[float], params: Params) -> list[float]:
    """:func:`plant_derivative` on Python floats: the 12-vector, the wrench and ``d`` as lists; a list."""
    _, _, _, u, v, w, phi, theta, psi, p, q, r = state
    force, tau_phi, tau_theta, tau_psi = wrench
    m, g = params["m"], params["g"]
    Ix, Iy, Iz = params["Ix"], params["Iy"], params["Iz"]
    d_x, d_y, d_z = disturbance
    s_phi, c_phi = math.sin(phi), math.cos(phi)
    s_theta, c_theta = math.sin(theta), math.cos(theta)
    s_psi, c_psi = math.sin(psi), math.cos(psi)
    f_over_m = force / m
    return [
        u,
        v,
        w,
        (s_psi * s_phi + c_psi * s_theta * c_phi) * f_over_m + d_x,
        (-c_psi * s_phi + s_psi * s_theta * c_phi) * f_over_m + d_y,
        (c_theta * c_phi) * f_over_m - g + d_z,
        p,
        q,
        r,
        (Iy - Iz) / Ix * q * r + tau_phi / Ix,
        (Iz - Ix) / Iy * p * r + tau_theta / Iy,
        (Ix - Iy) / Iz * p * q + tau_psi / Iz,
    ]


def rk4_step(state: ArrayLike, wrench: Vector, t: float, h: float, params: Params, substeps: int = 1) -> FloatArray:
    """Integrate eq 5 from ``t`` to ``t + h`` with the wrench held (zero-order hold on the rotors).

    ``substeps`` classical RK4 steps of ``h/n`` each; the stage times are
    ``t + j h/n + {0, h/(2n), h/(2n), h/n}`` (the gusts are evaluated there).
    """
    n = int(substeps)
    if n < 1:
        raise ValueError(f"sim.plant_substeps must be >= 1, got {substeps}")
    dt = h / n
    x = np.asarray(state, dtype=float).copy()
    for j in range(n):
        tj = t + j * dt
        k1 = plant_derivative(x, wrench, tj, params)
        k2 = plant_derivative(x + 0.5 * dt * k1, wrench, tj + 0.5 * dt, params)
        k3 = plant_derivative(x + 0.5 * dt * k2, wrench, tj + 0.5 * dt, params)
        k4 = plant_derivative(x + dt * k3, wrench, tj + dt, params)
        x = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return x
