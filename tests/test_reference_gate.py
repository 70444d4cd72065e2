"""The reference's measurement gate, validity, divergence rule, ``sim.record_every`` and the leader's leash
(docs/algorithm.md sections 3, 4 and 5), on the reference alone.

Wild samples are injected where the measurement is formed: :meth:`quadform.reference.sensors.Sensors.measure` is
wrapped (``_inject``), so the record's ``measured`` shows them and the controller gets them through the gate.
Each test that shows an effect also shows the run without it (gate or leash off), so that it can fail.
"""

import copy
import math
import weakref
from pathlib import Path

import numpy as np
import pytest
from quadform import reference as ref
from quadform.reference import vehicle as vehicle_module
from quadform.reference.control_steps import known_input_terms
from quadform.reference.formation import formation_params
from quadform.reference.ground_station import GroundStation
from quadform.reference.sensors import Sensors
from quadform.reference.tracking import kind_reset

PRESETS = Path(__file__).resolve().parents[1] / "python" / "quadform" / "presets"
GATE_OFF = {"position": math.inf, "angle_deg": math.inf, "acceleration": math.inf,
            "angular_acceleration_deg": math.inf}
SETPOINT = np.array([3.0, 2.0, 2.0])
ARRAYS = ("t", "state", "measured", "reference", "control", "rotor_speed")


@pytest.fixture(scope="module")
def tracking():
    return ref.load_scenario(PRESETS / "tracking_tuned.toml")


@pytest.fixture(scope="module")
def formation():
    return ref.load_scenario(PRESETS / "formation_tuned.toml")


def _with(sc, **sections):
    """A deep copy of ``sc`` with fields of its sections replaced (``control={"gate": {...}}``)."""
    out = copy.deepcopy(sc)
    for name, fields in sections.items():
        out.setdefault(name, {}).update(copy.deepcopy(fields))
    return out


def _hover(sc, seconds):
    """The tuned preset started at its setpoint (3, 2, 2) m, 10 deg: a hover under the gusts."""
    return _with(sc, sim={"duration": seconds}, initial={"position": SETPOINT.tolist(), "attitude_deg": [0, 0, 10]})


def _inject(monkeypatch, edits):
    """Wrap the sensors: the n-th measurement a vehicle's sensors make (row n) goes through ``edits[n]``, in every
    run from now on.  Also records every controller step's output (``outs``)."""
    original = Sensors.measure
    calls = weakref.WeakKeyDictionary()  # per Sensors object: a new run counts from 0

    def measure(self, state):
        m = original(self, state)
        n = calls.get(self, 0)
        calls[self] = n + 1
        return edits[n](m.copy()) if n in edits else m

    outs = []
    step = vehicle_module.controller_step

    def spy(*args, **kwargs):
        new, out = step(*args, **kwargs)
        outs.append(out)
        return new, out

    monkeypatch.setattr(Sensors, "measure", measure)
    monkeypatch.setattr(vehicle_module, "controller_step", spy)
    return outs


def _set(column, value):
    def edit(m):
        m[column] = value
        return m
    return edit


def _add(column, delta):
    def edit(m):
        m[column] += delta
        return m
    return edit


# ------------------------------------------------------------------------------------ the gate itself


def test_gate_defaults_ranges_and_thresholds():
    assert ref.gate_params({}) == ref.GATE_DEFAULTS == {
        "position": 1.0, "angle_deg": 20.0, "acceleration": 200.0, "angular_acceleration_deg": 50000.0,
        "reinit_after": 20}
    assert ref.gate_params({"gate": {"position": 0.5}})["angle_deg"] == 20.0  # a missing field: its default
    for bad in ({"position": 0.0}, {"angle_deg": -1.0}, {"acceleration": math.nan}, {"reinit_after": 0},
                {"reinit_after": 2.5}, {"position": "1"}, {"positon": 1.0}):
        with pytest.raises(ValueError, match="control.gate"):
            ref.gate_params({"gate": bad})
    # The derivatives' gates are bounds on accelerations: they scale with h.
    for h in (0.01, 0.02):
        np.testing.assert_allclose(ref.gate_thresholds(ref.GATE_DEFAULTS, h), [1.0] * 3 + [200.0 * h] * 3 + [
            math.radians(20.0)] * 3 + [h * math.radians(50000.0)] * 3, rtol=1e-15)


