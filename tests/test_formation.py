"""Simulation 2: the formation API, its scenario validation, the paper's claims, N followers, leader failure."""

import json
import subprocess
import sys

import numpy as np
import pytest
import quadform
from quadform import cli, station_rate
from quadform.metrics import worst_case
from quadform.reference.metrics import interval_axes


@pytest.fixture(scope="module")
def tuned():
    return quadform.run_formation("tuned")


def test_result_has_the_documented_arrays(tuned):
    n = tuned.t.size
    assert n == 5001
    assert tuned.state.shape == (n, 3, 12) and tuned.reference.shape == (n, 3, 12)
    assert tuned.control.shape == (n, 3, 4) and tuned.rotor_speed.shape == (n, 3, 4)
    assert tuned.lam.shape == (n, 3, 4) and tuned.lam_ref.shape == (n, 3, 4)
    assert np.all(np.isnan(tuned.lam[:, 0])) and np.all(np.isfinite(tuned.lam[:, 1:]))
    assert np.all(tuned.leader == 0)
    m = tuned.metrics
    assert m["preset"] == "tuned" and m["predictor"] == "smith" and m["diverged"] is False
    assert [(p["leader"], p["follower"], p["tau"]) for p in m["pairs"]] == [(1, 2, 0.15), (1, 3, 0.1)]
    iv = m["pairs"][0]["intervals"]
    assert [(i["t0"], i["t1"]) for i in iv] == [(0.0, 15.0), (15.0, 30.0), (30.0, 50.0)]
    assert set(iv[0]["axes"]) == {"x", "y", "z", "psi"}
    assert set(iv[0]["axes"]["x"]) == {"overshoot", "t_within_coarse", "t_within_fine", "rms_last5"}
    assert m["min_separation"] > 1.0 and m["leader_after_failure"] is None
    json.dumps(m)  # plain JSON all the way down


def test_interval_metrics_follow_their_definitions():
    # A known error per channel over an interval [10, 20) s sampled at 0.01 s (x, y, z in m, psi in deg):
    # x decays from 1 m with a dip to -0.05 m, y stays 0.01 m (inside its fine band from the start), z never
    # comes within 0.1 m, psi is NaN-free and 0.
    t = 10.0 + 0.01 * np.arange(1000)
    rel = t - 10.0
    x = np.where(rel < 2.0, 1.0 - rel / 2.0, 0.0)
    x[(rel >= 3.0) & (rel < 3.5)] = -0.05
    e = np.column_stack([x, np.full_like(t, 0.01), np.full_like(t, 0.5), np.zeros_like(t)])
    m = interval_axes(t, e, 10.0, 20.0)
    assert m["x"]["overshoot"] == pytest.approx(0.05)        # past zero, opposite to where it starts
    assert m["x"]["t_within_coarse"] == pytest.approx(1.8, abs=0.011)  # the dip stays inside 0.1 m
    assert m["x"]["t_within_fine"] == pytest.approx(3.5)     # but not inside 0.02 m: its end is the last exit
    assert m["x"]["rms_last5"] == 0.0
    assert m["y"]["overshoot"] == pytest.approx(0.01)        # starts inside: its largest excursion
    assert m["y"]["t_within_fine"] == 0.0 and m["y"]["rms_last5"] == pytest.approx(0.01)
    assert m["z"]["t_within_coarse"] is None and m["z"]["rms_last5"] == pytest.approx(0.5)
    assert m["psi"] == {"overshoot": 0.0, "t_within_coarse": 0.0, "t_within_fine": 0.0, "rms_last5": 0.0}


def test_tuned_meets_the_formation_targets(tuned):
    w = worst_case(tuned.metrics)
    assert w["t_within_coarse"] is not None and w["t_within_coarse"] <= 8.0
    assert w["t_within_fine"] is not None and w["t_within_fine"] <= 12.0
    assert w["rms_last5"] <= 0.02
    assert w["overshoot"] <= 0.15


def _per_follower(result, key):
    """follower -> the list of `key` over every interval and axis x, y, z (9 numbers in the tuned preset)."""
    return {p["follower"]: [iv["axes"][a][key] for iv in p["intervals"] for a in "xyz"]
            for p in result.metrics["pairs"]}


