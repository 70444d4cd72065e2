"""Whole runs of the compiled engine against the independent NumPy reference in the truth world
(docs/algorithm.md section 6): each effect on its own, then all together, for Simulation 1 and Simulation 2.

Both implementations draw the same numbers (the portable SplitMix64 streams of section 6), so the runs agree to
rounding, not only statistically.  The tolerances are about 100 times the largest difference measured over the
whole run when these tests were written (printed with ``pytest -s``); none of these runs is long enough for the
floating-point differences to grow beyond that.
"""

import math

import numpy as np
import pytest
import quadform
from quadform import reference as ref
from quadform.reference.metrics import formation_metrics, ground_violation_at

SENSORS = {"sensors.position_std": 0.01, "sensors.velocity_std": 0.02, "sensors.attitude_std_deg": 0.5,
           "sensors.rate_std_deg": 1.0}

#: One effect of section 6 at a time (overrides of the tuned presets).
EFFECTS = {
    "mass_scale": {"truth.mass_scale": 1.3},
    "inertia_scale": {"truth.inertia_scale": [1.5, 1.5, 1.5]},
    "spread": {"truth.spread": 0.2, "sim.seed": 7},
    "motor_lag": {"truth.motor_time_constant": 0.03},
    "drag_constant_wind": {"truth.drag": [0.1, 0.1, 0.1], "wind.model": "constant", "wind.mean": [2.0, 0.0, 0.0]},
    "dryden_wind": {"truth.drag": [0.1, 0.1, 0.1], "wind.model": "dryden", "wind.mean": [2.0, 0.0, 0.0],
                    "wind.turbulence": 1.5},
    "independent_gusts": {"disturbance.independent": True, "sim.seed": 3},
    "sensors": SENSORS,
    "rigid_body": {"truth.dynamics": "rigid_body"},
}
#: All of them together (the seed of the spread).
EFFECTS["all"] = {**{k: v for effect in EFFECTS.values() for k, v in effect.items()}, "sim.seed": 7}

#: Largest differences measured (whole run), per simulation: (state and measured, rotor speed, applied wrench).
#: Simulation 1 (10 s): state <= 1e-13, rotor <= 2e-12, wrench <= 2e-13 for every case.
#: Simulation 2 (12 s): state <= 7e-13, rotor <= 9e-12, wrench <= 4e-13 per effect; all together 1.3e-12, 3.1e-10,
#: 2.3e-12.
TOL_TRACKING = (1e-11, 1e-9, 1e-11)
TOL_FORMATION = {"one": (1e-10, 1e-9, 1e-10), "all": (1e-10, 3e-8, 3e-10)}


def test_the_engines_streams_draw_the_references_numbers_bit_for_bit():
    """Section 6's portable streams: the engine's uniforms and normals (AS 241 on one output each) are the
    reference's exactly, over every purpose and a few vehicles and seeds (200,000 normals: about 30,000 in the
    tails). The engine keeps the normals' arithmetic unfused whatever its flags allow (random.hpp)."""
    for seed, vehicle, purpose in [(0, 0, 3), (7, 2, 2), (-5, 9999, 0), (2**62, 1, 1)]:
        key = ref.vehicle_stream_key(seed, vehicle, purpose)
        u = quadform._core.vehicle_stream_uniforms(seed, vehicle, purpose, 1000)
        assert np.array_equal(u, ref.Stream(key).uniforms(1000))
        n = quadform._core.vehicle_stream_normals(seed, vehicle, purpose, 50_000)
        mine = ref.Stream(key).normals(50_000)
        assert np.array_equal(n, mine), int(np.sum(n != mine))
    with pytest.raises(ValueError, match="purpose = 4 is out of range"):
        quadform._core.vehicle_stream_normals(0, 0, 4, 1)


def _max_diffs(fast, slow):
    return (
        float(np.max(np.abs(fast.state - slow["state"]))),
        float(np.max(np.abs(fast.measured - slow["measured"]))),
        float(np.max(np.abs(fast.rotor_speed - slow["rotor_speed"]))),
        float(np.max(np.abs(fast.control - slow["control"]))),
    )


@pytest.fixture(scope="module")
def nominal_tracking():
    return quadform.run_tracking("tuned", eso=True, overrides={"sim.duration": 10.0})


@pytest.fixture(scope="module")
def nominal_formation():
    return quadform.run_formation("tuned", overrides={"sim.duration": 12.0})


@pytest.mark.parametrize("effect", list(EFFECTS))
def test_simulation1_in_the_truth_world_agrees_with_the_reference(effect, nominal_tracking):
    fast = quadform.run_tracking("tuned", eso=True, overrides={**EFFECTS[effect], "sim.duration": 10.0})
    slow = ref.simulate_tracking(fast.scenario, eso=True)
    assert fast.state.shape == slow["state"].shape == fast.measured.shape
    d_state, d_meas, d_rotor, d_control = _max_diffs(fast, slow)
    print(f"Simulation 1, {effect}: state {d_state:.1e}, measured {d_meas:.1e}, rotor {d_rotor:.1e}, "
          f"wrench {d_control:.1e}")
    tol_state, tol_rotor, tol_control = TOL_TRACKING
    assert d_state < tol_state and d_meas < tol_state
    assert d_rotor < tol_rotor and d_control < tol_control
    np.testing.assert_array_equal(fast.t, slow["t"])
    assert fast.diverged_at == slow["diverged_at"]
    assert fast.metrics["ground_violation_at"] == slow["ground_violation_at"]
    # the effect is on: the run is not the nominal one
    assert np.max(np.abs(fast.state - nominal_tracking.state)) > 1e-4
    if "sensors.position_std" in EFFECTS[effect]:
        assert np.max(np.abs(fast.measured - fast.state)[:, 0:3]) > 0.01
    else:
        np.testing.assert_array_equal(fast.measured, fast.state)


