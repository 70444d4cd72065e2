"""The ground station's feed-forward (issue 11 items 1 and 4; docs/algorithm.md section 5): station noise
against formation.acceleration_feedforward, fast and turning leaders against formation.leader_feedforward and
leader.yaw, and the study that makes the README's tables (quadform study feedforward)."""

import json
import subprocess
import sys

import numpy as np
import pytest
import quadform
from quadform import feedforward
from quadform.metrics import worst_case

NOISE = {"noise.position_std": 0.01}
TARGET_RMS_NOISE = 0.03  #: [m] the worst last-5-s RMS with 1 cm of station noise (issue 11 item 1)
TARGET_TILT_NOISE = 3.0  #: [deg] the followers' tilt RMS where the formation holds, with that noise
TARGET_RMS_LEADER = 0.1  #: [m] the worst last-5-s RMS behind a leader at 2 m/s (item 4)


def _run(overrides):
    r = quadform.run_formation("tuned", overrides=overrides)
    assert not r.diverged
    return r, worst_case(r.metrics)


def _hold_tilt(r):
    ivs = r.metrics["pairs"][0]["intervals"]
    return feedforward.follower_tilt_rms(r, [(iv["t1"] - 5.0, iv["t1"] + 1e-6) for iv in ivs])


def test_tuned_preset_rejects_station_noise():
    r, w = _run(NOISE)
    assert w["rms_last5"] <= TARGET_RMS_NOISE  # measured 0.0064 m
    assert _hold_tilt(r) <= TARGET_TILT_NOISE  # measured 1.2 deg
    assert w["t_within_coarse"] is not None  # every switch settles within 0.1 m


@pytest.mark.parametrize("feedforward, quiet", [("derivative", False), ("rate", True), ("none", True)])
def test_eq_12s_derivative_feedforward_amplifies_the_noise(feedforward, quiet):
    # With eq 12's predictor the old feed-forward (x2 + tau a) tilts the followers by 14.5 deg where they
    # hold (0.11 m RMS); "rate" and "none" leave out tau a (measured 1.4 and 1.0 deg, 0.0065 and 0.0068 m).
    r, w = _run({**NOISE, "formation.predictor": "paper", "formation.acceleration_feedforward": feedforward})
    if quiet:
        assert w["rms_last5"] <= TARGET_RMS_NOISE and _hold_tilt(r) <= TARGET_TILT_NOISE
    else:
        assert w["rms_last5"] > 3 * TARGET_RMS_NOISE and _hold_tilt(r) > 3 * TARGET_TILT_NOISE


@pytest.mark.parametrize("yaw", ["constant", "along_path"])
def test_waypoints_at_2_m_s(yaw):
    _, w = _run({**feedforward.WAYPOINTS, "leader.yaw": yaw})
    assert w["rms_last5"] <= TARGET_RMS_LEADER  # measured 0.0017 m (constant), 0.047 m (along the path)


def test_circle_at_2_m_s_needs_the_leader_feedforward():
    _, w = _run(feedforward.CIRCLE)
    assert w["rms_last5"] <= TARGET_RMS_LEADER  # measured 0.057 m
    _, without = _run({**feedforward.CIRCLE, "formation.leader_feedforward": "none"})
    assert without["rms_last5"] > 10 * TARGET_RMS_LEADER  # measured 1.75 m: the ESO's estimate of f lags


def test_circle_along_the_path_meets_the_target_when_the_frame_turns_at_a_bounded_rate():
    """The leader starts at 10 deg and the circle's path heads at 90 deg: its yaw reference steps by 80 deg and
    swings both followers around it at once (measured 2.1 m). Limited to 90 deg/s at the ground station it meets
    the target (0.071 m); a leader that starts along its path meets it without the limit (0.031 m; before eq 13
    and g_then were taken in the leader's frame when the command acts, a steady 0.10 m on vehicle 2)."""
    along = {**feedforward.CIRCLE, "leader.yaw": "along_path"}
    _, stepped = _run(along)
    assert stepped["rms_last5"] > 10 * TARGET_RMS_LEADER
    _, limited = _run({**along, "formation.leader_yaw_rate_max_deg": feedforward.LEADER_YAW_RATE_MAX})
    assert limited["rms_last5"] <= TARGET_RMS_LEADER
    r, aligned = _run({**along, "vehicles.0.psi_deg": 90.0})
    assert aligned["rms_last5"] <= 0.5 * TARGET_RMS_LEADER
    # The steady offset grew with tau_i: vehicle 2 (0.15 s) no longer sits 0.1 m off its slot in y.
    late = r.t >= 45.0
    assert abs(np.mean(r.lam[late, 1, 1] - r.lam_ref[late, 1, 1])) < 0.02


