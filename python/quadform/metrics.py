"""Metrics of a run, with the definitions of the design notes (so that figures and numbers are comparable).

Both are computed by the compiled engine, where the record is, so that a batch computes them on its worker
threads: Simulation 1 in cpp/include/quadform/sim/tracking_metrics.hpp (per axis x, y, z [m] and psi [deg],
settling time into the 2 % band of the step, last exit; peak-to-peak and ``max |error|`` over t >= 15 s; RMS over
t >= 10 s; max tilt, thrust range, rotor-limit hits), Simulation 2 in formation_metrics.hpp (per pair, per
interval, per channel: overshoot, time to within 0.1 m / 1 deg and 0.02 m / 0.2 deg, RMS over the last 5 s;
quadform.reference.metrics is its NumPy cross-check). This module summarises them.

The dicts' schemas are the TypedDicts below (:class:`TrackingMetrics`, :class:`FormationMetrics` and their
parts): the keys the engine writes (``bindings/sim.cpp``, ``bindings/formation.cpp``) plus those that
:mod:`quadform.api` adds. A value that does not exist (a window with no row, a band never reached, an event
that did not happen) is ``None``. ``tests/test_metrics_types.py`` checks the keys and types of real runs.
"""

from __future__ import annotations

from typing import Literal, TypedDict


class TrackingAxisMetrics(TypedDict):
    """One channel of a Simulation-1 run (error = state - setpoint; x, y, z in [m], psi in [deg]).

    Attributes
    ----------
    settling_time_2pct : float or None
        [s] time after which the error stays within 2 % of the step (last exit); None: never settled, or no
        step on this channel.
    p2p_ss : float or None
        Peak-to-peak error over t >= 15 s; None: the run is shorter than 15 s.
    max_abs_ss : float or None
        Largest absolute error over t >= 15 s; None: the run is shorter than 15 s.
    rms : float or None
        RMS error over t >= 10 s; None: no row in the window.
    """

    settling_time_2pct: float | None
    p2p_ss: float | None
    max_abs_ss: float | None
    rms: float | None


class TrackingAxes(TypedDict):
    """The four tracked channels of a Simulation-1 run.

    Attributes
    ----------
    x, y, z : TrackingAxisMetrics
        The position channels [m].
    psi : TrackingAxisMetrics
        The yaw channel [deg].
    """

    x: TrackingAxisMetrics
    y: TrackingAxisMetrics
    z: TrackingAxisMetrics
    psi: TrackingAxisMetrics


class TrackingMetrics(TypedDict):
    """``TrackingResult.metrics``: the metrics of one Simulation-1 run.

    Attributes
    ----------
    preset : str
        The preset's name or the scenario file it ran (added in Python).
    eso : bool
        ``control.eso`` as run: with the ESOs (case 1) or without (case 2) (added in Python).
    diverged : bool
        The run was stopped early: a state not finite, a tilt beyond 80 deg or a tracking error beyond
        1000 m (docs/algorithm.md section 4).
    diverged_at : float or None
        [s] when it diverged; None: it did not.
    axes : TrackingAxes
        Per channel x, y, z [m], psi [deg]: :class:`TrackingAxisMetrics`.
    max_tilt_deg : float or None
        [deg] the largest tilt of the vehicle over the run.
    thrust_min, thrust_max : float or None
        [N] the smallest and largest commanded thrust.
    thrust_mean_ss : float or None
        [N] the mean commanded thrust over t >= 15 s (None: a shorter run).
    rotor_limit_hits : int
        Recorded rows with a rotor at a speed limit.
    ground_violation_at : float or None
        [s] the first time the vehicle's true z is below the ground after take-off (reported, not modelled;
        docs/algorithm.md section 6); None: never.
    """

    preset: str
    eso: bool
    diverged: bool
    diverged_at: float | None
    axes: TrackingAxes
    max_tilt_deg: float | None
    thrust_min: float | None
    thrust_max: float | None
    thrust_mean_ss: float | None
    rotor_limit_hits: int
    ground_violation_at: float | None


class FormationAxisMetrics(TypedDict):
    """One channel of one pair in one formation interval (error = lambda - lambda_ref; x, y, z in [m], psi in
    [deg]), over the interval's rows where the follower has a lambda.

    Attributes
    ----------
    overshoot : float
        How far the error goes past zero on the side opposite to where it starts; for a channel that starts
        within its fine band, its largest excursion ``|e|``. NaN if the error was not finite.
    t_within_coarse : float or None
        [s] from the interval's start, after which ``|e|`` stays within 0.1 m (1 deg), last exit; None: it
        ends outside the band.
    t_within_fine : float or None
        [s] the same within 0.02 m (0.2 deg).
    rms_last5 : float or None
        RMS of the error over the interval's last 5 s; None: no row in the window.
    """

    overshoot: float
    t_within_coarse: float | None
    t_within_fine: float | None
    rms_last5: float | None


class FormationAxes(TypedDict):
    """The four channels of a pair's formation error.

    Attributes
    ----------
    x, y, z : FormationAxisMetrics
        The position channels [m].
    psi : FormationAxisMetrics
        The yaw channel [deg].
    """

    x: FormationAxisMetrics
    y: FormationAxisMetrics
    z: FormationAxisMetrics
    psi: FormationAxisMetrics