def test_the_prediction_uses_step_9s_known_inputs(tracking):
    tp = ref.tracking_params(tracking)
    h = tp["h"]
    rng = np.random.default_rng(4)
    s_u = rng.normal(0.0, 0.3, 12)
    w_a = np.array([11.0, 0.02, -0.03, 0.01])
    memory = {"gate_s_u": s_u, "gate_W_a": w_a, "gate_count": np.zeros(12, dtype=np.int64)}
    b_xy, b_inner = known_input_terms(s_u, w_a, tp)
    want = np.concatenate([s_u[0:3] + h * s_u[3:6], s_u[3:6] + h * np.array([*b_xy, b_inner[0]]),
                           s_u[6:9] + h * s_u[9:12], s_u[9:12] + h * b_inner[1:4]])
    np.testing.assert_array_equal(ref.gate_prediction(memory, tp), want)
    # At reset: s_u = s0, W_a = (m g, 0, 0, 0) -- a vehicle at rest is predicted at rest.
    s0 = np.zeros(12)
    s0[0:3] = [1.0, 2.0, 3.0]
    reset = ref.controller_reset(s0, tp)
    np.testing.assert_array_equal(reset["gate_W_a"], [tp["plant"]["m"] * tp["plant"]["g"], 0, 0, 0])
    np.testing.assert_allclose(ref.gate_prediction(reset, tp), s0, atol=1e-15)
    # One component beyond its gate is replaced by its prediction; the yaw innovation is wrapped.
    measured = want.copy()
    measured[1] += 1.5                        # y: 1.5 m > 1 m
    measured[4] += 1.9                        # v: 1.9 m/s < 200 m/s^2 h = 2 m/s
    measured[8] += 2.0 * math.pi - 0.1        # psi: a wrapped innovation of -0.1 rad, within 20 deg
    used, rejected, reinit, count = ref.gate_step(memory, measured, tp)
    assert np.flatnonzero(rejected).tolist() == [1] and not reinit
    assert used[1] == want[1] and np.array_equal(np.delete(used, 1), np.delete(measured, 1))
    np.testing.assert_array_equal(count, np.eye(12, dtype=int)[1])


def test_reinitialisation_resets_the_observers_only(tracking):
    """The gate's re-initialisation: each kind's observers as at reset (ADRC outer and inner ESOs, LADRC ESOs;
    the PID has none), not the TDs, not the PID's integrators and filters; an invalid step's: everything, as at
    reset (the TDs, the PID's integrators and filters and the gate too)."""
    rng = np.random.default_rng(8)
    s = rng.normal(0.0, 0.2, 12)
    observers = {"adrc": {"outer_z1", "outer_z2", "inner_z1", "inner_z2", "inner_z3"},
                 "ladrc": {"eso_z1", "eso_z2", "eso_z3"}, "pid": set()}
    for kind in ("adrc", "ladrc", "pid"):
        sc = _with(tracking, control={"kind": kind})
        tp = ref.tracking_params(sc)
        garbage = {k: rng.normal(0.0, 1.0, np.shape(v)) if k != "reset_finite" else v
                   for k, v in ref.controller_reset(np.zeros(12), tp).items()}
        fresh = kind_reset(s, kind)
        mem = copy.deepcopy(garbage)
        ref.reinitialise(mem, s, tp, "observers")
        for key in mem:
            want = fresh[key] if key in observers[kind] else garbage[key]
            np.testing.assert_array_equal(mem[key], want, err_msg=f"{kind}: {key}")
        mem = copy.deepcopy(garbage)
        ref.reinitialise(mem, s, tp, "all")
        everything = {**fresh, **ref.gate_reset(s, tp)}
        assert set(mem) == set(everything)
        for key in mem:
            np.testing.assert_array_equal(mem[key], everything[key], err_msg=f"{kind}: {key}")
        assert kind != "pid" or {"iv", "iw", "dv", "dw", "v_prev", "w_prev"} <= set(mem)


