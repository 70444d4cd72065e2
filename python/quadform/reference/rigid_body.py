"""Rigid-body (quaternion Newton-Euler) dynamics of the true vehicle, ``truth.dynamics = "rigid_body"``.

docs/algorithm.md section 6, "Rigid-body dynamics".  Eq 5 of the paper takes the Euler-angle rates as the
body rates (``xi' = Omega``); the rigid body does not.  Its 13 numbers are the position, the earth-frame
velocity, the unit quaternion ``q = (q0, q1, q2, q3)`` (body to earth, scalar first) and the body rates
``omega = (p_b, q_b, r_b)``::

    p'     = v
    v'     = (F / m) R(q) e_z - g e_z + d(t) + a_drag
    q'     = 1/2 q (x) (0, omega)
    omega' = J^-1 (tau - omega x J omega),   J = diag(J_x, J_y, J_z)

What the controller sees is the 12-vector of section 2 (:func:`state13_to_12`): ZYX Euler angles, ``psi``
unwrapped against the previous sample, and the Euler-angle rates.  Rotor inertia is not modelled.
"""

from __future__ import annotations

import math

import numpy as np

from ._typing import FloatArray, Params, Vector
from .adrc import wrap_angle

__all__ = [
    "euler_rotation_matrix",
    "quaternion_rotation_matrix",
    "quaternion_multiply",
    "euler_to_quaternion",
    "quaternion_to_euler",
    "euler_rates_to_body",
    "body_to_euler_rates",
    "state12_to_13",
    "state13_to_12",
    "rigid_body_derivative",
    "normalise_quaternion",
]


def euler_rotation_matrix(phi: float, theta: float, psi: float) -> FloatArray:
    """``R = R_z(psi) R_y(theta) R_x(phi)``, body to earth, z up; its third column is eq 5's thrust direction."""
    s_phi, c_phi = math.sin(phi), math.cos(phi)
    s_th, c_th = math.sin(theta), math.cos(theta)
    s_psi, c_psi = math.sin(psi), math.cos(psi)
    return np.array(
        [
            [c_psi * c_th, c_psi * s_th * s_phi - s_psi * c_phi, s_psi * s_phi + c_psi * s_th * c_phi],
            [s_psi * c_th, s_psi * s_th * s_phi + c_psi * c_phi, -c_psi * s_phi + s_psi * s_th * c_phi],
            [-s_th, c_th * s_phi, c_th * c_phi],
        ]
    )


def quaternion_rotation_matrix(q: Vector) -> FloatArray:
    """The rotation (body to earth) of the unit quaternion ``q = (q0, q1, q2, q3)``, scalar first."""
    q0, q1, q2, q3 = (float(c) for c in q)
    return np.array(
        [
            [1.0 - 2.0 * (q2 * q2 + q3 * q3), 2.0 * (q1 * q2 - q0 * q3), 2.0 * (q1 * q3 + q0 * q2)],
            [2.0 * (q1 * q2 + q0 * q3), 1.0 - 2.0 * (q1 * q1 + q3 * q3), 2.0 * (q2 * q3 - q0 * q1)],
            [2.0 * (q1 * q3 - q0 * q2), 2.0 * (q2 * q3 + q0 * q1), 1.0 - 2.0 * (q1 * q1 + q2 * q2)],
        ]
    )


def quaternion_multiply(a: Vector, b: Vector) -> FloatArray:
    """The Hamilton product ``a (x) b`` (scalar first)."""
    a0, a1, a2, a3 = (float(c) for c in a)
    b0, b1, b2, b3 = (float(c) for c in b)
    return np.array(
        [
            a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
            a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
            a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
            a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0,
        ]
    )


def euler_to_quaternion(phi: float, theta: float, psi: float) -> FloatArray:
    """``q`` of the ZYX Euler angles, with half angles::

        q0 = c_phi c_th c_psi + s_phi s_th s_psi,   q1 = s_phi c_th c_psi - c_phi s_th s_psi,
        q2 = c_phi s_th c_psi + s_phi c_th s_psi,   q3 = c_phi c_th s_psi - s_phi s_th c_psi
    """
    s_phi, c_phi = math.sin(0.5 * phi), math.cos(0.5 * phi)
    s_th, c_th = math.sin(0.5 * theta), math.cos(0.5 * theta)
    s_psi, c_psi = math.sin(0.5 * psi), math.cos(0.5 * psi)
    return np.array(
        [
            c_phi * c_th * c_psi + s_phi * s_th * s_psi,
            s_phi * c_th * c_psi - c_phi * s_th * s_psi,
            c_phi * s_th * c_psi + s_phi * c_th * s_psi,
            c_phi * c_th * s_psi - s_phi * s_th * c_psi,
        ]
    )


def quaternion_to_euler(q: Vector, psi_prev: float | None = None) -> FloatArray:
    """ZYX Euler angles ``(phi, theta, psi)`` of ``q``::

        phi   = atan2(2 (q0 q1 + q2 q3), 1 - 2 (q1^2 + q2^2))
        theta = asin(clamp(2 (q0 q2 - q3 q1), -1, 1))
        psi   = atan2(2 (q0 q3 + q1 q2), 1 - 2 (q2^2 + q3^2))

    With ``psi_prev``, ``psi`` is unwrapped: ``psi_prev + wrap(psi_atan2 - psi_prev)`` (continuous as in eq 5).
    """
    q0, q1, q2, q3 = (float(c) for c in q)
    phi = math.atan2(2.0 * (q0 * q1 + q2 * q3), 1.0 - 2.0 * (q1 * q1 + q2 * q2))
    theta = math.asin(min(1.0, max(-1.0, 2.0 * (q0 * q2 - q3 * q1))))
    psi = math.atan2(2.0 * (q0 * q3 + q1 * q2), 1.0 - 2.0 * (q2 * q2 + q3 * q3))
    if psi_prev is not None:
        psi = psi_prev + wrap_angle(psi - psi_prev)
    return np.array([phi, theta, psi])


