"""The ground station of Simulation 2 (paper Section III; docs/algorithm.md sections 5 and 6).

Per station period ``P`` (:meth:`GroundStation.step`; ``formation.period``, by default the control period ``h``,
section 5 "The ground station's own period"), from the vehicles' measurements (their onboard sensors', plus the
station's own ``[noise]``):

* for each follower of the current leader, in vehicle order: ``lambda`` (eq 2) from the measurements,
  ``lambda_ref`` from the schedule interval containing ``t_k``, with ``formation.leader_feedforward`` the known
  part of f, ``g = f(lambda_ref, leader)`` (:func:`~.formation.leader_feedforward_term`, the leader's velocity
  and yaw rate measured or its packet's, :func:`~.formation.leader_feedforward_state`), the pair controller
  (eq 8-12, :func:`~.formation.pair_step`; ``u'`` of the kind ``formation.acceleration_feedforward`` says), the
  conversion to earth-frame references (eq 13, :func:`~.formation.to_earth_frame`; with the leader feed-forward
  ``a_ref`` gains the turning frame's term, :func:`~.formation.turning_frame_acceleration`), the leash
  (``formation.reference_leash``), the packet with the integrated reference ``p_ref(j)``, then the integration
  ``p_ref(j+1) = p_ref(j) + P v_ref(j)`` (and yaw; j counts station steps);
  with ``formation.predictor = "smith"`` the pair's store of its last commands (filled with the reset's command
  after a leader change) and, with ``leader_feedforward = "reference"`` and ``tau_i - tau_L > 0``, the leader
  when the command acts: the law's ``g_then`` from the leader's trajectory velocity and yaw rate at
  ``t_k + tau_i - tau_L`` with the yaw ``psi_L + tau_i r_L``, and eq 13 at that yaw too (``r_L`` that of g);
* the leader's packet: the mission trajectory at ``t_k`` (:func:`~.formation.leader_reference`, with its yaw
  constant or along the path, ``leader.yaw``), shifted
  after a leader change so that it does not jump, its position held within the leash of the leader's measured
  position (velocity and acceleration the trajectory's), its yaw turning at most ``r_max P`` from the leader's
  packet yaw of the last station step (``formation.leader_yaw_rate_max_deg``; then at the yaw rate
  ``sign(d) r_max``, yaw acceleration 0).

:meth:`GroundStation.handle_failure` is the leader failure of section 5: the old leader is dropped, the new
one is the surviving follower with the smallest offset (:func:`~.formation.select_new_leader`), the offsets
are re-centred on it (:func:`~.formation.remap_offsets`), the trajectory is shifted and each new pair's
controller starts from the measurements of that step.  The failed leader itself holds from the vehicle step
``failed_at`` (the first at or after ``leader_failure_at``, :meth:`GroundStation.leader_stops`); the station hands
over at its first step at or after it (the same step unless the station is slower than the vehicles).

:meth:`GroundStation.substeps` says when the station steps: with ``P = h`` at every vehicle step; a slower one
(``P = m h``) at the vehicle steps ``k = 0, m, 2m, ...`` only; a faster one (``h = m P``) m times per vehicle step,
at ``t_k + i P`` on the reports of step k, of which only sub-step 0's packets are sent.

The station's ``[noise]`` generator is ``numpy.random.default_rng(sim.seed)``, one ``standard_normal((N, 4))``
per station step (x, y, z, psi per vehicle; a faster station's sub-steps each draw their own, in order), drawn
after the failure is handled (section 6, "One step", 2-3).  The compiled engine uses another generator for it:
runs with ground noise agree only statistically (``normal`` replaces the generator: any object with a
``standard_normal(shape)`` method).
"""

from __future__ import annotations

import math
from typing import Protocol, TypedDict

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._typing import FloatArray, Memory, Params
from .adrc import wrap_angle
from .formation import (
    leader_feedforward_state,
    leader_feedforward_term,
    leader_reference,
    pair_reset,
    pair_step,
    relative_state,
    remap_offsets,
    schedule_index,
    select_new_leader,
    to_earth_frame,
    to_leader_frame,
    turning_frame_acceleration,
)

__all__ = ["GroundStation", "StandardNormal", "StationStep"]

#: Tolerance on times (the failure step), against rounding of ``k h``.
_T_EPS = 1e-9


class StandardNormal(Protocol):
    """What draws the station's ``[noise]``: a ``numpy.random.Generator``, or any object with its
    ``standard_normal(shape)`` method."""

    def standard_normal(self, size: tuple[int, int]) -> NDArray[np.float64]: ...


