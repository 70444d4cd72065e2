"""Tests of the truth world of the independent NumPy reference (docs/algorithm.md section 6), on its own.

They pin the portable random numbers (SplitMix64 against its published test vector, the uniforms, the normals
by inversion with AS 241 against the standard library's, the per-vehicle stream keys), the truth draw, the
motor lag, the drag, the Dryden wind (stationary statistics and correlation time over a long realisation, the
stationary initial state, the draw order), the independent gust phase, the rigid-body dynamics (agreement with
eq 5 to first order, the difference at large rates, |q| = 1, conservation of angular momentum and energy of a
free spin, the conversions and psi unwrapping), the sensors (noise statistics; the controller flies the
measurement), the reported metrics (ground violation, collisions), the vehicle's receiver, and that a scenario
at the defaults of section 6 reproduces sections 2-5 bit for bit.
"""

import copy
import math
import statistics
from pathlib import Path

import numpy as np
import pytest
from quadform.reference import (
    GUST,
    SENSORS,
    TRUTH,
    Link,
    Receiver,
    Sensors,
    Stream,
    TruePlant,
    Vehicle,
    Wind,
    body_to_euler_rates,
    collision_count,
    controller_reset,
    controller_step,
    derive_seed,
    drag_acceleration,
    draw_truth,
    dryden_parameters,
    dryden_stationary,
    euler_rates_to_body,
    euler_rotation_matrix,
    euler_to_quaternion,
    ground_violation_at,
    min_separation,
    mix64,
    motor_speed,
    normal_quantile,
    normal_quantiles,
    plant_params,
    quaternion_rotation_matrix,
    quaternion_to_euler,
    rk4_step,
    sensor_params,
    simulate_formation,
    simulate_tracking,
    splitmix64_outputs,
    state12_to_13,
    state13_to_12,
    tracking_params,
    truth_params,
    vehicle_gust,
    vehicle_stream_key,
    wind_params,
    world_params,
)
from quadform.scenarios import load_document

PRESETS = Path(__file__).resolve().parents[1] / "python" / "quadform" / "presets"
MASK = (1 << 64) - 1


def _load(name):
    return load_document(PRESETS / name)  # with its base files composed under it


@pytest.fixture(scope="module")
def tracking_tuned():
    sc = _load("tracking_tuned.toml")
    sc["sim"]["duration"] = 3.0
    return sc


@pytest.fixture(scope="module")
def formation_tuned():
    sc = _load("formation_tuned.toml")
    sc["sim"]["duration"] = 2.0
    return sc


@pytest.fixture(scope="module")
def nominal():
    """Table 1's vehicle without gusts."""
    return plant_params(_load("tracking_tuned.toml")["plant"], {})


def _with(sc, **sections):
    """A deep copy of the scenario with ``sections`` merged in (``sim={"seed": 3}`` updates [sim])."""
    out = copy.deepcopy(sc)
    for name, values in sections.items():
        out.setdefault(name, {}).update(values)
    return out


def _true_plant(nominal, state0=None, phase=None, **truth):
    return TruePlant(draw_truth(nominal, truth_params(truth)), np.zeros(12) if state0 is None else state0, phase)


# ------------------------------------------------------------------------------------ random numbers


def _splitmix64_usual(state, n):
    """SplitMix64 as usually written (Vigna): state += gamma; z = mix(state)."""
    out = []
    for _ in range(n):
        state = (state + 0x9E3779B97F4A7C15) & MASK
        z = state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
        out.append(z ^ (z >> 31))
    return out


def test_splitmix64_published_test_vector():
    published = [6457827717110365317, 3203168211198807973, 9817491932198370423, 4593380528125082431,
                 16408922859458223821]
    assert _splitmix64_usual(1234567, 5) == published  # the vector is SplitMix64's, usual definition
    stream = Stream(1234567)
    assert [stream.next_u64() for _ in range(5)] == published
    assert splitmix64_outputs(1234567, 0, 5).tolist() == published  # vectorised uint64 form
    assert splitmix64_outputs(1234567, 3, 2).tolist() == published[3:]
    # derive_seed(seed, id) is output `id` of the stream keyed by `seed`; mix wraps at 64 bits.
    assert [derive_seed(1234567, j) for j in range(5)] == published
    assert derive_seed(2**64 - 1, 2**40) == _splitmix64_usual((2**64 - 1 + 2**40 * 0x9E3779B97F4A7C15) & MASK, 1)[0]
    assert 0 <= mix64(2**70 + 5) <= MASK and mix64(0) == 0


def _probability(o):
    """The contract's ``p_j = (2 (o_j >> 12) + 1) 2^-53`` of one 64-bit output."""
    return (2 * (o >> 12) + 1) * 2.0**-53


def _ulps(a, b):
    return abs(a - b) / math.ulp(max(abs(a), abs(b)))


def _branch(p):
    """AS 241's branch of p: 0 the centre (|p - 1/2| <= 0.425), 1 the near tail (r <= 5), 2 the far tail."""
    if abs(p - 0.5) <= 0.425:
        return 0
    return 1 if math.sqrt(-math.log(min(p, 1.0 - p))) <= 5.0 else 2


def test_uniforms_and_normals_are_the_contract_formulas():
    stream = Stream(42)
    raw = splitmix64_outputs(42, 0, 2008).tolist()
    u = [stream.uniform() for _ in range(4)]
    assert u == [(o >> 11) * 2.0**-53 for o in raw[:4]]
    assert all(0.0 <= x < 1.0 for x in u)
    # A normal consumes one output: n_j = Phi^-1(p_j) of o_j alone, then the next draw is o_{j+1}.
    n = stream.normal()
    assert stream.count == 5
    assert n == normal_quantile(_probability(raw[4]))
    assert stream.uniform() == (raw[5] >> 11) * 2.0**-53
    # Over many draws: each is the quantile of its own output, close to the standard library's AS 241.
    inv_cdf = statistics.NormalDist().inv_cdf
    for o in raw[6:]:
        p = _probability(o)
        assert 0.0 < p < 1.0 and (p * 2.0**53) % 2.0 == 1.0  # an odd multiple of 2^-53
        x = stream.normal()
        assert x == normal_quantile(p)
        assert _ulps(x, inv_cdf(p)) <= 2.0
    assert stream.count == 2008
    # The vectorised normals are the scalar ones bit for bit, in the same order, one output each.
    a, b = Stream(7), Stream(7)
    assert [a.normal() for _ in range(5000)] == b.normals(5000).tolist()
    assert a.count == b.count == 5000
    assert a.normal() == b.normals(1)[0]  # and the streams go on together


