"""Leader-follower formation control and Simulation 2 (paper Sections II.A, III, V; Table 2).

Written from the paper and docs/algorithm.md section 5 only (independent of the compiled core):

* relative motion: :func:`relative_state` (eq 1-2), :func:`relative_rate` (eq 3),
  :func:`formation_f` (eq 7's ``f`` with erratum 4 fixed; :func:`formation_f_as_printed` is the
  printed one, kept to pin the erratum), :func:`follower_input` (eq 7's ``u``),
  :func:`to_leader_frame` / :func:`to_earth_frame` (eq 7's ``u`` from velocities and its inverse,
  eq 13);
* the per-channel pair controller of the ground station: :func:`pair_reset`, :func:`pair_step`
  (ESO eq 8, law eq 9, TD eq 11; ``formation.predictor`` :func:`predictor_kind`: eq 12's "paper", "none" or
  the Smith predictor "smith", :func:`smith_prediction` on the store of the last n commands; the two choices not in the
  paper: ``formation.acceleration_feedforward``, the kind of ``u'`` sent, and ``formation.leader_feedforward``,
  the known part of f, :func:`leader_feedforward_term` on :func:`leader_feedforward_state`, with the turning
  frame's term of eq 13's derivative, :func:`turning_frame_acceleration`);
* the radio link: :func:`link_delay_steps`, :class:`Link` (delay, jitter, newest packet by stamp),
  :class:`LossModel` / :func:`loss_pattern` (independent or Gilbert-Elliott burst loss), :func:`link_rng`;
* leader trajectories (:func:`leader_reference`: ramp, circle, waypoints; yaw constant or along the path,
  :func:`waypoint_headings`), the formation schedule
  (:func:`schedule_index`, :func:`schedule_table`), leader failure (:func:`select_new_leader`,
  :func:`remap_offsets`);
* :func:`simulate_formation`: the whole of Simulation 2, a thin loop wiring the blocks: each
  :class:`~.vehicle.Vehicle`'s sensors -> the :class:`~.ground_station.GroundStation` (pair controllers,
  eq 13, reference integration and leash, leader failure) -> the :class:`Link` s (with
  :func:`link_down` for the outages) -> each vehicle's :class:`~.receiver.Receiver` (newest packet, dead
  reckoning, failsafe) -> each vehicle's onboard controller and true plant (section 6); the station at its own
  period ``formation.period`` (:func:`station_period`: ``P = m h``, m up to 1e6, or ``h / m``, m up to 100); the
  leader's packet yaw rate limited by ``formation.leader_yaw_rate_max_deg`` (:func:`formation_params` checks it,
  the station applies it).

Channels are ordered ``x, y, z, psi``; every per-channel quantity is a NumPy array of shape (4,).
Vehicles are 0-based here (the paper numbers them from 1); vehicle 0 is the initial leader and the
schedule's entries are, in order, the followers 1..N-1.

Measurement noise (optional, off in the paper and in the presets): when ``noise.position_std`` or
``noise.yaw_std_deg`` is nonzero, the generator is ``numpy.random.default_rng(sim.seed)`` and each
station period (``formation.period``, by default the control period; a faster station's every sub-step) draws one
``standard_normal((N, 4))`` array (x, y, z, psi per vehicle, in vehicle
order), scaled by ``position_std`` [m] for x, y, z and by ``yaw_std_deg`` (converted to rad) for psi,
added to the ground station's measurement only (the station measures the vehicles' onboard measurements,
section 6; it is drawn after a leader failure due at that step has been handled).  The C++ uses another
generator, so runs with noise are comparable only statistically.

Link faults (section ``link`` and ``events.link_outages``, off in the presets): each vehicle's link has
its own generator, ``numpy.random.default_rng((sim.seed, vehicle number from 1))``, drawn once per
packet sent for the loss (if ``loss_probability > 0``) and then once for the jitter (if
``jitter_max > 0``); nothing is drawn for a packet not sent (an outage).  Again the C++ draws from
another generator: only runs without loss and jitter are compared bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Literal, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._typing import FloatArray, Memory, Params, Record, Scenario, Vector
from .adrc import eso_spectral_radius_2, fal, fhan, wrap_angle
from .tracking import (
    check_observer_stability,
    is_diverged,
    load_scenario,
    recorded_rows,
    tracking_params,
)

if TYPE_CHECKING:
    from .ground_station import StandardNormal

__all__ = [
    "relative_state",
    "relative_rate",
    "formation_f",
    "formation_f_as_printed",
    "follower_input",
    "to_leader_frame",
    "to_earth_frame",
    "pair_params",
    "check_formation_stability",
    "pair_reset",
    "pair_step",
    "leader_feedforward_term",
    "leader_feedforward_state",
    "turning_frame_acceleration",
    "ACCELERATION_FEEDFORWARD",
    "LEADER_FEEDFORWARD",
    "PREDICTOR",
    "predictor_kind",
    "smith_prediction",
    "link_delay_steps",
    "gilbert_elliott_probabilities",
    "LossModel",
    "loss_pattern",
    "link_rng",
    "Link",
    "LINK_CAPACITY",
    "leader_reference",
    "LEADER_YAW",
    "waypoint_headings",
    "schedule_index",
    "schedule_table",
    "select_new_leader",
    "remap_offsets",
    "formation_params",
    "station_period",
    "link_down",
    "simulate_formation",
]

#: Only the psi channel (the 4th) is an angle: its errors are wrapped to (-pi, pi].
_PSI = 3

#: Fixed capacity of a link buffer, in packets (docs/algorithm.md section 5, "What crosses the radio").
LINK_CAPACITY = 256

#: Tolerance on times (schedule switches, the failure step), against rounding of ``k h``.
_T_EPS = 1e-9


# --------------------------------------------------------------------------------------------
# Relative motion (eq 1-3, 7, 13)
# --------------------------------------------------------------------------------------------


def relative_state(leader_state: Vector, follower_state: Vector) -> FloatArray:
    """``lambda = (lambda_x, lambda_y, lambda_z, lambda_psi)`` of eq 2, in the leader's frame M (eq 1).

    ::

        lambda_x   = (x_F - x_L) cos psi_L + (y_F - y_L) sin psi_L
        lambda_y   = (y_F - y_L) cos psi_L - (x_F - x_L) sin psi_L
        lambda_z   = z_F - z_L
        lambda_psi = psi_F - psi_L,   wrapped to (-pi, pi]
    """
    sl = np.asarray(leader_state, dtype=float).tolist()  # (Python floats: quicker)
    sf = np.asarray(follower_state, dtype=float).tolist()
    c, s = math.cos(sl[8]), math.sin(sl[8])
    dx, dy = sf[0] - sl[0], sf[1] - sl[1]
    return np.array(
        [dx * c + dy * s, dy * c - dx * s, sf[2] - sl[2], wrap_angle(sf[8] - sl[8])]
    )


def relative_rate(leader_state: Vector, follower_state: Vector) -> FloatArray:
    """``lambda'`` of eq 3 (the time derivative of eq 2 along the motion of both vehicles).

    ::

        lambda_x'   =  lambda_y r_L + cos psi_L (u_F - u_L) + sin psi_L (v_F - v_L)
        lambda_y'   = -lambda_x r_L + cos psi_L (v_F - v_L) - sin psi_L (u_F - u_L)
        lambda_z'   = w_F - w_L
        lambda_psi' = r_F - r_L
    """
    sl = np.asarray(leader_state, dtype=float).tolist()  # (Python floats: quicker)
    sf = np.asarray(follower_state, dtype=float).tolist()
    lam = relative_state(sl, sf)
    c, s = math.cos(sl[8]), math.sin(sl[8])
    du, dv = sf[3] - sl[3], sf[4] - sl[4]
    r_l = sl[11]
    return np.array(
        [lam[1] * r_l + c * du + s * dv, -lam[0] * r_l + c * dv - s * du, sf[5] - sl[5], sf[11] - r_l]
    )


def formation_f(lambda_: Vector, leader_state: Vector) -> FloatArray:
    """``f(lambda)`` of eq 7 with erratum 4 fixed (second row ``+ sin psi_L u_L``).

    ::

        f = ( lambda_y r_L - cos psi_L u_L - sin psi_L v_L,
             -lambda_x r_L - cos psi_L v_L + sin psi_L u_L,
             -w_L,
             -r_L )

    so that ``lambda' = f(lambda) + u`` (eq 7 without delay and Delta) equals eq 3 exactly.
    """
    lam = np.asarray(lambda_, dtype=float).tolist()
    sl = np.asarray(leader_state, dtype=float).tolist()  # (Python floats: quicker)
    c, s = math.cos(sl[8]), math.sin(sl[8])
    u_l, v_l, w_l, r_l = sl[3], sl[4], sl[5], sl[11]
    return np.array(
        [lam[1] * r_l - c * u_l - s * v_l, -lam[0] * r_l - c * v_l + s * u_l, -w_l, -r_l]
    )


def formation_f_as_printed(lambda_: Vector, leader_state: Vector) -> FloatArray:
    """``f(lambda)`` of eq 7 exactly as printed: second row ``-lambda_x r_L - cos psi_L v_L + cos psi_L u_L``.

    Wrong (erratum 4); kept only so that a test can show it disagrees with eq 3.
    """
    lam = np.asarray(lambda_, dtype=float).tolist()
    sl = np.asarray(leader_state, dtype=float).tolist()  # (Python floats: quicker)
    c, s = math.cos(sl[8]), math.sin(sl[8])
    u_l, v_l, w_l, r_l = sl[3], sl[4], sl[5], sl[11]
    return np.array(
        [lam[1] * r_l - c * u_l - s * v_l, -lam[0] * r_l - c * v_l + c * u_l, -w_l, -r_l]
    )


def to_leader_frame(velocity4: Vector, psi_leader: float) -> FloatArray:
    """Eq 7's ``u`` from an earth-frame ``(u, v, w, r)``: ``(c u + s v, c v - s u, w, r)``, ``psi_L``."""
    v = np.asarray(velocity4, dtype=float).tolist()
    c, s = math.cos(psi_leader), math.sin(psi_leader)
    return np.array([c * v[0] + s * v[1], c * v[1] - s * v[0], v[2], v[3]])


