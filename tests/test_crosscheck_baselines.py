"""Whole runs of the compiled engine against the independent NumPy reference for the baseline controllers
(docs/algorithm.md section 7): ``control.kind = "ladrc"`` and ``"pid"``, Simulation 1 of the tuned preset and a
shortened tuned formation, every recorded array compared over the whole run.

The gains are given as explicit overrides (``control.ladrc.*``, ``control.pid.*``), so that these runs depend on
no default of either side (the reference has none: it refuses a baseline whose section lacks a field).  Both
implementations were written from the contract separately; the reference never reads the C++.
"""

import numpy as np
import pytest
import quadform
from quadform import reference as ref

#: The gains of these cross-checks (those of tests/test_reference_baselines.py).
LADRC = {"omega_c_xy": 1.5, "omega_o_xy": 6.0, "omega_c_z": 5.0, "omega_o_z": 20.0, "omega_c_att": 10.0,
         "omega_o_att": 40.0, "omega_c_psi": 5.0, "omega_o_psi": 20.0}
PID = {"kp_pos_xy": 0.95, "kp_vel_xy": 1.8, "ki_vel_xy": 0.4, "kd_vel_xy": 0.2, "kp_pos_z": 1.0, "kp_vel_z": 4.0,
       "ki_vel_z": 2.0, "kd_vel_z": 0.0, "vel_int_max": 5.0, "kp_att": 6.5, "kp_yaw": 2.8, "rate_max_deg": 220.0,
       "kp_rate_rp": 25.0, "ki_rate_rp": 40.0, "kd_rate_rp": 0.3, "kp_rate_yaw": 10.0, "ki_rate_yaw": 5.0,
       "kd_rate_yaw": 0.0, "rate_int_max": 30.0, "d_cutoff_hz": 20.0}
GAINS = {"ladrc": LADRC, "pid": PID}

SENSORS = {"sensors.position_std": 0.01, "sensors.velocity_std": 0.02, "sensors.attitude_std_deg": 0.5,
           "sensors.rate_std_deg": 1.0}

#: Tolerances (state and measured [m, m/s, rad, rad/s], rotor speed [rad/s], applied wrench [N, N m]), about 10 x
#: the largest difference measured (pytest -s prints them) when the engine first had control.kind: Simulation 1
#: 8.6e-14 / 9.2e-12 / 3.5e-13 (ladrc with ESO, tilt-limited and noisy cases), Simulation 2 3.2e-13 / 6.3e-12 /
#: 4.9e-13 (ladrc).
TOL_TRACKING = (1e-12, 1e-10, 5e-12)
TOL_FORMATION = (5e-12, 1e-10, 1e-11)


def _overrides(kind, **extra):
    """``control.kind`` and every field of its section, explicitly."""
    return {"control.kind": kind, **{f"control.{kind}.{k}": v for k, v in GAINS[kind].items()}, **extra}


def _max_diffs(fast, slow):
    return (
        float(np.max(np.abs(fast.state - slow["state"]))),
        float(np.max(np.abs(fast.measured - slow["measured"]))),
        float(np.max(np.abs(fast.rotor_speed - slow["rotor_speed"]))),
        float(np.max(np.abs(fast.control - slow["control"]))),
    )


def _ran_the_gains(fast, kind):
    """The compiled run flew ``kind`` with exactly the gains given (the overrides took)."""
    control = fast.scenario["control"]
    assert control["kind"] == kind
    for field, value in GAINS[kind].items():
        assert control[kind][field] == value, f"control.{kind}.{field}"


