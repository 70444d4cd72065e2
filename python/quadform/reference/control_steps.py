"""The steps of docs/algorithm.md section 3 that every tracking controller shares (section 7).

Whatever ``control.kind`` a vehicle flies ("adrc", "ladrc", "pid"), its input, its output, the position
references (step 1: the TDs of Table 1, or a formation follower's fed-forward reference), the tilt limit and
eq 25 (step 4), the thrust (step 7) and the mixing (step 8) are those of section 3; the linear ADRC also takes
the attitude references of step 5 and the known input terms of step 9.  They are written once, here, and used
by :mod:`.tracking` (the ADRC of section 3), :mod:`.ladrc` and :mod:`.pid`.

Plain functions; those that advance a TD write its new state into ``new`` (the controller's next memory, a
copy of ``memory`` made by the caller).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ._typing import FloatArray, Memory, Params, Record, Vector
from .adrc import td_step
from .plant import clamped_squared_speeds

__all__ = [
    "FEEDFORWARD_SIZE",
    "TILT_DIVERGED",
    "split_reference",
    "position_references",
    "g1_transpose",
    "tilt_limit_eq25",
    "attitude_references",
    "thrust_and_mixing",
    "rotor_at_limit",
    "known_input_terms",
    "controller_output",
    "reference_memory",
    "read_gain_section",
]

#: Length of a feed-forward reference ``(p_ref[3], v_ref[3], a_ref[3], psi_ref, r_ref, r_ref')``.
FEEDFORWARD_SIZE = 12

#: Yaw is the third channel of the attitude TDs; only its TD error is wrapped (section 3, step 5).
_YAW_WRAP = np.array([False, False, True])

#: Tilt beyond which a vehicle is diverged (section 4), and the floor of the thrust denominator (step 7).
TILT_DIVERGED = math.radians(80.0)
_COS_TILT_FLOOR = math.cos(TILT_DIVERGED)


def split_reference(setpoint: ArrayLike | None,
                    feedforward: ArrayLike | None) -> tuple[FloatArray, FloatArray | None]:
    """``(sp, ff)``: the setpoint ``(x_sp, y_sp, z_sp, psi_sp)`` and the feed-forward reference (or None).

    In feed-forward mode (``feedforward`` given, 12 numbers) ``setpoint`` is ignored and ``sp`` is
    ``(p_ref, psi_ref)`` of the packet.
    """
    if feedforward is None:
        return np.asarray(setpoint, dtype=float), None
    ff = np.asarray(feedforward, dtype=float)
    if ff.shape != (FEEDFORWARD_SIZE,):
        raise ValueError(f"feedforward must have {FEEDFORWARD_SIZE} numbers, got shape {ff.shape}")
    return np.array([ff[0], ff[1], ff[2], ff[9]]), ff


def position_references(memory: Memory, new: Memory, sp: FloatArray, ff: FloatArray | None,
                        params: Params) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Step 1: ``(p_d, p_d', p_d'')`` (3 each) from the position TDs of eq 11, or the fed-forward reference.

    Table 1: ``r_xy`` for x and y, ``r_z`` for z.  In feed-forward mode the received ``p_ref, v_ref, a_ref``
    bypass the TDs (their memory is set to the packet so that it stays meaningful).
    """
    td = params["td"]
    if ff is None:
        r_pos = np.array([td["r_xy"], td["r_xy"], td["r_z"]])
        new["pos_td_x1"], new["pos_td_x2"], pos_dd = td_step(
            memory["pos_td_x1"], memory["pos_td_x2"], sp[0:3], r_pos, td["h0"], params["h"]
        )
    else:
        new["pos_td_x1"], new["pos_td_x2"], pos_dd = ff[0:3].copy(), ff[3:6].copy(), ff[6:9].copy()
    return new["pos_td_x1"], new["pos_td_x2"], pos_dd


def g1_transpose(psi: float, a_x: float, a_y: float) -> tuple[float, float]:
    """``(U1, U2) = G1(psi)^T (a_x, a_y)``, ``G1(psi) = [[sin psi, cos psi], [-cos psi, sin psi]]`` (eq 22)."""
    s_psi, c_psi = math.sin(psi), math.cos(psi)
    return s_psi * a_x - c_psi * a_y, c_psi * a_x + s_psi * a_y


