"""The ground station's feed-forward against station noise and fast, turning leaders (``quadform study
feedforward``; docs/algorithm.md section 5, the pair controller's ``acceleration_feedforward`` and
``leader_feedforward``, and the leader's ``yaw``). Neither is in the paper.

* the *noise* table: the tuned Simulation 2 with the ground station's measurement error Delta(t)
  (``noise.position_std`` 0, 5 mm, 1 cm), with eq 12's predictor and each ``formation.acceleration_feedforward``,
  and with the tuned preset's Smith predictor;
* the *leaders* table: the tuned Simulation 2 with the paper's ramp, a leader circling at 2 m/s and one flying
  waypoints at 2 m/s, each with its yaw constant and along its path, for each ``formation.leader_feedforward``.

Each row gives the worst over both pairs, every interval and the axes x, y, z (time after a switch to stay
within 0.1 m, RMS over the last 5 s of each interval, overshoot), and the followers' true tilt: RMS over
t >= 5 s (the formation switches included) and over the last 5 s of each interval (where the formation holds,
so what is left is the noise's and the leader's). Printed as markdown; with ``--out``, ``feedforward.md`` and
``feedforward.json``. The main job (``quadform paper``) prints both tables too.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, TypedDict

import numpy as np

from ._format import markdown_table
from .api import FormationResult, run_formation
from .metrics import worst_case

PRESET = "tuned"
NOISE_STD = (0.0, 0.005, 0.01)  #: [m] noise.position_std of the noise table
#: (formation.predictor, formation.acceleration_feedforward) of the noise table
NOISE_CASES = (("paper", "derivative"), ("paper", "rate"), ("paper", "none"), ("smith", "rate"))
LEADER_FEEDFORWARD = ("none", "measured", "reference")  #: formation.leader_feedforward
TILT_FROM = 5.0  #: [s] the tilt RMS is taken from here on (after the first approach)
HOLD = 5.0  #: [s] the last seconds of each interval, where the formation holds

#: A leader circling at 2 m/s (radius 5 m, 0.4 rad/s), starting where the leader stands, 2 m up.
CIRCLE = {"leader.trajectory": "circle", "leader.radius": 5.0, "leader.angular_rate": 0.4,
          "leader.center": [-5.0, 0.0, 2.0]}
#: Waypoints at 2 m/s, 2 m up: one leg per formation interval (the corners at the switches, 15 s and 30 s).
WAYPOINTS = {"leader.trajectory": "waypoints",
             "leader.waypoints": [[0.0, 0.0, 0.0, 2.0], [15.0, 30.0, 0.0, 2.0], [30.0, 30.0, 30.0, 2.0],
                                  [50.0, -10.0, 30.0, 2.0]]}
#: [deg/s] formation.leader_yaw_rate_max_deg of the leaders table's limited row (the circle's own 23 deg/s is
#: well under it; the 80 deg between the leader's initial yaw and the path's heading take about 1.2 s)
LEADER_YAW_RATE_MAX = 90.0
#: (label, overrides) of the leaders table
LEADERS: list[tuple[str, dict[str, Any]]] = [
    ("ramp (the paper's, 0.54 m/s)", {}),
    ("circle 2 m/s, yaw constant", CIRCLE),
    ("circle 2 m/s, yaw along the path", {**CIRCLE, "leader.yaw": "along_path"}),
    (f"circle 2 m/s, yaw along the path, leader_yaw_rate_max_deg = {LEADER_YAW_RATE_MAX:g}",
     {**CIRCLE, "leader.yaw": "along_path", "formation.leader_yaw_rate_max_deg": LEADER_YAW_RATE_MAX}),
    ("waypoints 2 m/s, yaw constant", WAYPOINTS),
    ("waypoints 2 m/s, yaw along the path", {**WAYPOINTS, "leader.yaw": "along_path"}),
]


class Row(TypedDict):
    """One run of a table (:func:`row`): the worst over both pairs, every interval and the axes x, y, z, and the
    followers' tilt RMS [deg] over t >= 5 s and over the last 5 s of each interval."""

    label: str
    overrides: dict[str, Any]
    diverged: bool
    t_within_coarse: float | None
    rms_last5: float | None
    overshoot: float | None
    tilt_rms: float
    tilt_rms_hold: float