SWAPPED = {"vehicles.1.delay": 0.10, "vehicles.2.delay": 0.15}  # the tuned preset's two delays exchanged


@pytest.mark.parametrize("predictor", ["smith", "paper", "none"])
def test_the_longer_delay_overshoots_more_with_the_geometry_held(predictor):
    # The two followers fly different manoeuvres (vehicle 2 from x = -3 m, vehicle 3 from +3 m, other
    # offsets), so comparing them confounds delay and geometry. Here each follower is compared with itself:
    # the tuned preset (vehicle 2 tau = 0.15 s, vehicle 3 tau = 0.10 s) against the same run with the two
    # delays swapped. Measured (summed overshoot over 3 intervals x 3 axes, m; 0.15 s vs 0.10 s): smith,
    # vehicle 2 0.0485 vs 0.0385, vehicle 3 0.0485 vs 0.0385; paper 0.0514 vs 0.0275, 0.121 vs 0.0746; none
    # 0.0558 vs 0.0392, 0.135 vs 0.123. Between the preset's two followers the order is the geometry's
    # (paper and none: vehicle 3, the shorter delay, overshoots more).
    base = quadform.run_formation("tuned", predictor=predictor)
    swap = quadform.run_formation("tuned", predictor=predictor, overrides=SWAPPED)
    assert [p["tau"] for p in base.metrics["pairs"]] == [0.15, 0.10]
    assert [p["tau"] for p in swap.metrics["pairs"]] == [0.10, 0.15]
    over_base, over_swap = _per_follower(base, "overshoot"), _per_follower(swap, "overshoot")
    assert sum(over_base[2]) > sum(over_swap[2]) * 1.05  # vehicle 2: tau 0.15 s (base) vs 0.10 s (swapped)
    assert sum(over_swap[3]) > sum(over_base[3]) * 1.05  # vehicle 3: tau 0.15 s (swapped) vs 0.10 s (base)


@pytest.mark.parametrize("predictor", ["smith", "paper"])
def test_the_shorter_delay_settles_faster_only_with_the_smith_predictor(predictor):
    # The paper's claim that the pair with the smaller delay settles faster, with the geometry held fixed
    # (the swap of the test above). A follower's total time to within 0.02 m over 3 intervals x 3 axes, its
    # delay 0.10 s -> 0.15 s, measured: smith, longer for both (vehicle 2 43.89 s -> 44.19 s, vehicle 3
    # 41.85 s -> 42.48 s); paper, vehicle 2 shorter (39.14 s -> 36.51 s: the lead of eq 12's u = x1 + tau x2
    # grows with tau) and vehicle 3 longer (38.24 s -> 39.95 s); none, vehicle 2 shorter (43.93 s -> 43.39 s)
    # and vehicle 3 longer (41.76 s -> 42.58 s), so not asserted. The differences between the preset's two
    # followers come from their manoeuvres, not their delays.
    base = quadform.run_formation("tuned", predictor=predictor)
    swap = quadform.run_formation("tuned", predictor=predictor, overrides=SWAPPED)
    fine_base, fine_swap = _per_follower(base, "t_within_fine"), _per_follower(swap, "t_within_fine")
    assert None not in fine_base[2] + fine_base[3] + fine_swap[2] + fine_swap[3]
    slower_2 = sum(fine_base[2]) - sum(fine_swap[2])  # vehicle 2: tau 0.15 s minus tau 0.10 s
    slower_3 = sum(fine_swap[3]) - sum(fine_base[3])  # vehicle 3: likewise
    if predictor == "smith":
        assert slower_2 > 0.15 and slower_3 > 0.3
    else:
        assert slower_2 < -1.0 and slower_3 > 1.0


def test_paper_preset_reports_its_divergence():
    r = quadform.run_formation("paper")
    assert r.diverged and r.metrics["diverged"]
    assert r.diverged_at == pytest.approx(27.2)
    assert r.t[-1] == pytest.approx(r.diverged_at)
    # The verdict is the tracking error (docs/algorithm.md section 4): vehicle 3's integrated reference has run
    # 1 km ahead of it, while no vehicle is yet 1 km from the origin (the old rule waited until 38.89 s).
    error = np.linalg.norm(r.state[-1, :, 0:3] - r.reference[-1, :, 0:3], axis=1)
    assert error[2] > 1000.0 and np.linalg.norm(r.state[-1, :, 0:3], axis=1).max() < 1000.0
    # Why: Table 2's beta_1 = 200 at h = 0.01 s puts the ESO closed with law (9) outside the unit circle.
    assert all(abs(m) > 1.0 for m in r.metrics["formation_internal_multiplier"])
    tuned_m = quadform.run_formation("tuned", overrides={"sim.duration": 1.0}).metrics
    assert all(abs(m) < 1.0 for m in tuned_m["formation_internal_multiplier"])