# ------------------------------------------------------------------------------------ validity


def test_an_invalid_step_gives_the_safe_command(tracking):
    tp = ref.tracking_params(_with(tracking, plant={"rotor_speed_max": 200.0}))  # below the hover speed 211 rad/s
    s0 = tp["state0"]
    memory = ref.controller_reset(s0, tp)
    for state, sp in ((np.full(12, np.nan), tp["setpoint"]), (s0, [np.inf, 0.0, 0.0, 0.0])):
        new, out = ref.controller_step(memory, state, sp, tp)
        assert not out["valid"]
        np.testing.assert_array_equal(out["rotor_speed"], 200.0)  # hover speed clamped into the limits
        for key in memory:
            np.testing.assert_array_equal(new[key], memory[key])   # the internal state unchanged
    # After a reset on a non-finite state, until a finite reset.
    bad = ref.controller_reset(np.full(12, np.nan), tp)
    assert not ref.controller_step(bad, s0, tp["setpoint"], tp)[1]["valid"]
    assert ref.controller_step(memory, s0, tp["setpoint"], tp)[1]["valid"]
    # A non-finite wrench of step 7 (an overflowed disturbance estimate): the safe command, and the observers,
    # TDs and gate re-initialised at the gated state.
    overflow = copy.deepcopy(memory)
    overflow["inner_z3"][0] = np.inf
    overflow["pos_td_x2"][:] = 0.3
    state = s0 + 0.01
    new, out = ref.controller_step(overflow, state, tp["setpoint"], tp)
    assert not out["valid"] and np.all(out["rotor_speed"] == 200.0)
    clean = ref.controller_reset(state, tp)
    for key in clean:
        np.testing.assert_array_equal(new[key], clean[key], err_msg=key)


# ------------------------------------------------------------------------------------ whole runs


@pytest.mark.parametrize("kind, seconds", [("adrc", 30.0), ("ladrc", 5.0), ("pid", 5.0)])
def test_the_gate_passes_a_clean_run_unchanged(tracking, kind, seconds):
    sc = _with(tracking, sim={"duration": seconds}, control={"kind": kind})
    gated = ref.simulate_tracking(sc)
    off = ref.simulate_tracking(_with(sc, control={"gate": GATE_OFF}))
    for key in ARRAYS:
        np.testing.assert_array_equal(gated[key], off[key], err_msg=key)
    assert gated["gate_rejections"] == off["gate_rejections"] == 0 and gated["gate_reinits"] == 0
    # a gate tight enough to reject does change it (the comparison above can fail)
    tight = ref.simulate_tracking(_with(sc, control={"gate": {"position": 1e-6}}))
    assert tight["gate_rejections"] > 0 and not np.array_equal(tight["state"], gated["state"])


@pytest.mark.parametrize("wild", ["z=1e300", "z+50"])
def test_a_single_wild_sample_is_rejected(tracking, monkeypatch, wild):
    sc = _hover(tracking, 4.0)
    edit = _set(2, 1e300) if wild == "z=1e300" else _add(2, 50.0)
    clean = ref.simulate_tracking(sc)
    outs = _inject(monkeypatch, {100: edit})
    res = ref.simulate_tracking(sc)
    assert res["measured"][100, 2] == (1e300 if wild == "z=1e300" else clean["measured"][100, 2] + 50.0)
    assert res["gate_rejections"] == 1 and res["gate_reinits"] == 0
    assert [k for k, out in enumerate(outs) if out["rejected"]] == [100] and outs[100]["rejected"] == 1 << 2
    assert res["diverged_at"] is None
    assert np.max(np.abs(res["state"][-1, 0:3] - SETPOINT)) < 0.05
    assert np.max(np.abs(res["state"][:, 0:3] - clean["state"][:, 0:3])) < 1e-4  # hardly a trace
    # Without the gate the same sample throws the hover off.
    outs.clear()
    open_ = ref.simulate_tracking(_with(sc, control={"gate": GATE_OFF}))
    assert open_["gate_rejections"] == 0
    assert np.max(np.abs(open_["state"][:, 0:3] - SETPOINT)) > 0.05