#: Corners of section 6 flown by Simulation 1 only (cheap): the Dryden axes with a 3-D mean and at another
#: altitude, no mean (e_u = earth x, V = 1 m/s), no turbulence; sub-steps with the motor lag and the rigid body
#: (stage times); the rigid body yawing through +-pi (psi unwrapped); the mixer's true k_T, k_d, l; no ESO.
CORNERS = {
    "dryden_3d_mean": ({"truth.drag": [0.1, 0.2, 0.3], "wind.model": "dryden", "wind.mean": [1.5, -2.0, 0.5],
                        "wind.turbulence": 2.3, "wind.altitude": 50.0}, True),
    "dryden_no_mean": ({"truth.drag": [0.1, 0.1, 0.1], "wind.model": "dryden", "wind.turbulence": 1.0}, True),
    "dryden_calm": ({"truth.drag": [0.1, 0.1, 0.1], "wind.model": "dryden", "wind.mean": [1.0, 1.0, 0.0]}, True),
    "substeps_lag_rigid": ({"sim.plant_substeps": 3, "truth.motor_time_constant": 0.05, "truth.dynamics": "rigid_body",
                            "truth.drag": [0.1, 0.1, 0.1], "wind.model": "constant", "wind.mean": [1.0, 2.0, 0.0]}, True),
    "rigid_yaw_through_pi": ({"truth.dynamics": "rigid_body", "initial.attitude_deg": [15.0, -12.0, 170.0],
                              "reference.psi_deg": -170.0, "initial.rates": [1.0, -1.0, 2.0]}, True),
    "mixer_scales": ({"truth.thrust_coefficient_scale": 0.8, "truth.drag_torque_coefficient_scale": 1.4,
                      "truth.arm_length_scale": 1.2}, True),
    "spread_sensors_no_eso": ({"truth.spread": 0.3, "sim.seed": 11, "sensors.position_std": 0.005}, False),
}


@pytest.mark.parametrize("corner", list(CORNERS))
def test_simulation1_corners_of_the_truth_world_agree(corner):
    overrides, eso = CORNERS[corner]
    fast = quadform.run_tracking("tuned", eso=eso, overrides={**overrides, "sim.duration": 8.0})
    slow = ref.simulate_tracking(fast.scenario, eso=eso)
    assert fast.state.shape == slow["state"].shape
    d_state, d_meas, d_rotor, d_control = _max_diffs(fast, slow)
    print(f"Simulation 1, {corner}: state {d_state:.1e}, rotor {d_rotor:.1e}")  # <= 3e-14, <= 5e-12
    tol_state, tol_rotor, tol_control = TOL_TRACKING
    assert d_state < tol_state and d_meas < tol_state and d_rotor < tol_rotor and d_control < tol_control
    assert fast.diverged_at == slow["diverged_at"] is None
    if corner == "rigid_yaw_through_pi":
        assert np.max(slow["state"][:, 8]) > math.pi  # psi went on through pi, continuously
        assert np.max(np.abs(np.diff(slow["state"][:, 8]))) < 0.1


@pytest.mark.parametrize("effect", list(EFFECTS))
def test_simulation2_in_the_truth_world_agrees_with_the_reference(effect, nominal_formation):
    fast = quadform.run_formation("tuned", overrides={**EFFECTS[effect], "sim.duration": 12.0})
    slow = ref.simulate_formation(fast.scenario)
    assert fast.state.shape == slow["state"].shape == fast.measured.shape
    d_state, d_meas, d_rotor, d_control = _max_diffs(fast, slow)
    print(f"Simulation 2, {effect}: state {d_state:.1e}, measured {d_meas:.1e}, rotor {d_rotor:.1e}, "
          f"wrench {d_control:.1e}")
    tol_state, tol_rotor, tol_control = TOL_FORMATION["all" if effect == "all" else "one"]
    assert d_state < tol_state and d_meas < tol_state
    assert d_rotor < tol_rotor and d_control < tol_control
    assert np.max(np.abs(fast.reference - slow["reference"])) < 100 * tol_state
    np.testing.assert_allclose(fast.lam, slow["lam"], atol=tol_state)  # NaN where the reference has NaN
    np.testing.assert_array_equal(fast.leader, slow["leader"])
    np.testing.assert_allclose(fast.separation, slow["separation"], rtol=0, atol=tol_state)
    assert fast.metrics["collisions"] == slow["collisions"]
    assert fast.metrics["ground_violation_at"] == slow["ground_violation_at"]
    assert fast.diverged_at == slow["diverged_at"]
    # "all" diverges at 4.82 s (6.97 s on the Box-Muller normals; the tuned k = 0.8; 0.7 does not)
    n = min(len(fast.t), len(nominal_formation.t))
    assert np.max(np.abs(fast.state[:n] - nominal_formation.state[:n])) > 1e-4  # the effect is on


