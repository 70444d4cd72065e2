"""Tests of the independent NumPy reference (python/quadform/reference/).

They pin the primitives against their definitions (docs/algorithm.md section 1), the errata of
DESIGN.md (1: thrust row; 2: eq 23 gain times h), the plant (section 2) and the whole of
Simulation 1 with the paper preset (sections 3 and 4).
"""

import copy
import math
from pathlib import Path

import numpy as np
import pytest
from quadform.reference import (
    controller_reset,
    eso2_step,
    eso3_step,
    eso_error_matrix_2,
    eso_spectral_radius_2,
    eso_spectral_radius_3,
    fal,
    fhan,
    fhan_fsg,
    hover_rotor_speed,
    mix,
    mixing_matrix,
    plant_derivative,
    plant_params,
    rk4_step,
    simulate_tracking,
    td_step,
    unmix_clamped,
    wrap_angle,
)
from quadform.scenarios import load_document

PRESET = Path(__file__).resolve().parents[1] / "python" / "quadform" / "presets" / "tracking_paper.toml"


@pytest.fixture(scope="module")
def scenario():
    return load_document(PRESET)  # with its base files composed under it


@pytest.fixture(scope="module")
def params(scenario):
    return plant_params(scenario["plant"], scenario["disturbance"])


@pytest.fixture(scope="module")
def sim1(scenario):
    """The two cases of Fig 2, run once for the module (about 0.5 s each)."""
    return {eso: simulate_tracking(scenario, eso=eso) for eso in (True, False)}


# ------------------------------------------------------------------------------------ fal, fhan


def test_fal_values_odd_and_continuous_at_delta():
    assert fal(4.0, 0.5, 0.5) == pytest.approx(2.0)  # |e|^alpha outside
    assert fal(0.25, 0.5, 0.5) == pytest.approx(0.25 / math.sqrt(0.5))  # linear inside
    assert fal(0.0, 0.5, 0.5) == 0.0
    rng = np.random.default_rng(1)
    e = rng.uniform(-5.0, 5.0, 1000)
    for alpha, delta in [(0.5, 0.5), (0.25, 0.5), (0.65, 0.005), (1.0, 0.1)]:
        np.testing.assert_allclose(fal(-e, alpha, delta), -fal(e, alpha, delta), rtol=0, atol=1e-15)
        for side in (+1.0, -1.0):
            left = fal(side * delta * (1 - 1e-12), alpha, delta)
            right = fal(side * delta * (1 + 1e-12), alpha, delta)
            assert left == pytest.approx(side * delta**alpha, rel=1e-9)
            assert right == pytest.approx(side * delta**alpha, rel=1e-9)
    assert isinstance(fal(0.3, 0.5, 0.5), float)
    assert fal(np.array([[0.1, -2.0]]), 0.5, 0.5).shape == (1, 2)


def _fhan_branch_distance(x1, x2, r, h0):
    """Distance of each point from the two branch boundaries of fhan (|y| = d0, |a| = d)."""
    d = r * h0
    d0 = h0 * d
    y = x1 + h0 * x2
    a0 = np.sqrt(d * d + 8 * r * np.abs(y))
    a = np.where(np.abs(y) > d0, x2 + (a0 - d) / 2 * np.sign(y), x2 + y / h0)
    return np.minimum(np.abs(np.abs(y) - d0) / d0, np.abs(np.abs(a) - d) / d)


def test_fhan_equals_fhan_fsg_on_random_points():
    rng = np.random.default_rng(7)
    n = 10_000
    scale = rng.choice([1e-3, 1e-1, 1.0, 10.0], n)
    x1 = rng.normal(0.0, 1.0, n) * scale
    x2 = rng.normal(0.0, 1.0, n) * scale
    r = rng.uniform(0.05, 20.0, n)
    h0 = rng.uniform(0.005, 0.2, n)
    keep = _fhan_branch_distance(x1, x2, r, h0) > 1e-6
    assert keep.sum() > 9_900
    got = fhan(x1[keep], x2[keep], r[keep], h0[keep])
    want = fhan_fsg(x1[keep], x2[keep], r[keep], h0[keep])
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)
    # Both branches of each test are exercised, and fhan is bounded by r.
    assert np.any(np.abs(got) >= r[keep] * (1 - 1e-12)) and np.any(np.abs(got) < 0.5 * r[keep])
    assert np.all(np.abs(got) <= r[keep] * (1 + 1e-12))


