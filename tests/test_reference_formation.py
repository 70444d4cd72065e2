"""Tests of the formation part of the independent NumPy reference (docs/algorithm.md section 5).

They pin the relative motion (eq 2, 3, 7 with erratum 4, eq 13), the pair controller (ESO eq 8, law
eq 9, TD eq 11, predictor eq 12), the link delay, the leader trajectories, the schedule, leader
selection and remapping, the feed-forward mode of the tracking controller, and whole Simulation-2
runs (short ones, and one 50 s run of a converging tuned-like variant), and the link faults (loss
model, jitter, outages with dead reckoning and the failsafe, the reference leash: one 30 s run with an
outage and one 50 s run with loss and jitter, both on the tuned preset), and the three choices not in
the paper (``formation.acceleration_feedforward``, ``formation.leader_feedforward`` with the turning frame's
term of eq 13, ``leader.yaw``), and ``formation.predictor`` as a string ("paper" | "none" | "smith", the Smith
predictor's store, prediction, ESO feed and ``g_then``), and the ground station's own period
(``formation.period``: slower and faster than the vehicles).
"""

import copy
import math
from pathlib import Path

import numpy as np
import pytest
from quadform.reference import (
    GroundStation,
    Link,
    LossModel,
    check_formation_stability,
    controller_reset,
    controller_step,
    fal,
    fhan,
    follower_input,
    formation_f,
    formation_f_as_printed,
    formation_params,
    gilbert_elliott_probabilities,
    leader_feedforward_state,
    leader_feedforward_term,
    leader_reference,
    link_delay_steps,
    link_rng,
    loss_pattern,
    pair_params,
    pair_reset,
    pair_step,
    predictor_kind,
    relative_rate,
    relative_state,
    remap_offsets,
    schedule_index,
    schedule_table,
    select_new_leader,
    simulate_formation,
    smith_prediction,
    station_period,
    to_earth_frame,
    to_leader_frame,
    tracking_params,
    turning_frame_acceleration,
    waypoint_headings,
    wrap_angle,
)
from quadform.scenarios import load_document

PRESETS = Path(__file__).resolve().parents[1] / "python" / "quadform" / "presets"


def _load(name):
    return load_document(PRESETS / name)  # with its base files composed under it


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
    # eq 12's predictor and k = 0.7, as when this was written (the Smith predictor's followers, at k = 0.8, do not
    # run 1 m ahead of their reference within 1.5 s: 0.94 m)
    sc["formation"].update(predictor="paper", k=[0.7] * 4)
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


# ------------------------------------------------- choices not in the paper: u', g, the leader's yaw


def test_new_fields_have_their_documented_defaults(paper):
    fm = {key: value for key, value in paper["formation"].items()
          if key not in ("acceleration_feedforward", "leader_feedforward")}
    pp = pair_params(fm, 0.01)
    assert pp["acceleration_feedforward"] == "derivative" and pp["leader_feedforward"] == "none"
    for kind in ("derivative", "rate", "none"):
        assert pair_params(dict(fm, acceleration_feedforward=kind), 0.01)["acceleration_feedforward"] == kind
    for kind in ("none", "measured", "reference"):
        assert pair_params(dict(fm, leader_feedforward=kind), 0.01)["leader_feedforward"] == kind
    for bad in (True, False, "predicted"):  # a bool (the switch's earlier form) does not say which state
        with pytest.raises(ValueError, match="leader_feedforward"):
            pair_params(dict(fm, leader_feedforward=bad), 0.01)
    with pytest.raises(ValueError, match="acceleration_feedforward"):
        pair_params(dict(fm, acceleration_feedforward="derivate"), 0.01)
    leader = {key: value for key, value in paper["leader"].items() if key != "yaw"}
    circle = dict(leader, trajectory="circle", radius=5.0, angular_rate=0.4, psi_deg=30.0)
    for t in (0.0, 3.7, 40.0):  # constant (the paper's) when absent, even on a circle
        np.testing.assert_array_equal(leader_reference(circle, t)[9:12], [math.radians(30.0), 0.0, 0.0])
        np.testing.assert_array_equal(leader_reference(circle, t), leader_reference(dict(circle, yaw="constant"), t))
    with pytest.raises(ValueError, match="leader.yaw"):
        leader_reference(dict(circle, yaw="along_track"), 0.0)


@pytest.mark.parametrize("predictor", [True, False])
def test_acceleration_feedforward_kinds(stable_pp, predictor):
    """u' = x2 + tau a ("derivative", with the predictor; x2 without), x2 ("rate"), 0 ("none"); the kind
    changes only what is sent as u', not u, U or the controller's memory."""
    rng = np.random.default_rng(21)
    tau, h = 0.15, stable_pp["h"]
    kinds = {kind: dict(stable_pp, acceleration_feedforward=kind) for kind in ("derivative", "rate", "none")}
    default = {key: value for key, value in stable_pp.items() if key != "acceleration_feedforward"}
    for _ in range(20):
        mem = {key: rng.normal(size=4) for key in ("s1", "s2", "x1", "x2")}
        lam, ref = rng.normal(size=4), rng.normal(size=4)
        steps = {kind: pair_step(mem, lam, ref, pp, tau, predictor=predictor) for kind, pp in kinds.items()}
        new_d, out_d = steps["derivative"]
        for kind in ("rate", "none"):
            new, out = steps[kind]
            for key in new_d:
                np.testing.assert_array_equal(new[key], new_d[key])
            for key in ("u", "U", "a"):
                np.testing.assert_array_equal(out[key], out_d[key])
        a = (new_d["x2"] - mem["x2"]) / h  # the TD's acceleration of this step
        assert np.all(np.abs(a) > 0.0)     # so that the difference below is not trivially 0
        np.testing.assert_array_equal(steps["rate"][1]["u_dot"], new_d["x2"])
        np.testing.assert_allclose(out_d["u_dot"] - steps["rate"][1]["u_dot"], tau * a if predictor else 0.0,
                                   rtol=1e-9, atol=1e-12)
        np.testing.assert_array_equal(steps["none"][1]["u_dot"], np.zeros(4))
        # absent: "derivative"
        np.testing.assert_array_equal(pair_step(mem, lam, ref, default, tau, predictor=predictor)[1]["u_dot"],
                                      out_d["u_dot"])


def _leader_state():
    sl = np.zeros(12)
    sl[0:3] = [2.0, -1.0, 4.0]
    sl[3:6] = [1.0, 2.0, 0.5]     # u_L, v_L, w_L
    sl[8] = math.pi / 6           # psi_L
    sl[11] = 0.3                  # r_L
    return sl


def test_leader_feedforward_term_by_hand():
    """g = f(lambda_ref, leader) of eq 7 (erratum 4 fixed), by hand for psi_L = 30 deg,
    (u, v, w)_L = (1, 2, 0.5), r_L = 0.3, lambda_ref = (-5, 3, 1, 0.2)."""
    c, s = math.sqrt(3.0) / 2.0, 0.5
    want = [3.0 * 0.3 - c * 1.0 - s * 2.0,    # lambda_y r_L - cos psi u - sin psi v   = -0.9660254
            5.0 * 0.3 - c * 2.0 + s * 1.0,    # -lambda_x r_L - cos psi v + sin psi u  =  0.2679492
            -0.5, -0.3]
    g = leader_feedforward_term([-5.0, 3.0, 1.0, 0.2], _leader_state())
    np.testing.assert_allclose(g, want, rtol=0, atol=1e-15)
    np.testing.assert_allclose(g, [-0.9660254037844386, 0.2679491924311228, -0.5, -0.3], rtol=0, atol=1e-15)