def euler_rates_to_body(angles: Vector, euler_rates: Vector) -> FloatArray:
    """Body rates from Euler-angle rates: ``p_b = phi' - sin theta psi'``,
    ``q_b = cos phi theta' + sin phi cos theta psi'``, ``r_b = -sin phi theta' + cos phi cos theta psi'``."""
    phi, theta, _ = (float(c) for c in angles)
    d_phi, d_theta, d_psi = (float(c) for c in euler_rates)
    s_phi, c_phi = math.sin(phi), math.cos(phi)
    s_th, c_th = math.sin(theta), math.cos(theta)
    return np.array(
        [d_phi - s_th * d_psi, c_phi * d_theta + s_phi * c_th * d_psi, -s_phi * d_theta + c_phi * c_th * d_psi]
    )


def body_to_euler_rates(angles: Vector, omega: Vector) -> FloatArray:
    """Euler-angle rates from body rates: ``phi' = p_b + (q_b sin phi + r_b cos phi) tan theta``,
    ``theta' = q_b cos phi - r_b sin phi``, ``psi' = (q_b sin phi + r_b cos phi) / cos theta``."""
    phi, theta, _ = (float(c) for c in angles)
    p_b, q_b, r_b = (float(c) for c in omega)
    s_phi, c_phi = math.sin(phi), math.cos(phi)
    yaw_part = q_b * s_phi + r_b * c_phi
    return np.array([p_b + yaw_part * math.tan(theta), q_b * c_phi - r_b * s_phi, yaw_part / math.cos(theta)])


def state12_to_13(state12: Vector) -> FloatArray:
    """The rigid body's 13 numbers at reset from a 12-vector (angles give ``q``, their rates the body rates)."""
    s = np.asarray(state12, dtype=float)
    out = np.empty(13)
    out[0:6] = s[0:6]
    out[6:10] = euler_to_quaternion(s[6], s[7], s[8])
    out[10:13] = euler_rates_to_body(s[6:9], s[9:12])
    return out


def state13_to_12(state13: Vector, psi_prev: float | None = None) -> FloatArray:
    """The 12-vector of section 2 seen by the controller: position, velocity, ZYX Euler angles (``psi``
    unwrapped against ``psi_prev``), Euler-angle rates."""
    x = np.asarray(state13, dtype=float)
    out = np.empty(12)
    out[0:6] = x[0:6]
    out[6:9] = quaternion_to_euler(x[6:10], psi_prev)
    out[9:12] = body_to_euler_rates(out[6:9], x[10:13])
    return out


def normalise_quaternion(state13: Vector) -> FloatArray:
    """The 13 numbers with ``q`` scaled back to unit length (after every RK4 sub-step)."""
    x = np.asarray(state13, dtype=float).copy()
    x[6:10] = x[6:10] / math.sqrt(float(x[6:10] @ x[6:10]))
    return x


def rigid_body_derivative(state13: Vector, wrench: Vector, params: Params, disturbance: Vector) -> FloatArray:
    """Right-hand side of the rigid-body equations (section 6) with the true parameters ``params``
    (``m, g, Ix, Iy, Iz``), the wrench ``(F, tau_x, tau_y, tau_z)`` (body torques) and ``disturbance``
    (3,): the earth-frame accelerations ``d(t) + a_drag`` (the caller evaluates the drag with this state)."""
    x = np.asarray(state13, dtype=float)
    force, tau_x, tau_y, tau_z = (float(c) for c in wrench)
    m, g = params["m"], params["g"]
    Ix, Iy, Iz = params["Ix"], params["Iy"], params["Iz"]
    q = x[6:10]
    p_b, q_b, r_b = (float(c) for c in x[10:13])
    q0, q1, q2, q3 = (float(c) for c in q)
    # Third column of R(q): the thrust direction in the earth frame.
    thrust_dir = np.array([2.0 * (q1 * q3 + q0 * q2), 2.0 * (q2 * q3 - q0 * q1), 1.0 - 2.0 * (q1 * q1 + q2 * q2)])
    d = np.asarray(disturbance, dtype=float)
    acc = force / m * thrust_dir + d
    acc[2] -= g
    q_dot = 0.5 * quaternion_multiply(q, (0.0, p_b, q_b, r_b))
    # omega' = J^-1 (tau - omega x J omega); the x row is tau_x/Ix + (Iy - Iz)/Ix q_b r_b, as eq 5's p'.
    jw = (Ix * p_b, Iy * q_b, Iz * r_b)
    gyro = (q_b * jw[2] - r_b * jw[1], r_b * jw[0] - p_b * jw[2], p_b * jw[1] - q_b * jw[0])
    omega_dot = np.array([(tau_x - gyro[0]) / Ix, (tau_y - gyro[1]) / Iy, (tau_z - gyro[2]) / Iz])
    return np.concatenate([x[3:6], acc, q_dot, omega_dot])