def _quantile_probabilities():
    """Odd multiples of 2^-53 over all three branches of AS 241, with both extremes, each side of the branch
    boundaries (|q| = 0.425, r = 5), the smallest multiples and a log-uniform spread down to 2^-53."""
    rng = np.random.default_rng(241)
    m = {1, 3, 5, 7, 2**53 - 1, 2**53 - 3}
    for edge in (0.075, 0.925, math.exp(-25.0), 1.0 - math.exp(-25.0), 0.5):
        k = round(edge * 2.0**53)
        m |= {k + d for d in range(-41, 42)}
    m |= {2 * k + 1 for k in rng.integers(0, 2**52, size=20_000).tolist()}
    for e in range(1, 53):  # p in [2^-e, 2^(1-e)) and 1 - p
        k = rng.integers(2 ** (52 - e), 2 ** (53 - e), size=400).tolist()
        m |= {2 * x + 1 for x in k} | {2**53 - 2 * x - 1 for x in k}
    return sorted(x * 2.0**-53 for x in m if x % 2 == 1 and 0 < x < 2**53)


def test_normal_quantile_agrees_with_the_standard_library():
    """The coefficient table checked independently: CPython's ``NormalDist.inv_cdf`` is AS 241 too (its own
    transcription), within 2 ulp in every branch (bit for bit on x86-64, where neither contracts to FMA)."""
    inv_cdf = statistics.NormalDist().inv_cdf
    ps = _quantile_probabilities()
    worst, seen = [0.0, 0.0, 0.0], [0, 0, 0]
    for p in ps:
        b = _branch(p)
        seen[b] += 1
        worst[b] = max(worst[b], _ulps(normal_quantile(p), inv_cdf(p)))
    assert min(seen) > 5000, seen  # far tail: p or 1 - p below exp(-25) = 1.4e-11
    assert max(worst) <= 2.0, worst
    # exactly at a few points, one or more per branch and both extremes (the draws' range: within +-8.21)
    for p in (2.0**-53, 1.0 - 2.0**-53, 1e-15, 1e-12, 0.001, 0.025, 0.075, 0.3, 0.5 + 2.0**-53, 0.975):
        assert normal_quantile(p) == inv_cdf(p), p
    assert normal_quantile(0.975) == pytest.approx(1.959963984540054, rel=1e-15)
    assert -8.21 < normal_quantile(2.0**-53) < -8.2
    # the array form is the scalar one bit for bit, also in the far tail that draws almost never reach
    assert normal_quantiles(ps).tolist() == [normal_quantile(p) for p in ps]
    for bad in (0.0, 1.0, -0.5, 1.5, math.nan):
        with pytest.raises(ValueError):
            normal_quantile(bad)
        with pytest.raises(ValueError):
            normal_quantiles([0.5, bad])


def test_normal_quantile_is_exactly_antisymmetric_on_the_draws():
    """``1 - p_j`` is itself an odd multiple of 2^-53 (exact), and Phi^-1(1 - p) == -Phi^-1(p) bit for bit."""
    ps = [_probability(o) for o in splitmix64_outputs(derive_seed(13, 0), 0, 20_000).tolist()]
    ps += _quantile_probabilities()
    for p in ps:
        assert (1.0 - p) * 2.0**53 % 2.0 == 1.0
        assert normal_quantile(1.0 - p) == -normal_quantile(p), p
    np.testing.assert_array_equal(normal_quantiles(1.0 - np.array(ps)), -normal_quantiles(ps))


def test_extreme_normal_draws_are_finite_and_bounded():
    """The smallest and largest p (outputs with o >> 12 = 0 and 2^52 - 1) give the extreme draws, +-8.2095."""
    lo, hi = _probability(0), _probability(MASK)
    assert (lo, hi) == (2.0**-53, 1.0 - 2.0**-53)
    assert (_probability(2**12 - 1), _probability(MASK - (2**12 - 1))) == (lo, hi)  # the 12 low bits unused
    extremes = [normal_quantile(p) for p in (lo, hi)] + normal_quantiles([lo, hi]).tolist()
    assert all(math.isfinite(x) and 8.2 < abs(x) < 8.21 for x in extremes), extremes
    assert extremes[0] == -extremes[1] == extremes[2] == -extremes[3]
    # monotone towards the extremes, every draw within them
    near = [normal_quantile(k * 2.0**-53) for k in range(1, 2001, 2)]
    assert near == sorted(near) and near[0] == extremes[0]
    x = Stream(derive_seed(8, 3)).normals(200_000)
    assert np.all(np.isfinite(x)) and np.all(np.abs(x) <= 8.3)


def test_normal_draws_mean_and_variance():
    n = 400_000
    x = Stream(derive_seed(2024, 5)).normals(n)
    assert abs(x.mean()) < 5.0 / math.sqrt(n)
    assert abs(x.var() - 1.0) < 5.0 * math.sqrt(2.0 / n)
    assert abs(np.mean(x**3)) < 5.0 * math.sqrt(15.0 / n)  # symmetric
    assert abs(np.mean(x**4) - 3.0) < 5.0 * math.sqrt(96.0 / n)  # Gaussian tails
    u = Stream(99).uniforms(n)
    assert abs(u.mean() - 0.5) < 5.0 * math.sqrt(1.0 / 12.0 / n)


