"""Tests of the formation part of the independent NumPy reference (docs/algorithm.md section 5).

They pin the relative motion (eq 2, 3, 7 with erratum 4, eq 13), the pair controller (ESO eq 8, law
eq 9, TD eq 11, predictor eq 12), the link delay, the leader trajectories, the schedule, leader
selection and remapping, the feed-forward mode of the tracking controller, and whole Simulation-2
runs (short ones, and one 50 s run of a converging tuned-like variant), and the link faults (loss
model, jitter, outages with dead reckoning and the failsafe, the reference leash: one 30 s run with an
outage and one 50 s run with loss and jitter, both on the tuned preset).
"""

import copy
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from quadform.reference import (
    Link,
    LossModel,
    check_formation_stability,
    controller_reset,
    controller_step,
    fal,
    follower_input,
    formation_f,
    formation_f_as_printed,
    gilbert_elliott_probabilities,
    leader_reference,
    link_delay_steps,
    link_rng,
    loss_pattern,
    pair_params,
    pair_reset,
    pair_step,
    relative_rate,
    relative_state,
    remap_offsets,
    schedule_index,
    schedule_table,
    select_new_leader,
    simulate_formation,
    to_earth_frame,
    to_leader_frame,
    tracking_params,
    wrap_angle,
)

PRESETS = Path(__file__).resolve().parents[1] / "python" / "quadform" / "presets"


def _load(name):
    with open(PRESETS / name, "rb") as handle:
        return tomllib.load(handle)


@pytest.fixture(scope="module")
def paper():
    return _load("formation_paper.toml")


@pytest.fixture(scope="module")
def tuned_like(paper):
    """Table 2 with a formation ESO that is not at the h beta_1 = 2 edge (beta_1 = 100, beta_2 = 20)
    and the tuned tracking gains of presets/tracking_tuned.toml for the vehicles."""
    sc = copy.deepcopy(paper)
    sc["formation"]["beta_1"] = [100.0] * 4
    sc["formation"]["beta_2"] = [20.0] * 4
    sc["control"] = copy.deepcopy(_load("tracking_tuned.toml")["control"])
    return sc


def _random_state(rng):
    s = np.zeros(12)
    s[0:3] = rng.uniform(-10.0, 10.0, 3)
    s[3:6] = rng.uniform(-3.0, 3.0, 3)
    s[6:8] = rng.uniform(-0.3, 0.3, 2)
    s[8] = rng.uniform(-math.pi, math.pi)
    s[9:12] = rng.uniform(-1.0, 1.0, 3)
    return s


# ------------------------------------------------------------------------------ relative motion


def _motion(t, c):
    """A smooth motion of one vehicle: state (12,) with u, v, w, r the exact derivatives."""
    a, b, w = c
    s = np.zeros(12)
    s[0:3] = [a[0] * math.sin(w[0] * t + b[0]), a[1] * math.cos(w[1] * t + b[1]), a[2] * t * t + b[2] * t]
    s[3:6] = [a[0] * w[0] * math.cos(w[0] * t + b[0]), -a[1] * w[1] * math.sin(w[1] * t + b[1]),
              2 * a[2] * t + b[2]]
    s[8] = a[3] * math.sin(w[3] * t) + b[3] * t + c[0][4]
    s[11] = a[3] * w[3] * math.cos(w[3] * t) + b[3]
    return s


def test_eq3_is_the_derivative_of_eq2():
    rng = np.random.default_rng(11)
    dt = 1e-5
    for _ in range(20):
        cl = (rng.uniform(-5, 5, 5), rng.uniform(-2, 2, 4), rng.uniform(0.2, 2.0, 4))
        cf = (rng.uniform(-5, 5, 5), rng.uniform(-2, 2, 4), rng.uniform(0.2, 2.0, 4))
        for t in rng.uniform(0.0, 20.0, 5):
            lp = relative_state(_motion(t + dt, cl), _motion(t + dt, cf))
            lm = relative_state(_motion(t - dt, cl), _motion(t - dt, cf))
            fd = (lp - lm) / (2 * dt)
            fd[3] = wrap_angle(lp[3] - lm[3]) / (2 * dt)  # lambda_psi is wrapped: differentiate the wrap
            rate = relative_rate(_motion(t, cl), _motion(t, cf))
            np.testing.assert_allclose(rate, fd, rtol=1e-6, atol=1e-6)
    # lambda_psi is wrapped to (-pi, pi]: psi_F = 3.0, psi_L = -3.0 is 6 - 2 pi, not 6.
    sl, sf = np.zeros(12), np.zeros(12)
    sl[8], sf[8] = -3.0, 3.0
    assert relative_state(sl, sf)[3] == pytest.approx(6.0 - 2 * math.pi)


def test_eq2_is_the_leader_frame():
    """Eq 1-2: the follower's position in the frame rotated by the leader's yaw."""
    sl, sf = np.zeros(12), np.zeros(12)
    sl[0:3], sl[8] = [1.0, 2.0, 3.0], math.pi / 2  # leader facing +y
    sf[0:3], sf[8] = [1.0, 5.0, 1.0], math.pi / 2 + 0.1
    np.testing.assert_allclose(relative_state(sl, sf), [3.0, 0.0, -2.0, 0.1], atol=1e-12)