def test_the_paper_preset_fails_for_two_reasons_named_by_the_station_rate():
    """docs/algorithm.md section 5, "The ground station's own period": at 5 ms Table 2's pair loop is inside the
    unit circle, yet the paper preset still diverges: Table 1's tracking gains fail on their own. With the tuned
    tracking controller the paper's ground station forms at 5 ms and not at 10 ms."""
    tuned_control = {"control": station_rate._control("tuned")}
    at_5ms = quadform.run_formation("paper", overrides={"formation.period": 0.005})
    assert all(abs(m) < 0.01 for m in at_5ms.metrics["formation_internal_multiplier"])
    assert at_5ms.diverged and at_5ms.diverged_at > 27.2
    fixed = quadform.run_formation("paper", overrides={"formation.period": 0.005, **tuned_control})
    assert not fixed.diverged and worst_case(fixed.metrics)["rms_last5"] < 0.2
    at_10ms = quadform.run_formation("paper", overrides=tuned_control)
    assert worst_case(at_10ms.metrics)["rms_last5"] > 100.0
    paper_tracking = {"control": station_rate._control("paper")}
    for period in (0.005, 0.01):
        r = quadform.run_formation("tuned", overrides={"formation.period": period, **paper_tracking})
        assert worst_case(r.metrics)["rms_last5"] > 1.0, period


def test_the_station_period_sets_the_packets_and_the_multiplier():
    slow = quadform.run_formation("tuned", overrides={"formation.period": 0.05})
    assert not slow.diverged and worst_case(slow.metrics)["rms_last5"] < 0.01
    # A packet every fifth step: vehicle 2's reference velocity changes only there (its delay is 15 steps).
    changes = np.flatnonzero(np.any(np.diff(slow.reference[:, 1, 3:6], axis=0) != 0.0, axis=1)) + 1
    assert changes.size > 100 and np.all(changes % 5 == 0)
    # The reported multiplier is the pair loop's at the station's period.
    fp = slow.core.formation
    assert slow.metrics["formation_internal_multiplier"][0] == fp.internal_loop_multiplier(0, 0.05)
    assert fp.internal_loop_multiplier(0, 0.05) < 0.0 < fp.internal_loop_multiplier(0, 0.01)


def test_station_rate_study_rows():
    cases = station_rate.cases()
    assert [c[0] for c in cases][:2] == ["paper, station 10 ms", "paper ground station + tuned tracking, station 10 ms"]
    row = station_rate.row(*cases[0])
    assert row["diverged"] and row["h_beta_1"] == pytest.approx(2.0) and row["multiplier_x"] < -1.0
    assert "| paper, station 10 ms | yes | 27.2 |" in station_rate.markdown([row])