def test_along_path_turns_the_leader_and_its_frame():
    r = quadform.run_formation("tuned", overrides={**feedforward.CIRCLE, "leader.yaw": "along_path"})
    psi = r.state[:, 0, 8]
    # The leader's yaw follows its heading: 0.4 rad/s after the first approach.
    late = r.t >= 20.0
    rate = (psi[late][-1] - psi[late][0]) / (r.t[late][-1] - r.t[late][0])
    assert rate == pytest.approx(0.4, rel=0.01)


def test_paper_preset_keeps_the_paper_structure():
    sc = quadform.run_formation("paper", overrides={"sim.duration": 1.0}).scenario
    assert sc["formation"]["leader_feedforward"] == "none" and sc["leader"]["yaw"] == "constant"


@pytest.mark.parametrize("field, value, allowed", [
    ("formation.acceleration_feedforward", '"jerk"', "derivative, rate, none"),
    ("formation.leader_feedforward", '"sideways"', "none, measured, reference"),
    ("leader.yaw", '"spin"', "constant, along_path"),
])
def test_cli_names_a_bad_choice(field, value, allowed):
    p = subprocess.run([sys.executable, "-m", "quadform.cli", "formation", "--preset", "tuned", "--set",
                        f"{field}={value}", "--json"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2
    assert "Traceback" not in p.stderr
    assert field.split(".")[-1] in p.stderr and allowed in p.stderr


def test_study_writes_both_tables(tmp_path):
    p = subprocess.run([sys.executable, "-m", "quadform.cli", "study", "feedforward", "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    data = json.loads((tmp_path / "feedforward.json").read_text())
    assert len(data["noise"]) == len(feedforward.NOISE_STD) * len(feedforward.NOISE_CASES)
    assert len(data["leaders"]) == len(feedforward.LEADERS) * len(feedforward.LEADER_FEEDFORWARD)
    md = (tmp_path / "feedforward.md").read_text()
    assert "predictor paper, acceleration_feedforward = rate" in md and "leader_feedforward = reference" in md


@pytest.mark.parametrize("value", [1, 1.0, [True], {"a": 1}])
def test_predictor_of_the_wrong_type_names_the_choices(value):
    with pytest.raises(ValueError, match=r"formation\.predictor must be one of: paper, none, smith, true"):
        quadform.run_formation("tuned", overrides={"formation.predictor": value, "sim.duration": 1.0})


def test_conflicting_cli_choices_are_refused():
    for args in (["--predictor", "smith", "--no-predictor"],):
        p = subprocess.run([sys.executable, "-m", "quadform.cli", "formation", "--preset", "tuned", *args,
                            "--set", "sim.duration=1"], capture_output=True, text=True, timeout=120)
        assert p.returncode == 2 and "not allowed with argument" in p.stderr and "Traceback" not in p.stderr
    p = subprocess.run([sys.executable, "-m", "quadform.cli", "sweep", "delay-margin", "--set",
                        'formation.predictor="paper"', "--quiet"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "formation.predictor" in p.stderr and "Traceback" not in p.stderr


def test_sampling_a_trajectory_without_waypoints_is_refused_not_a_crash():
    # The raw binding: sample() reads the first row; an empty list used to read out of bounds (exit 139).
    tr = quadform._core.LeaderTrajectory()
    tr.trajectory = "waypoints"
    with pytest.raises(ValueError, match="waypoints"):
        tr.sample(1.0)