def test_eq7_with_f_fixed_and_erratum4():
    """lambda' = f(lambda) + u exactly (eq 7 without delay and Delta) with erratum 4 fixed; the
    printed second row of f (cos psi_L u_L) gets it wrong by (cos - sin) psi_L u_L."""
    rng = np.random.default_rng(5)
    worst_printed = 0.0
    for _ in range(200):
        sl, sf = _random_state(rng), _random_state(rng)
        lam = relative_state(sl, sf)
        lhs = relative_rate(sl, sf)
        np.testing.assert_allclose(formation_f(lam, sl) + follower_input(sl, sf), lhs, rtol=0, atol=1e-12)
        printed = formation_f_as_printed(lam, sl) + follower_input(sl, sf)
        np.testing.assert_allclose(printed[[0, 2, 3]], lhs[[0, 2, 3]], atol=1e-12)
        expected_gap = (math.cos(sl[8]) - math.sin(sl[8])) * sl[3]
        assert printed[1] - lhs[1] == pytest.approx(expected_gap, abs=1e-12)
        worst_printed = max(worst_printed, abs(printed[1] - lhs[1]))
    assert worst_printed > 1.0  # the printed row is really wrong, not a rounding matter


def test_eq13_inverts_eq7_u():
    rng = np.random.default_rng(8)
    for _ in range(100):
        sl, sf = _random_state(rng), _random_state(rng)
        u = follower_input(sl, sf)
        np.testing.assert_allclose(to_earth_frame(u, sl[8]), sf[[3, 4, 5, 11]], atol=1e-12)
        v = rng.normal(size=4)
        np.testing.assert_allclose(to_leader_frame(to_earth_frame(v, sl[8]), sl[8]), v, atol=1e-12)
    # Eq 13 by hand: leader facing +y, u_x (forward in M) is +y in the earth frame.
    np.testing.assert_allclose(to_earth_frame([1.0, 0.0, 0.5, 0.2], math.pi / 2), [0.0, 1.0, 0.5, 0.2],
                               atol=1e-15)


# ------------------------------------------------------------------------------ pair controller


@pytest.fixture(scope="module")
def stable_pp(paper):
    fm = dict(paper["formation"], beta_1=[100.0] * 4, beta_2=[20.0] * 4)
    return pair_params(fm, paper["sim"]["control_period"])


def test_pair_eso_converges_on_first_order_system(stable_pp):
    """lambda' = U + d with d constant: s1 -> lambda, s2 -> d (eq 8), lambda -> lambda_ref (eq 9)."""
    h = stable_pp["h"]
    d = np.array([0.3, -0.5, 0.2, -0.1])
    ref = np.array([1.0, -2.0, 0.5, 0.3])
    lam = np.zeros(4)
    mem = pair_reset(lam)
    s2_hist = []
    for _ in range(2000):
        mem, out = pair_step(mem, lam, ref, stable_pp, tau=0.0, predictor=False)
        lam = lam + h * (out["U"] + d)  # the plant is driven by exactly what the ESO is fed
        s2_hist.append(mem["s2"].copy())
    s2_hist = np.array(s2_hist)
    np.testing.assert_allclose(mem["s2"], d, atol=1e-6)
    np.testing.assert_allclose(mem["s1"], lam, atol=1e-6)
    np.testing.assert_allclose(lam, ref, atol=1e-6)
    assert np.all(np.abs(s2_hist[0]) < 0.5 * np.abs(d))  # it had to converge, not start there


def test_pair_loop_through_td_and_delay(stable_pp, paper):
    """Closed through the TD and a 0.15 s delay (the plant gets u(t - tau)), the loop settles with
    beta = (100, 20); with Table 2's beta = (200, 4) (h beta_1 = 2) it diverges (DESIGN.md item 8)."""
    h, tau = stable_pp["h"], 0.15
    n = link_delay_steps(tau, h)
    table2 = pair_params(paper["formation"], h)

    def run(pp, steps):
        lam = np.zeros(4)
        ref = np.array([-5.0, 2.0, 1.0, 0.2])
        mem = pair_reset(lam)
        pipe = [np.zeros(4)] * n
        for _ in range(steps):
            mem, out = pair_step(mem, lam, ref, pp, tau)
            pipe.append(out["u"])
            lam = lam + h * (pipe.pop(0) - 0.5)
        return np.max(np.abs(lam - ref))

    assert run(stable_pp, 2000) < 1e-4
    assert run(table2, 2000) > 10.0


def test_predictor_term_is_tau_x2(stable_pp):
    rng = np.random.default_rng(2)
    tau = 0.15
    for _ in range(20):
        mem = {key: rng.normal(size=4) for key in ("s1", "s2", "x1", "x2")}
        lam, ref = rng.normal(size=4), rng.normal(size=4)
        new_p, out_p = pair_step(mem, lam, ref, stable_pp, tau, predictor=True)
        new_n, out_n = pair_step(mem, lam, ref, stable_pp, tau, predictor=False)
        for key in new_p:  # the switch changes only what is sent, not the controller's memory
            np.testing.assert_array_equal(new_p[key], new_n[key])
        np.testing.assert_array_equal(out_n["u"], new_n["x1"])
        np.testing.assert_array_equal(out_n["u_dot"], new_n["x2"])
        np.testing.assert_allclose(out_p["u"] - out_n["u"], tau * new_p["x2"], atol=1e-15)
        a = (new_p["x2"] - mem["x2"]) / stable_pp["h"]
        np.testing.assert_allclose(out_p["u_dot"] - out_n["u_dot"], tau * a, rtol=1e-9, atol=1e-12)
        # x1 integrates the old x2 (eq 11); U is the law of eq 9 on the old s1, s2.
        np.testing.assert_allclose(new_p["x1"], mem["x1"] + stable_pp["h"] * mem["x2"])
        e = ref - mem["s1"]
        e[3] = wrap_angle(e[3])
        np.testing.assert_allclose(out_p["U"], stable_pp["k"] * fal(e, stable_pp["alpha"], stable_pp["delta"])
                                   - mem["s2"])