def test_fhan_scalar_and_known_values():
    assert fhan(0.0, 0.0, 2.0, 0.05) == 0.0
    assert fhan(10.0, 0.0, 2.0, 0.05) == -2.0  # far above the target: full deceleration
    assert fhan(-10.0, 0.0, 2.0, 0.05) == 2.0
    assert isinstance(fhan(0.1, 0.2, 2.0, 0.05), float)
    # Inside the linear zone, fhan = -r a / d with a = x2 + y/h0.
    x1, x2, r, h0 = 1e-4, 0.0, 2.0, 0.05
    assert fhan(x1, x2, r, h0) == pytest.approx(-r * (x1 / h0) / (r * h0))


# ------------------------------------------------------------------------------------------- TD


def test_td_converges_to_step_and_respects_acceleration_bound():
    r, h0, h = 2.0, 0.05, 0.01
    x1, x2 = 0.0, 0.0
    xs, vs, accs = [], [], []
    for _ in range(600):
        x1, x2, a = td_step(x1, x2, 1.0, r, h0, h)
        xs.append(float(x1))
        vs.append(float(x2))
        accs.append(float(a))
    xs, vs, accs = np.array(xs), np.array(vs), np.array(accs)
    assert abs(xs[-1] - 1.0) < 1e-6 and abs(vs[-1]) < 1e-6
    assert xs.max() < 1.0 + 1e-6  # no overshoot
    assert np.max(np.abs(accs)) <= r * (1 + 1e-12)
    assert np.max(np.abs(np.diff(vs))) / h <= r * (1 + 1e-9)
    # Close to the time-optimal transfer time 2 sqrt(1/r) of a double integrator bounded by r.
    t_99 = (np.argmax(xs > 0.99) + 1) * h
    assert 0.9 * 2 * math.sqrt(1 / r) < t_99 < 1.3 * 2 * math.sqrt(1 / r)
    # x2 is the derivative of x1 (eq 11: x1 <- x1 + h x2).
    np.testing.assert_allclose(np.diff(xs), h * vs[:-1], atol=1e-15)


def test_td_wraps_yaw_error():
    assert wrap_angle(math.pi) == pytest.approx(math.pi)
    assert wrap_angle(-math.pi) == pytest.approx(math.pi)
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    # From 3.0 rad to -3.0 rad the short way is up through pi.
    _, x2, a = td_step(3.0, 0.0, -3.0, 1.0, 0.05, 0.01, wrap=True)
    assert a > 0
    _, _, a_plain = td_step(3.0, 0.0, -3.0, 1.0, 0.05, 0.01, wrap=False)
    assert a_plain < 0


# ------------------------------------------------------------------------------------------ ESO


def test_eso2_estimates_constant_disturbance():
    """y' = b(t) + d with b = cos t known and d unknown; z2 -> d (eq 8 / eq 23, erratum 2)."""
    d, h = 0.7, 0.01
    beta1, beta2, alpha, delta = 100.0, 300.0, 0.5, 0.5  # Table 1, outer loop
    z1, z2 = 0.0, 0.0
    est = []
    for k in range(1000):
        t = k * h
        y = math.sin(t) + d * t  # exact solution
        z1, z2 = eso2_step(z1, z2, y, math.cos(t), beta1, beta2, alpha, delta, h)
        est.append(float(z2))
    est = np.array(est)
    assert np.max(np.abs(est[-200:] - d)) < 0.02
    assert abs(est[0]) < 0.5 * d  # it had to converge, not start there


def test_eso3_estimates_constant_disturbance_on_double_integrator():
    """y'' = b(t) + d with b = cos t known; z2 -> y', z3 -> d (eq 27)."""
    d, h = -1.3, 0.01
    p = dict(beta1=200.0, beta2=600.0, beta3=2000.0, alpha1=0.5, alpha2=0.25, delta=0.5)  # Table 1
    z1 = z2 = z3 = 0.0
    est, rate_err = [], []
    for k in range(1500):
        t = k * h
        y = 1.0 - math.cos(t) + 0.5 * d * t * t  # exact solution with y(0) = y'(0) = 0
        z1, z2, z3 = eso3_step(z1, z2, z3, y, math.cos(t), p["beta1"], p["beta2"], p["beta3"],
                               p["alpha1"], p["alpha2"], p["delta"], h)
        est.append(float(z3))
        # Euler predictor form: z2 after the step is the slope over the next period, the rate
        # about half a period after t_{k+1}.
        t_rate = t + 1.5 * h
        rate_err.append(float(z2) - (math.sin(t_rate) + d * t_rate))
    est = np.array(est)
    assert np.max(np.abs(est[-300:] - d)) < 0.03
    assert np.max(np.abs(rate_err[-300:])) < 0.002