#: Simulation 1 cases (overrides of the tuned preset besides the kind and its gains).
TRACKING_CASES = {
    "tuned": {"sim.duration": 12.0},
    # yaw across +-pi: the wrap of the LADRC's psi channel and of the PID's yaw error
    "yaw_wrap": {"sim.duration": 6.0, "initial.attitude_deg": [2.0, -3.0, 170.0], "reference.psi_deg": -170.0},
    # the saturations (the PID's conditional integration): the tilt limit (about half of the rows, all kinds),
    # then the rotor limit (thrust-to-weight 1.13: 20 to 130 saturated rows in the reference, by kind)
    "tilt_limited": {"sim.duration": 6.0, "control.tilt_max_deg": 4.0},
    "rotor_limited": {"sim.duration": 6.0, "plant.rotor_speed_max": 225.0},
    # noisy measurements (the PID's filtered derivatives; the observers on noise)
    "sensors": {"sim.duration": 6.0, "sim.seed": 2, **SENSORS},
}


@pytest.mark.parametrize("case", list(TRACKING_CASES))
@pytest.mark.parametrize("kind, eso", [("ladrc", True), ("ladrc", False), ("pid", True)])
def test_simulation1_with_a_baseline_agrees_with_the_reference(kind, eso, case):
    fast = quadform.run_tracking("tuned", eso=eso, overrides=_overrides(kind, **TRACKING_CASES[case]))
    _ran_the_gains(fast, kind)
    slow = ref.simulate_tracking(fast.scenario, eso=eso)
    assert fast.state.shape == slow["state"].shape == fast.measured.shape
    d_state, d_meas, d_rotor, d_control = _max_diffs(fast, slow)
    print(f"Simulation 1, {kind}, eso={eso}, {case}: state {d_state:.1e}, measured {d_meas:.1e}, "
          f"rotor {d_rotor:.1e}, wrench {d_control:.1e}")
    tol_state, tol_rotor, tol_control = TOL_TRACKING
    assert d_state < tol_state and d_meas < tol_state
    assert d_rotor < tol_rotor and d_control < tol_control
    np.testing.assert_allclose(fast.reference, slow["reference"], rtol=0, atol=tol_state)
    np.testing.assert_array_equal(fast.t, slow["t"])
    assert fast.diverged_at == slow["diverged_at"] is None


def test_the_pid_ignores_eso_in_the_engine_too():
    with_eso = quadform.run_tracking("tuned", eso=True, overrides=_overrides("pid", **{"sim.duration": 3.0}))
    without = quadform.run_tracking("tuned", eso=False, overrides=_overrides("pid", **{"sim.duration": 3.0}))
    np.testing.assert_array_equal(with_eso.state, without.state)


@pytest.mark.parametrize("kind", ["ladrc", "pid"])
def test_simulation2_with_a_baseline_agrees_with_the_reference(kind):
    """The tuned formation shortened to 12 s (the first formation switch at 15 s is not reached; the vehicles
    fly the fed-forward references of the ground station from their 5 m offsets)."""
    fast = quadform.run_formation("tuned", overrides=_overrides(kind, **{"sim.duration": 12.0}))
    _ran_the_gains(fast, kind)
    slow = ref.simulate_formation(fast.scenario)
    assert fast.state.shape == slow["state"].shape
    d_state, d_meas, d_rotor, d_control = _max_diffs(fast, slow)
    print(f"Simulation 2, {kind}: state {d_state:.1e}, measured {d_meas:.1e}, rotor {d_rotor:.1e}, "
          f"wrench {d_control:.1e}")
    tol_state, tol_rotor, tol_control = TOL_FORMATION
    assert d_state < tol_state and d_meas < tol_state
    assert d_rotor < tol_rotor and d_control < tol_control
    assert np.max(np.abs(fast.reference - slow["reference"])) < tol_state
    np.testing.assert_allclose(fast.lam, slow["lam"], rtol=0, atol=tol_state)  # NaN where the reference has NaN
    np.testing.assert_allclose(fast.lam_ref, slow["lam_ref"], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(fast.leader, slow["leader"])
    np.testing.assert_array_equal(fast.t, slow["t"])
    assert fast.diverged_at == slow["diverged_at"] is None