def test_pair_psi_errors_are_wrapped(stable_pp):
    mem = pair_reset([0.0, 0.0, 0.0, 3.1])
    _, out = pair_step(mem, [0.0, 0.0, 0.0, 3.1], [0.0, 0.0, 0.0, -3.1], stable_pp, 0.0)
    assert out["e"][3] == pytest.approx(2 * math.pi - 6.2)  # the short way, through pi
    assert out["U"][3] > 0


# ----------------------------------------------------------------------------------------- link


def test_delay_steps():
    h = 0.01
    assert link_delay_steps(0.15, h) == 15  # 0.15 / 0.01 = 14.999999999999998
    assert link_delay_steps(0.10, h) == 10
    assert link_delay_steps(0.105, h) == 11  # rounded up to the next sample
    assert link_delay_steps(0.0, h) == 0
    assert link_delay_steps(0.01, h) == 1
    with pytest.raises(ValueError):
        Link(256, np.zeros(13))  # beyond the 256-packet buffer


def test_link_delivers_after_n_steps_and_holds_initial():
    initial = np.zeros(13)
    initial[0] = -math.inf
    initial[1:4] = [1.0, 2.0, 3.0]
    link = Link(3, initial)
    got = []
    for k in range(8):
        packet = np.full(13, float(k))
        link.send(k, packet)
        got.append(link.receive(k)[0])
    assert got[:3] == [-math.inf] * 3
    assert got[3:] == [0.0, 1.0, 2.0, 3.0, 4.0]
    zero = Link(0, initial)
    zero.send(0, np.full(13, 7.0))
    assert zero.receive(0)[0] == 7.0


# ----------------------------------------------------------------- trajectories, schedule, leader


def test_leader_trajectories():
    ramp = leader_reference({"trajectory": "ramp", "start": [1, 2, 3], "velocity": [0.3, 0.4, 0.2],
                             "psi_deg": 90.0}, 10.0)
    np.testing.assert_allclose(ramp, [4, 6, 5, 0.3, 0.4, 0.2, 0, 0, 0, math.pi / 2, 0, 0])
    circle = {"trajectory": "circle", "center": [1.0, 0.0, 5.0], "radius": 2.0, "angular_rate": 0.5}
    dt = 1e-5
    for t in (0.0, 1.3, 7.0):
        c0, cp, cm = (leader_reference(circle, t + s) for s in (0.0, dt, -dt))
        assert np.linalg.norm(c0[0:2] - [1.0, 0.0]) == pytest.approx(2.0) and c0[2] == 5.0
        np.testing.assert_allclose(c0[3:6], (cp[0:3] - cm[0:3]) / (2 * dt), atol=1e-8)
        np.testing.assert_allclose(c0[6:9], (cp[3:6] - cm[3:6]) / (2 * dt), atol=1e-8)
    wp = {"trajectory": "waypoints", "waypoints": [[0, 0, 0, 0], [10, 10, 0, 0], [20, 10, 5, 2]]}
    np.testing.assert_allclose(leader_reference(wp, 5.0)[0:6], [5, 0, 0, 1, 0, 0])
    np.testing.assert_allclose(leader_reference(wp, 15.0)[0:6], [10, 2.5, 1, 0, 0.5, 0.2])
    np.testing.assert_allclose(leader_reference(wp, 25.0)[0:6], [10, 5, 2, 0, 0, 0])  # held


def test_schedule_lookup(paper):
    t0s, offsets = schedule_table(paper["schedule"], 3)
    np.testing.assert_array_equal(t0s, [0.0, 15.0, 30.0])
    assert offsets.shape == (3, 3, 4)
    assert np.all(np.isnan(offsets[:, 0]))  # the leader has no offset
    np.testing.assert_array_equal(offsets[1, 1], [0.0, -3.0, 2.0, 0.0])
    np.testing.assert_array_equal(offsets[2, 2], [-5.0, -5.0, 0.0, 0.0])
    for t, i in [(0.0, 0), (14.99, 0), (15.0, 1), (1500 * 0.01, 1), (29.999, 1), (30.0, 2), (50.0, 2)]:
        assert schedule_index(t0s, t) == i, t