def test_vehicle_stream_keys():
    keys = {vehicle_stream_key(0, i, p) for i in range(8) for p in range(4)}
    assert len(keys) == 32
    assert vehicle_stream_key(5, 2, 3) == derive_seed(5, 2**32 + 16 * 2 + 3)
    assert vehicle_stream_key(5, 2, 3) != vehicle_stream_key(6, 2, 3)
    assert (TRUTH, GUST, SENSORS) == (0, 1, 3)


# ------------------------------------------------------------------------------------ truth draw


def test_truth_defaults_and_ranges():
    tp = truth_params(None)
    assert tp["mass_scale"] == 1.0 and tp["spread"] == 0.0 and tp["dynamics"] == "paper"
    np.testing.assert_array_equal(tp["inertia_scale"], [1.0, 1.0, 1.0])
    np.testing.assert_array_equal(tp["drag"], [0.0, 0.0, 0.0])
    for bad in ({"spread": 1.0}, {"mass_scale": 0.0}, {"mass_scale": 101.0}, {"motor_time_constant": 1.5},
                {"drag": [0.0, -1.0, 0.0]}, {"dynamics": "newton"}, {"inertia_scale": [1.0, 1.0]}):
        with pytest.raises(ValueError):
            truth_params(bad)
    with pytest.raises(ValueError):
        wind_params({"model": "gale"})
    with pytest.raises(ValueError):
        wind_params({"altitude": 1.0})
    with pytest.raises(ValueError):
        sensor_params({"position_std": -0.1})
    with pytest.raises(ValueError):
        world_params({"disturbance": {"independent": 1}})


def test_truth_draw_ranges_and_exact_scales(nominal):
    scales = dict(mass_scale=1.3, inertia_scale=[1.5, 0.8, 1.1], thrust_coefficient_scale=0.9,
                  drag_torque_coefficient_scale=1.2, arm_length_scale=1.05)
    scale_vec = np.array([1.3, 1.5, 0.8, 1.1, 0.9, 1.2, 1.05])
    names = ("m", "Ix", "Iy", "Iz", "kT", "kd", "l")
    # spread 0: exactly the scales, nothing drawn
    stream = Stream(1)
    true = draw_truth(nominal, truth_params(scales), stream)
    assert stream.count == 0
    for name, s in zip(names, scale_vec):
        assert true[name] == nominal[name] * s
    assert true["g"] == nominal["g"] and true["w_max"] == nominal["w_max"] and true["w_min"] == nominal["w_min"]
    # the true mixer is eq 6 with the true kT, kd, l
    w = np.array([200.0, 210.0, 190.0, 205.0])
    F = true["mixing"] @ (w * w)
    assert F[0] == pytest.approx(true["kT"] * np.sum(w * w), rel=1e-14)
    assert F[1] == pytest.approx(true["l"] * true["kT"] * (w[3] ** 2 - w[1] ** 2), rel=1e-12)
    # spread 0.2: the contract's formula on seven uniforms (mass, J_x, J_y, J_z, k_T, k_d, l), within +-20 %
    factors = []
    for i in range(300):
        key = vehicle_stream_key(11, i, TRUTH)
        true = draw_truth(nominal, truth_params({**scales, "spread": 0.2}), Stream(key))
        u = Stream(key).uniforms(7)
        np.testing.assert_array_equal(true["factors"], scale_vec * (1.0 + 0.2 * (2.0 * u - 1.0)))
        factors.append(true["factors"] / scale_vec)
    factors = np.array(factors)
    assert np.all(factors >= 0.8) and np.all(factors < 1.2)
    assert np.all(factors.min(axis=0) < 0.82) and np.all(factors.max(axis=0) > 1.18)  # the whole range is used
    assert abs(np.corrcoef(factors[:, 0], factors[:, 4])[0, 1]) < 0.25  # independent draws


# ------------------------------------------------------------------------------------ motors


def test_motor_lag_exact_step_response(nominal):
    T_m, h, w0, wc = 0.05, 0.01, 200.0, 260.0
    plant = _true_plant(nominal, motor_time_constant=T_m)
    m, kT, g = plant.params["m"], plant.params["kT"], plant.params["g"]
    # The first command sets w_0: a period at 200 rad/s keeps the motors there.
    plant.step(0.0, h, 1, np.full(4, w0), np.full(4, w0 * w0), None)
    np.testing.assert_array_equal(plant.motors.speed, np.full(4, w0))
    w_z0 = plant.state[5]
    t = 0.0
    for k in range(1, 31):
        plant.step(k * h, h, 2, np.full(4, wc), np.full(4, wc * wc), None)
        t += h
        # The speed is the exact exponential at every sample (no integration error accumulates).
        expected = wc + (w0 - wc) * math.exp(-k * h / T_m)
        np.testing.assert_allclose(plant.motors.speed, expected, rtol=1e-13)
        # Each RK4 stage saw the speeds of its stage time: the vertical velocity is the exact integral.
        integral = wc**2 * t + 2 * wc * (w0 - wc) * T_m * (1 - math.exp(-t / T_m)) \
            + (w0 - wc) ** 2 * T_m / 2 * (1 - math.exp(-2 * t / T_m))
        assert plant.state[5] - w_z0 == pytest.approx(4 * kT / m * integral - g * t, abs=1e-8)
    # Without the lag the thrust would have been the command's from the start: clearly different.
    no_lag = _true_plant(nominal)
    for k in range(31):
        no_lag.step(k * h, h, 2, np.full(4, wc if k else w0), np.full(4, (wc if k else w0) ** 2), None)
    assert no_lag.state[5] - plant.state[5] > 0.05
    # motor_speed is the formula; T_m = 0 is the command itself
    assert motor_speed(100.0, 300.0, 0.02, 0.04)[()] == 300.0 + (100.0 - 300.0) * math.exp(-0.5)
    np.testing.assert_array_equal(motor_speed([1.0, 2.0], [5.0, 6.0], 0.01, 0.0), [5.0, 6.0])