def test_station_rate_study_from_the_command_line(tmp_path):
    p = subprocess.run([sys.executable, "-m", "quadform.cli", "study", "station-rate", "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    rows = json.loads((tmp_path / "station_rate.json").read_text())
    assert len(rows) == len(station_rate.cases()) and "| tuned, station 50 ms | no |" in p.stdout


def test_leader_failure_picks_a_new_leader_and_reforms():
    r = quadform.run_formation("tuned", leader_failure_at=20.0)
    m = r.metrics
    assert not r.diverged
    assert m["failed_leader"] == 1 and m["leader_after_failure"] == 2 and r.new_leader == 2
    assert m["failed_at"] == pytest.approx(20.0)
    after = [p for p in m["pairs"] if p["leader"] == 2]
    assert [p["follower"] for p in after] == [3]
    first = after[0]["intervals"][0]
    assert first["t0"] == pytest.approx(20.0)
    for axis in ("x", "y", "z"):
        t = first["axes"][axis]["t_within_coarse"]
        assert t is not None and t <= 10.0, axis
    # The failed vehicle holds where it failed.
    k20 = int(np.searchsorted(r.t, 20.0))
    assert np.linalg.norm(r.state[-1, 0, :3] - r.state[k20, 0, :3]) < 0.1


def test_five_followers_in_a_wedge():
    vehicles = [{"position": [0.0, 0.0, 0.0], "psi_deg": 0.0, "delay": 0.0}]
    offsets = [(-3.0, -3.0), (3.0, -3.0), (-6.0, -6.0), (6.0, -6.0), (0.0, -6.0)]
    for i, (x, y) in enumerate(offsets):
        vehicles.append({"position": [x + 0.5, y - 0.5, 0.0], "psi_deg": 0.0, "delay": 0.05 + 0.02 * i})
    schedule = [
        {"t0": 0.0, "lambda_x": [o[0] for o in offsets], "lambda_y": [o[1] for o in offsets],
         "lambda_z": [0.0] * 5, "lambda_psi_deg": [0.0] * 5},
        {"t0": 15.0, "lambda_x": [o[0] / 2 for o in offsets], "lambda_y": [o[1] / 2 for o in offsets],
         "lambda_z": [1.0, 1.0, 2.0, 2.0, 3.0], "lambda_psi_deg": [0.0] * 5},
    ]
    r = quadform.run_formation("tuned", overrides={"vehicles": vehicles, "schedule": schedule, "sim.duration": 30.0})
    assert r.state.shape[1] == 6 and not r.diverged
    assert len(r.metrics["pairs"]) == 5
    err = np.abs(r.lam[-1, 1:, :3] - r.lam_ref[-1, 1:, :3])
    assert err.max() < 0.02
    assert r.metrics["min_separation"] > 1.0


def test_other_leader_trajectories():
    circle = quadform.run_formation("tuned", overrides={
        "leader.trajectory": "circle", "leader.radius": 10.0, "leader.angular_rate": 0.05,
        "leader.center": [-10.0, 0.0, 2.0], "sim.duration": 30.0})
    assert not circle.diverged
    way = quadform.run_formation("tuned", overrides={
        "leader.trajectory": "waypoints", "leader.waypoints": [[0.0, 0.0, 0.0, 0.0], [10.0, 5.0, 0.0, 2.0],
                                                               [20.0, 5.0, 5.0, 2.0]], "sim.duration": 25.0})
    assert not way.diverged
    np.testing.assert_allclose(way.reference[-1, 0, :3], [5.0, 5.0, 2.0], atol=1e-12)


@pytest.mark.parametrize(
    "overrides, message",
    [
        ({"vehicles": [{"position": [0.0, 0.0, 0.0]}]}, r"vehicles has 1 entries: allowed 2\.\.100000 \(a leader and at least one follower\)"),
        ({"vehicles.1.delay": -0.1}, r"vehicles\[1\]\.delay = -0\.1 is out of range: allowed \[0, 2\.55\]"),
        ({"vehicles.7.delay": 0.1}, r"vehicles\.7: no such entry \(there are 3"),
        ({"vehicles.1.wings": 2}, r"vehicles\[1\]\.wings: unknown key"),
        ({"schedule.1.lambda_x": [0.0]}, r"schedule\[1\]\.lambda_x has 1 entries: needs one per follower \(2\)"),
        ({"schedule.2.t0": 10.0}, r"schedule\[2\]\.t0 = 10.*must increase"),
        ({"schedule.0.t0": 1.0}, r"schedule\[0\]\.t0 = 1.*must start at 0"),
        ({"formation.beta_1": [200.0, 200.0, -1.0, 200.0]}, r"formation\.beta_1 \[2\] \(z\) = -1"),
        ({"formation.beta_1": [300.0] * 4}, r"formation\.beta_1 \[0\] \(x\) = 300: with beta_2\[0\] = 4.*unstable at h = 0\.01"),
        ({"formation.k": "fast"}, r"formation\.k must be a list of 4 numbers"),
        ({"formation.td_h0": 0.001}, r"formation\.td_h0 .*allowed \[h, inf\)"),
        ({"leader.trajectory": "spiral"}, r"leader\.trajectory = 'spiral' is not one of: ramp, circle, waypoints"),
        ({"leader.trajectory": "waypoints", "leader.waypoints": [[1.0, 0, 0, 0], [0.5, 1, 1, 1]]},
         r"leader\.waypoints row 1: times must increase"),
        ({"noise.position_std": -1.0}, r"noise\.position_std = -1 is out of range: allowed \[0, inf\)"),
        ({"events.leader_failure_at": -5.0}, r"events\.leader_failure_at = -5.* allowed \[0, inf\]"),
        ({"link.loss": 0.5}, r"link\.loss: unknown key; known here: .*loss_probability"),
        ({"link.loss_probability": 1.0}, r"link\.loss_probability = 1 is out of range: allowed \[0, 1\)"),
        ({"link.loss_probability": 0.5, "link.loss_burst_length": 0.5}, r"link\.loss_burst_length = 0\.5 is out"),
        ({"link.jitter_max": 3.0}, r"link\.jitter_max = 3 is out of range: allowed \[0, 2\.55\]"),
        ({"link.failsafe_timeout": 0.0}, r"link\.failsafe_timeout = 0 is out of range: allowed \(0, inf\]"),
        ({"events.link_outages": [[4.0, 1.0, 2.0]]}, r"events\.link_outages row 0: vehicle = 4 is out of range"),
        ({"events.link_outages": [[2.0, 3.0, 2.0]]}, r"events\.link_outages row 0: needs 0 <= start <= end"),
        ({"formation.reference_leash": 0.0}, r"formation\.reference_leash = 0 is out of range: allowed \(0, inf\]"),
        ({"control.yaw_rate_max_deg": -1.0}, r"control\.yaw_rate_max_deg = -1 is out of range"),
        ({"formation.period": 0.015}, r"formation\.period = 0\.015 is out of range: allowed 0 .* whole multiple "
                                      r"or divisor of the control period h = 0\.01 s"),
        ({"formation.period": -0.01}, r"formation\.period = -0\.01 is out of range"),
        ({"formation.period": 0.05, "link.failsafe_timeout": 0.05},
         r"formation\.period = 0\.05 .*shorter than link\.failsafe_timeout = 0\.05 s"),
        ({"formation.period": 0.1}, r"formation\.td_h0 = 0\.05 is out of range: allowed \[h, inf\) with the "
                                    r"pair controllers' period h = 0\.1 s"),
    ],
)
def test_bad_formation_input_is_refused_by_path(overrides, message):
    with pytest.raises(ValueError, match=message):
        quadform.run_formation("tuned", overrides=overrides)


def test_tau_scale_and_noise():
    r = quadform.run_formation("tuned", tau_scale=2.0, overrides={"sim.duration": 1.0})
    assert [p["tau"] for p in r.metrics["pairs"]] == [0.3, 0.2]
    with pytest.raises(ValueError, match="tau_scale"):
        quadform.run_formation("tuned", tau_scale=-1.0)
    noisy = quadform.run_formation("tuned", overrides={"noise.position_std": 0.01, "sim.seed": 4, "sim.duration": 20.0})
    again = quadform.run_formation("tuned", overrides={"noise.position_std": 0.01, "sim.seed": 4, "sim.duration": 20.0})
    other = quadform.run_formation("tuned", overrides={"noise.position_std": 0.01, "sim.seed": 5, "sim.duration": 20.0})
    np.testing.assert_array_equal(noisy.state, again.state)
    assert not np.array_equal(noisy.state, other.state)
    assert not noisy.diverged


def test_formation_cli_json_and_out(tmp_path, capsys):
    assert cli.main(["formation", "--preset", "tuned", "--no-predictor", "--tau-scale", "2", "--json",
                     "--set", "sim.duration=20"]) == 0
    m = json.loads(capsys.readouterr().out)
    assert m["predictor"] == "none" and m["pairs"][0]["tau"] == pytest.approx(0.3)
    assert cli.main(["formation", "--preset", "tuned", "--leader-failure-at", "20", "--out", str(tmp_path)]) == 0
    names = {p.name for p in tmp_path.iterdir()}
    assert {"fig3_formation_errors_tuned.png", "fig4_formation_tuned.png", "formation_tuned.npz",
            "formation_tuned.json"} <= names
    assert json.loads((tmp_path / "formation_tuned.json").read_text())["leader_after_failure"] == 2
