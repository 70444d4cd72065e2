"""Tests of the baseline controllers of the NumPy reference (docs/algorithm.md section 7).

``control.kind`` selects each vehicle's tracking controller: "adrc" (section 3, the default), "ladrc" (Gao's
linear ADRC, python/quadform/reference/ladrc.py) or "pid" (a PX4-style cascade, pid.py).  These tests pin that
"adrc" is unchanged (the recorded arrays of short runs, to 1e-10; see PIN_TOLERANCE), and that
each baseline flies, estimates, holds its integrators and refuses a scenario that lacks its section.  The
reference is slow Python: every run here is short.
"""

import copy
import math
from pathlib import Path

import numpy as np
import pytest
import quadform.reference.ladrc as ladrc_module
from quadform.reference import (
    CONTROLLER_KINDS,
    check_observer_stability,
    controller_reset,
    controller_step,
    eso3_step,
    load_scenario,
    rk4_step,
    simulate_formation,
    simulate_tracking,
    tracking_params,
)

PRESETS = Path(__file__).resolve().parents[1] / "python" / "quadform" / "presets"
PIN = Path(__file__).parent / "data" / "reference_adrc_pin.npz"


def _scenario(name, **overrides):
    """A preset as nested dicts, with ``{"section.field": value}`` overrides."""
    sc = load_scenario(PRESETS / name)
    for key, value in overrides.items():
        *sections, field = key.split(".")
        node = sc
        for section in sections:
            node = node.setdefault(section, {})
        node[field] = value
    return sc


# ---------------------------------------------------------------------- "adrc" is what it was


#: The short ADRC runs whose every recorded array is pinned. They were pinned at commit 787b164, before section 7,
#: as SHA-256 digests, bit for bit. Bits depend on the host: NumPy picks its float64 sin, cos, exp and power loops
#: for the CPU it runs on (AVX-512 or not), and the same commit that matched the digests on an Intel host with
#: AVX-512 (CI of b596fdf) gave other digests on an AMD host without it. The arrays in PIN are that commit's on
#: the AMD host; they are compared to PIN_TOLERANCE.
PIN_RUNS = {
    "sim1_eso": lambda: simulate_tracking(
        _scenario("tracking_tuned.toml", **{"sim.duration": 3.0, "initial.attitude_deg": [2.0, -3.0, 170.0],
                                            "reference.psi_deg": -170.0}), eso=True),
    "sim1_noeso": lambda: simulate_tracking(_scenario("tracking_tuned.toml", **{"sim.duration": 2.0}), eso=False),
    # Issue 11 changed the tuned preset's pair controller (acceleration_feedforward "rate", leader_feedforward
    # "reference", predictor "smith", k = 0.8): the overrides put back the configuration this pin was made with.
    "sim2": lambda: simulate_formation(_scenario("formation_tuned.toml", **{
        "sim.duration": 1.5, "formation.acceleration_feedforward": "derivative",
        "formation.leader_feedforward": "none", "formation.predictor": "paper", "formation.k": [0.7] * 4})),
}
PIN_ARRAYS = ("state", "control", "rotor_speed", "reference")


#: |got - pinned| <= PIN_TOLERANCE max(|pinned|, 1), element by element. Making the reference's sin, cos, exp, pow,
#: atan2, tan and log 1 ulp off at random in 5 % of their calls (what another host's library does) moves these
#: runs by at most 2e-14 on that scale; a changed gain, equation or branch moves them by far more than 1e-10.
PIN_TOLERANCE = 1e-10


def _assert_pinned(run, result):
    with np.load(PIN) as pin:
        for key in PIN_ARRAYS:
            want, got = pin[f"{run}.{key}"], np.asarray(result[key], dtype=float)
            assert got.shape == want.shape, f"{run}.{key}: shape {got.shape}, pinned {want.shape}"
            error = float(np.max(np.abs(got - want) / np.maximum(np.abs(want), 1.0)))
            assert error <= PIN_TOLERANCE, f"{run}.{key} changed: {error:.3g} off the pinned run"


@pytest.mark.parametrize("run", list(PIN_RUNS))
def test_adrc_is_what_it_was(run):
    _assert_pinned(run, PIN_RUNS[run]())