def test_motor_speeds_stay_within_limits(nominal):
    rng = np.random.default_rng(5)
    plant = _true_plant(nominal, motor_time_constant=0.02)
    w_min, w_max = nominal["w_min"], nominal["w_max"]
    for k in range(300):
        cmd = rng.choice([w_min, w_max, rng.uniform(w_min, w_max)], size=4)
        plant.motors.command(cmd)
        for s in np.linspace(0.0, 0.01, 5):
            w = plant.motors.at(s)
            assert np.all(w >= w_min) and np.all(w <= w_max)
        plant.motors.advance(0.01)
        assert np.all(plant.motors.speed >= w_min) and np.all(plant.motors.speed <= w_max)


# ------------------------------------------------------------------------------------ drag


def test_drag_opposes_the_air_relative_velocity_and_is_quadratic():
    rng = np.random.default_rng(3)
    for _ in range(200):
        R = euler_rotation_matrix(*rng.uniform(-1.0, 1.0, 3))
        v, w_air = rng.uniform(-5, 5, 3), rng.uniform(-3, 3, 3)
        c = rng.uniform(0.0, 0.3, 3)
        a = drag_acceleration(v, R, w_air, c, 1.2)
        assert a @ (v - w_air) < 0.0  # opposes the air-relative velocity (dissipative)
        # doubling the air-relative velocity quadruples the drag
        np.testing.assert_allclose(drag_acceleration(w_air + 2 * (v - w_air), R, w_air, c, 1.2), 4 * a, rtol=1e-12)
        # isotropic drag is exactly antiparallel, magnitude c |v_rel|^2 / m
        iso = drag_acceleration(v, R, w_air, np.full(3, 0.2), 1.2)
        rel = v - w_air
        np.testing.assert_allclose(iso, -0.2 / 1.2 * np.linalg.norm(rel) * rel, rtol=1e-12, atol=1e-15)
    # No relative air, no drag; the coefficients act along the body axes.
    np.testing.assert_array_equal(drag_acceleration([1.0, 2.0, 0.0], np.eye(3), [1.0, 2.0, 0.0], [1, 1, 1], 1.0), 0.0)
    yawed = euler_rotation_matrix(0.0, 0.0, math.pi / 2)  # body x is earth y
    a = drag_acceleration([0.0, 2.0, 0.0], yawed, [0.0, 0.0, 0.0], [0.5, 0.0, 0.0], 1.0)
    np.testing.assert_allclose(a, [0.0, -0.5 * 2.0 * 2.0, 0.0], atol=1e-15)
    assert np.linalg.norm(drag_acceleration([2.0, 0.0, 0.0], yawed, [0.0] * 3, [0.5, 0.0, 0.0], 1.0)) < 1e-15


def test_drag_in_the_true_plant_uses_the_true_mass_and_the_wind(nominal):
    state = np.zeros(12)
    state[3] = 4.0  # flying at 4 m/s along x, level, no thrust
    h = 0.001
    plain = _true_plant(nominal, state0=state)
    drag = _true_plant(nominal, state0=state, drag=[0.2, 0.0, 0.0], mass_scale=2.0)
    plain.step(0.0, h, 1, np.zeros(4), np.zeros(4), np.zeros(3))
    drag.step(0.0, h, 1, np.zeros(4), np.zeros(4), np.zeros(3))
    assert (drag.state[3] - plain.state[3]) / h == pytest.approx(-0.2 * 16.0 / 2.0, rel=1e-3)
    tail = _true_plant(nominal, state0=state, drag=[0.2, 0.0, 0.0], mass_scale=2.0)
    tail.step(0.0, h, 1, np.zeros(4), np.zeros(4), np.array([4.0, 0.0, 0.0]))  # moving with the air
    assert tail.state[3] == plain.state[3]


# ------------------------------------------------------------------------------------ wind


def test_dryden_parameters_and_stationary_covariance():
    dp = dryden_parameters([3.0, 4.0, 0.0], 1.54, 10.0)
    h_ft = 10.0 / 0.3048
    base = 0.177 + 0.000823 * h_ft
    np.testing.assert_allclose(dp["L"], [h_ft / base**1.2 * 0.3048] * 2 + [10.0], rtol=1e-14)
    np.testing.assert_allclose(dp["sigma"], [1.54 / base**0.4] * 2 + [1.54], rtol=1e-14)
    assert dp["V"] == 5.0 and dp["sigma"][0] > dp["sigma"][2]
    assert dryden_parameters([0.2, 0.0, 0.0], 1.0, 5.0)["V"] == 1.0  # V = max(|mean|, 1 m/s)
    # the stationary covariance of the discrete filter solves P = A P A^T + Q
    a, b, k, h = 0.97, 0.03, 2.0, 0.01
    p11, p12, p22 = dryden_stationary(a, b, k, h)
    A = np.array([[a, 0.0], [b, a]])
    Q = np.diag([(b * k) ** 2 * math.pi / h, 0.0])
    P = np.array([[p11, p12], [p12, p22]])
    np.testing.assert_allclose(A @ P @ A.T + Q, P, rtol=1e-12)