def tilt_limit_eq25(U1: float, U2: float, a_z: float, params: Params) -> tuple[float, float, float, float, bool]:
    """Step 4 (erratum 7): the tilt limit and eq 25.  Returns ``(U1, U2, phi_d, theta_d, limited)``.

    ``a_att = max(a_z, 0.1 g)``; ``(U1, U2)`` longer than ``a_att tan(tilt_max)`` is scaled down to that
    length (``limited`` True); ``F_att = m sqrt(U1^2 + U2^2 + a_att^2)`` realises the commanded acceleration,
    ``phi_d = asin(m U1 / F_att)``, ``theta_d = asin(m U2 / sqrt(F_att^2 - (m U1)^2))``, both arguments
    clamped to [-1, 1] against rounding.
    """
    pp = params["plant"]
    m, g = pp["m"], pp["g"]
    a_att = max(a_z, 0.1 * g)
    u_norm = math.hypot(U1, U2)
    u_limit = a_att * math.tan(params["tilt_max"])
    limited = u_norm > u_limit
    if limited:
        U1, U2 = U1 * u_limit / u_norm, U2 * u_limit / u_norm
    F_att = m * math.sqrt(U1 * U1 + U2 * U2 + a_att * a_att)
    phi_d = math.asin(min(1.0, max(-1.0, m * U1 / F_att)))
    theta_d = math.asin(min(1.0, max(-1.0, m * U2 / math.sqrt(F_att * F_att - (m * U1) ** 2))))
    return U1, U2, phi_d, theta_d, limited


