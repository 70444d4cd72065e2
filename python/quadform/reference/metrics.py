"""Formation (Simulation 2) metrics from a run's arrays, with the definitions of the design notes.

The compiled engine computes the same (cpp/include/quadform/sim/formation_metrics.hpp, on the worker threads of
a batch); this NumPy version, from the arrays alone, is the cross-check (tests/test_crosscheck.py).
Per pair, per interval of the schedule, per channel: error = lambda - lambda_ref (m; deg for psi).

Both simulations also report (docs/algorithm.md section 6, "Ground and collisions"; reported, not modelled):
:func:`ground_violation_at` (the first ``t_k`` at which some vehicle's true z is below 0 after it has been
above 0.05 m) and, for formations, :func:`collision_count` (rows whose smallest distance between two vehicles,
:func:`min_separation`, is below ``sim.collision_distance``, default 0.48 m).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._typing import Record

#: [m] a vehicle has taken off once its true z has been above this (section 6).
TAKEOFF_HEIGHT = 0.05
#: [m] default ``sim.collision_distance``: two arm lengths of Table 1's vehicle.
COLLISION_DISTANCE = 0.48


def ground_violation_at(t: np.ndarray, state: np.ndarray) -> float | None:
    """The first ``t_k`` at which some vehicle's true ``z`` is below 0 after it has been above 0.05 m, or
    below -0.05 m at all (it sank through the ground without ever lifting off).

    ``state`` is (n, 12) (one vehicle) or (n, N, 12).  "After": at an earlier row (strictly above 0.05 m,
    then strictly below 0).  ``None`` if it never happens."""
    z = np.asarray(state, dtype=float)[..., 2]
    if z.ndim == 1:
        z = z[:, None]
    if z.shape[0] == 0:
        return None
    # taken off before row k: some row j < k with z > 0.05
    above = np.maximum.accumulate(z > TAKEOFF_HEIGHT, axis=0)
    before = np.zeros_like(above)
    before[1:] = above[:-1]
    hits = np.flatnonzero(np.any((before & (z < 0.0)) | (z < -TAKEOFF_HEIGHT), axis=1))
    return float(np.asarray(t)[hits[0]]) if hits.size else None


def min_separation(state: np.ndarray) -> np.ndarray:
    """(n,) the smallest distance between two vehicles at each row (true positions of (n, N, 12))."""
    pos = np.asarray(state, dtype=float)[:, :, 0:3]
    n_veh = pos.shape[1]
    out = np.full(pos.shape[0], np.inf)
    for i in range(n_veh):
        for j in range(i + 1, n_veh):
            d = pos[:, i] - pos[:, j]
            out = np.fmin(out, np.sqrt(np.sum(d * d, axis=1)))
    return out


def collision_count(separation: np.ndarray, collision_distance: float = COLLISION_DISTANCE) -> int:
    """The number of rows whose smallest distance between two vehicles is below ``collision_distance``."""
    return int(np.count_nonzero(np.asarray(separation, dtype=float) < float(collision_distance)))


def settling_time(t: np.ndarray, error: np.ndarray, band: float) -> float | None:
    """Time after which |error| stays within `band` (last exit); ``None`` if it ends outside or band <= 0."""
    if band <= 0.0 or t.size == 0:
        return None
    outside = np.flatnonzero(np.abs(error) > band)
    if outside.size == 0:
        return float(t[0])
    last = outside[-1]
    return float(t[last + 1]) if last + 1 < t.size else None


# Formation (Simulation 2), per pair, per axis, per interval of the schedule: error = lambda - lambda_ref.
COARSE = {"x": 0.1, "y": 0.1, "z": 0.1, "psi": 1.0}    #: [m, deg] "within 0.1 m (1 deg for psi)"
FINE = {"x": 0.02, "y": 0.02, "z": 0.02, "psi": 0.2}   #: [m, deg] "within 0.02 m (0.2 deg)"
LAST = 5.0                                              #: [s] RMS window at the end of each interval
CHANNELS = ("x", "y", "z", "psi")


def overshoot(error: np.ndarray, fine: float) -> float:
    """How far the error goes past zero, on the side opposite to where it starts; for a channel that starts
    within the fine band (nothing to converge, e.g. z when only x and y switch), its largest excursion |e|."""
    if error.size == 0:
        return 0.0
    e0 = error[0]
    if abs(e0) <= fine:
        return float(np.abs(error).max())
    return float(max(0.0, np.max(-np.sign(e0) * error)))


def interval_axes(t: np.ndarray, error: np.ndarray, t0: float, t1: float) -> dict[str, dict[str, float | None]]:
    """The metrics of one interval of one pair; `t` ascending, `error` is (rows, 4) in m and deg."""
    out = {}
    rel = t - t0
    last = int(np.searchsorted(t, t1 - LAST, side="left"))  # rows t >= t1 - LAST
    for c, name in enumerate(CHANNELS):
        e = np.ascontiguousarray(error[:, c])
        tail = e[last:]
        out[name] = {
            "overshoot": overshoot(e, FINE[name]),
            "t_within_coarse": settling_time(rel, e, COARSE[name]),
            "t_within_fine": settling_time(rel, e, FINE[name]),
            "rms_last5": math.sqrt(float(np.dot(tail, tail)) / tail.size) if tail.size else None,
        }
    return out


def formation_metrics(
    t: np.ndarray,
    separation: np.ndarray,
    lam: np.ndarray,
    lam_ref: np.ndarray,
    leader: np.ndarray,
    interval_starts: list[float],
    delays: list[float],
    duration: float,
    diverged_at: float | None,
    failed_at: float | None = None,
    state: np.ndarray | None = None,
    collision_distance: float | None = None,
) -> Record:
    """The metrics dict of a formation run; vehicles are numbered from 1 as in the paper.

    With ``state`` (n, N, 12, true) the dict also has ``ground_violation_at``; with ``collision_distance``
    (section 6, default of the scenario 0.48 m) it has ``collisions``, counted on ``separation``."""
    bounds = sorted({*interval_starts, *([failed_at] if failed_at is not None else [])})
    end = float(t[-1]) if diverged_at is not None and t.size else duration
    bounds = [b for b in bounds if b < end] + [end]
    scale = np.array([1.0, 1.0, 1.0, math.degrees(1.0)])
    error = (lam - lam_ref) * scale
    pairs: dict[tuple[int, int], dict[str, Any]] = {}
    finite = np.isfinite(lam[:, :, 0])  # (rows, vehicles): a follower's rows (NaN for the leader)
    rows: NDArray[Any] | slice  # a follower's rows of an interval: indices, or a slice when it has them all
    for j in range(len(bounds) - 1):
        t0, t1 = bounds[j], bounds[j + 1]
        # rows t0 <= t < t1 (t <= t1 in the last interval); t is ascending
        start = int(np.searchsorted(t, t0, side="left"))
        stop = int(np.searchsorted(t, t1, side="right" if j == len(bounds) - 2 else "left"))
        for i in range(lam.shape[1]):
            rows = start + np.flatnonzero(finite[start:stop, i])
            if rows.size == 0:
                continue
            if rows.size == stop - start:  # every row of the interval: a view, not a copy
                rows = slice(start, stop)
            lead = int(leader[rows][0])
            key = (lead + 1, i + 1)
            pair = pairs.setdefault(key, {"leader": lead + 1, "follower": i + 1, "tau": delays[i], "intervals": []})
            pair["intervals"].append({"t0": t0, "t1": t1, "axes": interval_axes(t[rows], error[rows, i], t0, t1)})
    out = {
        "diverged": diverged_at is not None,
        "diverged_at": diverged_at,
        "min_separation": float(np.nanmin(separation)) if np.isfinite(separation).any() else None,
        "pairs": [pairs[k] for k in sorted(pairs, key=lambda k: (k[0] != int(leader[0]) + 1, k))],
    }
    if state is not None:
        out["ground_violation_at"] = ground_violation_at(t, state)
    if collision_distance is not None:
        out["collisions"] = collision_count(separation, collision_distance)
    return out