def test_dryden_wind_statistics_over_a_long_realisation():
    """Stationary standard deviations against sigma_u, sigma_v, sigma_w and the correlation time of u."""
    h, n = 0.01, 100_000
    params = wind_params({"model": "dryden", "mean": [0.0, 30.0, 0.0], "turbulence": 1.5, "altitude": 5.0})
    dp = dryden_parameters(params["mean"], 1.5, 5.0)
    wind = Wind(params, h, Stream(vehicle_stream_key(1, 0, 2)))
    out = np.empty((n, 3))
    for k in range(n):
        out[k] = wind.air_velocity()
        wind.advance()
    assert wind.stream.count == 5 + 3 * n  # 5 normals at reset, 3 per period, one output each
    gusts = out - params["mean"]
    # mean along +y: u_g is along earth y, v_g along e_z x e_u = -x, w_g along z
    std = gusts.std(axis=0)
    sigma = dp["sigma"]
    assert std[1] == pytest.approx(sigma[0], rel=0.12)  # u (T_u = 1.2 s: about 400 correlation times)
    assert std[0] == pytest.approx(sigma[1], rel=0.12)  # v
    assert std[2] == pytest.approx(sigma[2], rel=0.05)  # w (T_w = 0.17 s)
    # correlation time of u: the autocorrelation at lag T_u is about exp(-1), well above it at T_u / 4,
    # far below it at 3 T_u
    u = gusts[:, 1] - gusts[:, 1].mean()
    lag = int(round(dp["T"][0] / h))

    def acf(m):
        return float(u[:-m] @ u[m:]) / float(u @ u)

    assert 0.25 < acf(lag) < 0.5
    assert acf(lag // 4) > 0.7 and acf(3 * lag) < 0.15


def test_dryden_initial_state_is_stationary_and_draws_in_order():
    params = wind_params({"model": "dryden", "mean": [5.0, 0.0, 0.0], "turbulence": 2.0, "altitude": 20.0})
    dp = dryden_parameters(params["mean"], 2.0, 20.0)
    first = np.array([Wind(params, 0.01, Stream(derive_seed(9, i))).gusts() for i in range(4000)])
    np.testing.assert_allclose(first.std(axis=0), dp["sigma"], rtol=0.06)
    assert abs(np.corrcoef(first[:, 0], first[:, 2])[0, 1]) < 0.08  # independent channels
    # Reset: u from n1; v from n1, n2; w from n1, n2 (5 normals in that order).
    stream = Stream(77)
    wind = Wind(params, 0.01, stream)
    n = Stream(77).normals(5)
    a = math.exp(-0.01 / dp["T"][0])
    p11, _, _ = dryden_stationary(a, 1 - a, dp["K"][0], 0.01)
    assert wind.x_u == pytest.approx(math.sqrt(p11) * n[0], rel=1e-12)
    assert wind.y1[0] == pytest.approx(math.sqrt(dryden_stationary(a, 1 - a, dp["K"][1], 0.01)[0]) * n[1], rel=1e-12)
    aw = math.exp(-0.01 / dp["T"][2])
    assert wind.y1[1] == pytest.approx(math.sqrt(dryden_stationary(aw, 1 - aw, dp["K"][2], 0.01)[0]) * n[3],
                                       rel=1e-12)
    # One period: u advances with the 6th normal, v with the 7th, w with the 8th.
    x_u, y1, y2 = wind.x_u, list(wind.y1), list(wind.y2)
    wind.advance()
    nn = Stream(77).normals(8)[5:] * math.sqrt(math.pi / 0.01)
    assert wind.x_u == pytest.approx(a * x_u + (1 - a) * dp["K"][0] * nn[0], rel=1e-12)
    assert wind.y1[0] == pytest.approx(a * y1[0] + (1 - a) * dp["K"][1] * nn[1], rel=1e-12)
    assert wind.y2[0] == pytest.approx(a * y2[0] + (1 - a) * y1[0], rel=1e-12)
    assert wind.y1[1] == pytest.approx(aw * y1[1] + (1 - aw) * dp["K"][2] * nn[2], rel=1e-12)
    # No turbulence: the mean exactly; constant and none draw nothing.
    calm = Wind(wind_params({"model": "dryden", "mean": [1.0, 2.0, 0.5]}), 0.01, Stream(3))
    calm.advance()
    np.testing.assert_array_equal(calm.air_velocity(), [1.0, 2.0, 0.5])
    for model in ("none", "constant"):
        s = Stream(3)
        w = Wind(wind_params({"model": model, "mean": [1.0, 2.0, 0.5], "turbulence": 3.0}), 0.01, s)
        w.advance()
        assert s.count == 0
        np.testing.assert_array_equal(w.air_velocity(), [0.0, 0.0, 0.0] if model == "none" else [1.0, 2.0, 0.5])


# ------------------------------------------------------------------------------------ gusts per vehicle


def test_independent_gust_phase(tracking_tuned):
    sc = _with(tracking_tuned, disturbance={"independent": True}, sim={"seed": 4})
    tp = tracking_params(sc)
    phases = [Vehicle(i, tp, np.zeros(12)).plant.phase for i in range(3)]
    for i, phase in enumerate(phases):
        assert phase == 2.0 * math.pi * Stream(vehicle_stream_key(4, i, GUST)).uniform()
    assert len(set(phases)) == 3
    pp = tp["plant"]
    for t in np.linspace(0.0, 10.0, 37):
        np.testing.assert_array_equal(vehicle_gust(t, pp, phases[1]), pp["gust"] * np.sign(math.sin(t + phases[1])))
    assert Vehicle(0, tracking_params(tracking_tuned), np.zeros(12)).plant.phase is None  # default: common gust


# ------------------------------------------------------------------------------------ rigid body


def test_euler_quaternion_conversions_round_trip():
    rng = np.random.default_rng(8)
    for _ in range(200):
        angles = np.array([rng.uniform(-3.0, 3.0), rng.uniform(-1.4, 1.4), rng.uniform(-3.1, 3.1)])
        q = euler_to_quaternion(*angles)
        assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-15)
        np.testing.assert_allclose(quaternion_to_euler(q), angles, atol=1e-12)
        np.testing.assert_allclose(quaternion_rotation_matrix(q), euler_rotation_matrix(*angles), atol=1e-14)
        rates = rng.uniform(-3.0, 3.0, 3)
        omega = euler_rates_to_body(angles, rates)
        np.testing.assert_allclose(body_to_euler_rates(angles, omega), rates, atol=1e-11)
        s12 = np.concatenate([rng.uniform(-5, 5, 6), angles, rates])
        np.testing.assert_allclose(state13_to_12(state12_to_13(s12), psi_prev=angles[2]), s12, atol=1e-11)
    # eq 5's thrust direction is R's third column
    R = euler_rotation_matrix(0.3, -0.2, 1.0)
    s, c = math.sin, math.cos
    np.testing.assert_allclose(R[:, 2], [s(1.0) * s(0.3) + c(1.0) * s(-0.2) * c(0.3),
                                         -c(1.0) * s(0.3) + s(1.0) * s(-0.2) * c(0.3), c(-0.2) * c(0.3)])