def test_leader_selection_and_remapping():
    # Vehicle 0 (leader) fails; followers 1..4. Offsets (x, y, z, psi) in the current interval.
    off = np.array([
        [np.nan] * 4,
        [3.0, 4.0, 0.0, 0.0],    # |.| = 5
        [0.0, -3.0, 2.0, 0.1],   # |.| = sqrt(13)
        [-2.0, 0.0, 3.0, 0.0],   # |.| = sqrt(13): tie with vehicle 2, the lower index wins
        [1.0, 1.0, 1.0, 0.0],    # |.| = sqrt(3), but it has failed too
    ])
    assert select_new_leader(off, [1, 2, 3]) == 2
    assert select_new_leader(off, [3, 1]) == 3
    assert select_new_leader(off, [1, 2, 3, 4]) == 4
    with pytest.raises(ValueError):
        select_new_leader(off, [])
    table = np.stack([off, off * 2.0])  # two intervals
    new = remap_offsets(table, 2, failed=[0, 4])
    assert new.shape == table.shape
    for i in range(2):
        np.testing.assert_allclose(new[i, 1], table[i, 1] - table[i, 2])
        np.testing.assert_allclose(new[i, 3], table[i, 3] - table[i, 2])
        for gone in (0, 2, 4):
            assert np.all(np.isnan(new[i, gone]))
    np.testing.assert_allclose(new[0, 1], [3.0, 7.0, -2.0, -0.1])
    # The paper's first interval: (-5, -5, 0) and (5, -5, 0) tie; vehicle 2 (index 1) takes over.
    paper_off = np.array([[np.nan] * 4, [-5.0, -5.0, 0.0, 0.0], [5.0, -5.0, 0.0, 0.0]])
    assert select_new_leader(paper_off, [1, 2]) == 1
    np.testing.assert_allclose(remap_offsets(paper_off, 1, [0])[2], [10.0, 0.0, 0.0, 0.0])


# ------------------------------------------------------------------------ feed-forward tracking


def test_feedforward_bypasses_position_and_yaw_tds(tuned_like):
    params = tracking_params(tuned_like)
    s = np.zeros(12)
    s[0:3] = [0.5, -0.2, 1.0]
    mem = controller_reset(s)
    ff = np.array([1.0, 2.0, 3.0, 0.3, -0.4, 0.2, 0.1, 0.2, -0.3, 0.7, 0.05, 0.01])
    new, out = controller_step(mem, s, None, params, eso=True, feedforward=ff)
    np.testing.assert_array_equal(out["position_d"], ff[0:3])
    np.testing.assert_array_equal(new["pos_td_x2"], ff[3:6])
    assert out["attitude_d"][2] == ff[9]
    # The yaw torque follows the packet's psi_ref, r_ref, r_ref' (eq 31 with psi_d'' = r_ref'), with
    # r_d = -k1 e1 + r_ref clamped to +-yaw_rate_max (section 3 step 6; here 7.05 rad/s -> 200 deg/s).
    Iz, k1, k2 = params["plant"]["Iz"], params["inner"]["k_psi1"], params["inner"]["k_psi2"]
    e1 = wrap_angle(0.0 - ff[9])
    r_d = -k1 * e1 + ff[10]
    r_max = math.radians(tuned_like["control"]["yaw_rate_max_deg"])
    assert r_d > r_max
    tau_psi = Iz * (ff[11] - e1 - k1 * (0.0 - ff[10]) - k2 * (0.0 - r_max))
    assert out["wrench_commanded"][3] == pytest.approx(tau_psi, rel=1e-12)
    unlimited = dict(params, yaw_rate_max=math.inf)
    out_inf = controller_step(mem, s, None, unlimited, eso=True, feedforward=ff)[1]
    tau_psi_inf = Iz * (ff[11] - e1 - k1 * (0.0 - ff[10]) - k2 * (0.0 - r_d))
    assert out_inf["wrench_commanded"][3] == pytest.approx(tau_psi_inf, rel=1e-12)
    np.testing.assert_array_equal(out_inf["wrench_commanded"][0:3], out["wrench_commanded"][0:3])
    # The outer loop uses the fed-forward references (eq 24 with x_d'' = a_ref, ...).
    setpoint_out = controller_step(mem, s, [1.0, 2.0, 3.0, 0.7], params, eso=True)[1]
    assert not np.allclose(setpoint_out["U"], out["U"])
    # With a packet equal to the setpoint and zero rates the phi/theta TDs still run.
    ff0 = np.zeros(12)
    ff0[0:3] = s[0:3]
    _, hover_out = controller_step(mem, s, None, params, eso=True, feedforward=ff0)
    np.testing.assert_allclose(hover_out["U"], [0.0, 0.0], atol=1e-12)
    with pytest.raises(ValueError):
        controller_step(mem, s, None, params, feedforward=np.zeros(4))


# -------------------------------------------------------------------------------- Simulation 2


def _check_conventions(res, n_veh, failed_from=None):
    """Shapes; NaN rows of lam / lam_ref exactly for the current leader and failed vehicles
    (``failed_from``: {vehicle: first row it counts as failed}); zero columns 9, 10 of reference."""
    failed_from = failed_from or {}
    n = len(res["t"])
    for key, shape in [("state", (n, n_veh, 12)), ("reference", (n, n_veh, 12)), ("control", (n, n_veh, 4)),
                       ("rotor_speed", (n, n_veh, 4)), ("lam", (n, n_veh, 4)), ("lam_ref", (n, n_veh, 4))]:
        assert res[key].shape == shape, key
    assert res["leader"].shape == (n,) and res["leader"].dtype.kind == "i"
    rows = np.arange(n)[:, None]
    vehicles = np.arange(n_veh)[None, :]
    gone = vehicles == res["leader"][:, None]
    for vehicle, k0 in failed_from.items():
        gone = gone | ((vehicles == vehicle) & (rows >= k0))
    for key in ("lam", "lam_ref"):
        np.testing.assert_array_equal(np.all(np.isnan(res[key]), axis=2), gone)
        np.testing.assert_array_equal(np.any(np.isnan(res[key]), axis=2), gone)
    np.testing.assert_array_equal(res["reference"][:, :, 9:11], 0.0)