def test_eso_spectral_radius_table1_stable():
    h = 0.01
    rho_outer = eso_spectral_radius_2(100.0, 300.0, 0.5, 0.5, h)
    # Closed form: lambda^2 - (2 - h l1) lambda + (1 - h l1 + h^2 l2) = 0 with h l1 = 1.
    l2 = 300.0 / 0.5**0.5
    c = h * h * l2
    assert rho_outer == pytest.approx((1 + math.sqrt(1 - 4 * c)) / 2, rel=1e-12)
    assert rho_outer < 1
    rho_inner = eso_spectral_radius_3(200.0, 600.0, 2000.0, 0.5, 0.25, 0.5, h)
    assert rho_inner < 1
    # The inner ESO sits near the forward-Euler edge h beta1 = 2 (DESIGN.md, erratum 8):
    assert rho_inner > 0.95
    assert eso_spectral_radius_3(250.0, 600.0, 2000.0, 0.5, 0.25, 0.5, h) > 1


def test_eq23_as_printed_is_unstable():
    """Erratum 2: z1 <- z1 - beta01 e + h(...) (gain not times h) has radius ~ beta01 - 1."""
    h, beta01, beta02, alpha, delta = 0.01, 100.0, 300.0, 0.5, 0.5
    l2 = beta02 / delta ** (1 - alpha)
    printed = np.array([[1 - beta01, h], [-h * l2, 1.0]])
    assert np.max(np.abs(np.linalg.eigvals(printed))) > 1
    assert np.max(np.abs(np.linalg.eigvals(printed))) == pytest.approx(99.0, rel=1e-2)
    np.testing.assert_allclose(eso_error_matrix_2(beta01, beta02, alpha, delta, h)[0, 0], 1 - h * beta01)
    # Running the printed update on a constant measurement blows up; the fixed one converges.
    z1, z2 = 0.01, 0.0
    for _ in range(10):
        e = z1 - 0.0
        z1, z2 = z1 - beta01 * e + h * z2, z2 - h * beta02 * fal(e, alpha, delta)
    assert abs(z1) > 1e6
    z1, z2 = 0.01, 0.0
    for _ in range(500):
        z1, z2 = eso2_step(z1, z2, 0.0, 0.0, beta01, beta02, alpha, delta, h)
    assert abs(z1) < 1e-6 and abs(z2) < 1e-4


def test_simulation_refuses_unstable_observer(scenario):
    bad = copy.deepcopy(scenario)
    bad["control"]["inner"]["beta_1"] = 250.0
    with pytest.raises(ValueError, match="beta_1"):
        simulate_tracking(bad, eso=True)


# ---------------------------------------------------------------------------------------- plant


def test_hover_rotor_speed(params):
    w_hover = hover_rotor_speed(params)
    assert w_hover == pytest.approx(211.2, abs=0.05)
    wrench = mix(np.full(4, w_hover), params)
    np.testing.assert_allclose(wrench, [params["m"] * params["g"], 0, 0, 0], atol=1e-12)
    # At hover, with no gust at t = 0 (sign(sin 0) = 0), the plant does not accelerate.
    deriv = plant_derivative(np.zeros(12), wrench, 0.0, params)
    np.testing.assert_allclose(deriv, np.zeros(12), atol=1e-12)


