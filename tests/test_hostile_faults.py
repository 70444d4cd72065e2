"""Issue 12, classes 5-8: observers that one wild sample cannot poison (the measurement gate), what `valid`
means, a leader that survives its own link outage, verdicts on the tracking error, infeasible set-ups refused
by name, sim.record_every, and Ctrl-C during one long run. Each test failed before the change it pins (or
shows, with the protection off, that it can fail)."""

import math
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest
import quadform
from quadform import _core

Z = 2  # state index of z


def hover(corrupt, gate=None, steps=1000):
    """10 s of hover at (0, 0, 2) on the nominal plant; corrupt(k, measured) may spoil step k's measurement.
    Returns the final true state and each step's TrackingOutput."""
    plant = _core.QuadrotorParams()
    params = _core.TrackingControllerParams()
    for name, value in (gate or {}).items():
        setattr(params.gate, name, value)
    ctrl = _core.TrackingController(plant, params, 0.01)
    quad = _core.Quadrotor(plant)
    s = np.zeros(12)
    s[Z] = 2.0
    ctrl.reset(s)
    sp = _core.TrackingSetpoint([0.0, 0.0, 2.0], 0.0)
    calm = _core.GustParams()
    calm.gust_x = calm.gust_y = calm.gust_z = 0.0
    outs = []
    for k in range(steps):
        m = s.copy()
        corrupt(k, m)
        out = ctrl.step(m, sp)
        outs.append(out)
        s = quad.integrate(s, out.rotor_speed, 0.01 * k, 0.01, 1, calm)
    return s, outs


@pytest.mark.parametrize("wild", [1e300, "plus 50 m"])
def test_one_wild_sample_is_rejected_reported_and_the_hover_holds(wild):
    def corrupt(k, m):
        if k == 300:
            m[Z] = 1e300 if wild == 1e300 else m[Z] + 50.0

    s, outs = hover(corrupt)
    assert [k for k, o in enumerate(outs) if o.rejected] == [300]
    assert outs[300].rejected == 1 << Z and outs[300].valid
    assert all(o.valid and not o.reinitialised for o in outs)
    assert np.linalg.norm(s[:3] - [0.0, 0.0, 2.0]) < 0.05


def test_without_the_gate_the_wild_sample_loses_the_vehicle():
    s, outs = hover(lambda k, m: m.__setitem__(Z, 1e300) if k == 300 else None, gate={"position": math.inf})
    assert not (np.all(np.isfinite(s)) and np.linalg.norm(s[:3] - [0.0, 0.0, 2.0]) < 0.05)


def test_a_real_jump_is_accepted_after_reinit_after_rejections():
    def corrupt(k, m):
        if k >= 300:
            m[Z] += 5.0

    _s, outs = hover(corrupt, gate={"reinit_after": 10})
    assert [k for k, o in enumerate(outs) if o.rejected] == list(range(300, 310))
    assert [k for k, o in enumerate(outs) if o.reinitialised] == [310]


def test_a_clean_run_is_the_same_with_the_gate_on_or_off():
    gate_off = {f"control.gate.{f}": math.inf for f in ("position", "angle_deg", "acceleration",
                                                         "angular_acceleration_deg")}
    for preset in ("paper", "tuned"):
        on = quadform.run_tracking(preset, overrides={"sensors.position_std": 0.01, "sensors.rate_std_deg": 1.0})
        off = quadform.run_tracking(preset, overrides={"sensors.position_std": 0.01, "sensors.rate_std_deg": 1.0,
                                                       **gate_off})
        assert on.gate_rejections == 0 and on.gate_reinits == 0
        np.testing.assert_array_equal(on.state, off.state)
    f = quadform.run_formation("tuned")
    assert f.gate_rejections == 0 and f.gate_reinits == 0


def test_a_run_counts_its_rejections():
    r = quadform.run_tracking("tuned", overrides={"sensors.position_std": 0.05, "control.gate.position": 0.1})
    assert r.gate_rejections > 0 and not r.diverged


# -- valid means the command can be trusted --------------------------------------------------------------