def test_short_simulation2_tuned_like(tuned_like):
    sc = copy.deepcopy(tuned_like)
    sc["sim"]["duration"] = 4.0
    res = simulate_formation(sc)
    h = sc["sim"]["control_period"]
    assert res["diverged_at"] is None
    assert len(res["t"]) == 401
    for key in ("state", "reference", "control", "rotor_speed"):
        assert np.all(np.isfinite(res[key])), key
    _check_conventions(res, 3)
    assert np.all(res["leader"] == 0)
    ref, state = res["reference"], res["state"]
    # The leader's reference is the ramp (no delay), its yaw the trajectory's.
    t = res["t"][:, None]
    np.testing.assert_allclose(ref[:, 0, 0:3], t * np.array([0.3, 0.4, 0.2]), atol=1e-12)
    np.testing.assert_allclose(ref[:, 0, 3:6], np.tile([0.3, 0.4, 0.2], (401, 1)))
    np.testing.assert_array_equal(ref[:, 0, 8], 0.0)
    # Followers hold their initial position and yaw until the first packet: 15 and 10 steps.
    for j, n_j in [(1, 15), (2, 10)]:
        np.testing.assert_array_equal(ref[:n_j, j, 0:3], np.tile(state[0, j, 0:3], (n_j, 1)))
        np.testing.assert_array_equal(ref[:n_j, j, 3:6], 0.0)
        assert np.any(ref[n_j, j, 3:6] != 0.0)
        # After it: the integrated reference, p_ref(k+1) = p_ref(k) + h v_ref(k).
        np.testing.assert_allclose(np.diff(ref[n_j:, j, 0:3], axis=0), h * ref[n_j:-1, j, 3:6], atol=1e-12)
        np.testing.assert_allclose(np.diff(ref[n_j:, j, 8]), h * ref[n_j:-1, j, 11], atol=1e-12)
    # lambda is the true relative state w.r.t. vehicle 1; lam_ref the first interval of Table 2.
    k = 250
    np.testing.assert_allclose(res["lam"][k, 1], relative_state(state[k, 0], state[k, 1]))
    np.testing.assert_array_equal(res["lam_ref"][:, 1], np.tile([-5.0, -5.0, 0.0, 0.0], (401, 1)))
    # The formation is being approached: the x-y error of both pairs passes below a fifth of its
    # initial value (with k = 1 it then overshoots; see test_full_50s_run_converging_variant).
    err = np.linalg.norm((res["lam"] - res["lam_ref"])[:, :, 0:2], axis=2)
    for j in (1, 2):
        assert np.min(err[:, j]) < 0.2 * err[0, j]


def test_simulation2_predictor_switch_and_seeded_noise(tuned_like):
    sc = copy.deepcopy(tuned_like)
    sc["sim"]["duration"] = 1.0
    with_p = simulate_formation(sc, predictor=True)
    without = simulate_formation(sc, predictor=False)
    # Identical until the followers' first packets arrive, different afterwards.
    np.testing.assert_array_equal(with_p["state"][:11], without["state"][:11])
    assert not np.allclose(with_p["reference"][-1, 1], without["reference"][-1, 1])
    sc["noise"] = {"position_std": 0.01, "yaw_std_deg": 0.1}
    a, b = simulate_formation(sc), simulate_formation(sc)
    np.testing.assert_array_equal(a["state"], b["state"])  # seeded
    assert not np.allclose(a["state"], with_p["state"])
    sc["sim"]["seed"] = 1
    c = simulate_formation(sc)
    assert not np.allclose(a["state"][-1], c["state"][-1])


def test_simulation2_leader_failure(tuned_like):
    sc = copy.deepcopy(tuned_like)
    sc["sim"]["duration"] = 5.0
    sc["formation"]["k"] = [0.5] * 4
    res = simulate_formation(sc, leader_failure_at=3.0)
    kf = res["failure_step"]
    assert kf == 300 and res["diverged_at"] is None
    np.testing.assert_array_equal(res["leader"][:kf], 0)
    np.testing.assert_array_equal(res["leader"][kf:], 1)  # tie (-5,-5,0) / (5,-5,0): vehicle 2
    _check_conventions(res, 3, failed_from={0: kf})
    assert np.all(np.isnan(res["lam"][kf:, 0:2])) and np.all(np.isnan(res["lam_ref"][kf:, 0:2]))
    np.testing.assert_array_equal(res["lam_ref"][kf:, 2], np.tile([10.0, 0.0, 0.0, 0.0], (501 - kf, 1)))
    np.testing.assert_allclose(res["lam"][kf:, 2],
                               [relative_state(res["state"][k, 1], res["state"][k, 2]) for k in range(kf, 501)])
    # The failed leader holds the position and yaw it had at the failure step, with zero rates.
    ref0 = res["reference"][kf:, 0]
    np.testing.assert_array_equal(ref0[:, 0:3], np.tile(res["state"][kf, 0, 0:3], (501 - kf, 1)))
    np.testing.assert_array_equal(ref0[:, 3:6], 0.0)
    np.testing.assert_array_equal(ref0[:, 8], res["state"][kf, 0, 8])
    # The new leader's reference does not jump (continuous integration, then the shifted mission).
    ref1 = res["reference"][:, 1, 0:3]
    assert np.max(np.abs(np.diff(ref1[kf - 20:kf + 40], axis=0))) < 0.05
    # After its delay (15 steps), the new leader's packets are the mission ramp, shifted.
    np.testing.assert_allclose(res["reference"][kf + 15:, 1, 3:6], np.tile([0.3, 0.4, 0.2], (501 - kf - 15, 1)))