def test_a_real_jump_is_accepted_after_reinit_after_rejections(tracking, monkeypatch):
    """The x measurement offset by +5 m from row 200 on: rejected at rows 200..219, accepted at 220 (whatever
    its innovation) with one re-initialisation; the vehicle then flies the measured x to the setpoint."""
    sc = _hover(tracking, 10.0)
    outs = _inject(monkeypatch, {k: _add(0, 5.0) for k in range(200, 1001)})
    res = ref.simulate_tracking(sc)
    assert res["gate_rejections"] == 20 and res["gate_reinits"] == 1
    assert [k for k, out in enumerate(outs) if out["rejected"]] == list(range(200, 220))
    assert all(outs[k]["rejected"] == 1 for k in range(200, 220))  # x only
    assert [k for k, out in enumerate(outs) if out["reinitialised"]] == [220]
    np.testing.assert_array_equal(outs[220]["used_state"], res["measured"][220])
    assert res["diverged_at"] is None
    assert abs(res["measured"][-1, 0] - SETPOINT[0]) < 0.05 and abs(res["state"][-1, 0] - (SETPOINT[0] - 5.0)) < 0.05
    # with reinit_after = 5: five rejections
    outs.clear()
    five = ref.simulate_tracking(_with(sc, sim={"duration": 2.5}, control={"gate": {"reinit_after": 5}}))
    assert five["gate_rejections"] == 5 and five["gate_reinits"] == 1


def test_divergence_is_on_the_tracking_error(tracking):
    far = [2000.0, 0.0, 2.0]
    hover = ref.simulate_tracking(_with(tracking, sim={"duration": 1.0}, initial={"position": far},
                                        reference={"position": far}))
    assert hover["diverged_at"] is None and len(hover["t"]) == 101
    # 2 km from the setpoint is: diverged at row 0.
    away = ref.simulate_tracking(_with(tracking, sim={"duration": 1.0}, reference={"position": far}))
    assert away["diverged_at"] == 0.0 and len(away["t"]) == 1
    s = np.zeros(12)
    s[0] = 2000.0
    assert not ref.is_diverged(s, [2000.0, 0.0, 0.0]) and ref.is_diverged(s, [999.0, 0.0, 0.0])
    assert not ref.is_diverged(s, [1000.0, 0.0, 0.0])  # exactly 1000 m: not beyond
    # Simulation 2: against the reference each vehicle tracks (the leader's ramp 2 km away diverges at once).
    res = ref.simulate_formation(_with(ref.load_scenario(PRESETS / "formation_tuned.toml"), sim={"duration": 0.5},
                                       leader={"start": far}, formation={"reference_leash": math.inf}))
    assert res["diverged_at"] == 0.0


