"""Swarm scale (issue 13) from Python: one run on several threads, runs without arrays, the grid formation,
the CLI's --threads / --followers, hostile values of each. (Speed is the benchmark's business, not asserted.)"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
import quadform
from quadform import reference
from quadform.scenarios import ScenarioError

ARRAYS = ("t", "state", "measured", "reference", "control", "rotor_speed", "lam", "lam_ref", "leader", "separation",
          "failsafe")


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "quadform.cli", *args], capture_output=True, text=True, timeout=300)


def _same(a: dict, b: dict) -> bool:
    """Equal metrics dicts, NaN equal to NaN."""
    return json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


def _busy(followers: int, duration: float) -> dict:
    """A grid formation with everything that draws random numbers: station noise, lossy jittery links, sensors,
    the truth world with wind, a leader failure and an outage."""
    return {**quadform.grid_formation(followers, 3.0), "sim.duration": duration, "sim.seed": 5,
            "noise.position_std": 0.005, "link.loss_probability": 0.2, "link.jitter_max": 0.03,
            "events.leader_failure_at": duration / 2, "events.link_outages": [[3, 0.2, 0.8]],
            "truth.spread": 0.1, "truth.motor_time_constant": 0.02, "truth.drag": [0.1, 0.1, 0.1],
            "wind.model": "dryden", "wind.mean": [2.0, 0.0, 0.0], "wind.turbulence": 0.5,
            "sensors.position_std": 0.002}


def test_one_run_on_several_threads_is_bitwise_one_thread():
    one = quadform.run_formation("tuned", overrides=_busy(30, 2.0), threads=1)
    assert one.failed_leader == 1 and one.new_leader is not None
    for threads in (2, 3, None):
        many = quadform.run_formation("tuned", overrides=_busy(30, 2.0), threads=threads)
        for name in ARRAYS:
            np.testing.assert_array_equal(getattr(many, name), getattr(one, name), err_msg=f"{name}, {threads}")
        assert _same(many.metrics, one.metrics)
        assert (many.gate_rejections, many.gate_reinits) == (one.gate_rejections, one.gate_reinits)


def test_without_arrays_the_metrics_are_those_of_the_whole_run():
    overrides = {**quadform.grid_formation(60), "sim.duration": 3.0, "sim.record_every": 5}
    full = quadform.run_formation("tuned", overrides=overrides, threads=2)
    bare = quadform.run_formation("tuned", overrides=overrides, threads=2, keep_arrays=False)
    assert all(getattr(bare, name) is None for name in ARRAYS)
    assert _same(bare.metrics, full.metrics)
    assert len(full.metrics["pairs"]) == 60 and full.t.size == 3.0 / 0.01 / 5 + 1


def test_the_separation_of_a_large_formation_is_the_quadratic_one():
    r = quadform.run_formation("tuned", overrides={**quadform.grid_formation(400, 2.0), "sim.duration": 0.5,
                                                   "sim.record_every": 10}, threads=2)
    want = reference.min_separation(r.state)  # the reference's own (quadratic) search, row by row
    np.testing.assert_array_equal(r.separation, want)
    assert r.metrics["min_separation"] == np.min(want)


def test_grid_formation_layout():
    g = quadform.grid_formation(5, spacing=2.0, columns=2)
    assert [v["position"] for v in g["vehicles"]] == [[0, 0, 0], [-1, -2, 0], [1, -2, 0], [-1, -4, 0], [1, -4, 0],
                                                      [-1, -6, 0]]
    assert [v["delay"] for v in g["vehicles"]] == pytest.approx([0.0, 0.05, 0.06, 0.07, 0.08, 0.09])
    (iv,) = g["schedule"]
    assert iv["lambda_x"] == [-1, 1, -1, 1, -1] and iv["lambda_y"] == [-2, -2, -4, -4, -6]
    square = quadform.grid_formation(10)  # 4 columns: ceil(sqrt(10))
    assert sorted({v["position"][0] for v in square["vehicles"][1:]}) == [-6, -2, 2, 6]


@pytest.mark.parametrize("kwargs, message", [
    ({"followers": 0}, r"followers = 0 is out of range: allowed an integer >= 1"),
    ({"followers": 2.5}, r"followers = 2\.5 is out of range"),
    ({"followers": True}, r"followers = True is out of range"),
    ({"followers": 100000}, r"followers = 100000 is out of range: allowed 1\.\.99999"),
    ({"followers": 3, "spacing": 0.0}, r"spacing = 0 is out of range: allowed \(0, inf\)"),
    ({"followers": 3, "spacing": float("nan")}, r"spacing = nan is out of range"),
    ({"followers": 3, "columns": -1}, r"columns = -1 is out of range: allowed an integer >= 0"),
])
def test_grid_formation_refuses_bad_values_by_name(kwargs, message):
    with pytest.raises(ScenarioError, match=message):
        quadform.grid_formation(**kwargs)


@pytest.mark.parametrize("threads", [0, -2, 1.5, True, "2"])
def test_bad_thread_counts_are_refused_by_name(threads):
    with pytest.raises(ScenarioError, match=r"threads = .* is out of range: allowed an integer >= 1, or None"):
        quadform.run_formation("tuned", threads=threads)


def test_too_many_vehicles_for_the_budget_is_one_line_before_anything_runs():
    with pytest.raises(ScenarioError, match=r"vehicles has 60001 entries: their run state needs [0-9.]+ MB .*"
                                            r"above the budget sim.record_budget_mb = 2048"):
        quadform.run_formation("tuned", overrides={**quadform.grid_formation(60000), "sim.duration": 0.1})


def test_cli_threads_and_followers():
    done = _cli("formation", "--preset", "tuned", "--followers", "150", "--threads", "2", "--set",
                "sim.duration=1", "--set", "sim.record_every=10", "--json")
    assert done.returncode == 0, done.stderr
    metrics = json.loads(done.stdout)
    assert len(metrics["pairs"]) == 150 and metrics["min_separation"] > 3.0
    for bad, field in ((["--threads", "-1"], "--threads"), (["--followers", "0"], "followers")):
        done = _cli("formation", "--preset", "tuned", *bad)
        assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
        assert len(done.stderr.strip().splitlines()) == 1 and field in done.stderr, done.stderr


def test_a_formation_in_lanes_is_the_scalar_run_to_rounding_on_any_thread_count():
    """sim.lanes = 4: 23 followers and the leader in six groups; noisy sensors, lossy links, an outage, a leader
    failure (the new leader's group steps first). Flags exactly, arrays to rounding, bitwise across threads."""
    overrides = {**quadform.grid_formation(23, 3.0), "sim.duration": 3.0, "sim.seed": 5,
                 "link.loss_probability": 0.2, "link.jitter_max": 0.03, "events.leader_failure_at": 1.5,
                 "events.link_outages": [[3, 0.2, 0.8]], "sensors.position_std": 0.002,
                 "disturbance.independent": True}
    one = quadform.run_formation("tuned", overrides=overrides)
    lanes = quadform.run_formation("tuned", overrides={**overrides, "sim.lanes": 4})
    assert one.failed_leader == lanes.failed_leader == 1 and one.new_leader == lanes.new_leader
    for name in ("leader", "failsafe"):
        np.testing.assert_array_equal(getattr(lanes, name), getattr(one, name), err_msg=name)
    for name in ("state", "measured", "reference", "control", "rotor_speed", "lam", "separation"):
        a, b = getattr(one, name), getattr(lanes, name)
        assert np.array_equal(np.isnan(a), np.isnan(b)), name
        assert np.nanmax(np.abs(a - b)) <= 1e-10 * max(1.0, np.nanmax(np.abs(a))), name
        assert name == "separation" or np.nanmax(np.abs(a - b)) > 0.0, f"{name}: bitwise the scalar run"
    for threads in (2, 3):
        many = quadform.run_formation("tuned", overrides={**overrides, "sim.lanes": 4}, threads=threads)
        for name in ARRAYS:
            np.testing.assert_array_equal(getattr(many, name), getattr(lanes, name), err_msg=f"{name}, {threads}")


@pytest.mark.parametrize("overrides, message", [
    ({"sim.lanes": 3}, r"sim\.lanes = 3 is out of range: allowed 1, 2, 4, 8"),
    ({"sim.lanes": 0}, r"sim\.lanes = 0 is out of range: allowed 1, 2, 4, 8"),
    ({"sim.lanes": 4, "truth.drag": [0.1, 0.1, 0.1]},
     r"sim\.lanes = 4 is out of range here: the lanes have no drag \(truth\.drag is not zero\); allowed 1"),
    ({"sim.lanes": 8, "control.kind": "pid"},
     r"sim\.lanes = 8 is out of range here: the lanes fly the ADRC controller only \(control\.kind = 'pid'\)"),
])
def test_what_the_lanes_cannot_fly_is_refused_by_name(overrides, message):
    with pytest.raises(ScenarioError, match=message):
        quadform.run_formation("tuned", overrides=overrides)


def test_cli_refuses_bad_lanes_in_one_line():
    for value in ("3", "2.5", "x"):
        done = _cli("formation", "--preset", "tuned", "--set", f"sim.lanes={value}")
        assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
        assert len(done.stderr.strip().splitlines()) == 1 and "sim.lanes" in done.stderr, done.stderr


def test_simulation1_refuses_lanes_it_would_not_use():
    with pytest.raises(ScenarioError, match=r"sim\.lanes = 4 is out of range here: Simulation 1 flies one vehicle; "
                                            r"allowed 1"):
        quadform.run_tracking("tuned", overrides={"sim.lanes": 4})
    assert quadform.run_tracking("tuned", overrides={"sim.lanes": 1, "sim.duration": 1.0}).diverged_at is None