def test_a_non_finite_reset_leaves_every_step_invalid_until_a_finite_one():
    plant = _core.QuadrotorParams()
    ctrl = _core.TrackingController(plant, _core.TrackingControllerParams(), 0.01)
    s = np.zeros(12)
    s[Z] = 2.0
    assert ctrl.reset(np.full(12, np.nan)) is False and not ctrl.initialised
    out = ctrl.step(s, _core.TrackingSetpoint([0.0, 0.0, 2.0], 0.0))
    assert not out.valid
    np.testing.assert_allclose(out.rotor_speed, plant.hover_rotor_speed())
    assert ctrl.reset(s) is True
    assert ctrl.step(s, _core.TrackingSetpoint([0.0, 0.0, 2.0], 0.0)).valid


def test_a_pair_controller_reset_on_an_infinite_command_is_refused_by_name():
    pair = _core.PairController(_core.FormationParams(), 0.01, 0.15)
    with pytest.raises(ValueError, match="command must be 4 finite numbers"):
        pair.reset(np.zeros(4), np.array([np.inf, 0.0, 0.0, 0.0]))
    with pytest.raises(ValueError, match="lam must be 4 finite numbers"):
        pair.reset(np.array([np.nan, 0.0, 0.0, 0.0]))


@pytest.mark.parametrize("call, message", [
    (lambda: quadform.fal(1.0, 2.0, 0.5), r"fal: alpha = 2 is out of range: allowed \(0, 1\]"),
    (lambda: quadform.fal(1.0, 0.5, 0.0), r"fal: delta = 0 is out of range"),
    (lambda: quadform.fal(np.ones(3), 0.5, -1.0), r"fal: delta = -1 is out of range"),
    (lambda: quadform.fhan(1.0, 0.0, -2.0, 0.05), r"fhan: r = -2 is out of range"),
    (lambda: quadform.fhan(1.0, 0.0, 2.0, math.nan), r"fhan: h0 = nan is out of range"),
])
def test_fal_and_fhan_refuse_parameters_outside_their_ranges(call, message):
    with pytest.raises(ValueError, match=message):
        call()


# -- the leader's own link outage ------------------------------------------------------------------------

def leader_tilt_deg(result):
    s = result.state[:, 0, :]
    return np.degrees(np.arccos(np.clip(np.cos(s[:, 6]) * np.cos(s[:, 7]), -1, 1)))


def test_the_leader_survives_a_30_s_link_outage():
    outage = {"events.link_outages": [[1, 10.0, 40.0]]}
    r = quadform.run_formation("tuned", overrides=outage)
    limit = r.scenario["control"]["tilt_max_deg"]
    assert not r.diverged
    assert leader_tilt_deg(r).max() <= limit + 5.0
    assert r.failsafe[:, 0].any()  # the leader did hold (its failsafe) while its link was out
    # the leash is what holds it: without it the leader steps onto where its trajectory has gone
    loose = quadform.run_formation("tuned", overrides={**outage, "formation.reference_leash": math.inf})
    assert loose.diverged or leader_tilt_deg(loose).max() > limit + 5.0


# -- verdicts, feasibility, angle ranges ------------------------------------------------------------------

def test_a_hover_far_from_the_origin_is_not_diverged():
    far = {"initial.position": [2000.0, 0.0, 2.0], "reference.position": [2000.0, 0.0, 2.0], "sim.duration": 5.0}
    assert not quadform.run_tracking("tuned", overrides=far).diverged


def test_a_long_nominal_formation_is_not_diverged_for_being_far_away():
    # the leader's ramp passes 1000 m from the origin at about 1857 s (the old rule called it diverged there)
    r = quadform.run_formation("tuned", overrides={"sim.duration": 2000.0, "sim.record_every": 100})
    assert not r.diverged and np.linalg.norm(r.state[-1, 0, :3]) > 1000.0