def to_earth_frame(u: Vector, psi_leader: float) -> FloatArray:
    """Eq 13: the follower's earth-frame ``(u_2, v_2, w_2, r_2)`` from ``(u_x, u_y, u_z, u_psi)``.

    ::

        u_2 = u_x cos psi_L - u_y sin psi_L
        v_2 = u_x sin psi_L + u_y cos psi_L
        w_2 = u_z,   r_2 = u_psi

    The inverse of :func:`to_leader_frame` (eq 7's ``u``).  Applied to ``u'`` it gives ``a_ref`` and
    ``r_ref'`` (the rotation's own rate ``r_L`` is neglected, as the paper assumes; with
    ``formation.leader_feedforward`` the station adds :func:`turning_frame_acceleration`).
    """
    uu = np.asarray(u, dtype=float).tolist()
    c, s = math.cos(psi_leader), math.sin(psi_leader)
    return np.array([uu[0] * c - uu[1] * s, uu[0] * s + uu[1] * c, uu[2], uu[3]])


def follower_input(leader_state: Vector, follower_state: Vector) -> FloatArray:
    """Eq 7's ``u = (cos psi_L u_F + sin psi_L v_F, cos psi_L v_F - sin psi_L u_F, w_F, r_F)``."""
    sl = np.asarray(leader_state, dtype=float)
    sf = np.asarray(follower_state, dtype=float)
    return to_leader_frame(sf[[3, 4, 5, 11]], float(sl[8]))


# --------------------------------------------------------------------------------------------
# The pair controller (eq 8-12)
# --------------------------------------------------------------------------------------------


def _vec4(value: ArrayLike, name: str) -> FloatArray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        return np.full(4, float(arr))
    if arr.shape != (4,):
        raise ValueError(f"formation.{name} must be a number or 4 numbers (x, y, z, psi), got {value!r}")
    return arr.copy()


def _channels(value: ArrayLike) -> list[float]:
    """A value of the four channels (4 numbers, or one for all) as 4 Python floats."""
    if type(value) is np.ndarray and value.shape == (4,) and value.dtype == np.float64:
        channels: list[float] = value.tolist()
    elif isinstance(value, list) and len(value) == 4:
        channels = [float(x) for x in value]
    else:
        channels = np.broadcast_to(np.asarray(value, dtype=float), (4,)).tolist()
    return channels


def pair_params(formation: Params, h: float) -> Params:
    """The pair-controller parameters from the ``[formation]`` section (arrays over x, y, z, psi)."""
    return {
        "h": float(h),
        "alpha_ob": float(formation["alpha_ob"]),
        "delta_ob": float(formation["delta_ob"]),
        "beta_1": _vec4(formation["beta_1"], "beta_1"),
        "beta_2": _vec4(formation["beta_2"], "beta_2"),
        "alpha": _vec4(formation["alpha"], "alpha"),
        "delta": _vec4(formation["delta"], "delta"),
        "k": _vec4(formation["k"], "k"),
        "td_r": _vec4(formation["td_r"], "td_r"),
        "td_h0": _vec4(formation["td_h0"], "td_h0"),
        "predictor": predictor_kind(formation.get("predictor", "paper")),
        "acceleration_feedforward": _acceleration_feedforward(formation),
        "leader_feedforward": _leader_feedforward(formation),
    }


#: The values of ``formation.acceleration_feedforward`` (docs/algorithm.md section 5; default "derivative").
ACCELERATION_FEEDFORWARD = ("derivative", "rate", "none")


#: The values of ``formation.predictor`` (docs/algorithm.md section 5): "paper" (eq 10-12), "none", "smith".
PREDICTOR = ("paper", "none", "smith")


def predictor_kind(value: object) -> str:
    """``formation.predictor`` as a string: "paper" | "none" | "smith"; a bool (the switch's earlier form, still
    accepted in scenarios) maps True -> "paper", False -> "none".  Anything else is refused."""
    if isinstance(value, (bool, np.bool_)):
        return "paper" if bool(value) else "none"
    if isinstance(value, str) and value in PREDICTOR:
        return value
    raise ValueError(f"formation.predictor must be one of {', '.join(PREDICTOR)} (or a bool: true = paper, "
                     f"false = none), got {value!r}")


#: The values of ``formation.leader_feedforward`` (docs/algorithm.md section 5; default "none", the paper's).
LEADER_FEEDFORWARD = ("none", "measured", "reference")


def _leader_feedforward(formation: Params) -> str:
    """``formation.leader_feedforward``: "none" (the default), "measured" or "reference" (a string: a bool,
    the switch's earlier form, is refused, as it does not say which leader state g is on)."""
    value = formation.get("leader_feedforward", "none")
    kind = value if isinstance(value, str) else None
    if kind not in LEADER_FEEDFORWARD:
        raise ValueError(f"formation.leader_feedforward must be one of {', '.join(LEADER_FEEDFORWARD)}, "
                         f"got {value!r}")
    return kind


def _acceleration_feedforward(formation: Params) -> str:
    kind = str(formation.get("acceleration_feedforward", "derivative"))
    if kind not in ACCELERATION_FEEDFORWARD:
        raise ValueError(f"formation.acceleration_feedforward must be one of {', '.join(ACCELERATION_FEEDFORWARD)},"
                         f" got {kind!r}")
    return kind


def check_formation_stability(pp: Params) -> FloatArray:
    """Spectral radius of each channel's linearised formation ESO (section 1); refuse >= 1."""
    radii = np.array(
        [
            eso_spectral_radius_2(pp["beta_1"][c], pp["beta_2"][c], pp["alpha_ob"], pp["delta_ob"], pp["h"])
            for c in range(4)
        ]
    )
    for c, name in enumerate("x y z psi".split()):
        if radii[c] >= 1.0:
            raise ValueError(
                f"formation ESO ({name} channel) unstable at h={pp['h']}: beta_1={pp['beta_1'][c]}, "
                f"beta_2={pp['beta_2'][c]}, alpha_ob={pp['alpha_ob']}, delta_ob={pp['delta_ob']} give "
                f"spectral radius {radii[c]:.4f} >= 1"
            )
    return radii