def test_the_pin_sees_a_changed_gain():
    """The comparison can fail: the outer loop's k_x1 0.1 % off (5 -> 5.005) moves the run beyond the tolerance."""
    sc = _scenario("tracking_tuned.toml", **{"sim.duration": 2.0, "control.outer.k_x1": 5.005})
    with pytest.raises(AssertionError, match="sim1_noeso.state changed"):
        _assert_pinned("sim1_noeso", simulate_tracking(sc, eso=False))


def test_an_explicit_adrc_reads_no_baseline_section():
    """kind = "adrc" given explicitly is the default, and the sections of the other kinds are not read."""
    sc = _scenario("tracking_tuned.toml", **{"sim.duration": 2.0, "control.kind": "adrc", "control.ladrc": {},
                                            "control.pid": {"not_a_field": 1.0}})
    _assert_pinned("sim1_noeso", simulate_tracking(sc, eso=False))


# ------------------------------------------------------------------------------------ the baselines

#: Gains of the tests (chosen for them; the defaults live in the compiled library and the presets only).
LADRC = {"omega_c_xy": 1.5, "omega_o_xy": 6.0, "omega_c_z": 5.0, "omega_o_z": 20.0, "omega_c_att": 10.0,
         "omega_o_att": 40.0, "omega_c_psi": 5.0, "omega_o_psi": 20.0}
PID = {"kp_pos_xy": 0.95, "kp_vel_xy": 1.8, "ki_vel_xy": 0.4, "kd_vel_xy": 0.2, "kp_pos_z": 1.0, "kp_vel_z": 4.0,
       "ki_vel_z": 2.0, "kd_vel_z": 0.0, "vel_int_max": 5.0, "kp_att": 6.5, "kp_yaw": 2.8, "rate_max_deg": 220.0,
       "kp_rate_rp": 25.0, "ki_rate_rp": 40.0, "kd_rate_rp": 0.3, "kp_rate_yaw": 10.0, "ki_rate_yaw": 5.0,
       "kd_rate_yaw": 0.0, "rate_int_max": 30.0, "d_cutoff_hz": 20.0}
GAINS = {"ladrc": LADRC, "pid": PID}

#: A constant added acceleration (m/s^2): the square-wave gust with sign(sin(omega t)) = 1 for all t > 0.
CONSTANT_GUST = {"disturbance.gust_x": 0.3, "disturbance.gust_y": -0.2, "disturbance.gust_z": 0.5,
                 "disturbance.gust_frequency": 1e-9}


def _baseline(kind, name="tracking_tuned.toml", **overrides):
    """A tuned preset flying ``kind`` with the gains above (its section only)."""
    return _scenario(name, **{"control.kind": kind, f"control.{kind}": copy.deepcopy(GAINS[kind]), **overrides})


def _fly(sc, seconds, eso=True):
    """The loop of sections 2-4 written out (nominal world): the controller on the state, eq 5 by rk4_step.

    Returns ``(params, rows, final_state, final_memory)``, ``rows[k] = (memory before step k, out, state)``.
    """
    tp = tracking_params(sc)
    h = tp["h"]
    state = tp["state0"].copy()
    memory = controller_reset(state, tp)
    rows = []
    for k in range(int(round(seconds / h))):
        new, out = controller_step(memory, state, tp["setpoint"], tp, eso=eso)
        rows.append((memory, out, state))
        memory = new
        state = rk4_step(state, out["wrench"], k * h, h, tp["plant"], tp["substeps"])
    return tp, rows, state, memory