@pytest.mark.parametrize("kind, overrides, message", [
    ("tracking", {"plant.rotor_speed_max": 200.0},
     r"plant\.rotor_speed_max = 200 is below the hover speed sqrt\(m g / \(4 k_T\)\) = 211\.166 rad/s \(with mass = 1, gravity = 9\.81, thrust_coefficient = 5\.5e-05\): the vehicle cannot carry its weight"),
    ("tracking", {"plant.rotor_speed_min": 250.0}, r"plant\.rotor_speed_min = 250 is above the hover speed"),
    ("tracking", {"initial.attitude_deg": [40.0, 0.0, 0.0]},
     r"initial\.attitude_deg tilts the vehicle 40 deg: allowed within control\.tilt_max_deg = 20 deg"),
    ("tracking", {"reference.psi_deg": 1e20}, r"reference\.psi_deg = 1e\+20 is out of range: allowed \[-360, 360\]"),
    ("tracking", {"control.gate.position": 0.0}, r"control\.gate\.position = 0 is out of range: allowed \(0, inf\]"),
    ("tracking", {"control.gate.reinit_after": 0}, r"control\.gate\.reinit_after = 0 is out of range"),
    ("tracking", {"sim.record_every": 0}, r"sim\.record_every = 0 is out of range: allowed \[1, 1e\+06\]"),
    ("formation", {"leader.trajectory": "circle", "leader.angular_rate": 1e200},
     r"leader\.angular_rate gives a leader speed of 5e\+200 m/s: allowed up to 50 m/s"),
    ("formation", {"leader.trajectory": "waypoints", "leader.waypoints": [[0, 0, 0, 0], [0.001, 100, 0, 0]]},
     r"leader\.waypoints row 1 gives a leader speed of 100000 m/s"),
    ("formation", {"leader.velocity": [100.0, 0.0, 0.0]}, r"leader\.velocity gives a leader speed of 100 m/s"),
    ("formation", {"leader.psi_deg": -1e9}, r"leader\.psi_deg = -1e\+09 is out of range"),
    ("formation", {"vehicles.2.psi_deg": 400.0}, r"vehicles\[2\]\.psi_deg = 400 is out of range"),
])
def test_infeasible_set_ups_are_refused_by_name(kind, overrides, message):
    run = quadform.run_tracking if kind == "tracking" else quadform.run_formation
    with pytest.raises(quadform.ScenarioError, match=message):
        run("tuned", overrides=overrides)


def test_the_cli_refuses_an_infeasible_vehicle_in_one_line():
    p = subprocess.run([sys.executable, "-m", "quadform.cli", "tracking", "--set", "plant.rotor_speed_max=150"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and "plant.rotor_speed_max = 150" in p.stderr


# -- sim.record_every --------------------------------------------------------------------------------------

def test_record_every_keeps_every_kth_row_of_the_same_run():
    full = quadform.run_tracking("tuned")
    sparse = quadform.run_tracking("tuned", overrides={"sim.record_every": 10})
    assert sparse.t.size == (full.t.size - 1) // 10 + 1
    np.testing.assert_array_equal(sparse.state, full.state[::10])
    # the metrics are computed on the recorded rows: the settling time to within the row spacing
    ts_full = full.metrics["axes"]["x"]["settling_time_2pct"]
    assert sparse.metrics["axes"]["x"]["settling_time_2pct"] == pytest.approx(ts_full, abs=0.1)


def test_record_every_lets_a_long_run_fit_its_budget():
    with pytest.raises(quadform.ScenarioError, match=r"record fewer rows \(sim\.record_every\)"):
        quadform.run_tracking("tuned", overrides={"sim.duration": 1e5})
    r = quadform.run_tracking("tuned", overrides={"sim.duration": 2000.0, "sim.record_every": 1000})
    assert r.t.size == 201 and r.t[-1] == pytest.approx(2000.0)  # 2e5 steps, every 1000th


# -- Ctrl-C during one long run ---------------------------------------------------------------------------

def test_ctrl_c_during_one_long_run_is_seen_at_once(interruptible_popen):
    code = textwrap.dedent("""
        import sys, quadform
        print("started", flush=True)
        try:
            quadform.run_tracking("tuned", overrides={"sim.duration": 1e6, "sim.record_every": 100000})
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            r = quadform.run_tracking("tuned", overrides={"sim.duration": 1.0})  # the interpreter is usable
            print("usable", not r.diverged, flush=True)
            sys.exit(0)
        print("finished", flush=True)
    """)
    p = interruptible_popen([sys.executable, "-c", code])
    assert p.stdout.readline().strip() == "started"
    time.sleep(1.5)  # well into the run (1e8 steps: minutes)
    sent = time.monotonic()
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 0, err
    assert out.split() == ["interrupted", "usable", "True"]
    assert time.monotonic() - sent < 20.0  # seen within the run, not at its end
