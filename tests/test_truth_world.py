"""The world the controller does not know, through the public surface (issue: truth world).

The defaults are the ideal world of the paper bit for bit (metrics pinned to the values measured before the
truth world existed); each new field is validated with its dotted path and range; the must-show commands of the
issue run; the truth, the wind and the sensors do what they say, deterministically for a seed on any thread
count. The physics of each effect is tested in cpp/tests/test_truth.cpp and tests/test_reference_truth.py, the
agreement of the engine with the NumPy reference in tests/test_crosscheck_truth.py.
"""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import quadform
from quadform.metrics import worst_case
from quadform.scenarios import ScenarioError

IDEAL = json.loads((Path(__file__).parent / "data" / "ideal_world_metrics.json").read_text())


def cli(*args):
    return subprocess.run([sys.executable, "-m", "quadform.cli", *args], capture_output=True, text=True, timeout=300)


def _subset(got, want, path=""):
    """`got` restricted to the keys of `want` (new metrics keys are welcome), compared exactly."""
    if isinstance(want, dict):
        for key, value in want.items():
            assert key in got, f"{path}.{key} missing"
            _subset(got[key], value, f"{path}.{key}")
    elif isinstance(want, list):
        assert len(got) == len(want), path
        for i, (g, w) in enumerate(zip(got, want)):
            _subset(g, w, f"{path}[{i}]")
    else:
        assert got == want, f"{path}: {got!r} != {want!r}"


# ----------------------------------------------------------------------------------------- nothing changes

@pytest.mark.parametrize("preset", ["paper", "tuned"])
@pytest.mark.parametrize("eso", [True, False])
def test_tracking_defaults_are_the_ideal_world_bit_for_bit(preset, eso, sim1):
    _subset(sim1[(preset, eso)].metrics, IDEAL[f"trk_{preset}_{eso}"])


#: The tuned ground station before issue 11 (the record in data/ was made with it): eq 12's predictor with
#: k = 0.7, the derivative of u as the acceleration, no leader feed-forward.
FEEDFORWARD_BEFORE = {"formation.acceleration_feedforward": "derivative", "formation.leader_feedforward": "none",
                      "formation.predictor": "paper", "formation.k": [0.7] * 4}
#: The record's boolean predictor switch, as formation.predictor names it since issue 11.
PREDICTOR_NAME = {True: "paper", False: "none"}


@pytest.mark.parametrize(
    "name, kwargs",
    [("frm_paper", {"preset": "paper"}), ("frm_tuned", {"preset": "tuned", "overrides": FEEDFORWARD_BEFORE}),
     ("frm_tuned_fail", {"preset": "tuned", "leader_failure_at": 20.0, "overrides": FEEDFORWARD_BEFORE})],
)
def test_formation_defaults_are_the_ideal_world_bit_for_bit(name, kwargs):
    r = quadform.run_formation(**kwargs)
    _subset(r.metrics, {**IDEAL[name], "predictor": PREDICTOR_NAME[IDEAL[name]["predictor"]]})
    np.testing.assert_array_equal(r.measured, r.state)  # no sensors: the controllers read the truth
    assert r.metrics["collisions"] == 0


def test_explicit_defaults_change_nothing(sim1):
    defaults = {
        "truth.mass_scale": 1.0, "truth.inertia_scale": [1.0, 1.0, 1.0], "truth.spread": 0.0,
        "truth.motor_time_constant": 0.0, "truth.drag": [0.0, 0.0, 0.0], "truth.dynamics": "paper",
        "wind.model": "none", "wind.turbulence": 0.0, "sensors.position_std": 0.0,
        "disturbance.independent": False, "sim.seed": 12345,
    }
    r = quadform.run_tracking("tuned", overrides=defaults)
    np.testing.assert_array_equal(r.state, sim1[("tuned", True)].state)


# ------------------------------------------------------------------------------------------- validation

