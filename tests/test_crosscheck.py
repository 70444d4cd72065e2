"""Whole runs of the compiled engine against the independent NumPy reference (written from the paper)."""

import numpy as np
import pytest

import quadform
from quadform import reference as ref

#: Tolerances of the whole-run comparisons (max abs difference; state and reference [m, m/s, rad, rad/s], control
#: [N, N m], rotor speed [rad/s], lam [m]), about 10 x the largest difference measured (pytest -s prints them), rounded
#: up to a 1-2-5 value (issue 14).  The runs are deterministic.  These are other runs than those of
#: tests/test_crosscheck_baselines.py (ADRC with or without the ESO, not the baseline controllers), so they have
#: their own constants.
#: Simulation 1 (the three cases; largest of them): state 1.8e-14, control 8.0e-14, rotor speed 2.2e-12, reference
#: 3.5e-15 (tuned, 3 plant substeps, yaw across +-180 deg).
TOL_SIM1 = {"state": 2e-13, "control": 1e-12, "rotor_speed": 5e-11, "reference": 5e-14}
#: The diverging Simulation 1 run (stops at 0.05 s): state 8.3e-17.
TOL_SIM1_DIVERGING = {"state": 1e-15}
#: Simulation 2, tuned (with and without the predictor, with a leader failure, with a link outage; largest of them):
#: state 3.7e-13, reference 4.3e-14, control 5.5e-13, lam 1.2e-14; with the preset's acceleration_feedforward =
#: "rate" and leader_feedforward = "reference": state 2.1e-13, reference 3.2e-14, control 5.8e-13, lam 1.7e-14.
TOL_SIM2 = {"state": 5e-12, "reference": 5e-13, "control": 1e-11, "lam": 2e-13}
#: The paper formation over t <= 15 s (it diverges at 27.2 s and the runs part well before): state 1.4e-8.
TOL_SIM2_PAPER_EARLY = {"state": 2e-7}
#: Simulation 2, tuned, acceleration_feedforward = "rate" and leader_feedforward = "measured" (50 s): state 3.3e-13,
#: reference 4.7e-14, control 4.7e-13, lam 2.0e-14.
TOL_SIM2_FEEDFORWARD = {"state": 5e-12, "reference": 5e-13, "control": 5e-12, "lam": 5e-13}
#: Simulation 2, tuned, the leader circling (radius 5 m, 0.4 rad/s) with leader.yaw = "along_path",
#: leader_feedforward = "measured" and acceleration_feedforward = "derivative" (50 s; its yaw reaches 20 rad, the
#: attitude rates differ most): state 3.0e-12, reference 5.0e-13, control 8.4e-13, lam 1.2e-13.
TOL_SIM2_CIRCLE = {"state": 5e-11, "reference": 1e-11, "control": 1e-11, "lam": 2e-12}
#: The short runs of test_short_runs_with_the_new_choices_agree (largest of them): state 3.9e-13, reference 9.8e-14,
#: control 9.2e-14, lam 6.8e-14.
TOL_SIM2_NEW_CHOICES = {"state": 5e-12, "reference": 1e-12, "control": 1e-12, "lam": 1e-12}
#: The leader's yaw reference and yaw rate of the engine against the reference's trajectory (leader.yaw =
#: "along_path"): 8.9e-16 (the circle with w < 0), the others exactly equal.
TOL_LEADER_YAW = 1e-14


def _max_diff(name, fast, slow):
    """Largest absolute difference of two arrays (NaN where both are NaN ignored), printed."""
    fast, slow = np.asarray(fast, dtype=float), np.asarray(slow, dtype=float)
    assert fast.shape == slow.shape, name
    np.testing.assert_array_equal(np.isnan(fast), np.isnan(slow), err_msg=name)
    d = np.abs(fast - slow)
    m = float(np.nanmax(d)) if np.isfinite(d).any() else 0.0
    print(f"  {name}: max abs difference {m:.2e}")
    return m


@pytest.mark.parametrize(
    "preset, eso, overrides",
    [
        ("paper", True, {}),
        ("paper", False, {}),
        ("tuned", True, {"sim.plant_substeps": 3, "sim.duration": 12.0, "initial.attitude_deg": [2.0, -3.0, 170.0],
                         "reference.psi_deg": -170.0}),
    ],
)
def test_simulation1_agrees_with_the_reference(preset, eso, overrides):
    fast = quadform.run_tracking(preset, eso=eso, overrides=overrides)
    slow = ref.simulate_tracking(fast.scenario, eso=eso)
    assert fast.state.shape == slow["state"].shape
    for name in ("state", "control", "rotor_speed", "reference"):
        assert _max_diff(name, getattr(fast, name), slow[name]) < TOL_SIM1[name], name
    np.testing.assert_array_equal(fast.t, slow["t"])
    assert fast.diverged_at == slow["diverged_at"]