def test_simulation2_leader_failure_with_sensors_and_spread_agrees():
    """The failed leader holds what it measures; the new pairs start from the measurements of that step."""
    overrides = {**SENSORS, "truth.spread": 0.2, "sim.seed": 4, "sim.duration": 12.0}
    fast = quadform.run_formation("tuned", leader_failure_at=6.0, overrides=overrides)
    slow = ref.simulate_formation(fast.scenario, leader_failure_at=6.0)
    assert fast.state.shape == slow["state"].shape
    d_state = float(np.max(np.abs(fast.state - slow["state"])))
    print(f"Simulation 2, leader failure with sensors and spread: state {d_state:.1e}")  # 6.7e-10
    assert d_state < 1e-7
    np.testing.assert_array_equal(fast.leader, slow["leader"])
    assert slow["failure_step"] == 600 and fast.new_leader == slow["leader"][-1] + 1
    # the failed leader's reference is the position it measured at the failure step, not its true one
    k = slow["failure_step"]
    np.testing.assert_array_equal(slow["reference"][k:, 0, 0:3], np.tile(slow["measured"][k, 0, 0:3], (len(slow["t"]) - k, 1)))
    assert np.max(np.abs(slow["measured"][k, 0, 0:3] - slow["state"][k, 0, 0:3])) > 1e-4
    np.testing.assert_allclose(fast.reference[k:, 0], slow["reference"][k:, 0], atol=1e-7)


def test_simulation2_link_outage_with_sensors_agrees():
    """The failsafe holds the measured position of the step it engages."""
    overrides = {**SENSORS, "sim.duration": 12.0, "events.link_outages": [[3, 4.0, 6.0]]}
    fast = quadform.run_formation("tuned", overrides=overrides)
    slow = ref.simulate_formation(fast.scenario)
    d_state = float(np.max(np.abs(fast.state - slow["state"])))
    print(f"Simulation 2, outage with sensors: state {d_state:.1e}")  # 6e-13
    assert d_state < 1e-10
    np.testing.assert_array_equal(fast.failsafe, slow["failsafe"])
    assert slow["failsafe"][:, 2].any()
    np.testing.assert_allclose(fast.reference, slow["reference"], atol=1e-8)


def test_ground_violation_of_simulation1_agrees():
    """A vehicle sent from 1 m to 1 m below the ground, with sensors and drag in a Dryden wind."""
    overrides = {**SENSORS, **EFFECTS["dryden_wind"], "sim.duration": 5.0, "initial.position": [0.0, 0.0, 1.0],
                 "reference.position": [0.0, 0.0, -1.0]}
    fast = quadform.run_tracking("tuned", eso=True, overrides=overrides)
    slow = ref.simulate_tracking(fast.scenario, eso=True)
    assert np.max(np.abs(fast.state - slow["state"])) < 1e-10
    assert slow["ground_violation_at"] is not None
    assert fast.metrics["ground_violation_at"] == slow["ground_violation_at"] == ground_violation_at(fast.t, fast.state)


def test_collisions_and_ground_violation_of_simulation2_agree():
    """Two vehicles start 0.3 m apart (collisions); with every effect on and seed 7 a vehicle touches the ground
    after taking off (at 4.73 s when this test was written)."""
    overrides = {**EFFECTS["all"], "sim.duration": 8.0, "vehicles.1.position": [0.3, 0.0, 0.0]}
    fast = quadform.run_formation("tuned", overrides=overrides)
    slow = ref.simulate_formation(fast.scenario)
    d_state = float(np.max(np.abs(fast.state - slow["state"])))
    print(f"Simulation 2, collisions and ground: state {d_state:.1e}, collisions {slow['collisions']}, "
          f"ground violation at {slow['ground_violation_at']}")
    assert d_state < 1e-8
    assert slow["collisions"] > 0 and fast.metrics["collisions"] == slow["collisions"]
    assert fast.metrics["ground_violation_at"] == slow["ground_violation_at"]
    # ... and the engine's metrics are the NumPy ones of its own arrays
    sc = fast.core
    want = formation_metrics(fast.t, fast.separation, fast.lam, fast.lam_ref, fast.leader,
                             [iv.t0 for iv in sc.schedule], [v.delay for v in sc.vehicles], sc.sim.duration,
                             fast.diverged_at, fast.metrics["failed_at"], state=fast.state,
                             collision_distance=sc.sim.collision_distance)
    assert fast.metrics["collisions"] == want["collisions"]
    assert fast.metrics["ground_violation_at"] == want["ground_violation_at"]
    assert fast.metrics["min_separation"] == pytest.approx(want["min_separation"], rel=1e-12)
    assert math.isclose(sc.sim.collision_distance, 0.48)