def test_paper_preset_formation_starts_finite(paper):
    """Table 2 as printed: the run is accepted (each open formation ESO is just inside the
    forward-Euler edge, spectral radius ~ 0.9987) and the first seconds are finite."""
    radii = check_formation_stability(pair_params(paper["formation"], paper["sim"]["control_period"]))
    np.testing.assert_allclose(radii, math.sqrt(1 - 0.01**2 * 4.0 / 0.005**0.35), rtol=1e-9)
    assert np.all(radii < 1.0) and np.all(radii > 0.998)
    sc = copy.deepcopy(paper)
    sc["sim"]["duration"] = 2.0
    res = simulate_formation(sc)
    assert res["diverged_at"] is None and np.all(np.isfinite(res["state"]))


def test_full_50s_run_converging_variant(tuned_like):
    """The one 50 s run: tuned-like gains with k = 0.5 (k = 1 of the preset limit-cycles and grows,
    see the module report).  Every pair settles to the formation of each interval of Table 2."""
    sc = copy.deepcopy(tuned_like)
    sc["formation"]["k"] = [0.5] * 4
    res = simulate_formation(sc)
    assert res["diverged_at"] is None and len(res["t"]) == 5001
    _check_conventions(res, 3)
    err = res["lam"] - res["lam_ref"]
    t = res["t"]
    for t1 in (15.0, 30.0, 50.0):  # the last second of each interval
        window = (t > t1 - 1.0) & (t < t1 - 1e-9)
        for j in (1, 2):
            assert np.max(np.abs(err[window, j, 0:3])) < 0.05, (t1, j)
            assert np.max(np.abs(err[window, j, 3])) < math.radians(0.5), (t1, j)
    # The switches really happened: a large error right after each.
    for t_switch in (15.0, 30.0):
        k = int(round(t_switch / 0.01)) + 1
        assert np.max(np.abs(err[k, 1:, 0:3])) > 1.0


# ------------------------------------------------------------------------------------ link faults


@pytest.fixture(scope="module")
def tuned():
    return _load("formation_tuned.toml")


def _bursts(pattern):
    """Lengths of the runs of True in a bool array."""
    padded = np.concatenate([[False], pattern, [False]]).astype(int)
    edges = np.diff(padded)
    return np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)


def test_independent_loss_rate_and_no_memory():
    n, L = 100_000, 0.3
    lost = loss_pattern(L, 1.0, n, np.random.default_rng(3))
    assert lost.shape == (n,) and lost.dtype == bool
    assert abs(lost.mean() - L) < 0.01
    # Independent: a loss is followed by a loss as often as by chance; bursts are geometric, mean 1/(1-L).
    assert abs(lost[1:][lost[:-1]].mean() - L) < 0.02
    assert abs(_bursts(lost).mean() - 1.0 / (1.0 - L)) < 0.05
    assert not loss_pattern(0.0, 1.0, 1000, 0).any()
    assert not loss_pattern(0.0, 4.0, 1000, 0).any()


def test_gilbert_elliott_long_run_loss_and_mean_burst():
    enter, leave = gilbert_elliott_probabilities(0.2, 5.0)
    assert leave == pytest.approx(0.2) and enter == pytest.approx(0.2 / (5.0 * 0.8))
    assert enter / (enter + leave) == pytest.approx(0.2)  # the stationary lossy fraction is L
    n = 200_000
    for L, B in [(0.2, 5.0), (0.05, 3.0), (0.3, 2.0)]:
        lost = loss_pattern(L, B, n, np.random.default_rng(17))
        bursts = _bursts(lost)
        assert abs(lost.mean() - L) < 0.1 * L + 0.005, (L, B)
        assert abs(bursts.mean() - B) < 0.08 * B, (L, B)
        # A loss is followed by another with probability 1 - 1/B, far above L: really bursts.
        assert abs(lost[1:][lost[:-1]].mean() - (1.0 - 1.0 / B)) < 0.03, (L, B)
    for bad in [(1.0, 1.0), (-0.1, 1.0), (0.2, 0.5), (0.9, 2.0)]:  # (0.9, 2): enter = 4.5 > 1
        with pytest.raises(ValueError):
            LossModel(*bad)