def test_a_diverging_run_agrees_on_where_it_stops():
    # barely more thrust than the weight (a feasible vehicle) and rolling at 30 rad/s: it tips over
    overrides = {"sim.duration": 3.0, "plant.rotor_speed_max": 212.0, "initial.rates": [30.0, 0.0, 0.0]}
    fast = quadform.run_tracking("paper", overrides=overrides)
    slow = ref.simulate_tracking(fast.scenario)
    assert fast.diverged and slow["diverged_at"] is not None
    assert fast.diverged_at == pytest.approx(slow["diverged_at"])
    assert _max_diff("state", fast.state, slow["state"]) < TOL_SIM1_DIVERGING["state"]


@pytest.mark.parametrize("predictor, failure", [(True, None), (False, 20.0)])
def test_simulation2_agrees_with_the_reference(predictor, failure):
    fast = quadform.run_formation("tuned", predictor=predictor, leader_failure_at=failure)
    slow = ref.simulate_formation(fast.scenario, predictor=predictor, leader_failure_at=failure)
    assert fast.state.shape == slow["state"].shape
    for name in ("state", "reference", "control", "lam"):  # lam: NaN where the reference has NaN
        assert _max_diff(name, getattr(fast, name), slow[name]) < TOL_SIM2[name], name
    np.testing.assert_allclose(fast.lam_ref, slow["lam_ref"], atol=1e-12)
    np.testing.assert_array_equal(fast.leader, slow["leader"])


def test_the_diverging_paper_formation_agrees_until_chaos_takes_over():
    fast = quadform.run_formation("paper")
    slow = ref.simulate_formation(fast.scenario)
    assert fast.diverged_at == pytest.approx(slow["diverged_at"])
    early = fast.t <= 15.0
    assert _max_diff("state (t <= 15 s)", fast.state[early], slow["state"][early]) < TOL_SIM2_PAPER_EARLY["state"]


def test_simulation2_with_a_link_outage_agrees_with_the_reference():
    """Vehicle 3's link down 20-22 s (no loss, no jitter): dead reckoning, the failsafe, the leash."""
    fast = quadform.run_formation("tuned", overrides={"events.link_outages": [[3, 20.0, 22.0]]})
    slow = ref.simulate_formation(fast.scenario)
    assert fast.state.shape == slow["state"].shape
    for name in ("state", "reference", "control"):
        assert _max_diff(name, getattr(fast, name), slow[name]) < TOL_SIM2[name], name
    np.testing.assert_array_equal(fast.failsafe, slow["failsafe"])
    assert slow["failsafe"][:, 2].any()  # the failsafe did engage


def _compare_formation(fast, slow, tol):
    assert fast.state.shape == slow["state"].shape
    assert fast.diverged_at is None and slow["diverged_at"] is None
    for name in ("state", "reference", "control", "lam"):  # lam: NaN where the reference has NaN
        assert _max_diff(name, getattr(fast, name), slow[name]) < tol[name], name
    np.testing.assert_allclose(fast.lam_ref, slow["lam_ref"], atol=1e-12)
    np.testing.assert_array_equal(fast.leader, slow["leader"])


_CIRCLE = {"leader.trajectory": "circle", "leader.radius": 5.0, "leader.angular_rate": 0.4, "leader.yaw": "along_path"}


def test_simulation2_with_rate_feedforward_and_the_leader_feedforward_agrees():
    """The tuned Simulation 2 with u' = x2 ("rate") and g = f(lambda_ref, leader measured) (section 5)."""
    overrides = {"formation.acceleration_feedforward": "rate", "formation.leader_feedforward": "measured"}
    fast = quadform.run_formation("tuned", overrides=overrides)
    assert fast.scenario["formation"]["acceleration_feedforward"] == "rate"
    assert fast.scenario["formation"]["leader_feedforward"] == "measured"
    slow = ref.simulate_formation(fast.scenario, predictor=fast.predictor)
    _compare_formation(fast, slow, TOL_SIM2_FEEDFORWARD)