class Study(TypedDict):
    """Both tables (:func:`study`)."""

    noise: list[Row]
    leaders: list[Row]


def follower_tilt_rms(result: FormationResult, windows: list[tuple[float, float]]) -> float:
    """[deg] RMS of the followers' true tilt (the angle of the body z axis from the vertical,
    ``arccos(cos phi cos theta)``) over the samples with t in any window ``[t0, t1)``."""
    s, t = result.state, result.t
    if s is None or t is None:
        raise ValueError("follower_tilt_rms: the run's arrays were not kept (keep_arrays=False)")
    tilt = np.degrees(np.arccos(np.clip(np.cos(s[:, 1:, 6]) * np.cos(s[:, 1:, 7]), -1.0, 1.0)))
    inside = np.zeros(t.shape, dtype=bool)
    for t0, t1 in windows:
        inside |= (t >= t0 - 1e-9) & (t < t1 - 1e-9)
    return float(np.sqrt(np.mean(tilt[inside] ** 2)))


def row(label: str, overrides: dict[str, Any]) -> Row:
    """One run of the tuned Simulation 2 with `overrides` and what the tables show of it."""
    r = run_formation(PRESET, overrides=overrides)
    assert r.t is not None  # run_formation keeps the arrays by default
    w = worst_case(r.metrics)
    intervals = r.metrics["pairs"][0]["intervals"]
    end = float(r.t[-1]) + 1e-6
    holds = [(max(iv["t0"], iv["t1"] - HOLD), iv["t1"] if iv is not intervals[-1] else end) for iv in intervals]
    return {"label": label, "overrides": overrides, "diverged": r.diverged, "t_within_coarse": w["t_within_coarse"],
            "rms_last5": w["rms_last5"], "overshoot": w["overshoot"],
            "tilt_rms": follower_tilt_rms(r, [(TILT_FROM, end)]), "tilt_rms_hold": follower_tilt_rms(r, holds)}


def noise_rows() -> list[Row]:
    """Eq 12's predictor with each acceleration feed-forward, and the tuned preset's own (Smith, whose u = x1
    and u' = x2 have no tau term: the three choices coincide)."""
    return [row(f"noise {std * 1000:g} mm, predictor {pred}, acceleration_feedforward = {ff}",
                {"noise.position_std": std, "formation.predictor": pred, "formation.acceleration_feedforward": ff})
            for std in NOISE_STD for pred, ff in NOISE_CASES]


def leader_rows() -> list[Row]:
    return [row(f"{label}, leader_feedforward = {ff}", {**overrides, "formation.leader_feedforward": ff})
            for label, overrides in LEADERS for ff in LEADER_FEEDFORWARD]


def markdown(rows: list[Row]) -> str:
    return markdown_table(["run (tuned)", "diverged", "worst t to 0.1 m [s]", "worst last-5-s RMS [m]",
                           "worst overshoot [m]", "follower tilt RMS, t >= 5 s [deg]",
                           "follower tilt RMS, last 5 s of each interval [deg]"],
                          [[r["label"], r["diverged"], r["t_within_coarse"], r["rms_last5"], r["overshoot"],
                            r["tilt_rms"], r["tilt_rms_hold"]] for r in rows])


def study() -> Study:
    return {"noise": noise_rows(), "leaders": leader_rows()}


def text(result: Study) -> str:
    return ("### Station noise against the acceleration feed-forward\n\n" + markdown(result["noise"]) +
            "\n### Fast and turning leaders against the leader feed-forward\n\n" + markdown(result["leaders"]))


def write(result: Study, out: Path) -> None:
    (out / "feedforward.md").write_text(text(result))
    (out / "feedforward.json").write_text(json.dumps(result, indent=1) + "\n")