def test_psi_is_unwrapped_across_pi(nominal):
    q = euler_to_quaternion(0.0, 0.0, 3.2)  # atan2 gives 3.2 - 2 pi
    assert quaternion_to_euler(q)[2] == pytest.approx(3.2 - 2 * math.pi)
    assert quaternion_to_euler(q, psi_prev=3.1)[2] == pytest.approx(3.2)
    assert quaternion_to_euler(euler_to_quaternion(0.0, 0.0, -3.2), psi_prev=-3.1)[2] == pytest.approx(-3.2)
    assert quaternion_to_euler(q, psi_prev=3.1 + 4 * math.pi)[2] == pytest.approx(3.2 + 4 * math.pi)
    # a body spinning about z at 3 rad/s from psi = 3: psi grows continuously through pi, 3 pi, ...
    state = np.zeros(12)
    state[8], state[11] = 3.0, 3.0
    plant = _true_plant(nominal, state0=state, dynamics="rigid_body")
    psi = [plant.state[8]]
    for k in range(300):
        plant.step(k * 0.01, 0.01, 1, np.zeros(4), np.zeros(4), None)
        psi.append(plant.state[8])
    np.testing.assert_allclose(np.diff(psi), 0.03, rtol=1e-9)
    assert psi[-1] == pytest.approx(12.0, rel=1e-9)


def _one_period(nominal, state, dynamics, torque=(0.0, 0.0, 0.0)):
    plant = _true_plant(nominal, state0=state, dynamics=dynamics)
    wrench = np.array([nominal["m"] * nominal["g"], *torque])
    squared = nominal["mixing_inverse"] @ wrench
    plant.step(0.0, 0.01, 2, np.sqrt(squared), squared, None)
    return plant.state


def test_rigid_body_agrees_with_eq5_to_first_order(nominal):
    rng = np.random.default_rng(4)
    direction = rng.uniform(-1.0, 1.0, 12)
    direction[0:6] = 0.0
    diffs = []
    for eps in (1e-2, 5e-3, 2.5e-3):
        state = eps * direction
        torque = eps * np.array([0.1, -0.2, 0.05])  # rates, angles and torques all of order eps
        a = _one_period(nominal, state, "paper", torque=torque)
        b = _one_period(nominal, state, "rigid_body", torque=torque)
        diffs.append(np.max(np.abs(a - b)))
    # The difference is of second order in the angles and rates: halving them quarters it.
    print("rigid body - eq 5 after one period:", diffs)
    assert diffs[0] < 1e-4
    assert 3.0 < diffs[0] / diffs[1] < 5.0 and 3.0 < diffs[1] / diffs[2] < 5.0


def test_rigid_body_differs_from_eq5_at_large_rates(nominal):
    state = np.zeros(12)
    state[9:12] = [5.0, 0.0, 5.0]  # at zero angles Euler rates and body rates coincide, their derivatives do not
    a = _one_period(nominal, state, "paper")
    b = _one_period(nominal, state, "rigid_body")
    # theta'' = q_b' - p r at phi = theta = 0: after one period the pitch rates differ by about h p r = 0.25
    assert b[10] - a[10] == pytest.approx(-0.01 * 25.0, rel=0.1)


def test_free_rigid_body_conserves_angular_momentum_energy_and_unit_quaternion(nominal):
    state = np.zeros(12)
    state[6:9] = [0.2, -0.3, 0.5]
    state[9:12] = [2.0, 0.5, -1.0]
    plant = _true_plant(nominal, state0=state, dynamics="rigid_body", inertia_scale=[1.0, 1.3, 1.0])
    J = np.diag([plant.params["Ix"], plant.params["Iy"], plant.params["Iz"]])

    def invariants():
        q, omega = plant.body[6:10], plant.body[10:13]
        return quaternion_rotation_matrix(q) @ J @ omega, 0.5 * omega @ J @ omega

    L0, E0 = invariants()
    for k in range(300):
        plant.step(k * 0.01, 0.01, 1, np.zeros(4), np.zeros(4), None)
        assert abs(np.linalg.norm(plant.body[6:10]) - 1.0) < 1e-15
    L1, E1 = invariants()
    np.testing.assert_allclose(L1, L0, rtol=0, atol=1e-9 * np.linalg.norm(L0))
    assert E1 == pytest.approx(E0, rel=1e-9)
    assert np.linalg.norm(plant.body[10:13] - state12_to_13(state)[10:13]) > 0.1  # it did tumble
    # eq 5 with these Euler-angle rates as body rates does not conserve the momentum
    paper = _true_plant(nominal, state0=state, inertia_scale=[1.0, 1.3, 1.0])
    for k in range(300):
        paper.step(k * 0.01, 0.01, 1, np.zeros(4), np.zeros(4), None)
    omega = euler_rates_to_body(paper.state[6:9], paper.state[9:12])
    assert np.linalg.norm(euler_rotation_matrix(*paper.state[6:9]) @ J @ omega - L0) > 1e-3 * np.linalg.norm(L0)


def test_rigid_body_in_simulation1_keeps_a_unit_quaternion(tracking_tuned):
    sc = _with(tracking_tuned, truth={"dynamics": "rigid_body"})
    rigid = simulate_tracking(sc)
    paper = simulate_tracking(tracking_tuned)
    assert rigid["diverged_at"] is None
    diff = np.max(np.abs(rigid["state"] - paper["state"]))
    assert 1e-8 < diff < 0.05  # small angles and rates: close to eq 5, not equal