def test_record_every_keeps_every_fifth_row_and_the_last(tracking, formation):
    sc = _with(tracking, sim={"duration": 1.03})          # N = 103
    full = ref.simulate_tracking(sc)
    fifth = ref.simulate_tracking(_with(sc, sim={"record_every": 5}))
    rows = [*range(0, 104, 5), 103]
    assert len(rows) == 103 // 5 + 2
    np.testing.assert_allclose(fifth["t"], np.array(rows) * 0.01, rtol=0, atol=1e-15)
    for key in ARRAYS:
        np.testing.assert_array_equal(fifth[key], full[key][rows], err_msg=key)
    # N a multiple: the last row once
    assert len(ref.simulate_tracking(_with(sc, sim={"duration": 1.0, "record_every": 5}))["t"]) == 21
    # a diverged run ends with its diverged row
    spin = _with(sc, initial={"rates": [40.0, 0.0, 0.0]})
    spun, spun5 = ref.simulate_tracking(spin), ref.simulate_tracking(_with(spin, sim={"record_every": 5}))
    assert spun["diverged_at"] == spun5["diverged_at"] == spun5["t"][-1] and len(spun["t"]) % 5 != 1
    np.testing.assert_array_equal(spun5["state"][-1], spun["state"][-1])
    # the metrics are on the recorded rows: a ground violation where a recorded row is below ground
    sink = _with(sc, initial={"position": [3.0, 2.0, 0.2]}, reference={"position": [3.0, 2.0, -1.0]},
                 sim={"duration": 3.0})
    sank, sank7 = ref.simulate_tracking(sink), ref.simulate_tracking(_with(sink, sim={"record_every": 7}))
    first = sank["t"][np.flatnonzero(sank["state"][:, 2] < 0.0)[0]]
    first7 = sank7["t"][np.flatnonzero(sank7["state"][:, 2] < 0.0)[0]]
    assert sank["ground_violation_at"] == first and sank7["ground_violation_at"] == first7 != first
    # Simulation 2 likewise; its collisions are counted on the recorded rows (every row within 100 m)
    fsc = _with(formation, sim={"duration": 0.53, "collision_distance": 100.0})
    ffull, f5 = ref.simulate_formation(fsc), ref.simulate_formation(_with(fsc, sim={"record_every": 5}))
    rows = [*range(0, 54, 5), 53]
    for key in (*ARRAYS, "lam", "lam_ref", "leader", "failsafe", "separation", "ground_reference"):
        np.testing.assert_array_equal(f5[key], ffull[key][rows], err_msg=key)
    assert ffull["collisions"] == 54 and f5["collisions"] == len(rows) == 12
    for bad in (0, 2.5, 1_000_001):
        with pytest.raises(ValueError, match="record_every"):
            ref.simulate_tracking(_with(sc, sim={"record_every": bad}))


# ------------------------------------------------------------------------------------ the leader's leash


def test_the_leash_holds_the_leaders_packet(formation):
    """The station's step: the leader's packet position within the leash of the leader as the station
    measures it (its argument, noise included), velocity and acceleration the trajectory's."""
    fp = formation_params(formation)
    station = GroundStation(fp)
    meas = np.zeros((3, 12))
    meas[:, 0:3] = fp["state0"][:, 0:3]
    meas[0, 0:3] = [-3.0, 4.0, 0.0]                    # 5 m from the ramp's start (0, 0, 0)
    packet = station.step(0, 0.0, meas)["packets"][0]
    np.testing.assert_allclose(packet[1:4], [-3.0 + 0.6, 4.0 - 0.8, 0.0], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(packet[4:7], [0.3, 0.4, 0.2])
    meas[0, 0:3] = [0.5, 0.0, 0.0]                      # within 1 m: the trajectory itself
    np.testing.assert_array_equal(station.step(1, 0.01, meas)["packets"][0][1:4], [0.003, 0.004, 0.002])


def test_the_leash_brings_the_leader_back_at_a_bounded_pace(formation):
    """The leader's link out for 10 s (vehicle 1, numbered from 1): it holds its position (failsafe) while its
    ramp runs on 5.4 m; when the link returns the leash brings it back without a jump in its reference."""
    sc = _with(formation, sim={"duration": 14.0}, events={"link_outages": [[1, 1.0, 11.0]]})
    tilt_max = formation["control"]["tilt_max_deg"]

    def leader_tilt(res):
        s = res["state"][:, 0]
        return float(np.max(np.degrees(np.arccos(np.cos(s[:, 6]) * np.cos(s[:, 7])))))

    res = ref.simulate_formation(sc)
    assert res["diverged_at"] is None and res["failsafe"][:, 0].any()
    assert leader_tilt(res) < tilt_max + 5.0
    t, lead = res["t"], res["reference"][:, 0]
    back = t >= 11.0 - 1e-9  # a packet every step again (the leader's link has no delay)
    dist = np.linalg.norm(lead[back, 0:3] - res["state"][back, 0, 0:3], axis=1)
    assert np.max(dist) <= 1.0 + 1e-9 and np.max(dist) > 1.0 - 1e-9  # it binds
    np.testing.assert_array_equal(lead[back, 3:6], np.tile([0.3, 0.4, 0.2], (int(back.sum()), 1)))
    off = ref.simulate_formation(_with(sc, formation={"reference_leash": math.inf}))
    assert leader_tilt(off) > tilt_max + 5.0