def pair_reset(lambda_measured: Vector, td_x1: Vector | None = None, n_store: int = 0) -> Memory:
    """Initial pair-controller memory: ESO ``s1 = lambda`` measured, ``s2 = 0``; TD ``x1`` (0 unless
    given, e.g. the follower's last commanded velocity after a leader change), ``x2 = 0``; and the Smith
    predictor's store of the last ``n_store`` commands ``u(k-n) .. u(k-1)`` ((n_store, 4), oldest first), every
    row the reset's command ``x1`` (zero at the start; used by ``predictor = "smith"`` only, section 5)."""
    x1 = np.zeros(4) if td_x1 is None else np.asarray(td_x1, dtype=float).copy()
    n_store = int(n_store)
    if n_store < 0:
        raise ValueError(f"n_store must be >= 0, got {n_store}")
    return {
        "s1": np.asarray(lambda_measured, dtype=float).copy(),
        "s2": np.zeros(4),
        "x1": x1,
        "x2": np.zeros(4),
        "store": np.tile(x1, (n_store, 1)),
    }


def smith_prediction(memory: Memory, h: float, g: Vector | None = None) -> FloatArray:
    """The Smith predictor's ``lambda_hat = s1 + n h (s2 + g) + h (u(k-1) + ... + u(k-n))`` (4,), lambda ``n``
    samples ahead (``n`` the rows of ``memory["store"]``; ``n = 0``: ``s1``).  Not wrapped (the law wraps
    ``lambda_ref - lambda_hat`` on psi)."""
    store = np.asarray(memory["store"], dtype=float).reshape(-1, 4)
    n = store.shape[0]
    g = np.zeros(4) if g is None else np.asarray(g, dtype=float)
    lambda_hat: FloatArray = memory["s1"] + n * h * (memory["s2"] + g) + h * store.sum(axis=0)
    return lambda_hat


def leader_feedforward_term(lambda_ref: Vector, leader_state: Vector) -> FloatArray:
    """``g = f(lambda_ref, leader)``: the known part of eq 7's ``f`` (erratum 4 fixed), fed to the pair
    controller when ``formation.leader_feedforward`` is not "none" (docs/algorithm.md section 5).

    ::

        g = ( lambda_ref_y r_L - cos psi_L u_L - sin psi_L v_L,
             -lambda_ref_x r_L - cos psi_L v_L + sin psi_L u_L,
             -w_L,
             -r_L )

    ``leader_state`` (12,) gives the leader's yaw ``psi_L`` (index 8, the measured one), velocity
    ``(u_L, v_L, w_L)`` (3:6) and yaw rate ``r_L`` (11): the measured ones ("measured") or those of the
    leader's packet ("reference"; see :func:`leader_feedforward_state`).  The rotation terms are evaluated at
    the commanded offset ``lambda_ref``, not at the measured lambda.
    """
    return formation_f(lambda_ref, leader_state)


@overload
def leader_feedforward_state(kind: Literal["none"], leader_measured: Vector, leader_packet: Vector) -> None: ...
@overload
def leader_feedforward_state(kind: Literal["measured", "reference"], leader_measured: Vector,
                             leader_packet: Vector) -> FloatArray: ...
@overload
def leader_feedforward_state(kind: str, leader_measured: Vector, leader_packet: Vector) -> FloatArray | None: ...
def leader_feedforward_state(kind: str, leader_measured: Vector, leader_packet: Vector) -> FloatArray | None:
    """The leader state g is evaluated on, for ``formation.leader_feedforward = kind`` (section 5): None for
    "none"; the station's measurement of the leader for "measured"; for "reference" that measurement with its
    velocity and yaw rate replaced by those of the leader's packet of this step (``leader_packet``,
    ``(p, v, a, psi, r, r')`` (12,): its mission trajectory at ``t_k``); the yaw is the measured one in both."""
    if kind == "none":
        return None
    state = np.array(leader_measured, dtype=float, copy=True)
    if kind == "reference":
        packet = np.asarray(leader_packet, dtype=float)
        state[3:6] = packet[3:6]
        state[11] = packet[10]
    elif kind != "measured":
        raise ValueError(f"leader_feedforward must be one of {', '.join(LEADER_FEEDFORWARD)}, got {kind!r}")
    return state


def turning_frame_acceleration(v_ref: Vector, r_leader: float) -> FloatArray:
    """The term eq 13's derivative gains when the leader's frame turns at ``r_L``:
    ``r_L (-v_ref_y, v_ref_x, 0)``, added to ``a_ref`` with ``leader_feedforward`` (the ``r_L`` of g)."""
    v = np.asarray(v_ref, dtype=float)
    return float(r_leader) * np.array([-v[1], v[0], 0.0])


def pair_step(memory: Memory, lambda_measured: Vector, lambda_ref: Vector, pp: Params, tau: float,
              predictor: bool | str | None = None, g: Vector | None = None,
              g_then: Vector | None = None) -> tuple[Memory, dict[str, FloatArray]]:
    """One control period of the pair controller, all four channels (docs/algorithm.md section 5).

    ::

        e   = lambda_ref - s1                         (psi: wrapped)
        U   = k fal(e, alpha, delta) - s2 - g         (eq 9; g = 0 in the paper)
        a   = fhan(x1 - U, x2, td_r, td_h0);  x1 <- x1 + h x2;  x2 <- x2 + h a      (eq 11)
        u   = x1 + tau x2                             with the predictor (eq 12);  u = x1 without
        u'  = x2 + tau a  (x2 without the predictor)  acceleration_feedforward = "derivative"
            = x2                                      "rate"
            = 0                                       "none"
        e_o = s1 - lambda                             (psi: wrapped)
        s1 <- s1 + h (-beta_1 e_o + U + g + s2);  s2 <- s2 - h beta_2 fal(e_o, alpha_ob, delta_ob)   (eq 8)

    The ESO update uses the values before the step and is fed ``U + g`` (``U`` the virtual control
    ``U(t) = u(t - tau)``).  ``g`` is the known part of f (:func:`leader_feedforward_term`; None: zero,
    the paper's law, whatever ``pp["leader_feedforward"]`` says: the caller supplies it).
    ``predictor=None`` takes ``pp["predictor"]`` (a bool: True "paper", False "none"); the kind of ``u'`` is
    ``pp["acceleration_feedforward"]`` ("derivative" when absent).

    ``predictor = "smith"`` (section 5, not in the paper), with ``n = ceil(tau / h - 1e-9)`` and the store of
    the last n commands sent ``memory["store"]`` ((n, 4), oldest ``u(k-n)`` first; see :func:`pair_reset`)::

        lambda_hat = s1 + n h (s2 + g) + h (u(k-1) + ... + u(k-n))        (:func:`smith_prediction`)
        e   = lambda_ref - lambda_hat             (psi: wrapped)
        U   = k fal(e, alpha, delta) - s2 - g_then
        u   = x1 (after the TD step),  u' as without the predictor
        s1 <- s1 + h (-beta_1 e_o + u(k-n) + g + s2)   (n = 0: this step's u)

    and ``u(k)`` replaces ``u(k-n)`` in the store.  ``g_then`` (None: ``g``) is the known part of f when
    this command acts (the caller evaluates it: with ``leader_feedforward = "reference"`` and
    ``tau_i - tau_L > 0`` on the leader's trajectory at ``t_k + tau_i - tau_L``); only "smith" uses it.
    Returns ``(new_memory, out)``, ``out`` with ``U``, ``u``, ``u_dot``, ``e``, ``a`` (the TD's
    acceleration of this step) and ``g`` (each (4,)).
    """
    predictor = predictor_kind(pp["predictor"] if predictor is None else predictor)
    kind = pp.get("acceleration_feedforward", "derivative")
    if kind not in ACCELERATION_FEEDFORWARD:
        raise ValueError(f"acceleration_feedforward must be one of {', '.join(ACCELERATION_FEEDFORWARD)}, "
                         f"got {kind!r}")
    h = pp["h"]
    lam = np.asarray(lambda_measured, dtype=float)
    ref = np.asarray(lambda_ref, dtype=float)
    g = np.zeros(4) if g is None else np.asarray(g, dtype=float)
    g_then = g if g_then is None else np.asarray(g_then, dtype=float)
    s1, s2, x1, x2 = memory["s1"], memory["s2"], memory["x1"], memory["x2"]
    smith = predictor == "smith"
    paper = predictor == "paper"
    n = 0
    if smith:
        n = link_delay_steps(tau, h)
        store = memory.get("store")
        store = np.zeros((n, 4)) if store is None else np.asarray(store, dtype=float).reshape(-1, 4)
        if store.shape[0] != n:
            raise ValueError(f"the Smith predictor's store holds {store.shape[0]} commands, the link's delay is "
                             f"{n} samples (tau = {tau}, h = {h}): reset the pair with pair_reset(..., n_store={n})")
        e = ref - smith_prediction({"s1": s1, "s2": s2, "store": store}, h, g)
        law_g = g_then
    else:
        e = ref - s1
        law_g = g
    e[_PSI] = wrap_angle(float(e[_PSI]))  # (e is this step's own array)
    e_o = s1 - lam
    e_o[_PSI] = wrap_angle(float(e_o[_PSI]))
    # Smith: the ESO is fed the command that acts now, u(k-n) (n = 0: this step's u); else the virtual control
    # U(t) = u(t - tau).
    fed_stored = [math.nan] * 4
    if smith and n > 0:
        assert store is not None  # the Smith store, read above
        fed_stored = store[0].tolist()

    # The equations above, channel by channel on Python floats (the same operations as on the 4-vectors).
    columns = zip(*(_channels(v) for v in (e, e_o, s1, s2, x1, x2, g, law_g, fed_stored, pp["k"], pp["alpha"],
                                           pp["delta"], pp["td_r"], pp["td_h0"], pp["beta_1"], pp["beta_2"])))
    U_c, a_c, x1_c, x2_c, u_c, u_dot_c, fed_c, s1_c, s2_c = ([] for _ in range(9))
    for e_i, e_o_i, s1_i, s2_i, x1_i, x2_i, g_i, law_g_i, stored_i, k_i, alpha_i, delta_i, r_i, h0_i, beta_1_i, \
            beta_2_i in columns:
        U_i = k_i * fal(e_i, alpha_i, delta_i) - s2_i - law_g_i
        a_i = fhan(x1_i - U_i, x2_i, r_i, h0_i)
        x1_next = x1_i + h * x2_i
        x2_next = x2_i + h * a_i
        u_i = x1_next + tau * x2_next if paper else x1_next
        if kind == "derivative":
            u_dot_i = x2_next + tau * a_i if paper else x2_next
        elif kind == "rate":
            u_dot_i = x2_next
        else:  # "none"
            u_dot_i = 0.0
        fed_i = (stored_i if n > 0 else u_i) if smith else U_i
        U_c.append(U_i)
        a_c.append(a_i)
        x1_c.append(x1_next)
        x2_c.append(x2_next)
        u_c.append(u_i)
        u_dot_c.append(u_dot_i)
        fed_c.append(fed_i)
        s1_c.append(s1_i + h * (-beta_1_i * e_o_i + fed_i + g_i + s2_i))
        s2_c.append(s2_i - h * beta_2_i * fal(e_o_i, pp["alpha_ob"], pp["delta_ob"]))
    U, a, u, u_dot, fed = np.array(U_c), np.array(a_c), np.array(u_c), np.array(u_dot_c), np.array(fed_c)
    x1_new, x2_new, s1_new, s2_new = np.array(x1_c), np.array(x2_c), np.array(s1_c), np.array(s2_c)

    new = {"s1": s1_new, "s2": s2_new, "x1": x1_new, "x2": x2_new}
    if smith:
        assert store is not None
        new["store"] = np.vstack([store[1:], u[None, :]]) if n > 0 else np.zeros((0, 4))
    elif "store" in memory:
        new["store"] = memory["store"]
    return new, {"U": U, "u": u, "u_dot": u_dot, "e": e, "a": a, "g": g.copy(), "g_then": g_then.copy(), "fed": fed}