# ------------------------------------------------------------------------------------ sensors


def test_sensors_add_the_stream_normals_in_column_order():
    params = sensor_params({"position_std": 0.01, "velocity_std": 0.02, "attitude_std_deg": 0.5,
                            "rate_std_deg": 1.0})
    sensors = Sensors(params, Stream(31))
    state = np.arange(12, dtype=float)
    expected_std = np.array([0.01] * 3 + [0.02] * 3 + [math.radians(0.5)] * 3 + [math.radians(1.0)] * 3)
    reference = Stream(31)
    for _ in range(3):
        n = np.array([reference.normal() for _ in range(12)])
        np.testing.assert_array_equal(sensors.measure(state), state + expected_std * n)
    quiet = Sensors(sensor_params({}), Stream(31))
    assert not quiet.active
    np.testing.assert_array_equal(quiet.measure(state), state)
    assert quiet.stream.count == 0


def test_the_controller_flies_the_measurement(tracking_tuned):
    stds = {"position_std": 0.01, "velocity_std": 0.02, "attitude_std_deg": 0.5, "rate_std_deg": 1.0}
    sc = _with(tracking_tuned, sensors=stds, sim={"seed": 2})
    res = simulate_tracking(sc)
    noise = res["measured"] - res["state"]
    expected = np.array([0.01] * 3 + [0.02] * 3 + [math.radians(0.5)] * 3 + [math.radians(1.0)] * 3)
    np.testing.assert_allclose(noise.std(axis=0), expected, rtol=0.15)
    assert np.max(np.abs(noise.mean(axis=0)) / expected) < 0.25
    assert abs(np.corrcoef(noise[:, 0], noise[:, 1])[0, 1]) < 0.2
    # Replaying the controller on the recorded measurements gives the recorded rotor commands exactly.
    tp = tracking_params(sc)
    memory = controller_reset(tp["state0"])
    for k in range(len(res["t"])):
        memory, out = controller_step(memory, res["measured"][k], tp["setpoint"], tp)
        np.testing.assert_array_equal(out["rotor_speed"], res["rotor_speed"][k])
    # the sensor stream is the vehicle's: another seed, other noise
    other = simulate_tracking(_with(sc, sim={"seed": 3}))
    assert not np.allclose(other["measured"] - other["state"], noise)


# ------------------------------------------------------------------------------------ the truth in a run


def test_the_true_mass_is_flown_and_the_controller_compensates(tracking_tuned):
    sc = _with(tracking_tuned, sim={"duration": 8.0}, truth={"mass_scale": 1.3})
    heavy = simulate_tracking(sc)
    assert heavy["true_params"]["m"] == 1.3 * 1.0
    late = heavy["t"] > 6.0
    assert np.mean(heavy["control"][late, 0]) == pytest.approx(1.3 * 9.81, rel=0.03)  # hover thrust of 1.3 kg
    assert np.max(np.abs(heavy["state"][late, 0:3] - [3.0, 2.0, 2.0])) < 0.1


def test_ground_violation_and_collisions():
    t = np.arange(6) * 0.1
    z = np.array([0.0, -0.01, 0.06, 0.02, -0.001, -0.5])  # below 0 before taking off does not count
    state = np.zeros((6, 12))
    state[:, 2] = z
    assert ground_violation_at(t, state) == pytest.approx(0.4)
    assert ground_violation_at(t, np.zeros((6, 12))) is None
    sinking = np.zeros((6, 12))
    sinking[:, 2] = [0.0, -0.01, -0.04, -0.06, -0.2, -0.5]  # never lifts off: counted once 5 cm under ground
    assert ground_violation_at(t, sinking) == pytest.approx(0.3)
    two = np.zeros((6, 2, 12))
    two[:, 0, 2] = [0.0, 0.1, 0.2, 0.3, 0.2, 0.1]
    two[:, 1, 2] = [1.0, 0.5, 0.0, -0.1, 0.5, 0.5]  # vehicle 2 started above 0.05: it counts
    two[:, 1, 0] = [1.0, 0.5, 0.3, 0.4, 0.2, 2.0]
    assert ground_violation_at(t, two) == pytest.approx(0.3)
    sep = min_separation(two)
    np.testing.assert_allclose(sep, np.hypot(two[:, 1, 0], two[:, 1, 2] - two[:, 0, 2]))
    assert collision_count(sep) == int(np.sum(sep < 0.48)) == 2
    assert collision_count(sep, 0.0) == 0


def test_ground_violation_of_a_run_that_descends_through_the_ground(tracking_tuned):
    sc = _with(tracking_tuned, sim={"duration": 5.0}, initial={"position": [0.0, 0.0, 1.0]},
               reference={"position": [0.0, 0.0, -1.0], "psi_deg": 0.0})
    res = simulate_tracking(sc)
    below = np.flatnonzero(res["state"][:, 2] < 0.0)
    assert below.size and res["ground_violation_at"] == res["t"][below[0]]
    assert simulate_tracking(tracking_tuned)["ground_violation_at"] is None


def test_formation_reports_separation_and_collisions(formation_tuned):
    sc = copy.deepcopy(formation_tuned)
    sc["sim"]["duration"] = 0.5
    sc["vehicles"][1]["position"] = [0.3, 0.0, 0.0]
    res = simulate_formation(sc)
    pos = res["state"][:, :, 0:3]
    d = np.min([np.linalg.norm(pos[:, i] - pos[:, j], axis=1) for i, j in ((0, 1), (0, 2), (1, 2))], axis=0)
    np.testing.assert_allclose(res["separation"], d, rtol=1e-14)
    assert res["separation"][0] == pytest.approx(0.3)
    assert res["collisions"] == int(np.sum(d < 0.48)) > 0
    sc["sim"]["collision_distance"] = 0.1
    assert simulate_formation(sc)["collisions"] == int(np.sum(d < 0.1))