def test_simulation2_with_a_circling_leader_facing_along_its_path_agrees():
    """The leader circling (radius 5 m, 0.4 rad/s) heading along its path (psi = w t + pi/2, r = w), the
    followers' references carrying its velocity and yaw rate (leader_feedforward = "measured"), with the
    predictor's tau a in u' ("derivative": the tuned preset's "rate" is in the test above)."""
    overrides = {**_CIRCLE, "formation.leader_feedforward": "measured",
                 "formation.acceleration_feedforward": "derivative"}
    fast = quadform.run_formation("tuned", overrides=overrides)
    slow = ref.simulate_formation(fast.scenario, predictor=fast.predictor)
    _compare_formation(fast, slow, TOL_SIM2_CIRCLE)
    np.testing.assert_allclose(fast.reference[:, 0, 8], 0.4 * fast.t + np.pi / 2, rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    "overrides, predictor, failure",
    [
        ({**_CIRCLE, "leader.angular_rate": -0.4, "formation.leader_feedforward": "measured",
          "formation.acceleration_feedforward": "none", "sim.duration": 12.0}, True, None),
        ({"leader.trajectory": "waypoints", "leader.yaw": "along_path", "formation.leader_feedforward": "reference",
          "formation.acceleration_feedforward": "rate", "sim.duration": 16.0,
          # a reversal (east, west), a climb without horizontal motion, north, south (reversal), north-east
          "leader.waypoints": [[0, 0, 0, 0], [3, 1, 0, 0], [6, -1, 0, 0], [8, -1, 0, 1], [10, -1, 1, 1],
                               [12, -1, -1, 1], [14, 0, 0, 1]]}, False, None),
        ({**_CIRCLE, "formation.leader_feedforward": "reference", "formation.acceleration_feedforward": "derivative",
          "sim.duration": 14.0}, True, 8.0),
    ],
    ids=["circle-cw-measured-none", "waypoints-reference-rate-no-predictor", "circle-reference-failure"],
)
def test_short_runs_with_the_new_choices_agree(overrides, predictor, failure):
    fast = quadform.run_formation("tuned", predictor=predictor, leader_failure_at=failure, overrides=overrides)
    slow = ref.simulate_formation(fast.scenario, predictor=fast.predictor, leader_failure_at=failure)
    _compare_formation(fast, slow, TOL_SIM2_NEW_CHOICES)
    if failure is not None:
        assert slow["failure_step"] is not None and np.any(fast.leader != 0)


@pytest.mark.parametrize(
    "leader",
    [
        {"leader.velocity": [-0.3, 0.0, 0.1], "leader.psi_deg": 20.0},
        {"leader.velocity": [0.0, 0.0, 0.3], "leader.psi_deg": 20.0},  # no horizontal velocity: psi_deg alone
        {"leader.trajectory": "circle", "leader.radius": 5.0, "leader.angular_rate": -0.7, "leader.psi_deg": 45.0},
        {"leader.trajectory": "circle", "leader.radius": 5.0, "leader.angular_rate": 0.4, "leader.yaw": "constant",
         "leader.psi_deg": 33.0},
        # reversals (the short turn of +-pi is +pi), diagonal ones too, legs without horizontal motion (first,
        # middle), the hold after the last point
        {"leader.trajectory": "waypoints", "leader.psi_deg": -170.0,
         "leader.waypoints": [[0, 0, 0, 0], [1, 0, 0, 1], [2, 1, 0, 1], [3, 0, 0, 1], [4, 0, 1, 1], [5, 0, 0, 1],
                              [5.5, 0, 0, 2], [6, 1, 1, 2], [6.5, 0, 0, 2], [7, -1, 1, 2], [7.5, 0, 0, 2]]},
        {"leader.trajectory": "waypoints", "leader.waypoints": [[2, 0, 0, 0], [4, 0, 1, 0], [5, -1, 1, 0]]},
    ],
    ids=["ramp-west", "ramp-climb", "circle-cw", "circle-constant", "waypoints-reversals", "waypoints-late"],
)
def test_the_leaders_yaw_agrees_with_the_reference_trajectory(leader):
    """The leader (no delay) tracks its trajectory's yaw and yaw rate (section 5, "Leader trajectories")."""
    overrides = {"leader.yaw": "along_path", **leader, "sim.duration": 8.0}
    fast = quadform.run_formation("tuned", overrides=overrides)
    want = np.array([ref.leader_reference(fast.scenario["leader"], t)[[9, 10]] for t in fast.t])
    assert _max_diff("leader psi_ref", fast.reference[:, 0, 8], want[:, 0]) < TOL_LEADER_YAW
    assert _max_diff("leader r_ref", fast.reference[:, 0, 11], want[:, 1]) < TOL_LEADER_YAW