@pytest.mark.parametrize("kind, eso, tol_xy", [("ladrc", True, 0.05), ("ladrc", False, 0.05), ("pid", True, 0.1)])
def test_the_baseline_flies_the_tuned_simulation1_to_its_setpoint(kind, eso, tol_xy):
    """Simulation 1 of the tuned preset (gusts on, 12 s): at the setpoint (3, 2, 2) m, 10 deg from 8 s on."""
    sc = _baseline(kind, **{"sim.duration": 12.0})
    res = simulate_tracking(sc, eso=eso)
    assert res["diverged_at"] is None
    late = res["t"] >= 8.0
    err = res["state"][late][:, 0:3] - [3.0, 2.0, 2.0]
    assert np.max(np.abs(err[:, 0:2])) < tol_xy
    assert np.max(np.abs(err[:, 2])) < 0.05
    assert np.max(np.abs(res["state"][late, 8] - math.radians(10.0))) < math.radians(0.1)
    assert np.max(np.degrees(np.arccos(np.cos(res["state"][:, 6]) * np.cos(res["state"][:, 7])))) < 20.0
    # The run flew the selected controller: replaying it on the recorded measurements gives the recorded rotor
    # commands bit for bit, and the ADRC on them does not.
    tp = tracking_params(sc)
    memory = controller_reset(tp["state0"], tp)
    adrc = {**tp, "kind": "adrc"}
    adrc_memory = controller_reset(tp["state0"], adrc)
    differs = False
    for k in range(len(res["t"])):
        memory, out = controller_step(memory, res["measured"][k], tp["setpoint"], tp, eso=eso)
        np.testing.assert_array_equal(out["rotor_speed"], res["rotor_speed"][k])
        adrc_memory, adrc_out = controller_step(adrc_memory, res["measured"][k], tp["setpoint"], adrc, eso=eso)
        differs = differs or not np.allclose(adrc_out["rotor_speed"], out["rotor_speed"], rtol=0, atol=1e-6)
    assert differs


def test_the_pid_has_no_observer_eso_changes_nothing():
    sc = _baseline("pid", **{"sim.duration": 2.0})
    with_eso, without = simulate_tracking(sc, eso=True), simulate_tracking(sc, eso=False)
    for key in ("state", "control", "rotor_speed", "reference"):
        np.testing.assert_array_equal(with_eso[key], without[key])
    assert check_observer_stability(tracking_params(sc)) == {}


@pytest.mark.parametrize("kind", ["ladrc", "pid"])
def test_the_formation_flies_the_selected_kind(kind):
    """Simulation 2 (tuned formation, 2 s): every vehicle flies ``kind``.  The leader's packet is its ramp
    ``(p, v, 0, psi, 0, 0)`` with no delay, so its controller can be replayed from the record, bit for bit."""
    sc = _baseline(kind, "formation_tuned.toml", **{"sim.duration": 2.0})
    res = simulate_formation(sc)
    assert res["diverged_at"] is None
    tp = tracking_params(sc)
    memory = controller_reset(res["state"][0, 0], tp)
    adrc = {**tp, "kind": "adrc"}
    adrc_memory = controller_reset(res["state"][0, 0], adrc)
    differs = False
    for k in range(len(res["t"])):
        ref_k = res["reference"][k, 0]
        ff = np.concatenate([ref_k[0:6], np.zeros(3), [ref_k[8], ref_k[11], 0.0]])
        memory, out = controller_step(memory, res["measured"][k, 0], None, tp, feedforward=ff)
        np.testing.assert_array_equal(out["rotor_speed"], res["rotor_speed"][k, 0])
        adrc_memory, adrc_out = controller_step(adrc_memory, res["measured"][k, 0], None, adrc, feedforward=ff)
        differs = differs or not np.allclose(adrc_out["rotor_speed"], out["rotor_speed"], rtol=0, atol=1e-6)
    assert differs
    # the followers fly it too: their record is not the ADRC's (the ADRC formation of the pin diverges from it)
    assert not np.allclose(res["control"][:, 1:], simulate_formation(
        _scenario("formation_tuned.toml", **{"sim.duration": 2.0}))["control"][:, 1:], rtol=0, atol=1e-6)


# ------------------------------------------------------------------------------------ linear ADRC


def test_the_linear_eso_estimates_a_constant_added_disturbance():
    """Hovering at the setpoint under a constant (0.3, -0.2, 0.5) m/s^2: each ESO's z3 converges to it (the
    known input terms model the rest exactly), and the law cancels it; without ESO the PD error is d / kp."""
    sc = _baseline("ladrc", **CONSTANT_GUST, **{"initial.position": [3.0, 2.0, 2.0]})
    _, rows, state, memory = _fly(sc, 5.0, eso=True)
    np.testing.assert_allclose(memory["eso_z3"][0:3], [0.3, -0.2, 0.5], rtol=2e-3)
    np.testing.assert_allclose(memory["eso_z3"][3:6], 0.0, atol=1e-4)  # no torque disturbance (rad/s^2)
    np.testing.assert_allclose(memory["eso_z1"], state[[0, 1, 2, 6, 7, 8]], atol=1e-4)
    np.testing.assert_allclose(memory["eso_z2"], state[[3, 4, 5, 9, 10, 11]], atol=1e-3)
    assert np.max(np.abs(state[0:3] - [3.0, 2.0, 2.0])) < 3e-3
    _, _, state_no_eso, _ = _fly(sc, 5.0, eso=False)
    kp_xy = LADRC["omega_c_xy"] ** 2
    np.testing.assert_allclose(state_no_eso[0:2] - [3.0, 2.0], [0.3 / kp_xy, -0.2 / kp_xy], rtol=0.05)