# ------------------------------------------------------------------------------------ receiver


def test_receiver_failsafe_holds_the_measured_position():
    initial = np.zeros(13)
    initial[0] = -math.inf
    link = Link(0, initial)
    rx = Receiver(link, 0.01, failsafe_timeout=0.05)
    packet = np.concatenate([[0.0], [1.0, 2.0, 3.0], [0.5, 0.0, 0.0], np.zeros(3), [0.1, 0.2, 0.0]])
    link.send(0, packet)
    measured = np.arange(12, dtype=float) + 0.5
    np.testing.assert_array_equal(rx.setpoint(0, 0.0, measured), packet[1:])
    ff = rx.setpoint(3, 0.03, measured)  # flown on at its velocity from its arrival
    np.testing.assert_allclose(ff[[0, 9]], [1.0 + 0.03 * 0.5, 0.1 + 0.03 * 0.2])
    assert not rx.failsafe
    ff = rx.setpoint(6, 0.06, measured)  # nothing new for more than 0.05 s: hold what is measured
    assert rx.failsafe
    np.testing.assert_array_equal(ff, np.concatenate([measured[0:3], np.zeros(6), [measured[8], 0.0, 0.0]]))
    np.testing.assert_array_equal(rx.setpoint(7, 0.07, measured + 1.0), ff)  # held, not re-measured
    link.send(8, packet + np.eye(13)[0] * 0.08)
    np.testing.assert_array_equal(rx.setpoint(8, 0.08, measured), packet[1:])  # rejoins
    assert not rx.failsafe
    rx.stop_following(measured)  # a failed leader holds and never goes into failsafe
    np.testing.assert_array_equal(rx.setpoint(30, 0.3, measured + 5.0), ff)
    assert not rx.failsafe


# ------------------------------------------------------------------------------------ the defaults


_DEFAULTS = {
    "truth": {"mass_scale": 1.0, "inertia_scale": [1.0, 1.0, 1.0], "thrust_coefficient_scale": 1.0,
              "drag_torque_coefficient_scale": 1.0, "arm_length_scale": 1.0, "spread": 0.0,
              "motor_time_constant": 0.0, "drag": [0.0, 0.0, 0.0], "dynamics": "paper"},
    "wind": {"model": "none", "mean": [0.0, 0.0, 0.0], "turbulence": 0.0, "altitude": 5.0},
    "sensors": {"position_std": 0.0, "velocity_std": 0.0, "attitude_std_deg": 0.0, "rate_std_deg": 0.0},
    "disturbance": {"independent": False},
}


def _without_truth_world(sc):
    """The scenario as it was before section 6: no [truth], [wind], [sensors], disturbance.independent,
    sim.seed or sim.collision_distance (the presets now spell out their defaults)."""
    out = copy.deepcopy(sc)
    for name in ("truth", "wind", "sensors"):
        out.pop(name, None)
    out.get("disturbance", {}).pop("independent", None)
    out.get("sim", {}).pop("seed", None)
    out.get("sim", {}).pop("collision_distance", None)
    return out


def _assert_same_run(a, b, keys):
    for key in keys:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


def test_defaults_reproduce_simulation1_bit_for_bit(tracking_tuned):
    bare = _without_truth_world(tracking_tuned)
    assert "truth" not in bare and "independent" not in bare["disturbance"]
    plain = simulate_tracking(bare)
    explicit = simulate_tracking(_with(bare, sim={"seed": 0}, **_DEFAULTS))
    keys = ("t", "state", "measured", "reference", "control", "rotor_speed")
    _assert_same_run(plain, explicit, keys)
    np.testing.assert_array_equal(plain["measured"], plain["state"])
    # ... and the loop of sections 2-4 written out: the controller on the state, eq 5 by rk4_step.
    tp = tracking_params(bare)
    state = tp["state0"].copy()
    memory = controller_reset(state)
    for k in range(len(plain["t"])):
        np.testing.assert_array_equal(plain["state"][k], state)
        memory, out = controller_step(memory, state, tp["setpoint"], tp)
        np.testing.assert_array_equal(plain["control"][k], out["wrench"])
        state = rk4_step(state, out["wrench"], k * tp["h"], tp["h"], tp["plant"], tp["substeps"])
    # Wind acts only through the drag: without drag any wind changes nothing, bit for bit.
    for wind in ({"model": "constant", "mean": [3.0, -1.0, 0.5]},
                 {"model": "dryden", "mean": [3.0, -1.0, 0.0], "turbulence": 2.0}):
        _assert_same_run(plain, simulate_tracking(_with(bare, wind=wind)), keys)
    # An effect that is on does change the run (the comparison above can fail).
    assert not np.array_equal(simulate_tracking(_with(bare, truth={"drag": [0.0, 0.0, 1e-3]}))["state"],
                              plain["state"])


def test_defaults_reproduce_simulation2_bit_for_bit(formation_tuned):
    bare = _without_truth_world(formation_tuned)
    plain = simulate_formation(bare)
    explicit = simulate_formation(_with(bare, sim={"seed": 0, "collision_distance": 0.48}, **_DEFAULTS))
    _assert_same_run(plain, explicit, ("t", "state", "measured", "reference", "control", "rotor_speed", "lam",
                                       "lam_ref", "leader", "u_formation", "ground_reference", "separation"))
    np.testing.assert_array_equal(plain["measured"], plain["state"])
    assert plain["collisions"] == 0 and plain["ground_violation_at"] is None
    # Per-vehicle truth: with a spread every vehicle is another one.
    spread = simulate_formation(_with(bare, truth={"spread": 0.1}, sim={"seed": 5}))
    masses = [p["m"] for p in spread["true_params"]]
    assert len(set(masses)) == 3 and all(0.9 <= m < 1.1 for m in masses)
    assert masses[1] == 1.0 * (1.0 + 0.1 * (2.0 * Stream(vehicle_stream_key(5, 1, TRUTH)).uniform() - 1.0))