@pytest.mark.parametrize(
    "path, value, message",
    [
        ("truth.mass_scale", 0.0, "truth.mass_scale = 0 is out of range: allowed (0, 100]"),
        ("truth.inertia_scale", [1.5, -1.0, 1.0], "truth.inertia_scale[1] = -1 is out of range: allowed (0, 100]"),
        ("truth.inertia_scale", [1.5, 1.5], "truth.inertia_scale must be a list of 3 numbers"),
        ("truth.thrust_coefficient_scale", 101.0, "truth.thrust_coefficient_scale = 101 is out of range"),
        ("truth.spread", 1.0, "truth.spread = 1 is out of range: allowed [0, 1)"),
        ("truth.motor_time_constant", 2.0, "truth.motor_time_constant = 2 is out of range: allowed [0, 1]"),
        ("truth.drag", [0.1, float("nan"), 0.1], "truth.drag[1] = nan is out of range: allowed [0, 100]"),
        ("truth.dynamics", "quaternion", 'truth.dynamics = "quaternion" is not one of: "paper", "rigid_body"'),
        ("truth.dynamics", 1, "truth.dynamics must be a string"),
        ("truth.colour", 1, "truth.colour: unknown key"),
        ("wind.model", "breeze", 'wind.model = "breeze" is not one of: "none", "constant", "dryden"'),
        ("wind.mean", [200.0, 0.0, 0.0], "wind.mean[0] = 200 is out of range: allowed [-100, 100]"),
        ("wind.turbulence", -0.5, "wind.turbulence = -0.5 is out of range: allowed [0, 10]"),
        ("wind.altitude", 1.0, "wind.altitude = 1 is out of range: allowed [3.048, 304.8]"),
        ("sensors.position_std", -0.01, "sensors.position_std = -0.01 is out of range: allowed [0, 100]"),
        ("sensors.rate_std_deg", float("inf"), "sensors.rate_std_deg = inf is out of range: allowed [0, 100]"),
        ("disturbance.independent", 1, "disturbance.independent must be true or false"),
        ("sim.collision_distance", -1.0, "sim.collision_distance = -1 is out of range: allowed [0, inf)"),
    ],
)
def test_every_new_field_is_validated_by_name_and_range(path, value, message):
    with pytest.raises(ScenarioError, match=None) as err:
        quadform.run_tracking("tuned", overrides={path: value})
    assert message in str(err.value)
    with pytest.raises(ScenarioError) as err:
        quadform.run_formation("tuned", overrides={path: value, "sim.duration": 1.0})
    assert message in str(err.value)


def test_wind_that_could_do_nothing_or_cannot_be_filtered_is_refused():
    with pytest.raises(ScenarioError) as err:  # no drag: the wind would act on nothing
        quadform.run_tracking("tuned", overrides={"wind.model": "constant", "wind.mean": [5.0, 0.0, 0.0]})
    assert 'wind.model = "constant" has no effect with truth.drag = [0, 0, 0]' in str(err.value)
    with pytest.raises(ScenarioError) as err:  # h V / L_w = 0.01 * 100 / 3.048 = 0.33 > 0.1
        quadform.run_formation("tuned", overrides={"wind.model": "dryden", "wind.mean": [100.0, 0.0, 0.0],
                                                   "wind.altitude": 3.048, "truth.drag": [0.1, 0.1, 0.1]})
    assert "wind.mean is too fast for the Dryden filters" in str(err.value) and "0.328" in str(err.value)
    ok = {"wind.model": "dryden", "wind.mean": [25.0, 0.0, 0.0], "wind.altitude": 3.048,
          "truth.drag": [0.1, 0.1, 0.1], "sim.duration": 1.0}
    assert not quadform.run_tracking("tuned", overrides=ok).diverged  # 0.082: accepted


def test_a_bad_truth_field_on_the_command_line_is_one_line_and_exit_2():
    p = cli("formation", "--set", 'wind.model="gale"')
    assert p.returncode == 2
    assert 'wind.model = "gale" is not one of' in p.stderr
    assert "Traceback" not in p.stderr and len(p.stderr.strip().splitlines()) == 1


# ----------------------------------------------------------------------------------- the commands

def test_a_heavier_vehicle_than_the_controller_believes():
    p = cli("tracking", "--preset", "tuned", "--set", "truth.mass_scale=1.3", "--json")
    q = cli("tracking", "--preset", "tuned", "--set", "truth.mass_scale=1.3", "--no-eso", "--json")
    assert p.returncode == 0 and q.returncode == 0, p.stderr + q.stderr
    eso, no_eso = json.loads(p.stdout), json.loads(q.stdout)
    # The nominal vehicle hovers on 9.81 N; this one needs 30 % more, and the controller finds it.
    assert eso["thrust_mean_ss"] == pytest.approx(1.3 * 9.81, rel=0.01)
    assert IDEAL["trk_tuned_True"]["thrust_min"] < 9.81 * 1.1  # the nominal run
    for axis in ("x", "y"):
        assert eso["axes"][axis]["p2p_ss"] < no_eso["axes"][axis]["p2p_ss"]
    assert not eso["diverged"] and eso["ground_violation_at"] is None


def _formation_errors(metrics):
    return [a["rms_last5"] for p in metrics["pairs"] for iv in p["intervals"] for a in iv["axes"].values()]


def test_dryden_wind_with_drag_moves_the_formation_differently_for_each_seed():
    windy = ["--set", 'wind.model="dryden"', "--set", "wind.turbulence=1.5", "--set", "truth.drag=[0.1,0.1,0.1]"]
    runs = [cli("formation", "--preset", "tuned", *windy, "--set", f"sim.seed={s}", "--json") for s in (0, 1)]
    calm = cli("formation", "--preset", "tuned", "--json")
    for p in (*runs, calm):
        assert p.returncode == 0, p.stderr
    m0, m1, mc = (json.loads(p.stdout) for p in (*runs, calm))
    assert not m0["diverged"] and not m1["diverged"]
    e0, e1, ec = (np.array(_formation_errors(m)) for m in (m0, m1, mc))
    assert np.abs(e0 - ec).max() > 0.01 and np.abs(e0 - e1).max() > 0.01