def test_the_linear_eso_is_section_1s_eso3_with_alpha_1(monkeypatch):
    """The observer step is adrc.eso3_step with alpha1 = alpha2 = 1 and Gao's beta = (3 w_o, 3 w_o^2, w_o^3)."""
    calls = []

    def spy(*args):
        calls.append(args)
        return eso3_step(*args)

    monkeypatch.setattr(ladrc_module, "eso3_step", spy)
    tp = tracking_params(_baseline("ladrc"))
    memory = controller_reset(tp["state0"], tp)
    controller_step(memory, tp["state0"], tp["setpoint"], tp, eso=True)
    assert len(calls) == 1
    beta1, beta2, beta3, alpha1, alpha2 = calls[0][5:10]
    w_o = np.array([6.0, 6.0, 20.0, 40.0, 40.0, 20.0])  # x y z phi theta psi
    np.testing.assert_array_equal(beta1, 3 * w_o)
    np.testing.assert_array_equal(beta2, 3 * w_o**2)
    np.testing.assert_array_equal(beta3, w_o**3)
    assert alpha1 == alpha2 == 1.0
    # Without ESO the observers are not stepped.
    controller_step(memory, tp["state0"], tp["setpoint"], tp, eso=False)
    assert len(calls) == 1


def test_the_linear_adrc_without_eso_uses_the_measurement():
    tp = tracking_params(_baseline("ladrc"))
    rng = np.random.default_rng(3)
    state = tp["state0"] + rng.normal(0.0, 0.05, 12)
    clean = controller_reset(tp["state0"], tp)
    garbage = {**clean, "eso_z1": rng.normal(0, 1, 6), "eso_z2": rng.normal(0, 1, 6), "eso_z3": rng.normal(0, 1, 6)}
    new, out = controller_step(garbage, state, tp["setpoint"], tp, eso=False)
    _, out_clean = controller_step(clean, state, tp["setpoint"], tp, eso=False)
    np.testing.assert_array_equal(out["rotor_speed"], out_clean["rotor_speed"])  # the estimates are not read
    np.testing.assert_array_equal(out["eso_z1"], state[[0, 1, 2, 6, 7, 8]])
    np.testing.assert_array_equal(out["eso_z2"], state[[3, 4, 5, 9, 10, 11]])
    np.testing.assert_array_equal(out["eso_z3"], 0.0)
    for key in ("eso_z1", "eso_z2", "eso_z3"):
        np.testing.assert_array_equal(new[key], garbage[key])  # not stepped
    # with ESO the same memories do give different commands (the comparison above can fail)
    _, out_eso = controller_step(garbage, state, tp["setpoint"], tp, eso=True)
    assert not np.allclose(out_eso["rotor_speed"], out["rotor_speed"])


def test_the_linear_adrc_reset():
    tp = tracking_params(_baseline("ladrc"))
    s0 = np.arange(12, dtype=float) * 0.1
    memory = controller_reset(s0, tp)
    np.testing.assert_array_equal(memory["eso_z1"], s0[[0, 1, 2, 6, 7, 8]])
    np.testing.assert_array_equal(memory["eso_z2"], s0[[3, 4, 5, 9, 10, 11]])
    np.testing.assert_array_equal(memory["eso_z3"], 0.0)
    np.testing.assert_array_equal(memory["pos_td_x1"], s0[0:3])
    np.testing.assert_array_equal(memory["att_td_x1"], s0[6:9])