def test_loss_pattern_is_reproducible_with_the_seed():
    a = loss_pattern(0.2, 4.0, 5000, np.random.default_rng(9))
    b = loss_pattern(0.2, 4.0, 5000, np.random.default_rng(9))
    c = loss_pattern(0.2, 4.0, 5000, np.random.default_rng(10))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    # Each vehicle's link has its own stream.
    assert link_rng(0, 2).random() == link_rng(0, 2).random() != link_rng(0, 3).random()


def test_link_with_jitter_keeps_the_newest_and_ignores_late_older_packets():
    initial = np.zeros(13)
    initial[0] = -math.inf
    h, tau, jitter = 0.01, 0.05, 0.2
    link = Link(link_delay_steps(tau, h), initial, tau=tau, h=h, jitter_max=jitter, rng=np.random.default_rng(4))
    stamps, fresh, arrivals = [], [], []
    for k in range(400):
        link.send(k, np.full(13, float(k)))
        stamps.append(link.receive(k)[0])
        fresh.append(link.fresh)
        arrivals.append(link.arrival_step)
    stamps = np.array(stamps)
    seen = stamps[np.isfinite(stamps)]
    assert np.all(np.diff(seen) >= 0)          # never goes back to an older packet
    lag = np.arange(400)[np.isfinite(stamps)] - seen
    assert lag.min() >= 5 and lag.max() <= 25  # tau / h .. (tau + jitter_max) / h
    assert 0.2 < np.mean(fresh) < 0.9          # packets overtake one another: not one new every step
    # arrival_step is the step at which the current packet came in.
    for k in range(1, 400):
        assert arrivals[k] == (k if fresh[k] else arrivals[k - 1])
    with pytest.raises(ValueError):            # tau + jitter_max beyond the 256-packet buffer
        Link(5, initial, tau=0.05, h=h, jitter_max=2.51, rng=np.random.default_rng(0))


def test_link_loss_drops_packets():
    initial = np.zeros(13)
    initial[0] = -math.inf
    link = Link(2, initial, loss=LossModel(0.5, 1.0), rng=np.random.default_rng(1))
    sent, got = [], []
    for k in range(2000):
        sent.append(link.send(k, np.full(13, float(k))))
        got.append(link.receive(k)[0])
    assert 0.45 < 1.0 - np.mean(sent) < 0.55
    # What arrives is exactly what was not lost, 2 steps later.
    got = np.array(got)
    kept = np.flatnonzero(sent)
    np.testing.assert_array_equal(np.unique(got[np.isfinite(got)]), kept[kept <= 1997])


def test_reference_leash_bounds_the_integrated_reference(tuned):
    """The tuned preset (leash 1 m): the followers start 5 m and more from their places, so the integrated
    reference runs ahead of them; the leash holds it to 1 m, without it it runs further."""
    sc = copy.deepcopy(tuned)
    sc["sim"]["duration"] = 1.5
    on = simulate_formation(sc)
    sc["formation"]["reference_leash"] = math.inf
    off = simulate_formation(sc)
    lead_on = np.linalg.norm(on["ground_reference"][:, 1:, 0:3] - on["state"][:, 1:, 0:3], axis=2)
    lead_off = np.linalg.norm(off["ground_reference"][:, 1:, 0:3] - off["state"][:, 1:, 0:3], axis=2)
    assert np.max(lead_on) <= 1.0 + 1e-9
    assert np.max(lead_on) > 1.0 - 1e-9        # it does bind
    assert np.max(lead_off) > 1.1
    assert np.all(np.isnan(on["ground_reference"][:, 0]))  # the leader has no integrated reference
    # The yaw reference is not leashed.
    k = np.argmax(np.any(lead_on > 1.0 - 1e-9, axis=1))
    np.testing.assert_array_equal(on["ground_reference"][: k + 1, 1:, 3], off["ground_reference"][: k + 1, 1:, 3])


@pytest.fixture(scope="module")
def outage_run(tuned):
    """The tuned preset, vehicle 3's link down from 20 s to 22 s, cut at 30 s (before the last switch)."""
    sc = copy.deepcopy(tuned)
    sc["events"]["link_outages"] = [[3, 20.0, 22.0]]
    sc["sim"]["duration"] = 30.0
    return simulate_formation(sc)


def test_outage_engages_the_failsafe_until_the_link_returns(outage_run):
    res, h = outage_run, 0.01
    assert res["diverged_at"] is None and len(res["t"]) == 3001
    fs = res["failsafe"]
    assert fs.shape == (3001, 3) and fs.dtype == bool
    assert not fs[:, 0:2].any()
    # Vehicle 3 (tau = 0.10 s): its last packet, sent at 19.99 s, arrives at 20.09 s; nothing new for
    # 0.5 s -> the failsafe from 20.59 s; the first packet after the outage (sent at 22.00 s) at 22.10 s.
    on = np.flatnonzero(fs[:, 2])
    np.testing.assert_array_equal(on, np.arange(2059, 2210))
    ref, state = res["reference"][:, 2], res["state"][:, 2]
    # Between 20.09 and 20.58 s it flies the last packet on at its velocity (dead reckoning).
    dr = slice(2009, 2059)
    np.testing.assert_array_equal(ref[dr, 3:6], np.tile(ref[2009, 3:6], (50, 1)))
    np.testing.assert_allclose(ref[dr, 0:3], ref[2009, 0:3] + (np.arange(50) * h)[:, None] * ref[2009, 3:6],
                               atol=1e-12)
    np.testing.assert_allclose(ref[dr, 8], ref[2009, 8] + np.arange(50) * h * ref[2009, 11], atol=1e-12)
    assert np.linalg.norm(ref[2058, 0:3] - ref[2009, 0:3]) > 0.2  # it did move on
    # In the failsafe it holds its true position and yaw of 20.59 s, zero velocity and yaw rate.
    np.testing.assert_array_equal(ref[on, 0:3], np.tile(state[2059, 0:3], (len(on), 1)))
    np.testing.assert_array_equal(ref[on, 8], state[2059, 8])
    np.testing.assert_array_equal(ref[on][:, [3, 4, 5, 11]], 0.0)
    # Rejoined: the packet of 22.00 s, which the ground station integrated on meanwhile.
    assert np.linalg.norm(ref[2210, 0:3] - state[2059, 0:3]) > 0.5
    assert np.any(ref[2210, 3:6] != 0.0)