def test_thrust_row_is_kT_not_l_kT(params):
    """Erratum 1: F = kT sum(w^2); printed l kT would give a torque, 0.24 of the weight."""
    w = np.array([200.0, 210.0, 220.0, 230.0])
    kT, kd, l = params["kT"], params["kd"], params["l"]  # noqa: E741 (the paper's arm length)
    F, tau_phi, tau_theta, tau_psi = mix(w, params)
    s = w**2
    assert F == pytest.approx(kT * s.sum(), rel=1e-12)
    assert abs(F - l * kT * s.sum()) > 1.0
    assert tau_phi == pytest.approx(l * kT * (s[3] - s[1]), rel=1e-12)
    assert tau_theta == pytest.approx(l * kT * (s[0] - s[2]), rel=1e-12)
    assert tau_psi == pytest.approx(kd * (s[0] - s[1] + s[2] - s[3]), rel=1e-12)
    np.testing.assert_allclose(mixing_matrix(params)[0], [kT] * 4)


def test_inverse_mix_round_trip_and_clamp(params):
    rng = np.random.default_rng(3)
    for _ in range(100):
        w = rng.uniform(100.0, 340.0, 4)
        wrench = mix(w, params)
        w_back, applied = unmix_clamped(wrench, params)
        np.testing.assert_allclose(w_back, w, rtol=1e-9)
        np.testing.assert_allclose(applied, wrench, rtol=1e-9, atol=1e-12)
    # Infeasible: more thrust than the rotors give, and a negative thrust.
    w_max = params["w_max"]
    w_hi, applied_hi = unmix_clamped([100.0, 0.0, 0.0, 0.0], params)
    np.testing.assert_allclose(w_hi, np.full(4, w_max))
    assert applied_hi[0] == pytest.approx(4 * params["kT"] * w_max**2)
    w_lo, applied_lo = unmix_clamped([-5.0, 0.0, 0.0, 0.0], params)
    np.testing.assert_allclose(w_lo, np.zeros(4))
    np.testing.assert_allclose(applied_lo, np.zeros(4))


def test_gust_and_rk4(params):
    np.testing.assert_allclose(plant_derivative(np.zeros(12), np.zeros(4), 1.0, params)[3:6],
                               [0.1, 0.1, 0.2 - 9.81])
    np.testing.assert_allclose(plant_derivative(np.zeros(12), np.zeros(4), 4.0, params)[3:6],
                               [-0.1, -0.1, -0.2 - 9.81])
    # Free fall at constant gust is a quadratic: RK4 is exact. t in (0, pi): gust sign +1.
    s = rk4_step(np.zeros(12), np.zeros(4), 0.5, 0.2, params, substeps=3)
    az = 0.2 - 9.81
    np.testing.assert_allclose(s[[2, 5]], [0.5 * az * 0.2**2, az * 0.2], rtol=1e-12)
    np.testing.assert_allclose(s[[0, 3]], [0.5 * 0.1 * 0.2**2, 0.1 * 0.2], rtol=1e-12)
    # Stage times t + j h/n + {0, h/2n, h/2n, h/n}: from t = 0 the gust (sign(sin 0) = 0) is
    # missed only by the first stage of the first sub-step, weight 1/6 of h/n.
    for n in (1, 2, 5):
        s = rk4_step(np.zeros(12), np.zeros(4), 0.0, 0.01, params, substeps=n)
        assert s[5] == pytest.approx(-9.81 * 0.01 + 0.2 * 0.01 * (1 - 1 / (6 * n)), rel=1e-12)
    # A pure yaw torque spins up r linearly.
    s = rk4_step(np.zeros(12), [params["m"] * params["g"], 0, 0, 0.01], 0.0, 0.1, params)
    assert s[11] == pytest.approx(0.01 / params["Iz"] * 0.1, rel=1e-12)
    # Euler coupling of eq 5: p' = (Iy - Iz)/Ix q r.
    state = np.zeros(12)
    state[9:12] = [0.0, 1.0, 2.0]
    deriv = plant_derivative(state, np.zeros(4), 0.0, params)
    assert deriv[9] == pytest.approx((params["Iy"] - params["Iz"]) / params["Ix"] * 2.0)


# ----------------------------------------------------------------------------------- controller


def test_controller_reset_initialisation():
    s0 = np.arange(12, dtype=float) * 0.1
    mem = controller_reset(s0)
    np.testing.assert_allclose(mem["pos_td_x1"], s0[0:3])
    np.testing.assert_allclose(mem["att_td_x1"], s0[6:9])
    np.testing.assert_allclose(mem["outer_z1"], s0[3:5])
    np.testing.assert_allclose(mem["inner_z1"], s0[[2, 6, 7, 8]])
    np.testing.assert_allclose(mem["inner_z2"], s0[[5, 9, 10, 11]])
    for key in ("pos_td_x2", "att_td_x2", "rate_td_x1", "rate_td_x2", "outer_z2", "inner_z3"):
        np.testing.assert_array_equal(mem[key], 0.0)


