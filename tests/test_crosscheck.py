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
#: state 3.7e-13, reference 4.3e-14, control 5.5e-13, lam 1.2e-14.
TOL_SIM2 = {"state": 5e-12, "reference": 5e-13, "control": 1e-11, "lam": 2e-13}
#: The paper formation over t <= 15 s (it diverges at 27.2 s and the runs part well before): state 1.4e-8.
TOL_SIM2_PAPER_EARLY = {"state": 2e-7}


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
