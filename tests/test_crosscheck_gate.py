"""Whole runs of the compiled engine against the independent NumPy reference for the rules of docs/algorithm.md
added with the measurement gate: the gate of section 3 step 0 (for every ``control.kind``), the divergence on the
tracking error and ``sim.record_every`` (section 4), the leader's leash (section 5).

Every recorded array is compared over the whole run, and so are the gate's counts (``gate_rejections``,
``gate_reinits``; Simulation 2: summed over the vehicles).  The comparison helpers are those of the earlier
cross-checks (tests/test_crosscheck_baselines.py for Simulation 1, tests/test_crosscheck_truth.py for Simulation 2),
and so are Simulation 2's tolerances; Simulation 1's are its own (:data:`TOL_TRACKING`: with the normals by
inversion of issue 13 the LADRC's noisy run agrees to 1.2e-12 m, past the noiseless baselines' 1e-12).  The fields these runs set are also given to the reference explicitly (besides the engine's
``.scenario``), and the engine's ``.scenario`` is checked to have taken them.
"""

import math

import numpy as np
import pytest
import quadform
from quadform import reference as ref
from quadform.reference.metrics import formation_metrics
from test_crosscheck import _same_metrics
from test_crosscheck_baselines import SENSORS, _max_diffs, _overrides
from test_crosscheck_truth import TOL_FORMATION

TOL_FORMATION_ONE = TOL_FORMATION["one"]
#: Simulation 1 with the gate under noise: the LADRC's run agrees to 1.2e-12 m and 1.7e-10 rad/s (every other case
#: to 1.1e-13 m and 2.5e-11 rad/s), past the noiseless baselines' (1e-12, 1e-10, 5e-12).
TOL_TRACKING = (3e-12, 5e-10, 1e-11)


def _engine_counts(result):
    """``(gate_rejections, gate_reinits)`` of a compiled run."""
    return result.gate_rejections, result.gate_reinits


def _took(fast, overrides):
    """The compiled run flew exactly the fields given (dotted paths into its ``.scenario``)."""
    for path, value in overrides.items():
        node = fast.scenario
        for part in path.split("."):
            node = node[int(part)] if isinstance(node, list) else node[part]
        assert node == value, path


def _compare_tracking(fast, slow, label):
    assert fast.state.shape == slow["state"].shape == fast.measured.shape
    d_state, d_meas, d_rotor, d_control = _max_diffs(fast, slow)
    print(f"{label}: state {d_state:.1e}, measured {d_meas:.1e}, rotor {d_rotor:.1e}, wrench {d_control:.1e}; "
          f"gate {slow['gate_rejections']} rejections, {slow['gate_reinits']} re-initialisations")
    tol_state, tol_rotor, tol_control = TOL_TRACKING
    assert d_state < tol_state and d_meas < tol_state
    assert d_rotor < tol_rotor and d_control < tol_control
    np.testing.assert_allclose(fast.reference, slow["reference"], rtol=0, atol=tol_state)
    np.testing.assert_array_equal(fast.t, slow["t"])
    assert fast.diverged_at == slow["diverged_at"]
    assert _engine_counts(fast) == (slow["gate_rejections"], slow["gate_reinits"])


