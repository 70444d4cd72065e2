"""Metrics of a run, with the definitions of the design notes (so that figures and numbers are comparable).

Both are computed by the compiled engine, where the record is, so that a batch computes them on its worker
threads: Simulation 1 in cpp/include/quadform/sim/tracking_metrics.hpp (per axis x, y, z [m] and psi [deg],
settling time into the 2 % band of the step, last exit; peak-to-peak and max |error| over t >= 15 s; RMS over
t >= 10 s; max tilt, thrust range, rotor-limit hits), Simulation 2 in formation_metrics.hpp (per pair, per
interval, per channel: overshoot, time to within 0.1 m / 1 deg and 0.02 m / 0.2 deg, RMS over the last 5 s;
quadform.reference.metrics is its NumPy cross-check). This module summarises them.
"""

from __future__ import annotations


def worst_case(metrics: dict, axes: tuple[str, ...] = ("x", "y", "z"), since: float = 0.0) -> dict:
    """The worst value of each formation metric over every pair, every interval starting at or after `since`
    and every axis of `axes`; a time that is never reached makes the worst time ``None``."""
    worst: dict = {"t_within_coarse": 0.0, "t_within_fine": 0.0, "rms_last5": 0.0, "overshoot": 0.0}
    for pair in metrics["pairs"]:
        for interval in pair["intervals"]:
            if interval["t0"] < since - 1e-9:
                continue
            for axis in axes:
                a = interval["axes"][axis]
                for key in worst:
                    if worst[key] is None:
                        continue
                    worst[key] = None if a[key] is None else max(worst[key], a[key])
    return worst