class IntervalMetrics(TypedDict):
    """One interval of the formation schedule (a leader failure starts a new one) for one pair.

    Attributes
    ----------
    t0, t1 : float
        [s] the interval ``[t0, t1)`` (``t1`` included in the last one).
    axes : FormationAxes
        Per channel: :class:`FormationAxisMetrics`.
    """

    t0: float
    t1: float
    axes: FormationAxes


class PairMetrics(TypedDict):
    """One (leader, follower) pair of a Simulation-2 run.

    Attributes
    ----------
    leader, follower : int
        Vehicle numbers from 1, as in the paper.
    tau : float
        [s] the follower's link delay.
    intervals : list of IntervalMetrics
        One per interval of the schedule the pair flew.
    """

    leader: int
    follower: int
    tau: float
    intervals: list[IntervalMetrics]


class FormationMetrics(TypedDict):
    """``FormationResult.metrics``: the metrics of one Simulation-2 run.

    Attributes
    ----------
    preset : str
        The preset's name or the scenario file it ran (added in Python).
    predictor : str
        ``formation.predictor`` as run: ``"paper"`` (eq 10-12), ``"none"`` or ``"smith"`` (added in Python).
    diverged : bool
        The run was stopped early: a state not finite, a tilt beyond 80 deg or a tracking error beyond
        1000 m (docs/algorithm.md section 4).
    diverged_at : float or None
        [s] when it diverged; None: it did not.
    min_separation : float or None
        [m] the smallest distance between two vehicles over the run; None: no finite row.
    collisions : int
        Recorded rows with two vehicles closer than ``sim.collision_distance`` (true positions).
    ground_violation_at : float or None
        [s] the first time a vehicle's true z is below the ground after take-off; None: never.
    pairs : list of PairMetrics
        The pairs of the first leader first, then those formed after a failure; each group by (leader,
        follower).
    failed_leader : int or None
        Vehicle number (from 1) of the leader that failed; None: no failure (added in Python).
    failed_at : float or None
        [s] when the leader failed; None: no failure.
    leader_after_failure : int or None
        Vehicle number (from 1) of the new leader; None: no failure.
    formation_internal_multiplier : list of float
        Per channel x, y, z, psi: ``1 - h beta_1 - h k delta^(alpha-1)`` at the ground station's period, the
        ESO closed with law (9); ``|.| >= 1`` grows without bound (README, "What the paper gets wrong").
    """

    preset: str
    predictor: str
    diverged: bool
    diverged_at: float | None
    min_separation: float | None
    collisions: int
    ground_violation_at: float | None
    pairs: list[PairMetrics]
    failed_leader: int | None
    failed_at: float | None
    leader_after_failure: int | None
    formation_internal_multiplier: list[float]


class WorstCase(TypedDict):
    """What :func:`worst_case` returns: the worst of each formation metric (see :class:`FormationAxisMetrics`).

    Attributes
    ----------
    t_within_coarse, t_within_fine : float or None
        [s] the longest time to the band; None if some channel never reaches it.
    rms_last5 : float or None
        The largest last-5-s RMS; None if some window has no row.
    overshoot : float or None
        The largest overshoot.
    """

    t_within_coarse: float | None
    t_within_fine: float | None
    rms_last5: float | None
    overshoot: float | None


def worst_case(metrics: FormationMetrics, axes: tuple[str, ...] = ("x", "y", "z"), since: float = 0.0) -> WorstCase:
    """The worst value of each formation metric over the pairs, intervals and axes.

    Parameters
    ----------
    metrics : FormationMetrics
        ``FormationResult.metrics``.
    axes : tuple of str
        The channels to take, of ``"x"``, ``"y"``, ``"z"``, ``"psi"`` (default x, y, z).
    since : float
        [s] only the intervals that start at or after this time (1e-9 s tolerance).

    Returns
    -------
    WorstCase
        The largest value of each metric over every pair, every interval starting at or after `since` and
        every axis of `axes`; a time that is never reached (``None``) makes the worst time ``None``.

    Examples
    --------
    >>> w = worst_case(run_formation("tuned").metrics)  # doctest: +SKIP
    >>> w["t_within_coarse"], w["rms_last5"]  # doctest: +SKIP
    """
    worst = WorstCase(t_within_coarse=0.0, t_within_fine=0.0, rms_last5=0.0, overshoot=0.0)
    for pair in metrics["pairs"]:
        for interval in pair["intervals"]:
            if interval["t0"] < since - 1e-9:
                continue
            for axis in axes:
                a = _channel(interval["axes"], axis)
                for key in _WORST_KEYS:
                    current = worst[key]
                    if current is None:
                        continue
                    value = a[key]
                    worst[key] = None if value is None else max(current, value)
    return worst


_WORST_KEYS: tuple[Literal["t_within_coarse", "t_within_fine", "rms_last5", "overshoot"], ...] = (
    "t_within_coarse", "t_within_fine", "rms_last5", "overshoot")


def _channel(axes: FormationAxes, name: str) -> FormationAxisMetrics:
    """``axes[name]`` for a channel name that is only known at run time (KeyError for another name)."""
    if name == "x":
        return axes["x"]
    if name == "y":
        return axes["y"]
    if name == "z":
        return axes["z"]
    if name == "psi":
        return axes["psi"]
    raise KeyError(name)
