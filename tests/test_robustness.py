"""Robustness: link faults and the failsafe against their targets, determinism, and property-based fuzzing
(finite outputs or a clean ValueError naming the field, never a crash)."""

import gc
import math

import numpy as np
import pytest
import quadform
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from quadform import _core

FAULTY = {"link.loss_probability": 0.3, "link.jitter_max": 0.3}


@pytest.mark.parametrize("burst", [1.0, 5.0])
def test_thirty_percent_loss_and_jitter_on_both_links(burst):
    r = quadform.run_formation("tuned", overrides={**FAULTY, "link.loss_burst_length": burst})
    assert not r.diverged
    for pair in r.metrics["pairs"]:
        for iv in pair["intervals"]:
            for axis in ("x", "y", "z"):
                assert iv["axes"][axis]["rms_last5"] <= 0.05, (pair["follower"], iv["t0"], axis)
    # The faults act: the vehicles fly on between packets (a fresh packet every step would make the
    # reference's velocity change every step).
    v = r.reference[:, 1, 3]
    assert np.mean(np.diff(v) == 0.0) > 0.2


def test_a_two_second_outage_engages_the_failsafe_and_the_follower_rejoins():
    r = quadform.run_formation("tuned", overrides={"events.link_outages": [[3, 20.0, 22.0]]})
    assert not r.diverged
    fs = np.flatnonzero(r.failsafe[:, 2])
    assert fs.size > 0 and not r.failsafe[:, 1].any()
    assert 20.4 < r.t[fs[0]] < 20.7          # timeout 0.5 s after the last packet
    assert 22.0 <= r.t[fs[-1]] < 22.2        # until the first packet after the outage (delay 0.1 s)
    err = np.linalg.norm((r.lam - r.lam_ref)[:, 2, :3], axis=1)
    window = (r.t >= 22.0) & (r.t < 30.0)
    outside = np.flatnonzero(window & (err > 0.1))
    back = r.t[outside[-1] + 1] - 22.0
    assert back <= 10.0
    # The failsafe holds: the vehicle's reference stays where it engaged.
    held = r.reference[fs, 2, :3]
    assert np.ptp(held[: fs.size // 2], axis=0).max() < 1e-12


def test_the_same_seed_gives_bitwise_identical_runs_whatever_the_threads():
    overrides = [{**FAULTY, "noise.position_std": 0.01, "sim.seed": s, "sim.duration": 15.0} for s in (1, 2, 3, 1)]
    one = quadform.run_batch("formation", "tuned", overrides, threads=1)
    two = quadform.run_batch("formation", "tuned", overrides, threads=2)
    for a, b in zip(one, two):
        for name in ("state", "reference", "control", "rotor_speed", "lam"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    np.testing.assert_array_equal(one[0].state, one[3].state)  # same seed, same run
    assert not np.array_equal(one[0].state, one[1].state)


def test_run_batch_matches_single_runs_and_validates():
    single = quadform.run_tracking("tuned", overrides={"plant.mass": 1.1})
    batch = quadform.run_batch("tracking", "tuned", [{"plant.mass": 1.1}, {"control.eso": False}], threads=2)
    np.testing.assert_array_equal(batch[0].state, single.state)
    assert batch[0].metrics == single.metrics
    assert batch[1].eso is False
    light = quadform.run_batch("tracking", "tuned", [{}], keep_arrays=False)[0]
    assert light.state is None and light.metrics["axes"]["x"]["p2p_ss"] > 0


TRACKING_ARRAYS = ("t", "state", "measured", "reference", "control", "rotor_speed", "disturbance_estimate_x")
FORMATION_ARRAYS = ("t", "state", "measured", "reference", "control", "rotor_speed", "lam", "lam_ref", "leader",
                    "separation", "failsafe")


def test_batch_arrays_are_those_of_single_runs_and_outlive_their_batch():
    # With arrays, each thread records into one buffer that it reuses and copies each run's rows into slabs
    # that the arrays view (bindings/slabs.hpp): runs growing and shrinking in length, one diverging, a sparse
    # record, on two threads, must each give every array of the run alone, bit for bit, type and shape.
    overrides = [{"sim.duration": d, "plant.mass": 0.95 + 0.02 * i} for i, d in enumerate((5.0, 20.0, 8.0))]
    overrides += [{"initial.rates": [300.0, 0.0, 0.0]}, {"sim.record_every": 7, "sim.duration": 12.0}]
    batch = quadform.run_batch("tracking", "paper", overrides, threads=2)
    assert batch[3].diverged and batch[4].t.size == 1200 // 7 + 2
    for o, b in zip(overrides, batch):
        single = quadform.run_tracking("paper", overrides=o)
        for name in TRACKING_ARRAYS:
            got, want = getattr(b, name), getattr(single, name)
            assert got.dtype == want.dtype and got.shape == want.shape, name
            np.testing.assert_array_equal(got, want, err_msg=name)
    # One array kept alone keeps its memory: the rest of the batch freed, another batch run over that memory.
    kept, copy = batch[1].state, batch[1].state.copy()
    del batch, b
    gc.collect()
    quadform.run_batch("tracking", "paper", overrides[:3], threads=2)
    np.testing.assert_array_equal(kept, copy)


def test_formation_batch_arrays_larger_than_a_slab_are_those_of_the_run_alone():
    # 101 vehicles for 10 s: the state alone is 1001 x 1212 doubles, 9.7 MB, more than a slab's 8 MB.
    overrides = {**quadform.grid_formation(100), "sim.duration": 10.0}
    batch = quadform.run_batch("formation", "tuned", [overrides, {**overrides, "events.leader_failure_at": 4.0}],
                               threads=2)
    assert batch[0].state.nbytes > 8 << 20 and batch[1].new_leader is not None
    for o, b in zip([overrides, {**overrides, "events.leader_failure_at": 4.0}], batch):
        single = quadform.run_formation("tuned", overrides=o)
        for name in FORMATION_ARRAYS:
            got, want = getattr(b, name), getattr(single, name)
            assert got.dtype == want.dtype and got.shape == want.shape, name
            np.testing.assert_array_equal(got, want, err_msg=name)


def test_run_batch_without_arrays_gives_the_metrics_of_the_full_runs():
    # Without arrays each thread reuses one record: runs of different lengths (growing, then shorter than the
    # buffer) and a diverging one must give exactly the metrics and flags of the runs with their arrays.
    overrides = [{"sim.duration": d, "plant.mass": 0.95 + 0.02 * i} for i, d in enumerate((5.0, 20.0, 8.0, 30.0, 16.0))]
    overrides.append({"initial.rates": [300.0, 0.0, 0.0]})  # spun up beyond what the loop holds
    full = quadform.run_batch("tracking", "paper", overrides, threads=1)
    assert full[-1].diverged and not any(r.diverged for r in full[:-1])
    for threads in (1, 2):
        light = quadform.run_batch("tracking", "paper", overrides, threads=threads, keep_arrays=False)
        for a, b in zip(light, full):
            assert a.t is None and a.state is None
            assert (a.metrics, a.diverged, a.diverged_at) == (b.metrics, b.diverged, b.diverged_at)


def test_formation_batch_without_arrays_gives_the_metrics_of_the_full_runs():
    overrides = [{"sim.duration": 8.0}, {"sim.duration": 30.0, "events.leader_failure_at": 20.0},
                 {"sim.duration": 12.0, "vehicles.1.delay": 0.3}]
    full = quadform.run_batch("formation", "tuned", overrides, threads=1)
    assert full[1].new_leader == 2
    for threads in (1, 2):
        light = quadform.run_batch("formation", "tuned", overrides, threads=threads, keep_arrays=False)
        for a, b in zip(light, full):
            assert a.t is None and a.lam is None and a.failsafe is None
            assert (a.metrics, a.diverged, a.failed_leader, a.new_leader) == \
                (b.metrics, b.diverged, b.failed_leader, b.new_leader)
    with pytest.raises(ValueError, match=r"plant\.mass = -1"):
        quadform.run_batch("tracking", "tuned", [{}, {"plant.mass": -1.0}])
    with pytest.raises(ValueError, match="kind = 'hover' is not one of"):
        quadform.run_batch("hover")
    with pytest.raises(ValueError, match="threads = 0 is out of range"):
        quadform.run_batch("tracking", threads=0)


# ---- property-based fuzzing ---------------------------------------------------------------------------

FIELDS = {  # dotted path -> how wide to draw it (including invalid values on purpose)
    "plant.mass": (-1.0, 5.0),
    "plant.inertia_x": (-1e-2, 5e-2),
    "plant.thrust_coefficient": (-1e-5, 2e-4),
    "plant.rotor_speed_max": (-10.0, 1000.0),
    "control.outer.beta_01": (-50.0, 400.0),
    "control.outer.beta_02": (-50.0, 1e4),
    "control.inner.beta_1": (-10.0, 400.0),
    "control.inner.k_phi1": (-1.0, 50.0),
    "control.td.r_xy": (-1.0, 50.0),
    "control.td.h0": (0.0, 0.2),
    "control.tilt_max_deg": (-10.0, 100.0),
    "disturbance.gust_x": (-50.0, 50.0),
    "sim.control_period": (-0.01, 0.05),
}
odd_values = st.sampled_from([math.nan, math.inf, -math.inf, 0.0, 1e300, -1e300])


@st.composite
def overrides(draw):
    out = {}
    for path in draw(st.lists(st.sampled_from(sorted(FIELDS)), min_size=1, max_size=4, unique=True)):
        lo, hi = FIELDS[path]
        out[path] = draw(st.one_of(st.floats(lo, hi, allow_nan=False), odd_values))
    return out


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(overrides())
def test_fuzzed_tracking_runs_are_finite_or_refused_by_name(o):
    try:
        r = quadform.run_tracking("tuned", overrides={**o, "sim.duration": 0.5})
    except ValueError as exc:
        msg = str(exc)
        # Names the overridden field, or (a control period that makes an observer unstable) the gains and h.
        # (an observer's stability couples its gains: the refusal names the gain checked and the others' values)
        named = any(path in msg or f" {path.split('.')[-1]} = " in msg for path in o)
        assert named or ("sim.control_period" in o and "unstable at h = " in msg), msg
        return
    assert np.all(np.isfinite(r.control)) and np.all(np.isfinite(r.rotor_speed))
    # The verdict is the rule of docs/algorithm.md section 4 applied to the recorded rows: the first row that is
    # not finite, tilts beyond 80 deg or is 1000 m from its setpoint is the diverged one, and the last.
    s = r.state
    with np.errstate(invalid="ignore", over="ignore"):  # (a 1e300 state overflows the norm: not finite, as it should)
        tilt_cos = np.cos(s[:, 6]) * np.cos(s[:, 7])
        error = np.linalg.norm(s[:, 0:3] - r.reference[:, 0:3], axis=1)
        bad = ~np.all(np.isfinite(s), axis=1) | (tilt_cos < math.cos(math.radians(80))) | ~(error <= 1000.0)
    if r.diverged:
        assert bad[-1] and not bad[:-1].any() and r.diverged_at == pytest.approx(r.t[-1])
    else:
        # To the nearest whole control period (sim.steps() rounds duration / h).
        h = r.core.sim.control_period
        assert not bad.any() and r.t[-1] == pytest.approx(round(0.5 / h) * h)


state_values = st.floats(-1e4, 1e4, allow_nan=False) | odd_values


@settings(max_examples=300, deadline=None)
@given(st.lists(state_values, min_size=12, max_size=12), st.lists(state_values, min_size=4, max_size=4),
       st.booleans())
def test_fuzzed_controller_steps_never_emit_non_finite_numbers(state, sp, feedforward):
    plant = _core.QuadrotorParams()
    ctrl = _core.TrackingController(plant, _core.TrackingControllerParams(), 0.01)
    ctrl.reset(np.zeros(12))
    setpoint = _core.TrackingSetpoint(sp[:3], sp[3])
    finite = bool(np.all(np.isfinite(state)) and np.all(np.isfinite(sp)))
    for _ in range(3):
        out = ctrl.step(np.array(state), setpoint)
        assert np.all(np.isfinite(out.rotor_speed)) and np.all(np.isfinite(out.wrench))
        assert plant.rotor_speed_min <= out.rotor_speed.min() and out.rotor_speed.max() <= plant.rotor_speed_max
        # `valid` means the command can be trusted: never on a non-finite input; an overflow inside is reported
        # (re-initialised); and a valid step never used an absurd (1e300) component without rejecting it.
        if not finite:
            assert not out.valid
        elif not out.valid:
            assert out.reinitialised
        else:
            for i, v in enumerate(state):
                if abs(v) >= 1e300:
                    assert (out.rejected >> i) & 1 or out.reinitialised, (i, v)


@settings(max_examples=200, deadline=None)
@given(st.lists(state_values, min_size=4, max_size=4), st.lists(state_values, min_size=4, max_size=4))
def test_fuzzed_pair_steps_never_emit_non_finite_numbers(lam, ref):
    pair = _core.PairController(_core.FormationParams(), 0.01, 0.15)
    pair.reset(np.zeros(4))
    for _ in range(3):
        u, u_rate, _virtual = pair.step(np.array(lam), np.array(ref))
        assert np.all(np.isfinite(u)) and np.all(np.isfinite(u_rate))
        assert np.all(np.isfinite(pair.disturbance))  # the observers were not poisoned by what they refused


@settings(max_examples=300, deadline=None)
@given(st.floats(-1e6, 1e6), st.floats(0.01, 1.0), st.floats(1e-4, 10.0),
       st.floats(-1e3, 1e3), st.floats(1e-3, 1e3), st.floats(1e-3, 1.0))
def test_fuzzed_primitives(e, alpha, delta, x2, r, h0):
    f = quadform.fal(e, alpha, delta)
    assert math.isfinite(f) and quadform.fal(-e, alpha, delta) == -f
    g = quadform.fhan(e, x2, r, h0)
    assert math.isfinite(g) and abs(g) <= r * (1 + 1e-12)


def test_cli_refuses_bad_input_with_one_line(capsys):
    from quadform import cli

    for argv in (["formation", "--set", "link.loss_probability=2"], ["formation", "--tau-scale", "-1"],
                 ["tracking", "--set", "control.outer=3"]):
        assert cli.main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("quadform: error: ")