def _same_metrics(a, b, path="metrics"):
    """Nested dicts/lists equal, numbers to 1e-12 (relative above 1), None where the other has None."""
    if isinstance(a, dict):
        assert a.keys() == b.keys(), path
        for k in a:
            _same_metrics(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            _same_metrics(x, y, f"{path}[{i}]")
    elif a is None or b is None or isinstance(a, (bool, str)):
        assert a == b, f"{path}: {a!r} != {b!r}"
    else:
        assert a == pytest.approx(b, rel=1e-12, abs=1e-12), path


@pytest.mark.parametrize(
    "preset, failure, overrides",
    [
        ("tuned", None, {}),
        ("tuned", 20.0, {}),                                          # a new leader: a third pair, four intervals
        ("paper", None, {}),                                          # diverges at 27.2 s: the second interval ends there
        ("tuned", None, {"events.link_outages": [[3, 20.0, 22.0]]}),
        ("tuned", None, {"noise.position_std": 0.01, "link.loss_probability": 0.3, "link.jitter_max": 0.3}),
    ],
)
def test_formation_metrics_of_the_engine_agree_with_the_numpy_metrics(preset, failure, overrides):
    """The compiled engine's formation metrics against the NumPy ones computed from the run's own arrays."""
    from quadform.reference.metrics import formation_metrics

    r = quadform.run_formation(preset, leader_failure_at=failure, overrides=overrides)
    sc = r.core
    want = formation_metrics(r.t, r.separation, r.lam, r.lam_ref, r.leader, [iv.t0 for iv in sc.schedule],
                             [v.delay for v in sc.vehicles], sc.sim.duration, r.diverged_at, r.metrics["failed_at"])
    _same_metrics({k: r.metrics[k] for k in want}, want)
    assert len(r.metrics["pairs"]) == (3 if failure else 2)


# ---------------------------------------------------------------- formation.predictor = "smith" (section 5)

#: The Smith predictor at the gain the tuned preset flies it with (explicit, whatever the preset's default).
_SMITH = {"formation.predictor": "smith", "formation.k": [0.8] * 4}
#: Measured (50 s runs; the tuned preset's acceleration_feedforward "rate", leader_feedforward "reference" on
#: its ramp): at the paper's delays state 1.1e-13, reference 1.8e-14, control 5.5e-13, lam 1.5e-14; at 3x the
#: delays state 1.4e-13, reference 2.0e-14, control 5.3e-13, lam 1.3e-14; with the leader failing at 20 s state
#: 8.2e-14, reference 1.8e-14, control 3.7e-13, lam 7.1e-15.
TOL_SIM2_SMITH = {"state": 2e-12, "reference": 2e-13, "control": 1e-11, "lam": 2e-13}
#: The leader circling (radius 5 m, 0.4 rad/s, yaw constant) with "smith" and leader_feedforward "reference",
#: so that g_then (the trajectory at t_k + tau_i - tau_L) differs from g (50 s): state 9.0e-14, reference 1.3e-14,
#: control 2.2e-13, lam 9.8e-15.
TOL_SIM2_SMITH_CIRCLE = {"state": 1e-12, "reference": 2e-13, "control": 5e-12, "lam": 1e-13}


@pytest.mark.parametrize(
    "tau_scale, failure",
    [(1.0, None), (3.0, None), (1.0, 20.0)],
    ids=["paper-delays", "tau-x3", "leader-failure-20s"],
)
def test_simulation2_with_the_smith_predictor_agrees(tau_scale, failure):
    fast = quadform.run_formation("tuned", overrides=_SMITH, tau_scale=tau_scale, leader_failure_at=failure)
    assert fast.predictor == "smith" and fast.scenario["formation"]["predictor"] == "smith"
    slow = ref.simulate_formation(fast.scenario, leader_failure_at=failure)  # the scenario's predictor
    _compare_formation(fast, slow, TOL_SIM2_SMITH)
    if failure is not None:
        assert slow["failure_step"] is not None and np.any(fast.leader != 0)
    if tau_scale != 1.0:
        np.testing.assert_array_equal(slow["delay_steps"], [0, 45, 30])


def test_simulation2_with_the_smith_predictor_and_a_circling_leader_agrees():
    """"smith" with leader_feedforward = "reference" on a circle: the law's g_then is the leader's trajectory
    tau_i - tau_L ahead, not g (a reference using g there differs from the engine's references by 0.12 within
    the first second)."""
    overrides = {"leader.trajectory": "circle", "leader.radius": 5.0, "leader.angular_rate": 0.4,
                 "leader.center": [-5.0, 0.0, 2.0], "formation.predictor": "smith",
                 "formation.leader_feedforward": "reference"}
    fast = quadform.run_formation("tuned", overrides=overrides)
    slow = ref.simulate_formation(fast.scenario, predictor=fast.predictor)
    _compare_formation(fast, slow, TOL_SIM2_SMITH_CIRCLE)