def test_leader_feedforward_single_step_by_hand(stable_pp):
    """One step with g: U = k fal(e) - s2 - g; the TD runs on that U; the ESO is fed U + g."""
    pp, h, tau = stable_pp, stable_pp["h"], 0.15
    mem = {"s1": np.array([-4.0, 2.5, 0.8, 0.1]), "s2": np.array([0.2, -0.1, 0.05, 0.02]),
           "x1": np.array([-0.22, 0.44, 0.73, 0.43]), "x2": np.array([0.1, -0.1, 0.05, 0.0])}
    lam = np.array([-4.1, 2.45, 0.82, 0.12])
    ref = np.array([-5.0, 3.0, 1.0, 0.2])
    g = leader_feedforward_term(ref, _leader_state())
    new, out = pair_step(mem, lam, ref, pp, tau, predictor=True, g=g)
    for c in range(4):
        e = ref[c] - mem["s1"][c]
        U = pp["k"][c] * fal(e, pp["alpha"][c], pp["delta"][c]) - mem["s2"][c] - g[c]
        a = fhan(mem["x1"][c] - U, mem["x2"][c], pp["td_r"][c], pp["td_h0"][c])
        x1 = mem["x1"][c] + h * mem["x2"][c]
        x2 = mem["x2"][c] + h * a
        e_o = mem["s1"][c] - lam[c]
        s1 = mem["s1"][c] + h * (-pp["beta_1"][c] * e_o + U + g[c] + mem["s2"][c])
        s2 = mem["s2"][c] - h * pp["beta_2"][c] * fal(e_o, pp["alpha_ob"], pp["delta_ob"])
        assert abs(a) < pp["td_r"][c]  # the TD in its linear region here (x1 near U): a depends on g
        assert out["U"][c] == pytest.approx(U, rel=1e-12, abs=1e-12), c
        assert new["x1"][c] == pytest.approx(x1, rel=1e-12, abs=1e-12), c
        assert new["x2"][c] == pytest.approx(x2, rel=1e-12, abs=1e-12), c
        assert out["u"][c] == pytest.approx(x1 + tau * x2, rel=1e-12, abs=1e-12), c
        assert out["u_dot"][c] == pytest.approx(x2 + tau * a, rel=1e-12, abs=1e-12), c
        assert new["s1"][c] == pytest.approx(s1, rel=1e-12, abs=1e-12), c
        assert new["s2"][c] == pytest.approx(s2, rel=1e-12, abs=1e-12), c
    # Against the paper's step (g = 0): U is shifted by exactly -g; the ESO, fed U + g, is the same as the
    # paper's fed its U, so its memory does not change; the TD (on U) and what is sent do.
    new0, out0 = pair_step(mem, lam, ref, pp, tau, predictor=True)
    np.testing.assert_allclose(out["U"], out0["U"] - g, rtol=0, atol=1e-15)
    np.testing.assert_allclose(new["s1"], new0["s1"], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(new["s2"], new0["s2"])
    np.testing.assert_array_equal(new["x1"], new0["x1"])  # x1 integrates the old x2
    assert np.all(new["x2"] != new0["x2"]) and np.all(out["u"] != out0["u"])
    np.testing.assert_array_equal(pair_step(mem, lam, ref, pp, tau, predictor=True, g=np.zeros(4))[0]["x2"],
                                  new0["x2"])


def test_leader_feedforward_leaves_the_eso_only_the_unknown_part(stable_pp):
    """lambda' = f(lambda) + U (eq 7, no delay, Delta = 0) behind a leader at constant velocity and yaw rate:
    with g = f(lambda_ref) the ESO's s2 estimates f - g, which vanishes as lambda -> lambda_ref; without it
    s2 estimates the whole f."""
    h = stable_pp["h"]
    sl = _leader_state()
    ref = np.array([-5.0, 3.0, 1.0, 0.2])
    final = {}
    for use_g in (True, False):
        lam = np.array([-3.0, 1.0, 0.0, 0.0])
        mem = pair_reset(lam)
        for _ in range(3000):
            g = leader_feedforward_term(ref, sl) if use_g else None
            mem, out = pair_step(mem, lam, ref, stable_pp, tau=0.0, predictor=False, g=g)
            lam = lam + h * (formation_f(lam, sl) + out["U"])
        np.testing.assert_allclose(lam, ref, atol=1e-6)
        final[use_g] = mem["s2"]
    np.testing.assert_allclose(final[True], 0.0, atol=1e-6)
    np.testing.assert_allclose(final[False], formation_f(ref, sl), atol=1e-6)
    assert np.all(np.abs(formation_f(ref, sl)) > 0.2)


def test_the_turning_frame_term_is_the_derivative_of_eq13():
    """d/dt of eq 13's R(psi_L) u with psi_L' = r_L: R(psi_L) u' + r_L (-v_ref_y, v_ref_x, 0)."""
    rng = np.random.default_rng(13)
    dt = 1e-6
    for _ in range(20):
        u0, u1 = rng.normal(size=4), rng.normal(size=4)
        psi0, r_l = rng.uniform(-math.pi, math.pi), rng.uniform(-1.0, 1.0)
        fd = (to_earth_frame(u0 + dt * u1, psi0 + dt * r_l) - to_earth_frame(u0 - dt * u1, psi0 - dt * r_l)) / (2 * dt)
        v_ref = to_earth_frame(u0, psi0)
        np.testing.assert_allclose(to_earth_frame(u1, psi0)[0:3] + turning_frame_acceleration(v_ref, r_l), fd[0:3],
                                   rtol=0, atol=1e-8)
    np.testing.assert_array_equal(turning_frame_acceleration([1.0, 2.0, 3.0], 0.5), [-1.0, 0.5, 0.0])


def test_leader_feedforward_state_measured_or_reference():
    meas = _leader_state()
    packet = np.array([9.0, 9.0, 9.0, 0.3, 0.4, 0.2, 0.01, 0.02, 0.0, 2.0, 0.25, 0.0])  # (p, v, a, psi, r, r')
    assert leader_feedforward_state("none", meas, packet) is None
    np.testing.assert_array_equal(leader_feedforward_state("measured", meas, packet), meas)
    known = leader_feedforward_state("reference", meas, packet)
    np.testing.assert_array_equal(known[3:6], [0.3, 0.4, 0.2])
    assert known[11] == 0.25
    assert known[8] == meas[8]  # the yaw is the measured one, not the packet's
    np.testing.assert_array_equal(known[[0, 1, 2, 6, 7, 9, 10]], meas[[0, 1, 2, 6, 7, 9, 10]])
    np.testing.assert_array_equal(meas, _leader_state())  # not modified
    with pytest.raises(ValueError):
        leader_feedforward_state("measure", meas, packet)


@pytest.mark.parametrize("kind", ["measured", "reference"])
def test_ground_station_feeds_g_at_lambda_ref(tuned, kind):
    """One station step with leader_feedforward: what it sends is pair_step with g = f(lambda_ref, leader) --
    the rotation terms at the commanded offset, not at the measured lambda; the leader's yaw the measured one,
    its velocity and yaw rate the measured ones ("measured") or those of its packet of this step, the mission
    trajectory at t_k ("reference") -- converted by eq 13, a_ref with the turning frame's term at that r_L;
    with "none", g = 0 and no such term.  (The pair's TD is set near its input so that it is in its linear
    region and what is sent depends on g, not only on its sign.)"""
    sc = copy.deepcopy(tuned)
    sc["leader"].update(trajectory="circle", radius=5.0, angular_rate=0.4, yaw="along_path", center=[0.0, 0.0, 0.0])
    sc["formation"]["reference_leash"] = math.inf
    sc["formation"]["predictor"] = "paper"  # g through eq 12's predictor ("smith": g_then, the test further down)
    fp = formation_params(sc)
    k, t_k = 37, 0.37
    traj = leader_reference(fp["leader"], t_k)
    meas = fp["state0"].copy()
    meas[0] = _leader_state()          # the leader measured: other velocity and yaw rate than its trajectory's
    meas[1, 0:3] += [0.4, -0.3, 0.2]   # a follower away from its initial place
    meas[1, 3:6] = [0.2, -0.1, 0.0]
    pp, psi_l, tau = fp["pair"], meas[0, 8], fp["delay"][1]
    lam_ref = fp["offsets"][0, 1]
    lam_m = relative_state(meas[0], meas[1])
    assert np.linalg.norm(lam_m[0:2] - lam_ref[0:2]) > 1.0
    known = meas[0].copy()
    if kind == "reference":
        known[3:6], known[11] = traj[3:6], traj[10]
        assert np.linalg.norm(known[3:6] - meas[0, 3:6]) > 1.0 and known[11] == 0.4 != meas[0, 11]
    g_ref = formation_f(lam_ref, known)
    mem = pair_reset(lam_m + 0.05)
    mem["x1"] = pair_step(mem, lam_m, lam_ref, pp, tau, g=g_ref)[1]["U"] + 0.01
    assert np.all(np.abs(pair_step(mem, lam_m, lam_ref, pp, tau, g=g_ref)[1]["a"]) < pp["td_r"])

    def station_packet(leader_feedforward):
        sc["formation"]["leader_feedforward"] = leader_feedforward
        station = GroundStation(formation_params(sc))
        station.pair_mem[1] = copy.deepcopy(mem)
        sent = station.step(k, t_k, meas)["packets"]
        np.testing.assert_array_equal(sent[0][1:], traj)  # the leader's packet: its trajectory at t_k
        return sent[1][4:10]  # v_ref, a_ref

    def packet(g, r_l=None):
        out = pair_step(mem, lam_m, lam_ref, pp, tau, g=g)[1]
        v_ref, a_ref = to_earth_frame(out["u"], psi_l), to_earth_frame(out["u_dot"], psi_l)
        if r_l is not None:
            a_ref[0:3] += r_l * np.array([-v_ref[1], v_ref[0], 0.0])
        return np.concatenate([v_ref[0:3], a_ref[0:3]])

    on = station_packet(kind)
    np.testing.assert_array_equal(on, packet(g_ref, known[11]))
    assert not np.allclose(on, packet(g_ref), rtol=0, atol=1e-4)  # the turning frame's term
    assert not np.allclose(on, packet(formation_f(lam_m, known), known[11]), rtol=0, atol=1e-4)
    other = meas[0].copy() if kind == "reference" else known.copy()
    if kind == "measured":
        other[3:6], other[11] = traj[3:6], traj[10]
    assert not np.allclose(on, packet(formation_f(lam_ref, other), other[11]), rtol=0, atol=1e-4)
    np.testing.assert_array_equal(station_packet("none"), packet(None))
    assert not np.allclose(on, packet(None), rtol=0, atol=1e-3)


@pytest.mark.parametrize("w", [0.4, -0.4])
@pytest.mark.parametrize("psi_deg", [0.0, 30.0])
def test_along_path_yaw_on_a_circle(w, psi_deg):
    """psi = w t + pi/2 (w t - pi/2 if w < 0) + psi_deg: the heading of the velocity, continuous in t
    (20 rad after 50 s, not wrapped), yaw rate w."""
    circle = {"trajectory": "circle", "center": [1.0, -2.0, 3.0], "radius": 5.0, "angular_rate": w,
              "psi_deg": psi_deg, "yaw": "along_path"}
    psi0 = math.radians(psi_deg)
    ts = np.arange(0.0, 50.0 + 1e-9, 0.05)
    traj = np.array([leader_reference(circle, t) for t in ts])
    heading = np.arctan2(traj[:, 4], traj[:, 3])
    np.testing.assert_allclose(wrap_angle(traj[:, 9] - psi0 - heading), 0.0, atol=1e-12)
    np.testing.assert_allclose(traj[:, 9] - traj[0, 9], w * ts, rtol=0, atol=1e-12)
    assert traj[0, 9] == pytest.approx(psi0 + math.copysign(math.pi / 2, w), abs=1e-15)
    assert abs(traj[-1, 9] - traj[0, 9]) == pytest.approx(20.0)
    np.testing.assert_array_equal(traj[:, 10], w)
    np.testing.assert_array_equal(traj[:, 11], 0.0)
    constant = np.array([leader_reference(dict(circle, yaw="constant"), t) for t in ts])
    np.testing.assert_array_equal(constant[:, 0:9], traj[:, 0:9])  # the yaw changes nothing else


def test_along_path_yaw_on_a_ramp():
    ramp = {"trajectory": "ramp", "start": [1.0, 2.0, 3.0], "velocity": [0.3, 0.4, 0.2], "psi_deg": 10.0,
            "yaw": "along_path"}
    for t in (0.0, 5.0, 50.0):
        np.testing.assert_allclose(leader_reference(ramp, t)[9:12],
                                   [math.atan2(0.4, 0.3) + math.radians(10.0), 0.0, 0.0], rtol=0, atol=1e-15)
    back = dict(ramp, velocity=[-0.3, 0.0, 0.1], psi_deg=0.0)
    assert leader_reference(back, 7.0)[9] == pytest.approx(math.pi, abs=1e-15)
    climb = dict(ramp, velocity=[0.0, 0.0, 0.5])  # no horizontal velocity: psi_deg alone
    np.testing.assert_array_equal(leader_reference(climb, 3.0)[9:12], [math.radians(10.0), 0.0, 0.0])


def test_along_path_yaw_on_waypoints():
    """Each leg's heading is the previous one's plus the short turn (a reversal turns by +pi, (-pi, pi]);
    a leg without horizontal motion keeps the heading before it, those before the first moving leg take its
    heading; the hold after the last point the last leg's; yaw rate 0."""
    pts = [[0, 0, 0, 0],
           [1, 0, 0, 1],   # leg 0: climb only        -> the first moving leg's heading, 0
           [3, 2, 0, 1],   # leg 1: east               0
           [5, 2, 2, 1],   # leg 2: north              pi/2
           [6, 2, 2, 2],   # leg 3: climb only         keeps pi/2
           [8, 2, 0, 2],   # leg 4: south, a reversal  pi/2 + wrap(-pi/2 - pi/2) = pi/2 + pi = 3 pi/2
           [9, 1, 0, 2],   # leg 5: west, right turn   3 pi/2 - pi/2 = pi
           [10, 2, 0, 2],  # leg 6: east, reversal     pi + pi = 2 pi
           [11, 2, -1, 2]]  # leg 7: south             2 pi - pi/2 = 3 pi/2
    want = np.array([0.0, 0.0, 0.5, 0.5, 1.5, 1.0, 2.0, 1.5]) * math.pi
    np.testing.assert_allclose(waypoint_headings(pts), want, rtol=0, atol=1e-15)
    wp = {"trajectory": "waypoints", "waypoints": pts, "psi_deg": -20.0, "yaw": "along_path"}
    psi0 = math.radians(-20.0)
    for leg, (t_a, t_b) in enumerate(zip([p[0] for p in pts][:-1], [p[0] for p in pts][1:])):
        for t in (t_a, 0.5 * (t_a + t_b), t_b - 1e-6):  # the leg is [t_i, t_i+1): the heading steps at t_i
            np.testing.assert_allclose(leader_reference(wp, t)[9:12], [want[leg] + psi0, 0.0, 0.0],
                                       rtol=0, atol=1e-15, err_msg=f"leg {leg}, t = {t}")
    for t in (11.0, 30.0):  # held at the last point: the last leg's heading
        out = leader_reference(wp, t)
        np.testing.assert_array_equal(out[3:6], 0.0)
        assert out[9] == pytest.approx(want[-1] + psi0, abs=1e-15)
    # Short turns across +-pi: 170 deg, then -170 deg is +20 deg on (190 deg), then 170 deg again.
    d = [math.radians(a) for a in (170.0, -170.0, 170.0)]
    cross = [[0, 0, 0, 0]]
    for i, a in enumerate(d):
        cross.append([i + 1, cross[-1][1] + math.cos(a), cross[-1][2] + math.sin(a), 0.0])
    np.testing.assert_allclose(waypoint_headings(cross), np.radians([170.0, 190.0, 170.0]), rtol=0, atol=1e-12)
    # Before the first point (a mission starting at 2 s): the first leg's heading.
    late = dict(wp, waypoints=[[2, 0, 0, 0], [4, 0, 1, 0], [5, -1, 1, 0]], psi_deg=0.0)
    assert leader_reference(late, 0.0)[9] == pytest.approx(math.pi / 2)
    assert leader_reference(late, 4.5)[9] == pytest.approx(math.pi)
    # No horizontal motion at all, or a single point: psi_deg alone (the contract is silent; as the ramp).
    for flat in ([[0, 0, 0, 0], [2, 0, 0, 1], [4, 0, 0, 2]], [[0, 1, 2, 3]]):
        for t in (0.0, 1.0, 9.0):
            assert leader_reference(dict(wp, waypoints=flat), t)[9] == psi0


def test_along_path_leader_is_flown_with_its_yaw_rate(tuned):
    """A short reference run: the leader's packets carry psi = w t + pi/2 and r_ref = w (no delay), and a
    follower's recorded yaw reference follows the turning leader."""
    sc = copy.deepcopy(tuned)
    sc["sim"]["duration"] = 3.0
    sc["leader"].update(trajectory="circle", radius=5.0, angular_rate=0.4, yaw="along_path", psi_deg=0.0)
    sc["formation"]["leader_feedforward"] = "reference"
    sc["vehicles"][0]["position"] = [5.0, 0.0, 0.0]
    sc["vehicles"][0]["psi_deg"] = 90.0
    res = simulate_formation(sc)
    assert res["diverged_at"] is None
    t, ref = res["t"], res["reference"]
    np.testing.assert_allclose(ref[:, 0, 8], 0.4 * t + math.pi / 2, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(ref[:, 0, 11], 0.4)
    assert np.all(np.diff(ref[20:, 1:, 8], axis=0) > 0.0)  # the followers turn with it


# ------------------------------------------------------------------- formation.predictor = "smith"


def test_predictor_values_and_their_boolean_forms(paper):
    """"paper" | "none" | "smith"; a bool (a scenario's earlier form) maps true -> "paper", false -> "none";
    anything else is refused, by pair_params, pair_step and simulate_formation alike."""
    assert [predictor_kind(v) for v in (True, False, np.bool_(True), "paper", "none", "smith")] == \
        ["paper", "none", "paper", "paper", "none", "smith"]
    fm = dict(paper["formation"])
    assert pair_params(dict(fm, predictor=True), 0.01)["predictor"] == "paper"
    assert pair_params(dict(fm, predictor=False), 0.01)["predictor"] == "none"
    assert pair_params(dict(fm, predictor="smith"), 0.01)["predictor"] == "smith"
    assert pair_params({k: v for k, v in fm.items() if k != "predictor"}, 0.01)["predictor"] == "paper"
    for bad in ("Smith", "true", "", 1, 0, None, 0.5):
        with pytest.raises(ValueError, match="predictor"):
            pair_params(dict(fm, predictor=bad), 0.01)
    pp = pair_params(fm, 0.01)
    with pytest.raises(ValueError, match="predictor"):
        pair_step(pair_reset(np.zeros(4)), np.zeros(4), np.ones(4), pp, 0.1, predictor="smyth")
    sc = copy.deepcopy(paper)
    sc["sim"]["duration"] = 0.02
    with pytest.raises(ValueError, match="predictor"):
        simulate_formation(sc, predictor="smyth")
    sc["formation"]["predictor"] = "smyth"
    with pytest.raises(ValueError, match="predictor"):
        simulate_formation(sc)


def test_simulate_formation_takes_the_scenarios_predictor_unless_told(tuned_like):
    """predictor=None takes the scenario's (here true -> "paper"); a bool or a string overrides it."""
    sc = copy.deepcopy(tuned_like)
    sc["sim"]["duration"] = 0.6
    sc["formation"]["predictor"] = True
    base = simulate_formation(sc)
    np.testing.assert_array_equal(base["state"], simulate_formation(sc, predictor="paper")["state"])
    np.testing.assert_array_equal(base["state"], simulate_formation(sc, predictor=True)["state"])
    sc["formation"]["predictor"] = "smith"
    smith = simulate_formation(sc)
    np.testing.assert_array_equal(smith["state"], simulate_formation(tuned_like | {"sim": sc["sim"]},
                                                                     predictor="smith")["state"])
    assert not np.allclose(smith["reference"][-1, 1], base["reference"][-1, 1])
    none = simulate_formation(sc, predictor=False)
    np.testing.assert_array_equal(none["state"], simulate_formation(sc, predictor="none")["state"])
    assert not np.allclose(none["reference"][-1, 1], smith["reference"][-1, 1])


def test_smith_step_by_hand(stable_pp):
    """One "smith" step, h = 0.01, tau = 0.03 (n = 3), x channel by hand:
    lambda_hat = s1 + n h (s2 + g) + h (u(k-1) + u(k-2) + u(k-3))
               = 1.0 + 0.03 (0.2 + 0.1) + 0.01 (0.5 + 0.4 + 0.3) = 1.021;
    the law on lambda_ref - lambda_hat with g_then, u = x1 (after the TD), u' = x2, the ESO fed u(k-3) + g
    (the oldest of the store, 0.5), and the store shifted with u(k) at the end."""
    pp = dict(stable_pp, acceleration_feedforward="derivative")
    h, tau = pp["h"], 0.03
    assert h == 0.01 and link_delay_steps(tau, h) == 3
    store = np.array([[0.5, 0.1, -0.2, 0.05],    # u(k-3), the oldest: what acts now
                      [0.4, 0.2, -0.1, 0.04],    # u(k-2)
                      [0.3, 0.3, 0.0, 0.03]])    # u(k-1)
    mem = {"s1": np.array([1.0, -2.0, 0.4, 0.1]), "s2": np.array([0.2, -0.1, 0.05, 0.02]),
           "x1": np.array([0.25, 0.35, -0.05, 0.02]), "x2": np.array([-0.1, 0.1, 0.05, 0.0]), "store": store.copy()}
    g = np.array([0.1, -0.3, 0.02, -0.01])
    g_then = np.array([0.15, -0.25, 0.02, 0.01])
    lam = np.array([1.01, -1.98, 0.41, 0.12])
    ref = np.array([1.5, -1.0, 0.2, 0.3])
    lam_hat = smith_prediction(mem, h, g)
    assert lam_hat[0] == pytest.approx(1.021, abs=1e-15)
    # U does not depend on the TD's state: put x1 near it, so the TD is in its linear region
    mem["x1"] = pair_step(mem, lam, ref, pp, tau, predictor="smith", g=g, g_then=g_then)[1]["U"] + 0.01
    new, out = pair_step(mem, lam, ref, pp, tau, predictor="smith", g=g, g_then=g_then)
    for c in range(4):
        lh = mem["s1"][c] + 3 * h * (mem["s2"][c] + g[c]) + h * (store[0, c] + store[1, c] + store[2, c])
        assert lam_hat[c] == pytest.approx(lh, rel=1e-14, abs=1e-15)
        e = ref[c] - lh
        U = pp["k"][c] * fal(e, pp["alpha"][c], pp["delta"][c]) - mem["s2"][c] - g_then[c]
        a = fhan(mem["x1"][c] - U, mem["x2"][c], pp["td_r"][c], pp["td_h0"][c])
        x1 = mem["x1"][c] + h * mem["x2"][c]
        x2 = mem["x2"][c] + h * a
        e_o = mem["s1"][c] - lam[c]
        s1 = mem["s1"][c] + h * (-pp["beta_1"][c] * e_o + store[0, c] + g[c] + mem["s2"][c])
        s2 = mem["s2"][c] - h * pp["beta_2"][c] * fal(e_o, pp["alpha_ob"], pp["delta_ob"])
        assert abs(a) < pp["td_r"][c]  # the TD in its linear region: a depends on U, not only on its sign
        assert out["e"][c] == pytest.approx(e, rel=1e-13, abs=1e-14), c
        assert out["U"][c] == pytest.approx(U, rel=1e-13, abs=1e-14), c
        assert out["u"][c] == x1 == new["x1"][c], c        # u = x1: no tau x2
        assert new["x2"][c] == pytest.approx(x2, rel=1e-13, abs=1e-14), c
        assert out["u_dot"][c] == new["x2"][c], c           # "derivative" without the predictor: x2
        assert new["s1"][c] == pytest.approx(s1, rel=1e-13, abs=1e-14), c
        assert new["s2"][c] == pytest.approx(s2, rel=1e-13, abs=1e-14), c
    np.testing.assert_array_equal(out["fed"], store[0])
    np.testing.assert_array_equal(new["store"], np.vstack([store[1:], out["u"]]))
    np.testing.assert_array_equal(mem["store"], store)  # the caller's memory is not modified
    # The ESO is fed u(k-n) + g, not U + g: against "none" (same memory), only s1 differs, by h (u(k-3) - U_none).
    new_none, out_none = pair_step(mem, lam, ref, pp, tau, predictor="none", g=g, g_then=g_then)
    np.testing.assert_array_equal(new_none["s2"], new["s2"])
    np.testing.assert_allclose(new["s1"] - new_none["s1"], h * (store[0] - out_none["U"]), rtol=0, atol=1e-15)
    # A store of the wrong length (not the link's n) is refused.
    with pytest.raises(ValueError, match="store"):
        pair_step(dict(mem, store=store[1:]), lam, ref, pp, tau, predictor="smith", g=g)
    # "rate" and "none": u' = x2 and 0, as without the predictor.
    assert np.array_equal(pair_step(mem, lam, ref, dict(pp, acceleration_feedforward="rate"), tau, predictor="smith",
                                    g=g)[1]["u_dot"], pair_step(mem, lam, ref, pp, tau, predictor="smith", g=g)[0]["x2"])
    np.testing.assert_array_equal(pair_step(mem, lam, ref, dict(pp, acceleration_feedforward="none"), tau,
                                            predictor="smith", g=g)[1]["u_dot"], 0.0)


def test_smith_with_no_delay_is_the_eso_fed_this_steps_u(stable_pp):
    """tau = 0 (n = 0): lambda_hat = s1, an empty store, and the ESO fed the u of this step (x1 after the TD
    step) instead of U; so against "none" only s1 differs, by h (u - U)."""
    pp, h = stable_pp, stable_pp["h"]
    rng = np.random.default_rng(5)
    for _ in range(20):
        mem = pair_reset(rng.normal(size=4), rng.normal(size=4), n_store=0)
        mem["x2"], mem["s2"] = rng.normal(size=4), rng.normal(size=4) * 0.1
        assert mem["store"].shape == (0, 4)
        np.testing.assert_array_equal(smith_prediction(mem, h, rng.normal(size=4)), mem["s1"])
        lam, ref, g = rng.normal(size=4), rng.normal(size=4), rng.normal(size=4) * 0.2
        new_s, out_s = pair_step(mem, lam, ref, pp, 0.0, predictor="smith", g=g)
        new_n, out_n = pair_step(mem, lam, ref, pp, 0.0, predictor="none", g=g)
        np.testing.assert_array_equal(out_s["U"], out_n["U"])
        np.testing.assert_array_equal(out_s["u"], out_n["u"])
        np.testing.assert_array_equal(out_s["fed"], out_s["u"])
        np.testing.assert_array_equal(new_s["s2"], new_n["s2"])
        np.testing.assert_allclose(new_s["s1"] - new_n["s1"], h * (out_s["u"] - out_n["U"]), rtol=0, atol=1e-14)
        assert np.all(np.abs(new_s["s1"] - new_n["s1"]) > 1e-6)
        assert new_s["store"].shape == (0, 4)


def test_pair_reset_fills_the_store_with_the_command():
    """At a reset the n stored commands are all the reset's command (the TD's x1); zero at the start."""
    cmd = np.array([0.3, -0.2, 0.1, 0.05])
    mem = pair_reset(np.ones(4), cmd, n_store=15)
    assert mem["store"].shape == (15, 4)
    np.testing.assert_array_equal(mem["store"], np.tile(cmd, (15, 1)))
    np.testing.assert_array_equal(mem["x1"], cmd)
    np.testing.assert_array_equal(pair_reset(np.ones(4), n_store=10)["store"], np.zeros((10, 4)))
    # lambda_hat with the store full of the command: s1 + n h (s2 + g) + n h cmd
    np.testing.assert_allclose(smith_prediction(mem, 0.01), 1.0 + 15 * 0.01 * cmd, rtol=0, atol=1e-15)


def _delayed_integrator(pp, predictor, tau, d, ref, steps, lam0=None):
    """The pair controller on lambda(k+1) = lambda(k) + h (d + u(k-n)), n = ceil(tau / h - 1e-9), the u's of
    the n steps before the start zero; returns lambda (steps, 4)."""
    h = pp["h"]
    n = link_delay_steps(tau, h)
    lam = np.zeros(4) if lam0 is None else np.asarray(lam0, dtype=float)
    mem = pair_reset(lam, n_store=n)
    pipe = [np.zeros(4)] * n
    hist = np.empty((steps, 4))
    for k in range(steps):
        mem, out = pair_step(mem, lam, ref, pp, tau, predictor=predictor)
        pipe.append(out["u"])
        lam = lam + h * (d + pipe.pop(0))
        hist[k] = lam
    return hist


@pytest.fixture(scope="module")
def smith_pp(tuned):
    """The tuned preset's pair controller with k = 0.8 (the gain it flies the Smith predictor with)."""
    return pair_params(dict(tuned["formation"], k=[0.8] * 4), tuned["sim"]["control_period"])


def test_smith_without_disturbance_is_the_undelayed_loop_shifted_by_n(smith_pp):
    """With d = 0 the ESO is exact (s1 = lambda, s2 = 0), so lambda_hat(k) = lambda(k + n): the delayed
    Smith loop is the undelayed one (n = 0) shifted by n samples, to round-off -- which an off-by-one in the
    store, the prediction or the ESO's feed would break."""
    ref = np.array([1.0, -1.0, 0.5, 0.2])
    base = _delayed_integrator(smith_pp, "smith", 0.0, np.zeros(4), ref, 800)
    for tau in (0.1, 0.15, 0.45):
        n = link_delay_steps(tau, smith_pp["h"])
        lam = _delayed_integrator(smith_pp, "smith", tau, np.zeros(4), ref, 800 + n)
        np.testing.assert_array_equal(lam[:n], 0.0)  # nothing has acted yet
        np.testing.assert_allclose(lam[n:], base, rtol=0, atol=1e-12, err_msg=f"tau = {tau}")
    # Not so with eq 12's predictor: its response changes with the delay.
    paper = _delayed_integrator(smith_pp, "paper", 0.45, np.zeros(4), ref, 845)
    assert np.max(np.abs(paper[45:] - base)) > 0.05


#: Overshoot (% of the step) on the delay-n integrator with d = (0.1, -0.05, 0.05, 0.02), steps
#: (1, -1, 0.5, 0.2), the tuned pair controller with k = 0.8, measured: "smith" 0.15-0.24 % at tau = 0.15 s,
#: 0.29-0.46 % at 0.45 s, 0.39-0.61 % at 0.6 s (the ESO's transient on d, times n h, in lambda_hat);
#: "paper" 0 % at 0.15 s, 5.4-20.5 % at 0.45 s, 29-89 % at 0.6 s. The Smith loop settles (1 %) in 3.0-4.0 s at
#: every delay; "paper" in 14.6-19.4 s at 0.45 s and not within 30 s at 0.6 s.
SMITH_OVERSHOOT_MAX = 1.0   # %, every delay
PAPER_OVERSHOOT_MIN = 3.0   # %, from tau = 0.45 s
SMITH_SETTLE_MAX = 5.0      # s, within 1 %


def _overshoot_and_settling(hist, ref, h):
    over = 100.0 * np.max((hist - ref) * np.sign(ref), axis=0) / np.abs(ref)
    late = np.abs(hist - ref) > 0.01 * np.abs(ref)
    settle = np.array([h * (np.nonzero(late[:, c])[0].max() + 1) if late[:, c].any() else 0.0 for c in range(4)])
    return over, settle


@pytest.mark.parametrize("tau", [0.15, 0.45, 0.6])
def test_smith_settles_without_overshoot_where_the_paper_predictor_overshoots(smith_pp, tau):
    """Constant d, a step of lambda_ref: the Smith loop settles with (practically) no overshoot and in the same
    time at every delay; eq 12's predictor overshoots from tau = 0.45 s (3x the paper's largest delay)."""
    h = smith_pp["h"]
    ref, d = np.array([1.0, -1.0, 0.5, 0.2]), np.array([0.1, -0.05, 0.05, 0.02])
    smith = _delayed_integrator(smith_pp, "smith", tau, d, ref, 3000)
    over, settle = _overshoot_and_settling(smith, ref, h)
    assert np.all(over < SMITH_OVERSHOOT_MAX), over
    assert np.all(settle < SMITH_SETTLE_MAX), settle
    np.testing.assert_allclose(smith[-1], ref, rtol=0, atol=1e-9)  # and converges (the ESO took d)
    paper = _delayed_integrator(smith_pp, "paper", tau, d, ref, 3000)
    p_over, p_settle = _overshoot_and_settling(paper, ref, h)
    if tau >= 0.45:
        assert np.all(p_over > PAPER_OVERSHOOT_MIN), p_over
        assert np.all(p_settle > 2.0 * SMITH_SETTLE_MAX), p_settle
    else:  # at the paper's delays eq 12's predictor does not overshoot here either
        assert np.all(p_over < SMITH_OVERSHOOT_MAX), p_over


def test_g_then_enters_only_the_smith_law(stable_pp):
    """g_then replaces g in the law only, and only with "smith": U shifts by -(g_then - g), the ESO (fed
    u(k-n) + g) and the prediction (s2 + g) do not see it; "paper" and "none" ignore it."""
    pp, tau = stable_pp, 0.05
    rng = np.random.default_rng(11)
    mem = pair_reset(rng.normal(size=4), rng.normal(size=4) * 0.3, n_store=5)
    mem["store"] = rng.normal(size=(5, 4)) * 0.3
    lam, ref = mem["s1"] + 0.01, mem["s1"] + 0.5
    g, g_then = rng.normal(size=4) * 0.2, rng.normal(size=4) * 0.2
    new, out = pair_step(mem, lam, ref, pp, tau, predictor="smith", g=g, g_then=g_then)
    new_g, out_g = pair_step(mem, lam, ref, pp, tau, predictor="smith", g=g)  # g_then None: g
    np.testing.assert_array_equal(pair_step(mem, lam, ref, pp, tau, predictor="smith", g=g, g_then=g)[1]["U"],
                                  out_g["U"])
    np.testing.assert_allclose(out["U"] - out_g["U"], -(g_then - g), rtol=0, atol=1e-14)
    np.testing.assert_array_equal(out["e"], out_g["e"])
    np.testing.assert_array_equal(new["s1"], new_g["s1"])
    np.testing.assert_array_equal(new["s2"], new_g["s2"])
    for other in ("paper", "none"):
        a = pair_step(mem, lam, ref, pp, tau, predictor=other, g=g, g_then=g_then)
        b = pair_step(mem, lam, ref, pp, tau, predictor=other, g=g)
        for key in ("s1", "s2", "x1", "x2"):
            np.testing.assert_array_equal(a[0][key], b[0][key])
        np.testing.assert_array_equal(a[1]["u"], b[1]["u"])


@pytest.mark.parametrize("predictor, feedforward", [("smith", "reference"), ("smith", "measured"),
                                                    ("paper", "reference")])
def test_ground_station_gives_g_then_from_the_trajectory_ahead(tuned, predictor, feedforward):
    """The station passes g_then = f(lambda_ref, leader then), the leader's trajectory velocity and yaw rate at
    t_k + tau_i - tau_L and the yaw psi_L + tau_i r_L (psi_L measured, r_L that of g), only with "smith",
    "reference" and tau_i - tau_L > 0; else None (g).  Delays (0.1, 0.15, 0.1): vehicle 2 looks 0.05 s ahead,
    vehicle 3 (as late as the leader) not.  Eq 13 converts at the same yaw (psi_L for vehicle 3)."""
    import quadform.reference.ground_station as gs

    sc = copy.deepcopy(tuned)
    sc["leader"].update(trajectory="circle", radius=5.0, angular_rate=0.4, yaw="along_path", center=[0.0, 0.0, 0.0])
    sc["formation"].update(predictor=predictor, leader_feedforward=feedforward)
    for veh, tau in zip(sc["vehicles"], (0.1, 0.15, 0.1)):
        veh["delay"] = tau
    fp = formation_params(sc)
    station = GroundStation(fp)
    assert [m["store"].shape for m in station.pair_mem[1:]] == [(15, 4), (10, 4)]
    seen = {}
    real = gs.pair_step

    def spy(memory, lam, lam_ref, pp, tau, predictor=None, g=None, g_then=None):
        seen[round(tau, 9)] = (np.array(lam_ref), g, g_then)
        return real(memory, lam, lam_ref, pp, tau, predictor=predictor, g=g, g_then=g_then)

    k, t_k = 37, 0.37
    meas = fp["state0"].copy()
    meas[0] = _leader_state()
    try:
        gs.pair_step = spy
        sent = station.step(k, t_k, meas)
    finally:
        gs.pair_step = real
    lam_ref2, g2, g_then2 = seen[0.15]
    assert g2 is not None
    _, g3, g_then3 = seen[0.1]
    assert g_then3 is None
    psi_l = meas[0, 8]
    np.testing.assert_allclose(sent["packets"][2][4:7], to_earth_frame(sent["u"][2], psi_l)[0:3], rtol=0, atol=1e-15)
    if predictor != "smith" or feedforward != "reference":
        assert g_then2 is None
        np.testing.assert_allclose(sent["packets"][1][4:7], to_earth_frame(sent["u"][1], psi_l)[0:3], rtol=0,
                                   atol=1e-15)
        return
    r_l = leader_reference(fp["leader"], t_k)[10]  # the leader packet's yaw rate, that of g (0.4 rad/s)
    assert r_l == pytest.approx(0.4)
    then = meas[0].copy()
    ahead = leader_reference(fp["leader"], t_k + 0.05)
    then[3:6], then[11] = ahead[3:6], ahead[10]
    then[8] = psi_l + 0.15 * r_l
    np.testing.assert_allclose(g_then2, formation_f(lam_ref2, then), rtol=0, atol=1e-15)
    np.testing.assert_allclose(sent["packets"][1][4:7], to_earth_frame(sent["u"][1], then[8])[0:3], rtol=0,
                               atol=1e-15)
    measured_yaw = then.copy()
    measured_yaw[8] = psi_l  # the yaw of now is another leader frame
    assert not np.allclose(g_then2, formation_f(lam_ref2, measured_yaw), rtol=0, atol=1e-3)
    now = leader_reference(fp["leader"], t_k)
    assert np.linalg.norm(ahead[3:5] - now[3:5]) > 0.03  # the circle's velocity turned meanwhile (0.04 m/s)
    assert not np.allclose(g_then2, g2, rtol=0, atol=1e-3)
    wrong = meas[0].copy()  # tau_i alone (the leader's own delay forgotten) is another time
    late = leader_reference(fp["leader"], t_k + 0.15)
    wrong[3:6], wrong[11] = late[3:6], late[10]
    assert not np.allclose(g_then2, formation_f(lam_ref2, wrong), rtol=0, atol=1e-2)


def test_the_smith_store_is_refilled_with_the_command_after_a_leader_failure(tuned):
    """After the failure each new pair's store holds n_j copies of its reset command (the follower's last
    commanded velocity in the new leader's frame), and the run flies on."""
    sc = copy.deepcopy(tuned)
    sc["formation"]["predictor"] = "smith"
    fp = formation_params(sc)
    station = GroundStation(fp, leader_failure_at=0.5)
    meas = fp["state0"].copy()
    for k in range(51):
        t_k = k * fp["h"]
        station.handle_failure(k, t_k, meas)
        station.step(k, t_k, meas)
        if k == 49:
            v_last = station.v_cmd_last.copy()
    assert station.failure_step == 50 and station.leader == 1
    new_leader_psi = meas[1, 8]
    mem = station.pair_mem[2]
    # the store after the failure step: n - 1 copies of the command, then this step's u
    cmd = to_leader_frame(v_last[2], new_leader_psi)
    n = int(fp["delay_steps"][2])
    assert mem["store"].shape == (n, 4) and n > 1
    np.testing.assert_allclose(mem["store"][:-1], np.tile(cmd, (n - 1, 1)), rtol=0, atol=1e-15)
    assert np.abs(cmd).max() > 1e-3


# ----------------------------------------------- formation.period (section 5, "The ground station's own period")


def test_station_period_is_a_whole_multiple_or_fraction_of_h():
    assert station_period(0.0, 0.01) == (0.01, 1, 1)
    assert station_period(None, 0.01) == (0.01, 1, 1)
    assert station_period(0.01, 0.01) == (0.01, 1, 1)
    assert station_period(0.05, 0.01) == (0.05, 5, 1)
    assert station_period(0.01 / 3, 0.01) == (0.01 / 3, 1, 3)
    assert station_period(0.01 * (1 + 5e-10), 0.01)[1:] == (1, 1)  # within 1e-9, relative
    for bad in (0.015, -0.01, 0.01 * (1 + 2e-9), 0.01 / 2.5, 1e-9, True, math.inf, math.nan):
        with pytest.raises(ValueError, match="formation.period"):
            station_period(bad, 0.01)
    assert station_period(0.4, 0.01, failsafe_timeout=0.5) == (0.4, 40, 1)
    with pytest.raises(ValueError, match="failsafe_timeout"):
        station_period(0.5, 0.01, failsafe_timeout=0.5)
    # a faster station h / m for m up to 100, a slower one m h up to 1e6
    assert station_period(0.01 / 100, 0.01) == (0.01 / 100, 1, 100)
    assert station_period(0.01 * 1e6, 0.01, failsafe_timeout=math.inf) == (0.01 * 1e6, 1_000_000, 1)
    for bad in (0.01 / 101, 0.01 / 1000, 0.01 * (1e6 + 1)):
        with pytest.raises(ValueError, match="formation.period"):
            station_period(bad, 0.01, failsafe_timeout=math.inf)


def test_the_station_runs_its_controllers_and_smith_store_at_its_period(tuned):
    sc = copy.deepcopy(tuned)
    sc["formation"]["period"] = 0.05
    fp = formation_params(sc)
    assert fp["pair"]["h"] == 0.05 and fp["station_every"] == 5 and fp["station_substeps"] == 1
    np.testing.assert_array_equal(fp["delay_steps"], [0, 15, 10])        # the links, at h
    np.testing.assert_array_equal(fp["station_delay_steps"], [0, 3, 2])  # n = ceil(tau / P - 1e-9)
    station = GroundStation(fp)
    assert [m["store"].shape for m in station.pair_mem[1:]] == [(3, 4), (2, 4)]
    assert station.substeps(10) == [(0, 0.1)] and station.substeps(11) == []
    sc["formation"]["period"] = 0.01 / 3
    fp = formation_params(sc)
    np.testing.assert_array_equal(fp["station_delay_steps"], [0, 45, 30])
    station = GroundStation(fp)
    assert [i for i, _ in station.substeps(7)] == [0, 1, 2]
    np.testing.assert_allclose([t for _, t in station.substeps(7)], [0.07, 0.07 + 0.01 / 3, 0.07 + 0.02 / 3],
                               rtol=0, atol=1e-15)
    # the configuration checks at P: the ESOs' discrete stability (h beta_1 = 3 at 0.1 s) and td_h0 >= P
    sc["formation"]["period"] = 0.1
    with pytest.raises(ValueError, match="unstable at h=0.1"):
        simulate_formation(sc)
    sc["formation"]["period"] = 0.02
    sc["formation"]["td_h0"] = 0.015
    with pytest.raises(ValueError, match="td_h0"):
        simulate_formation(sc)


@pytest.mark.parametrize("noise", [0.0, 0.01])
def test_period_zero_is_the_control_period(tuned, noise):
    """``formation.period = 0`` (and the field missing) and ``= sim.control_period`` are the same run, bit for bit."""
    sc = copy.deepcopy(tuned)
    sc["sim"]["duration"] = 2.0
    sc["noise"]["position_std"] = noise
    runs = []
    for period in (None, 0.0, sc["sim"]["control_period"]):
        if period is None:
            sc["formation"].pop("period", None)
        else:
            sc["formation"]["period"] = period
        runs.append(simulate_formation(sc, leader_failure_at=1.0))
    for other in runs[1:]:
        for key in ("t", "state", "measured", "reference", "control", "rotor_speed", "lam", "lam_ref", "leader",
                    "u_formation", "ground_reference", "failsafe"):
            np.testing.assert_array_equal(other[key], runs[0][key], err_msg=key)
        assert other["failure_step"] == runs[0]["failure_step"] == other["handover_step"] == 100


def test_a_slower_stations_packets_change_only_at_its_steps(tuned):
    """P = 5 h: packets are sent only at k = 0, 5, 10, ...; each follower's reference velocity (what it flies, its
    packet's) changes only when one of them arrives, at k = 5 j + n_i, and its position is flown on at that velocity
    in between (the receiver's rule); the integration is p_ref(j+1) = p_ref(j) + P v_ref(j)."""
    sc = copy.deepcopy(tuned)
    sc["sim"]["duration"] = 4.0
    sc["formation"]["period"] = 0.05
    res = simulate_formation(sc)
    assert res["diverged_at"] is None
    _check_conventions(res, 3)
    h, m = 0.01, 5
    k = np.arange(len(res["t"]))
    sent = ~np.isnan(res["u_formation"][:, 1, 0])
    np.testing.assert_array_equal(sent, k % m == 0)
    for j, n_j in [(1, 15), (2, 10)]:
        v = res["reference"][:, j, 3:6]
        changed = np.flatnonzero(np.any(np.diff(v, axis=0) != 0.0, axis=1)) + 1
        assert len(changed) > 40
        assert np.all((changed - n_j) % m == 0), changed
        # between arrivals the vehicle flies on at the packet's velocity
        p = res["reference"][:, j, 0:3]
        steady = np.setdiff1d(np.arange(n_j, len(k) - 1), changed - 1)
        np.testing.assert_allclose(p[steady + 1] - p[steady], h * v[steady], rtol=0, atol=1e-12)
        # what arrives at 5 j + n_j is what the station integrated at 5 j: P v_ref per station step
        rows = k[sent][k[sent] + n_j < len(k)]  # station steps whose packet has arrived by the end
        g = res["ground_reference"][rows, j, 0:3]
        np.testing.assert_array_equal(p[rows + n_j], g)
        np.testing.assert_allclose(np.diff(g, axis=0), 0.05 * v[rows[:-1] + n_j], rtol=0, atol=1e-12)
    # the leader's packet (its ramp) is dead-reckoned exactly in between
    np.testing.assert_allclose(res["reference"][:, 0, 0:3], res["t"][:, None] * np.array([0.3, 0.4, 0.2]),
                               rtol=0, atol=1e-12)


def test_a_slower_station_hands_over_at_its_first_step_after_the_failure(tuned):
    """P = 5 h, leader_failure_at = 1.02 s: the leader holds from row 102 (failed_at), the station still has it as
    the leader until its step at row 105, where it picks the new one."""
    sc = copy.deepcopy(tuned)
    sc["sim"]["duration"] = 1.5
    sc["formation"]["period"] = 0.05
    res = simulate_formation(sc, leader_failure_at=1.02)
    assert res["failure_step"] == 102 and res["handover_step"] == 105
    np.testing.assert_array_equal(res["leader"][:105], 0)
    np.testing.assert_array_equal(res["leader"][105:], 1)
    ref0 = res["reference"][102:, 0]
    np.testing.assert_array_equal(ref0[:, 0:3], np.tile(res["measured"][102, 0, 0:3], (len(ref0), 1)))
    np.testing.assert_array_equal(ref0[:, 3:6], 0.0)
    assert np.any(res["reference"][101, 0, 3:6] != 0.0)


# ----------------------------------- formation.leader_yaw_rate_max_deg (section 5, "What crosses the radio")


def test_leader_yaw_rate_max_is_off_by_default_and_refuses_zero_or_negative(tuned):
    sc = copy.deepcopy(tuned)
    sc["formation"].pop("leader_yaw_rate_max_deg", None)
    assert formation_params(sc)["leader_yaw_rate_max"] == math.inf
    sc["formation"]["leader_yaw_rate_max_deg"] = math.inf
    assert formation_params(sc)["leader_yaw_rate_max"] == math.inf
    sc["formation"]["leader_yaw_rate_max_deg"] = 30.0
    assert formation_params(sc)["leader_yaw_rate_max"] == pytest.approx(math.radians(30.0), rel=1e-15)
    for bad in (0.0, -30.0, -math.inf, math.nan, True, "30"):
        sc["formation"]["leader_yaw_rate_max_deg"] = bad
        with pytest.raises(ValueError, match="formation.leader_yaw_rate_max_deg"):
            formation_params(sc)


def _leader_packets(sc, duration, leader_failure_at=math.inf, meas=None):
    """The leader's packets (and the current leader) of each station step of ``duration`` [s], the station driven
    on fixed reports (the initial states: the leader's packet does not depend on them, apart from the leash)."""
    fp = formation_params(sc)
    station = GroundStation(fp, leader_failure_at=leader_failure_at)
    meas = fp["state0"].copy() if meas is None else meas
    out, leaders = [], []
    for k in range(int(round(duration / fp["h"])) + 1):
        t_k = k * fp["h"]
        for i, t_s in station.substeps(k):
            if i == 0:
                station.handle_failure(k, t_k, meas)
            sent = station.step(k, t_s, meas)
            out.append(np.concatenate([[t_s], sent["packets"][station.leader][1:]]))
            leaders.append(station.leader)
    return np.array(out), np.array(leaders), fp


@pytest.mark.parametrize("period, rate_deg", [(0.0, 30.0), (0.02, 30.0), (0.005, 45.0), (0.0, -30.0)])
def test_the_leaders_packet_yaw_turns_at_most_r_max_p_per_station_step(tuned, period, rate_deg):
    """The leader starts at 10 deg, its circle's path heads at 90 deg + w t (w = 0.4 rad/s = 22.9 deg/s): limited
    to r_max (30 or 45 deg/s), its packet's yaw moves r_max P per station step, with the yaw rate r_max and no yaw
    acceleration, until it meets the path's yaw (after about 80 / (30 - 22.9) = 11.3 s, or 3.6 s), and from then on
    is the path's (with its rate w).  rate_deg < 0: a clockwise circle (w = -0.4, the path heading at -90 deg + w t,
    100 deg the other way: met after about 14.1 s), the limit |rate_deg| turning it clockwise."""
    sc = copy.deepcopy(tuned)
    w = 0.4 if rate_deg > 0 else -0.4
    r_max_deg = abs(rate_deg)
    sc["leader"].update(trajectory="circle", radius=5.0, angular_rate=w, center=[-5.0, 0.0, 2.0], yaw="along_path")
    sc["formation"].update(period=period, leader_yaw_rate_max_deg=r_max_deg)
    packets, _, fp = _leader_packets(sc, 16.0)
    P, r_max = fp["period"], math.radians(r_max_deg)
    t, psi, r, r_dot = packets[:, 0], packets[:, 10], packets[:, 11], packets[:, 12]
    path = np.array([leader_reference(fp["leader"], ts)[9] for ts in t])
    steps = np.diff(np.concatenate([[fp["state0"][0, 8]], psi]))  # from the initial yaw
    assert np.all(np.abs(steps) <= r_max * P * (1 + 1e-12))
    limited = psi != path
    met = int(np.argmin(limited))  # the first station step on the path's yaw
    assert met > 0 and not limited[met:].any()
    # met at the first t_j with |path(t_j) - psi(t_j - P)| <= r_max P, psi(t_j - P) = psi_0 + r_max t_j
    expected_met = (abs(path[0] - fp["state0"][0, 8]) - r_max * P) / (r_max - abs(w))
    assert t[met] - P < expected_met <= t[met] + 1e-9
    sign = math.copysign(1.0, w)
    np.testing.assert_allclose(steps[:met], sign * r_max * P, rtol=1e-12, atol=0)
    np.testing.assert_array_equal(r[:met], sign * r_max)
    np.testing.assert_array_equal(r_dot[:met], 0.0)
    np.testing.assert_array_equal(r[met:], w)
    # without the limit the packet is the path's from the first step (a 80 deg step)
    sc["formation"]["leader_yaw_rate_max_deg"] = math.inf
    free, _, _ = _leader_packets(sc, 1.0)
    np.testing.assert_array_equal(free[:, 10], path[: len(free)])


def test_a_new_leaders_yaw_is_limited_against_its_last_packet_yaw(tuned, monkeypatch):
    """At a leader failure (2 s) the new leader's packet yaw continues from the shifted path (its trajectory shifted
    onto its integrated reference: no jump) and is limited against its last packet yaw, the one it had as a
    follower: it moves at most r_max h per step across the handover, and it is the shifted path's once it turns
    slower than r_max (w = 23 < 30 deg/s).  The station's packets are read off GroundStation.step."""
    sc = copy.deepcopy(tuned)
    sc["sim"]["duration"] = 4.0
    sc["leader"].update(trajectory="circle", radius=5.0, angular_rate=0.4, center=[-5.0, 0.0, 2.0], yaw="along_path")
    sc["formation"]["leader_yaw_rate_max_deg"] = 30.0
    sent, shifts = [], []
    real = GroundStation.step

    def spy(self, k, t_k, meas):
        out = real(self, k, t_k, meas)
        sent.append((t_k, self.leader, {v: p.copy() for v, p in out["packets"].items()}))
        shifts.append(self.shift[3])
        return out

    monkeypatch.setattr(GroundStation, "step", spy)
    res = simulate_formation(sc, leader_failure_at=2.0)
    assert res["diverged_at"] is None and res["handover_step"] == 200
    r_max, h = math.radians(30.0), 0.01
    leader_psi = np.array([packets[leader][10] for _, leader, packets in sent])
    assert [leader for _, leader, _ in sent[199:201]] == [0, 1]
    # the old leader, from 10 deg towards the path's 90 deg + w t: limited all along (it would meet it at 11.3 s)
    np.testing.assert_allclose(np.diff(np.concatenate([[math.radians(10.0)], leader_psi[:200]])), r_max * h,
                               rtol=1e-12, atol=0)
    # the new leader: from its last packet yaw as a follower, at most r_max h, then on the shifted path (here the
    # follower's last yaw-rate command was above r_max: the shifted path, its integrated reference, is 0.55 h
    # ahead of its last packet yaw, and the first packet as the leader is limited)
    last_as_follower = sent[199][2][1][10]
    path = np.array([leader_reference(sc["leader"], t)[9] + shift for (t, _, _), shift in zip(sent, shifts)])
    turn = path[200] - last_as_follower
    assert turn > r_max * h
    assert leader_psi[200] == pytest.approx(last_as_follower + r_max * h, rel=0, abs=1e-15)
    assert sent[200][2][1][11] == r_max and sent[200][2][1][12] == 0.0
    assert np.all(np.abs(np.diff(leader_psi[200:])) <= r_max * h * (1 + 1e-12))
    np.testing.assert_allclose(leader_psi[201:], path[201:], rtol=0, atol=1e-12)
    np.testing.assert_array_equal([packets[1][11] for _, _, packets in sent[201:]], 0.4)
    assert abs(shifts[200]) > 1.0 and shifts[199] == 0.0  # the shift: the follower was 70 deg off the path's yaw