def test_each_linear_observer_must_be_discretely_stable():
    """Euler's error matrix of the linear ESO has the triple eigenvalue 1 - h w_o: stable iff h w_o < 2."""
    tp = tracking_params(_baseline("ladrc"))
    radii = check_observer_stability(tp)
    for group, w_o in (("xy", 6.0), ("z", 20.0), ("att", 40.0), ("psi", 20.0)):
        assert radii[group] == pytest.approx(abs(1.0 - 0.01 * w_o), abs=1e-4)
    sc = _baseline("ladrc", **{"control.ladrc.omega_o_att": 250.0, "sim.duration": 0.1})
    with pytest.raises(ValueError, match="control.ladrc.omega_o_att"):
        simulate_tracking(sc)


# -------------------------------------------------------------------------------------------- PID


def _integrates(before, gain, error, limit, h=0.01):
    return np.minimum(limit, np.maximum(-limit, before + h * gain * error))


def test_the_pid_holds_its_velocity_integrator_while_the_tilt_limit_is_active():
    """With a 4 deg tilt limit the 3 m step is tilt-limited about half of the time: iv is held exactly then
    (anti-windup), integrated otherwise; the rate integrator, whose loop is not saturated, integrates on."""
    sc = _baseline("pid", **{"control.tilt_max_deg": 4.0})
    tp, rows, _, _ = _fly(sc, 6.0)
    c = tp["pid"]
    ki_vel = np.array([c["ki_vel_xy"], c["ki_vel_xy"], c["ki_vel_z"]])
    ki_rate = np.array([c["ki_rate_rp"], c["ki_rate_rp"], c["ki_rate_yaw"]])
    held = 0
    for (memory, out, _), (after, _, _) in zip(rows[:-1], rows[1:]):
        assert not out["rotor_limited"]
        if out["tilt_limited"]:
            np.testing.assert_array_equal(after["iv"], memory["iv"])
            held += bool(np.any(np.abs(out["ev"]) > 1e-3))  # and there was an error to integrate
        else:
            np.testing.assert_array_equal(after["iv"], _integrates(memory["iv"], ki_vel, out["ev"], 5.0))
        np.testing.assert_array_equal(after["iw"], _integrates(memory["iw"], ki_rate, out["ew"], 30.0))
    limited = sum(out["tilt_limited"] for _, out, _ in rows)
    assert 100 < limited < 500 and held > 100


def test_the_pid_holds_both_integrators_while_a_rotor_is_at_its_limit():
    """Rotors limited to 220 rad/s (thrust-to-weight 1.08): the climb saturates them for a while."""
    sc = _baseline("pid", **{"plant.rotor_speed_max": 220.0})
    tp, rows, _, _ = _fly(sc, 4.0)
    saturated = 0
    for (memory, out, _), (after, _, _) in zip(rows[:-1], rows[1:]):
        at_limit = bool(np.any(out["rotor_speed"] >= 220.0) or np.any(out["rotor_speed"] <= 0.0))
        assert out["rotor_limited"] == at_limit
        if at_limit:
            saturated += 1
            np.testing.assert_array_equal(after["iv"], memory["iv"])
            np.testing.assert_array_equal(after["iw"], memory["iw"])
        elif not out["tilt_limited"]:
            assert not np.array_equal(after["iv"], memory["iv"])
    assert saturated > 20


def test_the_pid_velocity_integrator_removes_a_constant_disturbances_steady_error():
    """Hovering at the setpoint under a constant (0.3, -0.2, 0.5) m/s^2 for 25 s: with the integrators the error
    goes to ~0 and iv to -d; without them (ki_vel = 0) it stays at d / (kp_pos kp_vel)."""
    sc = _baseline("pid", **CONSTANT_GUST, **{"initial.position": [3.0, 2.0, 2.0]})
    _, _, state, memory = _fly(sc, 25.0)
    assert np.max(np.abs(state[0:3] - [3.0, 2.0, 2.0])) < 3e-3
    np.testing.assert_allclose(memory["iv"], [-0.3, 0.2, -0.5], rtol=0.02)
    no_i = _baseline("pid", **CONSTANT_GUST, **{"initial.position": [3.0, 2.0, 2.0], "control.pid.ki_vel_xy": 0.0,
                                                "control.pid.ki_vel_z": 0.0})
    _, _, state_no_i, memory_no_i = _fly(no_i, 25.0)
    np.testing.assert_array_equal(memory_no_i["iv"], 0.0)
    np.testing.assert_allclose(state_no_i[0:3] - [3.0, 2.0, 2.0], [0.3 / (0.95 * 1.8), -0.2 / (0.95 * 1.8), 0.5 / 4.0],
                               rtol=0.02)