# --------------------------------------------------------------------------------------------
# The radio link
# --------------------------------------------------------------------------------------------


def link_delay_steps(tau: float, h: float) -> int:
    """Delay of a link in control periods: ``ceil(tau / h - 1e-9)`` (0 for ``tau = 0``)."""
    if tau < 0.0 or not math.isfinite(tau):
        raise ValueError(f"link delay must be finite and >= 0, got {tau}")
    return max(0, int(math.ceil(tau / h - 1e-9)))


def gilbert_elliott_probabilities(loss_probability: float, burst_length: float) -> tuple[float, float]:
    """``(enter, leave)`` of the two-state burst-loss chain for a long-run loss ``L`` and a mean burst ``B``.

    ``leave = 1 / B`` (the lossy state is left with that probability per packet, so a burst lasts ``B``
    packets on average) and ``enter = L / (B (1 - L))`` (so that the stationary lossy fraction
    ``enter / (enter + leave)`` is ``L``).  Needs ``enter <= 1``, i.e. ``L <= B / (1 + B)``.
    """
    L, B = float(loss_probability), float(burst_length)
    if not (0.0 <= L < 1.0):
        raise ValueError(f"link.loss_probability must be in [0, 1), got {L}")
    if not (B >= 1.0) or not math.isfinite(B):
        raise ValueError(f"link.loss_burst_length must be finite and >= 1, got {B}")
    enter, leave = L / (B * (1.0 - L)), 1.0 / B
    if enter > 1.0:
        raise ValueError(f"link.loss_probability {L} is not reachable with bursts of mean length {B} "
                         f"(needs L <= B / (1 + B))")
    return enter, leave


class LossModel:
    """Packet loss of one link (docs/algorithm.md section 5, "Link faults").

    ``burst_length == 1``: each packet is lost independently with probability ``L`` (``u < L``).
    ``burst_length B > 1``: Gilbert-Elliott, a good and a lossy state; per packet the chain first moves
    (lossy -> good with ``1 / B``, good -> lossy with ``L / (B (1 - L))``), then the packet is lost iff the
    chain is in the lossy state.  The chain starts in the good state.  One uniform ``u`` in [0, 1) per
    packet (:meth:`lost`).
    """

    def __init__(self, loss_probability: float = 0.0, burst_length: float = 1.0) -> None:
        self.enter, self.leave = gilbert_elliott_probabilities(loss_probability, burst_length)
        self.probability = float(loss_probability)
        self.independent = float(burst_length) == 1.0
        self.bad = False

    @property
    def active(self) -> bool:
        return self.probability > 0.0

    def lost(self, u: float) -> bool:
        if self.independent:
            return bool(u < self.probability)
        if self.bad:
            self.bad = not (u < self.leave)
        else:
            self.bad = bool(u < self.enter)
        return self.bad


def loss_pattern(loss_probability: float, burst_length: float, n: int,
                 rng: np.random.Generator | int | Sequence[int] | None) -> NDArray[np.bool_]:
    """``n`` packets through a fresh :class:`LossModel`: bool (n,), True where a packet is lost.

    ``rng``: a ``numpy.random.Generator`` (or a seed), one ``rng.random()`` per packet."""
    if not isinstance(rng, np.random.Generator):
        rng = np.random.default_rng(rng)
    model = LossModel(loss_probability, burst_length)
    return np.array([model.lost(u) for u in rng.random(int(n))], dtype=bool)


def link_rng(seed: int, vehicle_number: int) -> np.random.Generator:
    """The generator of vehicle ``vehicle_number``'s link (numbered from 1): ``default_rng((seed, number))``.

    (The compiled engine uses another generator: runs with loss or jitter agree only statistically.)"""
    return np.random.default_rng((int(seed), int(vehicle_number)))


