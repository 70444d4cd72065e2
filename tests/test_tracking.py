"""Simulation 1: what the paper shows (ESO rejects the gusts, yaw untouched) and what the tuned preset adds."""

import numpy as np
import pytest
import quadform


def test_result_object_has_the_documented_arrays(sim1):
    r = sim1[("paper", True)]
    n = r.t.size
    assert n == 3001
    assert r.state.shape == (n, 12) and r.reference.shape == (n, 12)
    assert r.control.shape == (n, 4) and r.rotor_speed.shape == (n, 4)
    assert r.diverged is False and r.diverged_at is None
    assert np.all(np.isfinite(r.state))
    m = r.metrics
    assert m["preset"] == "paper" and m["eso"] is True and m["diverged"] is False and m["diverged_at"] is None
    assert set(m["axes"]) == {"x", "y", "z", "psi"}
    assert set(m["axes"]["x"]) == {"settling_time_2pct", "p2p_ss", "max_abs_ss", "rms"}
    for key in ("max_tilt_deg", "thrust_min", "thrust_max", "rotor_limit_hits"):
        assert key in m
    np.testing.assert_allclose(r.reference[-1, [0, 1, 2]], [3.0, 2.0, 2.0])
    assert r.reference[-1, 8] == pytest.approx(np.radians(10.0))


def test_paper_with_eso_rejects_the_gusts(sim1):
    with_eso, without = sim1[("paper", True)].metrics, sim1[("paper", False)].metrics
    assert not with_eso["diverged"] and not without["diverged"]
    for axis in ("x", "y"):
        assert with_eso["axes"][axis]["p2p_ss"] <= 0.04
        assert without["axes"][axis]["p2p_ss"] >= 2.5 * with_eso["axes"][axis]["p2p_ss"]


def test_yaw_is_unaffected_by_the_gusts(sim1):
    for key in sim1:
        psi = sim1[key].metrics["axes"]["psi"]
        assert psi["p2p_ss"] < 1e-6 and psi["max_abs_ss"] < 1e-6  # degrees


def test_tuned_meets_its_targets(sim1):
    m = sim1[("tuned", True)].metrics
    assert not m["diverged"]
    for axis in ("x", "y", "z"):
        assert m["axes"][axis]["p2p_ss"] <= 0.01, axis
    assert m["axes"]["x"]["settling_time_2pct"] <= 8.0
    assert m["max_tilt_deg"] <= 20.0
    assert m["rotor_limit_hits"] == 0


def test_substeps_change_the_plant_accuracy_only_slightly():
    one = quadform.run_tracking("tuned", overrides={"sim.plant_substeps": 1})
    ten = quadform.run_tracking("tuned", overrides={"sim.plant_substeps": 10})
    assert np.max(np.abs(one.state[:, :3] - ten.state[:, :3])) < 1e-3