def test_the_pid_reset_and_its_diagnostics():
    tp = tracking_params(_baseline("pid"))
    s0 = np.arange(12, dtype=float) * 0.1
    memory = controller_reset(s0, tp)
    np.testing.assert_array_equal(memory["v_prev"], s0[3:6])
    np.testing.assert_array_equal(memory["w_prev"], s0[9:12])
    for key in ("iv", "iw", "dv", "dw"):
        np.testing.assert_array_equal(memory[key], 0.0)
    assert "att_td_x1" not in memory  # the cascade has no attitude TDs
    _, out = controller_step(memory, s0, tp["setpoint"], tp)
    np.testing.assert_array_equal(out["attitude_ref"], [out["phi_d"], out["theta_d"], tp["setpoint"][3]])
    p_sp, q_sp, r_sp = out["rate_ref"]
    assert p_sp == pytest.approx(max(-math.radians(220.0), min(math.radians(220.0), 6.5 * (out["phi_d"] - s0[6]))))
    assert abs(r_sp) <= tp["yaw_rate_max"]


# --------------------------------------------------------------------------- refused scenarios


@pytest.mark.parametrize("kind", ["ladrc", "pid"])
def test_a_missing_section_is_refused_by_name(kind):
    sc = _scenario("tracking_tuned.toml", **{"control.kind": kind})
    sc["control"].pop(kind, None)
    with pytest.raises(KeyError, match=f"control.{kind}"):
        tracking_params(sc)
    formation = _scenario("formation_tuned.toml", **{"control.kind": kind, "sim.duration": 0.1})
    formation["control"].pop(kind, None)
    with pytest.raises(KeyError, match=f"control.{kind}"):
        simulate_formation(formation)


@pytest.mark.parametrize("kind", ["ladrc", "pid"])
def test_every_missing_field_is_refused_by_name(kind):
    for field in GAINS[kind]:
        sc = _baseline(kind)
        del sc["control"][kind][field]
        with pytest.raises(KeyError, match=rf"control\.{kind}\.{field}"):
            tracking_params(sc)


@pytest.mark.parametrize(
    "key, value",
    [("control.ladrc.omega_c_xy", 0.0), ("control.ladrc.omega_o_z", -1.0), ("control.ladrc.omega_c_psi", math.inf),
     ("control.ladrc.omega_o_att", "40"), ("control.pid.kp_att", 0.0), ("control.pid.ki_vel_z", -0.1),
     ("control.pid.vel_int_max", math.inf), ("control.pid.d_cutoff_hz", math.nan), ("control.pid.kd_rate_rp", True)],
)
def test_a_field_out_of_its_range_is_refused_by_name(key, value):
    kind = key.split(".")[1]
    with pytest.raises(ValueError, match=key.replace(".", r"\.")):
        tracking_params(_baseline(kind, **{key: value}))


def test_the_pid_rate_limit_may_be_infinite_and_unknown_fields_are_refused():
    tp = tracking_params(_baseline("pid", **{"control.pid.rate_max_deg": math.inf}))
    assert tp["pid"]["rate_max"] == math.inf
    with pytest.raises(ValueError, match="omega_c_xz"):
        tracking_params(_baseline("ladrc", **{"control.ladrc.omega_c_xz": 1.0}))


@pytest.mark.parametrize("kind", ["LADRC", "lqr", "", 3])
def test_an_unknown_kind_is_refused_naming_the_allowed_values(kind):
    sc = _scenario("tracking_tuned.toml", **{"control.kind": kind})
    with pytest.raises(ValueError, match="control.kind") as err:
        tracking_params(sc)
    for allowed in CONTROLLER_KINDS:
        assert repr(allowed) in str(err.value)


if __name__ == "__main__":  # python tests/test_reference_baselines.py: (re)write the pin (only before a change!)
    pinned = {}
    for pin_run, make in PIN_RUNS.items():
        pin_result = make()
        pinned.update({f"{pin_run}.{key}": np.asarray(pin_result[key], dtype=float) for key in PIN_ARRAYS})
    np.savez_compressed(PIN, **pinned)