class Link:
    """One vehicle's radio link: packets sent at step k arrive at step ``k + n``.

    A packet is an array ``[stamp, p_ref(3), v_ref(3), a_ref(3), psi_ref, r_ref, r_ref']``.  Without
    faults ``n = n_delay`` for every packet.  With ``jitter_max > 0`` (needs ``tau`` and ``h``) each packet
    gets its own ``n = ceil((tau + U[0, jitter_max]) / h - 1e-9)``; with a :class:`LossModel` some are
    dropped.  Per packet sent, the link draws (from ``rng``) first the loss uniform (if loss is on), then
    the jitter uniform (if jitter is on; drawn for a lost packet too).  The buffer holds at most
    :data:`LINK_CAPACITY` packets in flight (the largest delay must be below it).

    :meth:`receive` delivers every packet due and returns the newest one received so far (by stamp; an
    older one arriving late is ignored); before the first arrives it returns ``initial`` (the vehicle's
    initial position and yaw, zero rates).  ``arrival_step`` is the step at which the current packet was
    received (0 before the first), ``fresh`` whether the last :meth:`receive` brought a newer packet.
    """

    def __init__(self, n_delay: int, initial: Vector, capacity: int = LINK_CAPACITY, *, tau: float | None = None,
                 h: float | None = None, jitter_max: float = 0.0, loss: LossModel | None = None,
                 rng: np.random.Generator | None = None) -> None:
        self.n_delay = int(n_delay)
        self.capacity = int(capacity)
        self.jitter_max = float(jitter_max)
        if self.jitter_max < 0.0 or not math.isfinite(self.jitter_max):
            raise ValueError(f"link.jitter_max must be finite and >= 0, got {jitter_max}")
        if self.jitter_max > 0.0:
            if tau is None or h is None:
                raise ValueError("a link with jitter needs its tau and h")
            self.tau, self.h = float(tau), float(h)
            n_max = link_delay_steps(self.tau + self.jitter_max, self.h)
        else:
            n_max = self.n_delay
        if n_max >= capacity:
            raise ValueError(f"link delay of {n_max} steps exceeds the buffer capacity of {capacity} packets")
        self.loss = loss if loss is not None and loss.active else None
        if (self.loss is not None or self.jitter_max > 0.0) and rng is None:
            raise ValueError("a link with loss or jitter needs a generator")
        self.rng = rng
        self.current: FloatArray = np.asarray(initial, dtype=float).copy()
        self.arrival_step = 0
        self.fresh = False
        self._queue: list[tuple[int, FloatArray]] = []  # (arrival step, packet), in sending order

    def send(self, k: int, packet: Vector) -> bool:
        """Hand the packet of step ``k`` to the link; False if it is lost."""
        lost = self.loss.lost(self._uniform()) if self.loss is not None else False
        if self.jitter_max > 0.0:
            n = link_delay_steps(self.tau + self.jitter_max * self._uniform(), self.h)
        else:
            n = self.n_delay
        if lost:
            return False
        if len(self._queue) >= self.capacity:
            raise RuntimeError("link buffer full")
        self._queue.append((k + n, np.asarray(packet, dtype=float).copy()))
        return True

    def _uniform(self) -> float:
        """One ``rng.random()`` (a link with loss or jitter has its generator, checked in ``__init__``)."""
        assert self.rng is not None
        return self.rng.random()

    def receive(self, k: int) -> FloatArray:
        self.fresh = False
        if self._queue:
            keep = []
            for due, packet in self._queue:
                if due > k:
                    keep.append((due, packet))
                elif packet[0] > self.current[0]:
                    self.current = packet
                    self.fresh = True
            self._queue = keep
        if self.fresh:
            self.arrival_step = k
        return self.current


def _initial_packet(state0: Vector) -> FloatArray:
    s = np.asarray(state0, dtype=float)
    packet = np.zeros(13)
    packet[0] = -math.inf
    packet[1:4] = s[0:3]
    packet[10] = s[8]
    return packet


# --------------------------------------------------------------------------------------------
# Leader trajectory, schedule, leader failure
# --------------------------------------------------------------------------------------------


#: The values of ``leader.yaw`` (docs/algorithm.md section 5, "Leader trajectories"; default "constant").
LEADER_YAW = ("constant", "along_path")


def waypoint_headings(points: ArrayLike) -> FloatArray:
    """The along-path heading of each leg of ``leader.waypoints`` ``[[t, x, y, z], ...]`` (n - 1 legs), rad.

    Leg j's heading is ``atan2(dy, dx)`` of its horizontal displacement, made continuous: each leg's is the
    previous one's plus the short turn to it, ``wrap(atan2(dy, dx) - previous)`` in (-pi, pi] (a reversal is
    a turn of +pi).  A leg without horizontal motion (``dx = dy = 0``) keeps the heading before it; the legs
    before the first moving one take that leg's heading.  Without any moving leg every heading is 0 (the
    contract is silent there; 0 as the ramp's ``v_x = v_y = 0``).  ``psi_deg`` is not included.
    """
    pts = np.asarray(points, dtype=float)
    n_legs = max(len(pts) - 1, 0)
    headings = np.zeros(n_legs)
    moving = [j for j in range(n_legs)
              if not (pts[j + 1, 1] - pts[j, 1] == 0.0 and pts[j + 1, 2] - pts[j, 2] == 0.0)]
    if not moving:
        return headings
    previous = math.atan2(pts[moving[0] + 1, 2] - pts[moving[0], 2], pts[moving[0] + 1, 1] - pts[moving[0], 1])
    for j in range(n_legs):
        if j in moving and j != moving[0]:
            raw = math.atan2(pts[j + 1, 2] - pts[j, 2], pts[j + 1, 1] - pts[j, 1])
            previous = previous + float(wrap_angle(raw - previous))
        headings[j] = previous
    return headings