# -------------------------------------------------------------------------------- Simulation 1


def _ss_error(result, column, target):
    keep = result["t"] >= 15.0 - 1e-9
    return result["state"][keep, column] - target


def test_sim1_shapes_and_no_divergence(sim1, scenario):
    for eso, res in sim1.items():
        n = int(round(scenario["sim"]["duration"] / scenario["sim"]["control_period"])) + 1
        assert res["diverged_at"] is None, f"eso={eso} diverged at {res['diverged_at']}"
        assert res["t"].shape == (n,)
        assert res["state"].shape == (n, 12) and res["reference"].shape == (n, 12)
        assert res["control"].shape == (n, 4) and res["rotor_speed"].shape == (n, 4)
        np.testing.assert_allclose(res["t"][[0, -1]], [0.0, scenario["sim"]["duration"]])
        np.testing.assert_allclose(res["state"][0], np.zeros(12))
        ref = res["reference"]
        np.testing.assert_allclose(ref[:, [0, 1, 2, 8]], [[3.0, 2.0, 2.0, math.radians(10.0)]] * n)
        np.testing.assert_array_equal(ref[:, [3, 4, 5, 9, 10, 11]], 0.0)
        # Applied control is the forward mixing of the recorded rotor speeds.
        p = plant_params(scenario["plant"], scenario["disturbance"])
        np.testing.assert_allclose(res["control"], (mixing_matrix(p) @ (res["rotor_speed"].T ** 2)).T,
                                   rtol=1e-9, atol=1e-12)
        # The vehicle arrives: every axis within 5 cm (and yaw within 0.1 deg) after 15 s.
        for column, target in [(0, 3.0), (1, 2.0), (2, 2.0)]:
            assert np.max(np.abs(_ss_error(res, column, target))) < 0.05
        assert np.max(np.abs(_ss_error(res, 8, math.radians(10.0)))) < math.radians(0.1)


def test_sim1_eso_reduces_xy_error(sim1):
    for column, target in [(0, 3.0), (1, 2.0)]:
        with_eso = np.ptp(_ss_error(sim1[True], column, target))
        without = np.ptp(_ss_error(sim1[False], column, target))
        assert with_eso < 0.6 * without, (column, with_eso, without)


def test_sim1_substeps_honoured(scenario, sim1):
    """plant_substeps (given as a dotted override) changes the integration, not the result."""
    flat = {**scenario, "sim.plant_substeps": 4, "sim.duration": 5.0}
    res = simulate_tracking(flat, eso=True)
    assert res["t"].shape == (501,)
    diff = np.max(np.abs(res["state"] - sim1[True]["state"][:501]))
    # The gust switches at t = 0 and t = pi; RK4 samples the jump at its stage times, so the two
    # runs differ by O(h * gust) (2.5e-4 m/s in w from the first step alone).
    assert 1e-5 < diff < 2e-3


def test_divergence_stops_the_run(scenario):
    spin = copy.deepcopy(scenario)
    spin["initial"]["rates"] = [40.0, 0.0, 0.0]  # rolls past 80 deg within a few steps
    res = simulate_tracking(spin, eso=True)
    assert res["diverged_at"] is not None and 0 < res["diverged_at"] < 0.5
    n = len(res["t"])
    assert res["t"][-1] == pytest.approx(res["diverged_at"])
    assert res["state"].shape == (n, 12) and res["control"].shape == (n, 4)
    last, before = res["state"][-1], res["state"][-2]
    def tilt(s):
        return math.degrees(math.acos(math.cos(s[6]) * math.cos(s[7])))

    assert tilt(last) > 80.0 and tilt(before) <= 80.0
    tilted = copy.deepcopy(scenario)
    tilted["initial"]["attitude_deg"] = [85.0, 0.0, 0.0]
    res = simulate_tracking(tilted, eso=False)
    assert res["diverged_at"] == 0.0 and len(res["t"]) == 1