def _compare_formation(fast, slow, label):
    assert fast.state.shape == slow["state"].shape
    d_state, d_meas, d_rotor, d_control = _max_diffs(fast, slow)
    print(f"{label}: state {d_state:.1e}, measured {d_meas:.1e}, rotor {d_rotor:.1e}, wrench {d_control:.1e}; "
          f"gate {slow['gate_rejections']} rejections, {slow['gate_reinits']} re-initialisations")
    tol_state, tol_rotor, tol_control = TOL_FORMATION_ONE
    assert d_state < tol_state and d_meas < tol_state
    assert d_rotor < tol_rotor and d_control < tol_control
    assert np.max(np.abs(fast.reference - slow["reference"])) < tol_state
    np.testing.assert_allclose(fast.lam, slow["lam"], rtol=0, atol=tol_state)  # NaN where the reference has NaN
    np.testing.assert_allclose(fast.lam_ref, slow["lam_ref"], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(fast.leader, slow["leader"])
    np.testing.assert_array_equal(fast.failsafe, slow["failsafe"])
    np.testing.assert_array_equal(fast.t, slow["t"])
    assert fast.diverged_at == slow["diverged_at"]
    assert _engine_counts(fast) == (slow["gate_rejections"], slow["gate_reinits"])


# ------------------------------------------------------------------------------------ (a) the gate, Simulation 1

#: Runs in which the gate rejects samples: "noisy" and "tight" without a re-initialisation (a component is
#: never rejected 20 steps in a row), "reinit" with some (3 in a row).
GATE_CASES = {
    # large position noise against the default gate of 1 m
    "noisy": {"sim.duration": 6.0, "sim.seed": 2, "sensors.position_std": 0.35},
    # the default small noise against a 2 cm position gate
    "tight": {"sim.duration": 6.0, "sim.seed": 2, **SENSORS, "control.gate.position": 0.02},
    # and re-initialisations after 3 rejections in a row
    "reinit": {"sim.duration": 6.0, "sim.seed": 2, **SENSORS, "control.gate.position": 0.02,
               "control.gate.reinit_after": 3},
}


@pytest.mark.parametrize("case", list(GATE_CASES))
@pytest.mark.parametrize("kind", ["adrc", "ladrc", "pid"])
def test_simulation1_with_gate_rejections_agrees_with_the_reference(kind, case):
    overrides = GATE_CASES[case] if kind == "adrc" else _overrides(kind, **GATE_CASES[case])
    fast = quadform.run_tracking("tuned", eso=True, overrides=overrides)
    _took(fast, overrides)
    slow = ref.simulate_tracking({**fast.scenario, **overrides}, eso=True)
    assert slow["gate_rejections"] > 0 and (case != "reinit" or slow["gate_reinits"] > 0)  # the gate acts
    _compare_tracking(fast, slow, f"Simulation 1, {kind}, {case}")


# ------------------------------------------------------------------------------------ (b) the leader's leash

#: The leader's link (vehicle 1) out from 1 s to 11 s: it holds its position while its ramp runs on 5.4 m; the
#: leash (1 m in the tuned preset) brings it back (the reference: max tilt 22.2 deg; 52 deg without the leash).
LEADER_OUTAGE = {"sim.duration": 14.0, "events.link_outages": [[1, 1.0, 11.0]]}


def test_simulation2_with_the_leaders_leash_agrees_with_the_reference():
    fast = quadform.run_formation("tuned", overrides=LEADER_OUTAGE)
    _took(fast, LEADER_OUTAGE)
    slow = ref.simulate_formation({**fast.scenario, **LEADER_OUTAGE})
    assert slow["failsafe"][:, 0].any()
    lead = np.linalg.norm(slow["reference"][:, 0, 0:3] - slow["state"][:, 0, 0:3], axis=1)
    assert np.max(lead[slow["t"] >= 11.0 - 1e-9]) > 1.0 - 1e-9  # the leader's leash binds
    _compare_formation(fast, slow, "Simulation 2, the leader's link out 1-11 s")
    assert fast.metrics["collisions"] == slow["collisions"]


def test_simulation2_with_gate_rejections_agrees_with_the_reference():
    """Every vehicle's sensors noisy, a 2 cm position gate, re-initialised after 3 rejections in a row: the counts
    summed over the three vehicles."""
    overrides = {"sim.duration": 6.0, "sim.seed": 2, **SENSORS, "control.gate.position": 0.02,
                 "control.gate.reinit_after": 3}
    fast = quadform.run_formation("tuned", overrides=overrides)
    _took(fast, overrides)
    slow = ref.simulate_formation({**fast.scenario, **overrides})
    assert slow["gate_rejections"] > 0 and slow["gate_reinits"] > 0
    _compare_formation(fast, slow, "Simulation 2, 2 cm position gate")


# ------------------------------------------------------------------------------------ (c) record_every, divergence


RECORD_CASES = {
    # N = 603: rows 0, 5, ..., 600 and 603
    "tuned": {"sim.duration": 6.03, "sim.record_every": 5},
    # from 0.2 m down to -1 m: the ground violation is found on the recorded rows (every 7th), not between them
    "sink": {"sim.duration": 3.0, "sim.record_every": 7, "initial.position": [3.0, 2.0, 0.2],
             "reference.position": [3.0, 2.0, -1.0]},
}


@pytest.mark.parametrize("case", list(RECORD_CASES))
def test_simulation1_record_every_agrees_with_the_reference(case):
    overrides = RECORD_CASES[case]
    fast = quadform.run_tracking("tuned", overrides=overrides)
    _took(fast, overrides)
    slow = ref.simulate_tracking({**fast.scenario, **overrides})
    n, every = int(round(overrides["sim.duration"] / 0.01)), overrides["sim.record_every"]
    assert len(slow["t"]) == n // every + (1 if n % every == 0 else 2)
    _compare_tracking(fast, slow, f"Simulation 1, record_every = {every}, {case}")
    assert fast.metrics["ground_violation_at"] == slow["ground_violation_at"]
    if case == "sink":
        assert slow["ground_violation_at"] is not None


def test_a_diverging_run_with_record_every_agrees_on_its_last_row():
    overrides = {"sim.duration": 3.0, "sim.record_every": 5, "plant.rotor_speed_max": 212.0,
                 "initial.rates": [30.0, 0.0, 0.0]}
    fast = quadform.run_tracking("paper", overrides=overrides)
    slow = ref.simulate_tracking({**fast.scenario, **overrides})
    assert fast.diverged and slow["diverged_at"] is not None
    assert fast.diverged_at == pytest.approx(slow["diverged_at"]) == pytest.approx(fast.t[-1])
    assert fast.state.shape == slow["state"].shape
    assert np.max(np.abs(fast.state - slow["state"])) < 1e-6


def test_a_hover_2_km_out_is_not_diverged_in_either():
    overrides = {"sim.duration": 3.0, "initial.position": [2000.0, 0.0, 2.0], "reference.position": [2000.0, 0.0, 2.0]}
    fast = quadform.run_tracking("tuned", overrides=overrides)
    slow = ref.simulate_tracking({**fast.scenario, **overrides})
    assert slow["diverged_at"] is None and not fast.diverged
    _compare_tracking(fast, slow, "Simulation 1, a hover at x = 2 km")


def test_simulation2_record_every_agrees_with_the_reference():
    """The tuned formation to 16.03 s (across the switch at 15 s), every 5th row; the collisions are counted on the
    recorded rows (every row within 100 m) and the engine's formation metrics are the NumPy ones of those rows."""
    overrides = {"sim.duration": 16.03, "sim.record_every": 5, "sim.collision_distance": 100.0}
    fast = quadform.run_formation("tuned", overrides=overrides)
    _took(fast, overrides)
    slow = ref.simulate_formation({**fast.scenario, **overrides})
    assert len(slow["t"]) == 1603 // 5 + 2
    _compare_formation(fast, slow, "Simulation 2, record_every = 5")
    assert fast.metrics["collisions"] == slow["collisions"] == len(slow["t"])
    sc = fast.core
    want = formation_metrics(fast.t, fast.separation, fast.lam, fast.lam_ref, fast.leader,
                             [iv.t0 for iv in sc.schedule], [v.delay for v in sc.vehicles], sc.sim.duration,
                             fast.diverged_at, fast.metrics["failed_at"])
    _same_metrics({k: fast.metrics[k] for k in want}, want)
    assert math.isfinite(fast.metrics["min_separation"])