def leader_reference(leader: Params, t: float) -> FloatArray:
    """The mission trajectory at ``t`` as a feed-forward reference ``(p, v, a, psi, r, r')`` (12,).

    ``leader.trajectory``:

    * ``"ramp"``: ``p = start + velocity t``, ``v = velocity``, ``a = 0``;
    * ``"circle"``: ``p = center + radius (cos wt, sin wt, 0)``, ``w = angular_rate``, v and a exact;
    * ``"waypoints"``: ``leader.waypoints = [[t, x, y, z], ...]`` (times increasing), piecewise linear,
      ``v`` the slope of the segment containing ``t`` (``[t_i, t_i+1)``), ``a = 0``; held at the first
      point before it and at the last point after it (``v = 0``).

    Yaw, ``leader.yaw`` (``psi0 = psi_deg``, or ``psi`` in rad):

    * ``"constant"`` (the paper's, the default): ``psi = psi0``, ``r = r' = 0``;
    * ``"along_path"``: the heading of the horizontal velocity plus ``psi0``, continuous in t: ramp
      ``atan2(v_y, v_x)`` (``psi0`` alone if ``v_x = v_y = 0``), ``r = 0``; circle ``w t + pi/2``
      (``w t - pi/2`` if ``w < 0``), ``r = w``; waypoints the leg's heading of :func:`waypoint_headings`
      (before the first point the first leg's, during the hold after the last point the last leg's), ``r = 0``
      (the heading steps at a waypoint).  ``r' = 0`` in every case.
    """
    kind = str(leader.get("trajectory", "ramp"))
    yaw = str(leader.get("yaw", "constant"))
    if yaw not in LEADER_YAW:
        raise ValueError(f"leader.yaw must be one of {', '.join(LEADER_YAW)}, got {yaw!r}")
    along = yaw == "along_path"
    # p, v, a as 3 Python floats each (the ramp and the circle) or arrays (the waypoints)
    p: Sequence[float] | FloatArray = [0.0, 0.0, 0.0]
    v: Sequence[float] | FloatArray = [0.0, 0.0, 0.0]
    a: Sequence[float] | FloatArray = [0.0, 0.0, 0.0]
    heading, rate = 0.0, 0.0
    if kind == "ramp":
        start = _floats3(leader.get("start", [0.0, 0.0, 0.0]), "start")
        vel = _floats3(leader.get("velocity", [0.0, 0.0, 0.0]), "velocity", broadcast=False)
        p, v = [start_i + vel_i * t for start_i, vel_i in zip(start, vel)], vel
        if along and not (vel[0] == 0.0 and vel[1] == 0.0):
            heading = math.atan2(vel[1], vel[0])
    elif kind == "circle":
        center = _floats3(leader.get("center", [0.0, 0.0, 0.0]), "center")
        radius = float(leader["radius"])
        w = float(leader["angular_rate"])
        c, s = math.cos(w * t), math.sin(w * t)
        p = [center_i + radius * unit_i for center_i, unit_i in zip(center, (c, s, 0.0))]
        v = [radius * w * unit_i for unit_i in (-s, c, 0.0)]
        a = [-radius * w * w * unit_i for unit_i in (c, s, 0.0)]
        if along:
            heading = w * t - math.pi / 2 if w < 0.0 else w * t + math.pi / 2
            rate = w
    elif kind == "waypoints":
        pts = np.asarray(leader.get("waypoints", leader.get("points")), dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 4 or len(pts) < 1:
            raise ValueError("leader.waypoints must be a list of [t, x, y, z]")
        times = pts[:, 0]
        if np.any(np.diff(times) <= 0.0):
            raise ValueError("leader.waypoints times must be strictly increasing")
        if t < times[0]:
            p = pts[0, 1:].copy()
            leg = 0
        elif t >= times[-1]:
            p = pts[-1, 1:].copy()
            leg = len(pts) - 2
        else:
            i = int(np.searchsorted(times, t, side="right")) - 1
            slope = (pts[i + 1, 1:] - pts[i, 1:]) / (times[i + 1] - times[i])
            p = pts[i, 1:] + slope * (t - times[i])
            v = slope
            leg = i
        if along and len(pts) >= 2:
            heading = float(waypoint_headings(pts)[leg])
    else:
        raise ValueError(f"leader.trajectory must be ramp, circle or waypoints, got {kind!r}")
    psi0 = math.radians(float(leader["psi_deg"])) if "psi_deg" in leader else float(leader.get("psi", 0.0))
    return np.array([*p, *v, *a, heading + psi0, rate, 0.0], dtype=float)


def _floats3(value: ArrayLike, name: str, broadcast: bool = True) -> list[float]:
    """A 3-vector of ``[leader]`` as 3 Python floats (with ``broadcast``, one number for the three)."""
    arr = np.asarray(value, dtype=float)
    if broadcast and arr.shape != (3,):
        arr = np.broadcast_to(arr, (3,))
    elif arr.shape != (3,):
        raise ValueError(f"leader.{name} must be 3 numbers, got {value!r}")
    values: list[float] = arr.tolist()
    return values


def schedule_index(t0s: ArrayLike, t: float) -> int:
    """Index of the schedule interval containing ``t``: the last one with ``t0 <= t`` (to 1e-9 s)."""
    t0s = np.asarray(t0s, dtype=float)
    return max(0, int(np.searchsorted(t0s, t + _T_EPS, side="right")) - 1)


def schedule_table(schedule: list[Params], n_vehicles: int) -> tuple[FloatArray, FloatArray]:
    """``(t0s (n_int,), offsets (n_int, N, 4))`` from the ``[[schedule]]`` entries.

    Each entry lists, per follower (vehicles 1..N-1 in order), ``lambda_x, lambda_y, lambda_z`` [m] and
    ``lambda_psi_deg``; ``offsets[i, j]`` is vehicle j's ``lambda_ref`` (psi in rad) in interval i,
    NaN for the leader (vehicle 0).
    """
    if not schedule:
        raise ValueError("schedule must have at least one interval")
    n_f = n_vehicles - 1
    t0s = np.array([float(entry["t0"]) for entry in schedule])
    if t0s[0] != 0.0 or np.any(np.diff(t0s) <= 0.0):
        raise ValueError(f"schedule t0 must start at 0 and increase strictly, got {t0s.tolist()}")
    offsets = np.full((len(schedule), n_vehicles, 4), np.nan)
    for i, entry in enumerate(schedule):
        cols = []
        for key in ("lambda_x", "lambda_y", "lambda_z"):
            cols.append(np.asarray(entry[key], dtype=float))
        if "lambda_psi_deg" in entry:
            cols.append(np.radians(np.asarray(entry["lambda_psi_deg"], dtype=float)))
        else:
            cols.append(np.asarray(entry.get("lambda_psi", [0.0] * n_f), dtype=float))
        for name, col in zip(("lambda_x", "lambda_y", "lambda_z", "lambda_psi"), cols):
            if col.shape != (n_f,):
                raise ValueError(f"schedule[{i}].{name} must have one entry per follower ({n_f})")
        offsets[i, 1:, :] = np.stack(cols, axis=1)
    return t0s, offsets


def select_new_leader(offsets_now: ArrayLike, candidates: Iterable[int]) -> int:
    """The new leader after a failure: among ``candidates`` (0-based vehicle indices, surviving
    followers), the one with the smallest ``|(lambda_x, lambda_y, lambda_z)|`` of its offset in the
    current interval (``offsets_now`` (N, 4)); ties go to the lowest index."""
    offsets_now = np.asarray(offsets_now, dtype=float)
    best, best_norm = None, math.inf
    for j in sorted(int(c) for c in candidates):
        norm = float(np.sqrt(np.sum(offsets_now[j, 0:3] ** 2)))
        if norm < best_norm:
            best, best_norm = j, norm
    if best is None:
        raise ValueError("no surviving follower can take over as leader")
    return best


def remap_offsets(offsets: ArrayLike, new_leader: int, failed: Iterable[int] = ()) -> FloatArray:
    """Offsets re-centred on the new leader: ``lambda_ref_j - lambda_ref_new`` in every interval
    (component-wise, psi wrapped); NaN rows for the new leader and the failed vehicles.

    ``offsets`` is (n_int, N, 4) or (N, 4)."""
    off = np.asarray(offsets, dtype=float)
    squeeze = off.ndim == 2
    if squeeze:
        off = off[None]
    out = off - off[:, new_leader : new_leader + 1, :]
    out[..., 3] = wrap_angle(out[..., 3])
    out[:, new_leader, :] = np.nan
    for f in failed:
        out[:, int(f), :] = np.nan
    remapped: FloatArray = out[0] if squeeze else out
    return remapped


# --------------------------------------------------------------------------------------------
# Simulation 2
# --------------------------------------------------------------------------------------------


#: The largest ratio ``m`` of a slower station, ``formation.period = m h`` (docs/algorithm.md section 5).
STATION_RATIO_MAX_SLOW = 1_000_000
#: The largest ratio ``m`` of a faster station, ``formation.period = h / m`` (docs/algorithm.md section 5).
STATION_RATIO_MAX_FAST = 100

#: Relative tolerance of ``formation.period`` against ``m h`` or ``h / m``.
_PERIOD_RTOL = 1e-9


def station_period(period: float | None, h: float, failsafe_timeout: float = math.inf) -> tuple[float, int, int]:
    """The ground station's own period (``formation.period``, docs/algorithm.md section 5, not in the paper):
    ``(P, m_slow, m_fast)``.

    ``period = 0`` (or None, the field missing): the station steps with the vehicles, ``P = h``, ``(h, 1, 1)``.
    Otherwise ``P = period`` must be within 1e-9 (relative) of ``m h`` (a slower station: ``m_slow = m``,
    ``m_fast = 1``; a whole ``1 <= m <= 1e6``) or of ``h / m`` (a faster one: ``m_slow = 1``, ``m_fast = m``; a
    whole ``1 <= m <= 100``), and shorter than ``link.failsafe_timeout``.  ``P`` is returned as given (the
    station's lines use it, not ``m h``)."""
    h = float(h)
    if period is None or (not isinstance(period, bool) and isinstance(period, (int, float)) and period == 0):
        return h, 1, 1
    if isinstance(period, bool):
        raise ValueError(f"formation.period must be a number [s], got {period!r}")
    P = float(period)
    if not (math.isfinite(P) and P > 0.0):
        raise ValueError(f"formation.period must be 0 (the control period) or > 0 [s], got {period!r}")
    if P >= h:
        m = int(round(P / h))
        near, m_max = m * h, STATION_RATIO_MAX_SLOW
    else:
        m = int(round(h / P))
        near, m_max = h / m, STATION_RATIO_MAX_FAST  # m >= 1: P < h
    if not (1 <= m <= m_max) or abs(P - near) > _PERIOD_RTOL * near:
        raise ValueError(f"formation.period = {P} must be m h for a whole m in 1..{STATION_RATIO_MAX_SLOW} or h / m "
                         f"for a whole m in 1..{STATION_RATIO_MAX_FAST} (h = {h}, to 1e-9 relative)")
    if not (P < float(failsafe_timeout)):
        raise ValueError(f"formation.period = {P} must be shorter than link.failsafe_timeout = {failsafe_timeout}")
    if m == 1:
        return P, 1, 1
    return (P, m, 1) if P > h else (P, 1, m)


def formation_params(scenario: Scenario) -> Params:
    """Everything Simulation 2 needs from a scenario shaped like ``presets/formation_paper.toml``."""
    sc = load_scenario(scenario)
    tp = tracking_params(sc)  # plant, h, substeps, the vehicles' tracking-controller gains
    sim = sc.get("sim", {})
    h = tp["h"]
    vehicles = sc.get("vehicles", [])
    n = len(vehicles)
    if n < 2:
        raise ValueError("a formation needs at least 2 vehicles")
    state0 = np.zeros((n, 12))
    delay = np.zeros(n)
    for i, veh in enumerate(vehicles):
        state0[i, 0:3] = veh.get("position", [0.0, 0.0, 0.0])
        state0[i, 3:6] = veh.get("velocity", [0.0, 0.0, 0.0])
        state0[i, 8] = math.radians(float(veh["psi_deg"])) if "psi_deg" in veh else float(veh.get("psi", 0.0))
        delay[i] = float(veh.get("delay", 0.0))
    t0s, offsets = schedule_table(sc.get("schedule", []), n)
    noise = sc.get("noise", {})
    events = sc.get("events", {})
    link = sc.get("link", {})
    leash = float(sc["formation"].get("reference_leash", math.inf))
    if not (leash > 0.0):
        raise ValueError(f"formation.reference_leash must be > 0 (inf: off), got {leash}")
    # formation.leader_yaw_rate_max_deg (section 5, "What crosses the radio"): (0, inf], inf (the default): off.
    yaw_rate_max = sc["formation"].get("leader_yaw_rate_max_deg", math.inf)
    if isinstance(yaw_rate_max, bool) or not isinstance(yaw_rate_max, (int, float)) or not (yaw_rate_max > 0.0):
        raise ValueError(f"formation.leader_yaw_rate_max_deg must be > 0 [deg/s] (inf: off), got {yaw_rate_max!r}")
    timeout = float(link.get("failsafe_timeout", 0.5))
    if not (timeout > 0.0):
        raise ValueError(f"link.failsafe_timeout must be > 0, got {timeout}")
    # section 6, "Vehicles in SIMD lanes": sim.lanes changes how the engine groups its vehicles, not what each
    # computes (to rounding); this reference flies one at a time whatever it is, and refuses what the engine does.
    lanes = sim.get("lanes", 1)
    if isinstance(lanes, bool) or lanes not in (1, 2, 4, 8):
        raise ValueError(f"sim.lanes must be one of 1, 2, 4, 8, got {lanes!r}")
    # section 6, "Ground and collisions": sim.collision_distance [m], default two arm lengths of Table 1.
    collision_distance = float(sim.get("collision_distance", 0.48))
    if not (collision_distance >= 0.0):
        raise ValueError(f"sim.collision_distance must be >= 0, got {collision_distance}")
    # formation.period (section 5): the station's own period P, a whole multiple or fraction of h.
    period, m_slow, m_fast = station_period(sc["formation"].get("period", 0.0), h, timeout)
    outages = []
    for row in events.get("link_outages", []) or []:
        if len(row) != 3:
            raise ValueError(f"events.link_outages rows are [vehicle, start, end], got {row!r}")
        number, start, end = float(row[0]), float(row[1]), float(row[2])
        if number != int(number) or not (1 <= int(number) <= n):
            raise ValueError(f"events.link_outages: vehicle {row[0]!r} is not one of 1..{n}")
        if not (end >= start):
            raise ValueError(f"events.link_outages: end {end} before start {start}")
        outages.append((int(number) - 1, start, end))
    return {
        "tracking": tp,
        "h": h,
        "duration": float(sim.get("duration", 50.0)),
        "seed": int(sim.get("seed", 0)),
        "period": period,      # P, the ground station's period (h unless formation.period says otherwise)
        "station_every": m_slow,   # P = m h: the station steps at the vehicle steps k = 0, m, 2m, ...
        "station_substeps": m_fast,  # h = m P: m station steps per vehicle step
        "pair": pair_params(sc["formation"], period),  # the pair controllers run at P
        "leader": dict(sc.get("leader", {})),
        "state0": state0,
        "delay": delay,
        "delay_steps": np.array([link_delay_steps(tau, h) for tau in delay], dtype=int),  # the links, at h
        # the Smith predictor's store, at the station's period: n = ceil(tau / P - 1e-9)
        "station_delay_steps": np.array([link_delay_steps(tau, period) for tau in delay], dtype=int),
        "t0s": t0s,
        "offsets": offsets,
        "position_std": float(noise.get("position_std", 0.0)),
        "yaw_std": math.radians(float(noise.get("yaw_std_deg", 0.0))),
        "leader_failure_at": float(events.get("leader_failure_at", math.inf)),
        "reference_leash": leash,
        "leader_yaw_rate_max": math.radians(float(yaw_rate_max)),  # rad/s; inf: off
        "loss_probability": float(link.get("loss_probability", 0.0)),
        "loss_burst_length": float(link.get("loss_burst_length", 1.0)),
        "jitter_max": float(link.get("jitter_max", 0.0)),
        "failsafe_timeout": timeout,
        "link_outages": outages,  # (0-based vehicle, start, end)
        "collision_distance": collision_distance,
    }


def link_down(outages: Iterable[tuple[int, float, float]], vehicle: int, t: float) -> bool:
    """Whether ``vehicle``'s link is in one of its ``events.link_outages`` rows at ``t``: ``start <= t < end``
    (to 1e-9 s); ``outages`` are ``(0-based vehicle, start, end)``."""
    return any(v == vehicle and t >= start - _T_EPS and not (t >= end - _T_EPS) for v, start, end in outages)


def check_station_td(pp: Params) -> None:
    """The configuration check of the pair controllers' TDs at the station's period: ``td_h0 >= P``
    (section 5, "The ground station's own period"; ``pp["h"]`` is P)."""
    h0 = np.asarray(pp["td_h0"], dtype=float)
    for c, name in enumerate("x y z psi".split()):
        if not (h0[c] >= pp["h"]):
            raise ValueError(f"formation.td_h0 ({name} channel) = {h0[c]} must be >= the station's period "
                             f"{pp['h']}")


def simulate_formation(scenario: Scenario, predictor: bool | str | None = None,
                       leader_failure_at: float | None = None, station_noise: StandardNormal | None = None) -> Record:
    """Simulation 2 of the paper (Section V) on the NumPy reference (docs/algorithm.md sections 5 and 6).

    ``scenario``: nested dict (as parsed from ``presets/formation_paper.toml``), dict with dotted keys,
    or a TOML path.  ``predictor`` ("paper" | "none" | "smith", or a bool: True "paper", False "none")
    overrides ``formation.predictor`` when not None (None: the scenario's); ``leader_failure_at`` [s] overrides
    ``events.leader_failure_at`` when not None (inf: never).  ``station_noise`` (None: the station's own
    ``numpy.random.default_rng(sim.seed)``) replaces the generator of the station's ``[noise]``: any object with
    a ``standard_normal((N, 4))`` method, called once per station step.

    The ground station runs at its own period ``P`` (``formation.period``, 0 or missing: ``h``; section 5, "The
    ground station's own period"): its pair controllers, the Smith store (``n = ceil(tau / P - 1e-9)``) and the
    integration at ``P``.  A slower station (``P = m h``) runs steps 2-3 below only at ``k = 0, m, 2m, ...`` (no
    packet sent between: the receivers fly on their last packet); the failed leader holds from ``failed_at``
    (the first vehicle step at or after ``leader_failure_at``) and the station hands over at its first step at
    or after it.  A faster one (``h = m P``) steps m times per vehicle step, at ``t_k + i P``, each on the
    reports of step k with its own noise draw; only sub-step 0's packets are sent (and recorded in
    ``u_formation``, ``ground_reference``), a failure is handled at sub-step 0.

    The loop wires the blocks together, in the order of section 6 ("One step, both simulations"), at each
    row ``k = 0..K``, ``K = round(duration / h)``, ``t_k = k h``:

    1. every :class:`~.vehicle.Vehicle`'s sensors measure its true state;
    2. the :class:`~.ground_station.GroundStation` handles a leader failure due at this step (from those
       measurements; the failed leader's receiver holds what it measures);
    3. the station adds its ``[noise]``, steps its pair controllers and sends the packets; the links deliver
       (no packet is sent to a vehicle while ``start <= t_k < end`` of one of its ``events.link_outages``
       rows); each vehicle's :class:`~.receiver.Receiver` gives it its reference;
    4. each vehicle's tracking controller steps on its measurement, in feed-forward mode; the row is recorded;
    5. for ``k < K`` each vehicle takes its wind for the period and its true plant is integrated.

    A diverged vehicle (rule of section 4, on the true state: not finite, tilted beyond 80 deg, or more than
    1000 m from the reference its receiver gives it at that step) ends the run at its row.  Only the rows with
    ``k`` a multiple of ``sim.record_every`` are kept, and the last one; the metrics are on those.

    Returns a dict: ``t`` (n,), ``state`` (n, N, 12, true), ``measured`` (n, N, 12, the vehicles' sensor
    measurements), ``reference`` (n, N, 12: ``p_ref, v_ref, phi_d, theta_d, psi_ref, 0, 0, r_ref``),
    ``control`` (n, N, 4 applied wrench, as the controller computes it with the nominal mixer),
    ``rotor_speed`` (n, N, 4 commanded), ``lam`` and ``lam_ref`` (n, N, 4: true lambda and its reference
    w.r.t. the current leader, psi in rad; NaN rows for the current leader and a failed vehicle), ``leader``
    (n,) int (0-based), ``diverged_at`` (float or None), ``separation`` (n,: the smallest distance between
    two vehicles, true positions), ``ground_violation_at`` (float or None) and ``collisions`` (int; see
    :mod:`.metrics`), and extras: ``u_formation`` (n, N, 4: eq 12's u sent to each follower, NaN
    otherwise; only at the vehicle steps where the station sends), ``delay_steps`` (N,), ``failure_step`` (int or
    None: the vehicle step ``failed_at``), ``handover_step`` (int or None: that of the station's step which picked
    the new leader; ``failure_step`` unless the station is slower), ``station_period`` (P), ``failsafe`` (n, N)
    bool (True while a vehicle's link failsafe holds it), ``ground_reference`` (n, N, 4: the ground station's integrated
    ``p_ref, psi_ref`` of each follower as sent at row k, after the leash; NaN for the leader and failed
    vehicles), ``gate_rejections`` and ``gate_reinits`` (ints: the measurement gate's steps with a rejection
    and its re-initialisations, section 3 step 0, summed over the vehicles).
    """
    # The blocks import this module (relative motion, pair controller, link): imported here, not above.
    from .ground_station import GroundStation
    from .metrics import collision_count, ground_violation_at, min_separation
    from .receiver import Receiver
    from .vehicle import Vehicle

    fp = formation_params(scenario)
    tp = fp["tracking"]
    pp = fp["pair"]
    if predictor is not None:
        pp["predictor"] = predictor_kind(predictor)
    eso = tp["eso"]
    if eso:
        check_observer_stability(tp)
    check_formation_stability(pp)  # at the station's period P (pp["h"])
    check_station_td(pp)

    h = fp["h"]
    n_steps = int(round(fp["duration"] / h))
    n_veh = fp["state0"].shape[0]
    t_fail = fp["leader_failure_at"] if leader_failure_at is None else float(leader_failure_at)

    links = [
        Link(int(fp["delay_steps"][i]), _initial_packet(fp["state0"][i]), tau=float(fp["delay"][i]), h=h,
             jitter_max=fp["jitter_max"], loss=LossModel(fp["loss_probability"], fp["loss_burst_length"]),
             rng=link_rng(fp["seed"], i + 1))
        for i in range(n_veh)
    ]
    vehicles = [
        Vehicle(i, tp, fp["state0"][i], eso=eso, receiver=Receiver(links[i], h, fp["failsafe_timeout"]))
        for i in range(n_veh)
    ]
    station = GroundStation(fp, t_fail, normal=station_noise)

    rows = n_steps + 1
    t_rec = np.empty(rows)
    state_rec = np.empty((rows, n_veh, 12))
    measured_rec = np.empty((rows, n_veh, 12))
    ref_rec = np.empty((rows, n_veh, 12))
    control_rec = np.empty((rows, n_veh, 4))
    rotor_rec = np.empty((rows, n_veh, 4))
    lam_rec = np.full((rows, n_veh, 4), np.nan)
    lam_ref_rec = np.full((rows, n_veh, 4), np.nan)
    u_rec = np.full((rows, n_veh, 4), np.nan)
    leader_rec = np.empty(rows, dtype=int)
    failsafe_rec = np.zeros((rows, n_veh), dtype=bool)
    ground_rec = np.full((rows, n_veh, 4), np.nan)  # the station's p_ref, psi_ref after step k (followers)
    diverged_at = None
    n_rows = rows

    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        for k in range(rows):
            t_k = k * h
            state = np.array([v.state for v in vehicles])
            # Not finite or tilted beyond 80 deg; the tracking error once the references are known (section 4).
            diverged = any(is_diverged(state[i]) for i in range(n_veh))
            # 1. Each vehicle's sensors measure its true state.
            measured = np.array([v.measure() for v in vehicles])
            try:
                # 2. A leader failure due at this step: the leader holds what it measures from failed_at on.
                failed_now = station.leader_stops(k)
                if failed_now is not None:
                    failed_vehicle = vehicles[failed_now]
                    assert failed_vehicle.receiver is not None  # every vehicle of a formation has its receiver
                    failed_vehicle.receiver.stop_following(measured[failed_now])
                # 3. The ground station's steps at this vehicle step (none, one, or m sub-steps at t_k + i P, on
                #    the reports of step k): the handover at its first step at or after failed_at, its own noise,
                #    the pair controllers; the packets of its first (sub-)step are sent.
                for i, t_s in station.substeps(k):
                    if i == 0:
                        station.handle_failure(k, t_k, measured)
                    sent = station.step(k, t_s, station.measure(measured))
                    if i != 0:
                        continue
                    for v, packet in sent["packets"].items():
                        if not link_down(fp["link_outages"], v, t_k):
                            links[v].send(k, packet)
                    for j in sent["u"]:
                        u_rec[k, j] = sent["u"][j]
                        ground_rec[k, j] = sent["ground_reference"][j]
                # the links deliver, the receivers
                # 4. Every vehicle's tracking controller on its measurement, feed-forward mode.
                for i, veh in enumerate(vehicles):
                    ff = veh.setpoint(k, t_k)
                    assert veh.receiver is not None
                    failsafe_rec[k, i] = veh.receiver.failsafe
                    # the tracking error against the reference this vehicle tracks at this step
                    diverged = diverged or is_diverged(state[i], ff[0:3])
                    out = veh.control(feedforward=ff)
                    ref_rec[k, i] = [ff[0], ff[1], ff[2], ff[3], ff[4], ff[5],
                                     out["phi_d"], out["theta_d"], ff[9], 0.0, 0.0, ff[10]]
                    control_rec[k, i] = out["wrench"]
                    rotor_rec[k, i] = out["rotor_speed"]
            except (ValueError, OverflowError):  # math domain errors on a non-finite state
                if not diverged:
                    raise
                ref_rec[k] = np.nan
                control_rec[k] = np.nan
                rotor_rec[k] = np.nan

            # Record (true lambda w.r.t. the current leader).
            iv = schedule_index(fp["t0s"], t_k)
            t_rec[k] = t_k
            state_rec[k] = state
            measured_rec[k] = measured
            leader_rec[k] = station.leader
            for j in station.followers():
                lam_rec[k, j] = relative_state(state[station.leader], state[j])
                lam_ref_rec[k, j] = station.offsets[iv, j]
            if diverged:
                diverged_at = t_k
                n_rows = k + 1
                break
            # 5. The period's wind, then each true plant to t_{k+1}.
            if k < n_steps:
                for veh in vehicles:
                    veh.advance(t_k)

    # Section 4: only rows with k a multiple of sim.record_every, and the last one; the metrics on those.
    keep = recorded_rows(n_rows, tp["record_every"])
    t_out = t_rec[keep]
    state_out = state_rec[keep]
    separation = min_separation(state_out)
    return {
        "t": t_out,
        "state": state_out,
        "measured": measured_rec[keep],
        "reference": ref_rec[keep],
        "control": control_rec[keep],
        "rotor_speed": rotor_rec[keep],
        "lam": lam_rec[keep],
        "lam_ref": lam_ref_rec[keep],
        "leader": leader_rec[keep],
        "diverged_at": diverged_at,
        "separation": separation,
        "ground_violation_at": ground_violation_at(t_out, state_out),
        "collisions": collision_count(separation, fp["collision_distance"]),
        "u_formation": u_rec[keep],
        "delay_steps": fp["delay_steps"].copy(),
        "failure_step": station.failure_step,    # the vehicle step at which the leader failed (failed_at / h)
        "handover_step": station.handover_step,  # the vehicle step of the station's step that picked the new leader
        "station_period": fp["period"],
        "failsafe": failsafe_rec[keep],
        "ground_reference": ground_rec[keep],
        "gate_rejections": sum(v.gate_rejections for v in vehicles),
        "gate_reinits": sum(v.gate_reinits for v in vehicles),
        "true_params": [v.true_params for v in vehicles],
    }