class StationStep(TypedDict):
    """What one station period gives (:meth:`GroundStation.step`)."""

    packets: dict[int, FloatArray]
    u: dict[int, FloatArray]
    ground_reference: dict[int, FloatArray]
    interval: int


class GroundStation:
    """The ground station of a formation run; ``fp`` from :func:`~.formation.formation_params`.

    ``leader_failure_at`` [s] (inf: never) is the failure time actually flown (the scenario's, or the
    simulation's override).  State: the integrated follower references ``p_ref``, ``psi_ref`` (from the
    vehicles' initial positions and yaws), each follower's last commanded ``(v_ref, r_ref)``, the pair
    controllers' memories, the current ``leader``, the ``failed`` vehicles, the re-centred ``offsets`` and
    the trajectory ``shift``.
    """

    def __init__(self, fp: Params, leader_failure_at: float = math.inf, normal: StandardNormal | None = None) -> None:
        self.fp = fp
        self.pp = fp["pair"]
        h: float = fp["h"]
        self.h = h  # the vehicles' control period
        # The station's own period P (section 5, formation.period): P = every h (slower) or h / substeps (faster).
        self.period = float(fp.get("period", h))
        self.every = int(fp.get("station_every", 1))
        self.n_sub = int(fp.get("station_substeps", 1))
        state0 = fp["state0"]
        self.n = state0.shape[0]
        self.offsets = fp["offsets"].copy()
        self.p_ref = state0[:, 0:3].copy()
        self.psi_ref = state0[:, 8].copy()
        # The yaw of each vehicle's packet of the last station step (the leader's yaw-rate limit turns the leader's
        # packet from it); at the start the initial yaws.
        self.psi_sent = state0[:, 8].copy()
        self.yaw_rate_max = float(fp.get("leader_yaw_rate_max", math.inf))  # rad/s; inf: off
        self.v_cmd_last = np.zeros((self.n, 4))  # last commanded (v_ref, r_ref), earth frame
        self.leader = 0
        # Each pair controller is reset on the scenario's initial states (s1 = lambda, s2 = 0, TD at 0;
        # section 5): like the vehicles' controllers, a reset sees the known initial state, no sensor
        # measurement is drawn for it (the first is drawn at row 0).
        self.pair_mem: list[Memory | None] = [None] * self.n
        # The Smith predictor's store of the last n_j commands (n_j = ceil(tau_j / P - 1e-9), the link's delay in
        # station samples) starts at zero.
        delay_steps: NDArray[np.int_] = fp["delay_steps"]  # the links' delays, at h
        self.n_store = [int(n) for n in fp.get("station_delay_steps", delay_steps)]
        for j in range(1, self.n):
            self.pair_mem[j] = pair_reset(relative_state(state0[self.leader], state0[j]), n_store=self.n_store[j])
        self.failed: list[int] = []
        self.shift = np.zeros(4)  # mission-trajectory shift (p, psi) after a leader change
        t_fail = float(leader_failure_at)
        # failed_at: the first vehicle step at or after leader_failure_at (the leader holds from there on)
        self.k_fail = max(int(math.ceil(t_fail / self.h - _T_EPS)), 0) if math.isfinite(t_fail) else None
        self.failure_step: int | None = None   # the vehicle step at which the leader failed (held), once it has
        self.handover_step: int | None = None  # the vehicle step of the station's step that picked the new leader
        self.failed_leader: int | None = None
        self.noisy = fp["position_std"] != 0.0 or fp["yaw_std"] != 0.0
        self.rng: StandardNormal | None
        if not self.noisy:
            self.rng = None
        elif normal is not None:
            self.rng = normal
        else:
            self.rng = np.random.default_rng(fp["seed"])

    def followers(self) -> list[int]:
        """The current leader's followers (surviving vehicles other than the leader), in vehicle order."""
        return [j for j in range(self.n) if j != self.leader and j not in self.failed]

    def substeps(self, k: int) -> list[tuple[int, float]]:
        """The station's steps at vehicle step ``k`` (``t_k = k h``), ``[(i, t)]``: ``[(0, t_k)]`` with ``P = h``;
        a slower station (``P = m h``) ``[(0, t_k)]`` when ``k`` is a multiple of m, else none; a faster one
        (``h = m P``) ``[(i, t_k + i P) for i in 0..m-1]`` (only sub-step 0's packets are sent)."""
        t_k = k * self.h
        if self.every > 1:
            return [(0, t_k)] if k % self.every == 0 else []
        if self.n_sub > 1:
            return [(i, t_k + i * self.period) for i in range(self.n_sub)]
        return [(0, t_k)]

    def leader_stops(self, k: int) -> int | None:
        """The vehicle side of the failure: at ``failed_at`` (vehicle step ``k_fail``) returns the leader that
        stops following the station (it then holds what it measures,
        :meth:`~.receiver.Receiver.stop_following`), else None.  The station hands over at its own next step
        (:meth:`handle_failure`)."""
        if self.k_fail is None or k != self.k_fail or self.failure_step is not None:
            return None
        self.failure_step = k
        self.failed_leader = self.leader
        return self.leader

    def handle_failure(self, k: int, t_k: float, measured: FloatArray) -> int | None:
        """The station's side of the leader failure, at one of its steps (vehicle step ``k``, ``t_k``): the
        first at or after ``failed_at`` hands over to a new leader; returns the failed vehicle then, else None.
        ``measured`` (N, 12) are the vehicles' reports of this step (before the station's noise).  (Called at
        every vehicle step, as with ``P = h``, it also marks the leader failed, :meth:`leader_stops`.)"""
        if self.k_fail is None or k < self.k_fail or self.handover_step is not None:
            return None
        if self.failure_step is None:
            self.leader_stops(k)
        self.handover_step = k
        old = self.leader
        self.failed.append(old)
        iv = schedule_index(self.fp["t0s"], t_k)
        candidates = [j for j in range(self.n) if j != old and j not in self.failed]
        self.leader = select_new_leader(self.offsets[iv], candidates)
        self.offsets = remap_offsets(self.offsets, self.leader, self.failed)
        traj = leader_reference(self.fp["leader"], t_k)
        self.shift = np.array([*(self.p_ref[self.leader] - traj[0:3]), self.psi_ref[self.leader] - traj[9]])
        # (the yaw-rate limit turns the new leader's packet from psi_sent[new leader], its last packet yaw as a
        # follower, psi_ref(j-1): not from its integrated psi_ref(j) the shift is taken from)
        for j in range(self.n):
            if j == self.leader or j in self.failed:
                self.pair_mem[j] = None
                continue
            lam_m = relative_state(measured[self.leader], measured[j])
            # TD x1 = the follower's last commanded velocity in the new leader's frame; the Smith store filled
            # with that command (section 5: "all equal to the reset's command at a reset").
            self.pair_mem[j] = pair_reset(lam_m, to_leader_frame(self.v_cmd_last[j], measured[self.leader, 8]),
                                          n_store=self.n_store[j])
        return old

    def measure(self, measured: ArrayLike) -> FloatArray:
        """The station's measurement: the vehicles' measurements plus its own ``[noise]`` (x, y, z, psi)."""
        meas = np.array(measured, dtype=float, copy=True)
        if self.noisy:
            assert self.rng is not None  # a noisy station has its generator
            draw = self.rng.standard_normal((self.n, 4))
            meas[:, 0:3] += self.fp["position_std"] * draw[:, 0:3]
            meas[:, 8] += self.fp["yaw_std"] * draw[:, 3]
        return meas

    def step(self, k: int, t_k: float, meas: FloatArray) -> StationStep:
        """One station period from the station's measurement ``meas`` (N, 12) at the station's time ``t_k``
        (a faster station's sub-step: ``t_k + i P``): the packets to send and what to record.

        Returns ``packets`` ({vehicle: packet (13,)}: ``[t_k, p_ref, v_ref, a_ref, psi_ref, r_ref, r_ref']``),
        ``u`` ({follower: eq 12's u (4,)}), ``ground_reference`` ({follower: the sent ``p_ref, psi_ref``}).
        The integration is ``p_ref += P v_ref``, ``psi_ref += P r_ref``.
        """
        h, leash = self.period, self.fp["reference_leash"]
        iv = schedule_index(self.fp["t0s"], t_k)
        psi_l = float(meas[self.leader, 8])
        packets: dict[int, FloatArray] = {}
        u_sent: dict[int, FloatArray] = {}
        ground: dict[int, FloatArray] = {}
        # The leader's packet of this step: the mission trajectory at t_k, shifted after a leader change, and
        # held by the same leash within `leash` of the leader as measured at k (its velocity and acceleration
        # stay the trajectory's).  Computed first: leader_feedforward = "reference" takes its velocity and yaw
        # rate (sent after the followers' packets, as in section 5's step 2; it does not depend on them).
        traj = leader_reference(self.fp["leader"], t_k)
        traj[0:3] += self.shift[0:3]
        traj[9] += self.shift[3]
        lead = traj[0:3] - meas[self.leader, 0:3]
        dist = math.sqrt(float(lead @ lead))
        if dist > leash:
            traj[0:3] = meas[self.leader, 0:3] + lead * (leash / dist)
        # formation.leader_yaw_rate_max_deg: the packet's yaw turns at most r_max P from the leader's packet yaw of
        # the last station step (at the start its initial yaw; after a leader change the new leader's last packet
        # yaw, as a follower); limited, it turns at r_max with no yaw acceleration.
        if math.isfinite(self.yaw_rate_max):
            last = float(self.psi_sent[self.leader])
            turn = float(wrap_angle(traj[9] - last))
            most = self.yaw_rate_max * h
            if abs(turn) > most:
                sign = math.copysign(1.0, turn)
                traj[9] = last + sign * most
                traj[10] = sign * self.yaw_rate_max
                traj[11] = 0.0
        # formation.leader_feedforward: g = f(lambda_ref, leader), cancelled by the law and fed to the ESO as a
        # known input, and the turning frame's term added to a_ref (section 5); g = 0 (the paper's) for "none".
        known = leader_feedforward_state(self.pp["leader_feedforward"], meas[self.leader], traj)
        # predictor = "smith" with leader_feedforward = "reference", when tau_i - tau_L > 0 (tau_L the current
        # leader's own link delay): the leader when the command acts.  The law's known part g_then is f on its
        # mission trajectory's velocity and yaw rate at t_k + tau_i - tau_L and the yaw psi_L + tau_i r_L (r_L that
        # of g, the packet's), and eq 13 converts at that yaw; else g and psi_L (section 5).
        ahead = self.pp["predictor"] == "smith" and self.pp["leader_feedforward"] == "reference"
        tau_l = float(self.fp["delay"][self.leader])
        for j in self.followers():
            lam_m = relative_state(meas[self.leader], meas[j])
            lam_ref = self.offsets[iv, j]
            g = None if known is None else leader_feedforward_term(lam_ref, known)
            g_then = None
            tau_j = float(self.fp["delay"][j])
            lead_time = tau_j - tau_l
            psi_c = psi_l  # the yaw eq 13 converts at
            if ahead and lead_time > 0.0:
                psi_c = psi_l + tau_j * float(known[11])
                then = leader_feedforward_state("reference", meas[self.leader],
                                                leader_reference(self.fp["leader"], t_k + lead_time))
                then[8] = psi_c
                g_then = leader_feedforward_term(lam_ref, then)
            memory = self.pair_mem[j]
            assert memory is not None  # each follower of the current leader has its pair controller
            self.pair_mem[j], pout = pair_step(memory, lam_m, lam_ref, self.pp, tau_j, g=g, g_then=g_then)
            vel = to_earth_frame(pout["u"], psi_c)    # eq 13: (v_ref, r_ref)
            acc = to_earth_frame(pout["u_dot"], psi_c)  # and their derivatives (a_ref, r_ref')
            if known is not None:                       # with the frame turning at the r_L of g
                acc[0:3] += turning_frame_acceleration(vel, known[11])
            # The leash: the reference sent at step k stays within `leash` of the follower as measured at k.
            lead = self.p_ref[j] - meas[j, 0:3]
            dist = math.sqrt(float(lead @ lead))
            if dist > leash:
                self.p_ref[j] = meas[j, 0:3] + lead * (leash / dist)
            # the packet [t_k, p_ref, v_ref, a_ref, psi_ref, r_ref, r_ref']: eq 13's (u_2, v_2, w_2, r_2) and their
            # derivatives, on Python floats
            p_ref, psi_ref, (u_2, v_2, w_2, r_2), (a_x, a_y, a_z, r_2_dot) = \
                self.p_ref[j].tolist(), float(self.psi_ref[j]), vel.tolist(), acc.tolist()
            packets[j] = np.array([t_k, *p_ref, u_2, v_2, w_2, a_x, a_y, a_z, psi_ref, r_2, r_2_dot])
            self.psi_sent[j] = psi_ref
            ground[j] = np.array([*p_ref, psi_ref])
            self.p_ref[j] = self.p_ref[j] + h * vel[0:3]
            self.psi_ref[j] = self.psi_ref[j] + h * vel[3]
            self.v_cmd_last[j] = vel
            u_sent[j] = pout["u"]
        packets[self.leader] = np.concatenate([[t_k], traj])
        self.p_ref[self.leader], self.psi_ref[self.leader] = traj[0:3], traj[9]
        self.psi_sent[self.leader] = traj[9]
        self.v_cmd_last[self.leader] = traj[[3, 4, 5, 10]]
        return {"packets": packets, "u": u_sent, "ground_reference": ground, "interval": iv}