def test_motor_lag_and_rigid_body_simulation1_is_finite_and_differs(sim1):
    r = quadform.run_tracking("paper", overrides={"truth.motor_time_constant": 0.03, "truth.dynamics": "rigid_body"})
    ideal = sim1[("paper", True)]
    assert np.isfinite(r.state).all() and not r.diverged
    assert np.abs(r.state - ideal.state).max() > 1e-3


# ------------------------------------------------------------------------------------- what each does

def test_sensors_are_what_the_controller_reads_and_the_truth_is_kept():
    r = quadform.run_tracking("tuned", overrides={"sensors.position_std": 0.01, "sensors.attitude_std_deg": 0.5,
                                                  "sim.seed": 3})
    noise = r.measured - r.state
    assert noise[:, :3].std() == pytest.approx(0.01, rel=0.05)
    assert np.degrees(noise[:, 6:9].std()) == pytest.approx(0.5, rel=0.05)
    assert np.abs(noise[:, 3:6]).max() == 0.0 and np.abs(noise[:, 9:]).max() == 0.0
    f = quadform.run_formation("tuned", overrides={"sensors.velocity_std": 0.02, "sim.duration": 2.0})
    assert f.measured.shape == f.state.shape == (201, 3, 12)
    assert (f.measured - f.state)[:, :, 3:6].std() == pytest.approx(0.02, rel=0.1)


def test_independent_gusts_reach_the_relative_coordinates():
    common = quadform.run_formation("tuned", overrides={"disturbance.gust_x": 0.5, "sim.duration": 29.0})
    own = quadform.run_formation("tuned", overrides={"disturbance.gust_x": 0.5, "sim.duration": 29.0,
                                                     "disturbance.independent": True})
    assert worst_case(own.metrics, since=15.0)["rms_last5"] > 3 * worst_case(common.metrics, since=15.0)["rms_last5"]


def test_a_spread_fleet_is_drawn_per_vehicle_and_reproducible():
    over = {"truth.spread": 0.3, "truth.mass_scale": 1.1, "sim.seed": 8, "sim.duration": 20.0}
    a = quadform.run_formation("tuned", overrides=over)
    b = quadform.run_formation("tuned", overrides=over)
    np.testing.assert_array_equal(a.state, b.state)
    thrust = a.control[a.t >= 15.0, :, 0].mean(axis=0)  # each vehicle's hover thrust shows its own mass
    assert thrust.max() - thrust.min() > 0.3
    assert np.all((thrust > 9.81 * 1.1 * 0.7 * 0.97) & (thrust < 9.81 * 1.1 * 1.3 * 1.03))


def test_every_effect_is_deterministic_on_any_thread_count():
    every = {"truth.spread": 0.1, "truth.motor_time_constant": 0.02, "truth.drag": [0.1, 0.1, 0.1],
             "wind.model": "dryden", "wind.turbulence": 0.77, "sensors.position_std": 0.005,
             "disturbance.independent": True, "sim.duration": 8.0}
    runs = [{**every, "sim.seed": s, "truth.dynamics": d} for s in (1, 2) for d in ("paper", "rigid_body")]
    one = quadform.run_batch("formation", "tuned", runs, threads=1)
    two = quadform.run_batch("formation", "tuned", runs, threads=2)
    for a, b in zip(one, two):
        np.testing.assert_array_equal(a.state, b.state)
        np.testing.assert_array_equal(a.measured, b.measured)
    assert not np.array_equal(one[0].state, one[2].state)  # another seed, another world
    quiet = quadform.run_batch("tracking", "tuned", runs[:2], threads=2, keep_arrays=False)
    assert quiet[0].measured is None and quiet[0].metrics["thrust_max"] > 9.81
    assert quiet[0].metrics["thrust_mean_ss"] is None  # 8 s: no steady-state window (t >= 15 s)


def test_ground_violation_is_reported_not_modelled():
    # Flying from 2 m down to a setpoint on the ground: the gusts push it a few mm below.
    r = quadform.run_tracking("paper", overrides={"initial.position": [0.0, 0.0, 2.0],
                                                  "reference.position": [3.0, 2.0, 0.0]})
    z = r.state[:, 2]
    airborne = np.argmax(z > 0.05)
    below = np.flatnonzero((np.arange(z.size) > airborne) & (z < 0.0))
    assert z.max() > 0.05 and below.size > 0
    assert r.metrics["ground_violation_at"] == pytest.approx(r.t[below[0]])
    assert quadform.run_tracking("paper").metrics["ground_violation_at"] is None
    # Too heavy to lift off: it sinks from rest (the dynamics model no ground) and is reported 5 cm down.
    heavy = quadform.run_tracking("tuned", overrides={"truth.mass_scale": 3.0, "sim.duration": 5.0})
    first = np.flatnonzero(heavy.state[:, 2] < -0.05)[0]
    assert heavy.metrics["ground_violation_at"] == pytest.approx(heavy.t[first])