def test_outage_follower_rejoins_and_the_leash_holds(outage_run):
    res, t = outage_run, outage_run["t"]
    err = np.linalg.norm((res["lam"] - res["lam_ref"])[:, :, 0:3], axis=2)
    assert np.max(err[(t > 20.0) & (t < 23.0), 2]) > 0.5       # the outage did throw vehicle 3 out
    assert np.max(err[(t > 19.0) & (t < 30.0 - 1e-9), 1]) < 0.5  # vehicle 2 flies on undisturbed
    # Back within 0.1 m of its formation reference within 10 s of the link's return (22.10 s), and it
    # stays there until the next switch (30 s).
    ok = (err[:, 2] < 0.1) | (t >= 30.0 - 1e-9)
    late = np.flatnonzero(~ok)
    k_back = late[-1] + 1
    assert t[k_back] > 22.1 and t[k_back] <= 32.1
    # The leash: each follower's integrated reference within 1 m of where the station measures it
    # (no noise: the true state), and it did bind during the outage.
    lead = np.linalg.norm(res["ground_reference"][:, 1:, 0:3] - res["state"][:, 1:, 0:3], axis=2)
    assert np.max(lead) <= 1.0 + 1e-9
    assert np.max(lead[(t > 20.5) & (t < 22.2), 1]) > 1.0 - 1e-9
    # What the vehicle flies is the leashed p_ref sent at row k-10, delayed by its 10 steps.
    ref = res["reference"][:, 2, 0:3]
    fresh = np.flatnonzero(~res["failsafe"][:, 2])
    fresh = fresh[(fresh > 10) & ((fresh < 2009) | (fresh >= 2210))]
    np.testing.assert_array_equal(ref[fresh], res["ground_reference"][fresh - 10, 2, 0:3])


def test_loss_and_jitter_do_not_diverge_the_tuned_run(tuned):
    sc = copy.deepcopy(tuned)
    sc["link"].update(loss_probability=0.3, jitter_max=0.3)
    res = simulate_formation(sc)
    assert res["diverged_at"] is None and len(res["t"]) == 5001
    assert np.all(np.isfinite(res["state"]))
    t = res["t"]
    err = np.linalg.norm((res["lam"] - res["lam_ref"])[:, :, 0:3], axis=2)
    for t1 in (15.0, 30.0, 50.0):
        window = (t > t1 - 1.0) & (t < t1 - 1e-9)
        assert np.max(err[window, 1:]) < 0.1, t1
    # The faults really act: many steps without a new packet (the follower's v_ref repeats exactly),
    # and between packets the vehicle dead-reckons (its position reference moves at that v_ref).
    ref = res["reference"]
    for j in (1, 2):
        stale = np.all(ref[1:, j, 3:6] == ref[:-1, j, 3:6], axis=1)[100:]
        assert 0.25 < np.mean(stale) < 0.9, j
        k = 100 + np.flatnonzero(stale)[:50] + 1
        np.testing.assert_allclose(ref[k, j, 0:3] - ref[k - 1, j, 0:3], 0.01 * ref[k, j, 3:6], atol=1e-12)


def test_link_faults_are_reproducible_with_the_seed(tuned):
    sc = copy.deepcopy(tuned)
    sc["sim"]["duration"] = 2.0
    sc["link"].update(loss_probability=0.2, loss_burst_length=3.0, jitter_max=0.2)
    a, b = simulate_formation(sc), simulate_formation(sc)
    for key in ("state", "reference", "control", "failsafe"):
        np.testing.assert_array_equal(a[key], b[key])
    sc["sim"]["seed"] = 1
    c = simulate_formation(sc)
    assert not np.allclose(a["reference"][50:], c["reference"][50:])
    sc["link"].update(loss_probability=0.0, jitter_max=0.0)
    clean = simulate_formation(sc)
    assert not np.allclose(a["state"][-1], clean["state"][-1])


def test_link_outage_rows_are_checked(tuned):
    sc = copy.deepcopy(tuned)
    sc["sim"]["duration"] = 0.05
    for bad in ([[4, 1.0, 2.0]], [[0, 1.0, 2.0]], [[2, 3.0, 1.0]], [[2, 1.0]]):
        sc["events"]["link_outages"] = bad
        with pytest.raises(ValueError):
            simulate_formation(sc)