def attitude_references(memory: Memory, new: Memory, phi_d: float, theta_d: float, sp: FloatArray,
                        ff: FloatArray | None, params: Params) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Step 5: ``(a_d, a_d', a_d'')`` (3 each, phi theta psi) from the attitude TDs of Table 1.

    TD_xi (``r_xi``, the yaw error wrapped) on ``phi_d, theta_d, psi_sp``, then TD_omega (``r_omega``) on the
    rate TD_xi has just produced: ``a_d = TD_xi.x1``, ``a_d' = TD_xi.x2``, ``a_d'' = TD_omega.x2``.  In
    feed-forward mode the yaw TDs are still stepped (on ``psi_ref``) but the packet's ``psi_ref, r_ref,
    r_ref'`` replace their output.
    """
    td = params["td"]
    h, h0 = params["h"], td["h0"]
    angle_sp = np.array([phi_d, theta_d, sp[3]])
    new["att_td_x1"], new["att_td_x2"], _ = td_step(
        memory["att_td_x1"], memory["att_td_x2"], angle_sp, td["r_xi"], h0, h, wrap=_YAW_WRAP
    )
    new["rate_td_x1"], new["rate_td_x2"], _ = td_step(
        memory["rate_td_x1"], memory["rate_td_x2"], new["att_td_x2"], td["r_omega"], h0, h
    )
    ang_d = new["att_td_x1"]
    ang_d1 = new["att_td_x2"]
    ang_d2 = new["rate_td_x2"]
    if ff is not None:
        ang_d, ang_d1, ang_d2 = ang_d.copy(), ang_d1.copy(), ang_d2.copy()
        ang_d[2], ang_d1[2], ang_d2[2] = ff[9], ff[10], ff[11]
    return ang_d, ang_d1, ang_d2


def thrust_and_mixing(a_z: float, tau_phi: float, tau_theta: float, tau_psi: float, phi: float, theta: float,
                      params: Params) -> Record:
    """Steps 7-8: the thrust of eq 31 (first row, erratum 3) and the mixing with the rotor limits.

    ``F = m a_z / max(cos theta cos phi, cos 80 deg)`` with the measured angles; the squared rotor speeds
    from the inverse of eq 6 (erratum 1) clamped to ``[w_min^2, w_max^2]``; the applied wrench is the
    forward mixing of the clamped squares.  Returns ``wrench_commanded``, ``rotor_speed_squared``,
    ``rotor_speed`` and ``wrench`` (applied).
    """
    pp = params["plant"]
    tilt_cos = max(math.cos(theta) * math.cos(phi), _COS_TILT_FLOOR)
    force = pp["m"] * a_z / tilt_cos
    wrench_cmd = np.array([force, tau_phi, tau_theta, tau_psi])
    squared = clamped_squared_speeds(wrench_cmd, pp)
    return {
        "wrench_commanded": wrench_cmd,
        "rotor_speed_squared": squared,
        "rotor_speed": np.sqrt(squared),
        "wrench": pp["mixing"] @ squared,
    }


def rotor_at_limit(squared: Vector, params: Params) -> bool:
    """Whether some rotor is at a limit: its clamped squared speed at ``w_min^2`` or ``w_max^2`` (section 2)."""
    pp = params["plant"]
    sq = np.asarray(squared, dtype=float)
    return bool(np.any(sq <= pp["w_min"] ** 2) or np.any(sq >= pp["w_max"] ** 2))


def known_input_terms(state: Vector, wrench: Vector, params: Params) -> tuple[FloatArray, FloatArray]:
    """Step 9's known input terms on the applied wrench ``(F_a, tau_a)`` and the measured state.

    Returns ``(b_xy, b_inner)``: ``b_xy`` (2,) the x and y channels, ``sin psi U1a + cos psi U2a`` and
    ``-cos psi U1a + sin psi U2a`` with ``U1a = F_a sin phi / m``, ``U2a = F_a sin theta cos phi / m`` (eq 21
    on the applied thrust); ``b_inner`` (4,) the z, phi, theta, psi channels, ``-g + cos theta cos phi F_a /
    m`` (erratum 3) and ``(Iy - Iz)/Ix q r + tau_phi_a / Ix`` and its two likes (eq 26).
    """
    pp = params["plant"]
    m, g = pp["m"], pp["g"]
    Ix, Iy, Iz = pp["Ix"], pp["Iy"], pp["Iz"]
    _, _, _, _, _, _, phi, theta, psi, p, q, r = np.asarray(state, dtype=float).tolist()
    F_a, tau_phi_a, tau_theta_a, tau_psi_a = np.asarray(wrench, dtype=float).tolist()
    s_psi, c_psi = math.sin(psi), math.cos(psi)
    U1a = F_a * math.sin(phi) / m
    U2a = F_a * math.sin(theta) * math.cos(phi) / m
    b_xy = np.array([s_psi * U1a + c_psi * U2a, -c_psi * U1a + s_psi * U2a])
    b_inner = np.array(
        [
            -g + math.cos(theta) * math.cos(phi) * F_a / m,
            (Iy - Iz) / Ix * q * r + tau_phi_a / Ix,
            (Iz - Ix) / Iy * p * r + tau_theta_a / Iy,
            (Ix - Iy) / Iz * p * q + tau_psi_a / Iz,
        ]
    )
    return b_xy, b_inner


def controller_output(mixed: Record, phi_d: float, theta_d: float, position_d: Vector, attitude_d: Vector,
                      U1: float, U2: float, **extra: Any) -> Record:
    """The ``out`` dict every controller step returns (:func:`.tracking.controller_step`), plus ``extra``."""
    out = {
        "rotor_speed": mixed["rotor_speed"],
        "rotor_speed_squared": mixed["rotor_speed_squared"],
        "wrench": mixed["wrench"],
        "wrench_commanded": mixed["wrench_commanded"],
        "phi_d": phi_d,
        "theta_d": theta_d,
        "position_d": np.array(position_d, dtype=float),
        "attitude_d": np.array(attitude_d, dtype=float),
        "U": np.array([U1, U2]),
    }
    out.update(extra)
    return out


def reference_memory(state0: Vector, attitude: bool = True) -> Memory:
    """The TDs' initial memory (section 3, "Initialisation"): every TD at the initial value of its signal, with
    zero derivative -- the position TDs at the position and, with ``attitude``, the attitude TDs at the angles
    and the rate TDs at 0."""
    s = np.asarray(state0, dtype=float)
    memory: Memory = {"pos_td_x1": s[0:3].copy(), "pos_td_x2": np.zeros(3)}
    if attitude:
        memory.update({
            "att_td_x1": s[6:9].copy(),
            "att_td_x2": np.zeros(3),
            "rate_td_x1": np.zeros(3),
            "rate_td_x2": np.zeros(3),
        })
    return memory


#: The ranges of section 7's tables: (0, inf), [0, inf), (0, inf].
POSITIVE, NON_NEGATIVE, POSITIVE_OR_INF = "(0, inf)", "[0, inf)", "(0, inf]"


def read_gain_section(control: Params, name: str, fields: dict[str, str]) -> dict[str, float]:
    """The fields of ``control.<name>`` as floats, each checked against its range (``fields``: name -> range).

    The reference keeps no default for a baseline's gains (they live in the compiled library and the presets):
    a missing section or field is a KeyError naming it, a field of the wrong type or out of its range a
    ValueError naming it, and so is a field the contract does not know.
    """
    if not isinstance(control.get(name), dict):
        raise KeyError(f"control.{name}: missing section (control.kind = {name!r} needs every one of its fields: "
                       f"{', '.join(fields)})")
    section = control[name]
    unknown = sorted(set(section) - set(fields))
    if unknown:
        raise ValueError(f"control.{name}: unknown field(s) {', '.join(unknown)} (known: {', '.join(fields)})")
    values = {}
    for field, allowed in fields.items():
        if field not in section:
            raise KeyError(f"control.{name}.{field}: missing (control.kind = {name!r}; no default in the reference)")
        raw = section[field]
        if isinstance(raw, bool) or not isinstance(raw, (int, float)):
            raise ValueError(f"control.{name}.{field} must be a number, got {raw!r}")
        value = float(raw)
        ok = {
            POSITIVE: 0.0 < value < math.inf,
            NON_NEGATIVE: 0.0 <= value < math.inf,
            POSITIVE_OR_INF: 0.0 < value <= math.inf,
        }[allowed]
        if not ok:
            raise ValueError(f"control.{name}.{field} must be in {allowed}, got {raw!r}")
        values[field] = value
    return values
