"""The errata of the paper, checked from Python: one test per C++ errata test, name for name.

Each test states the same claim as its C++ counterpart, through the public Python surface (``quadform``,
the ``quadform._core`` bindings) and, where the claim is about the algorithm, against the independent NumPy
reference (``quadform.reference``) too. Where it is cheap, the printed (wrong) form is shown to fail the
claim, so that each test can fail.

=====================================================================  ===================================
C++ test                                                               Python test
=====================================================================  ===================================
test_plant.cpp     Mixer.Erratum1ThrustIsKtTimesSumOfSquares           test_mixer_erratum1_thrust_is_kt_times_sum_of_squares
test_adrc.cpp      Eso2.Erratum2PrintedEq23IsUnstable                  test_eso2_erratum2_printed_eq23_is_unstable
test_adrc.cpp      Fal.ContinuousAtDeltaErratum5                       test_fal_continuous_at_delta_erratum5
test_control.cpp   ControllerFixture.Erratum3AltitudeEsoSeesNoPhantomDisturbance
                                                                       test_controller_erratum3_altitude_eso_sees_no_phantom_disturbance
test_control.cpp   InnerLoop.Erratum6BacksteppingGivesTheErrorDynamicsOfEq32
                                                                       test_inner_loop_erratum6_backstepping_gives_the_error_dynamics_of_eq32
test_control.cpp   DesiredAttitude.Erratum7ThrustRealisesTheCommandedAcceleration
                                                                       test_desired_attitude_erratum7_thrust_realises_the_commanded_acceleration
test_formation.cpp RelativeMotion.Eq7HoldsWithErratum4Fixed            test_relative_motion_eq7_holds_with_erratum4_fixed
test_formation.cpp PairController.TableTwoInternalLoopIsUnstable       test_pair_controller_table_two_internal_loop_is_unstable
                   (DESIGN item 8)
=====================================================================  ===================================

``InnerLoop`` and ``desired_attitude`` are not bound on their own: erratum 6 is checked on one step of the
bound ``TrackingController`` (its z reference reproduced with the bound ``TrackingDifferentiator``) and on
the reference's formula; erratum 7's algebra on the reference's ``tilt_limit_eq25`` and its range claim on
the bound controller.
"""

import math
from pathlib import Path

import numpy as np
import pytest
import quadform
from quadform import _core
from quadform import reference as ref
from quadform.reference import control_steps

PRESETS = Path(quadform.__file__).parent / "presets"
H = 0.01


def _ref_plant(**overrides):
    plant = dict(ref.load_scenario(str(PRESETS / "tracking_paper.toml"))["plant"])
    plant.update(overrides)
    return ref.plant_params(plant)


# --------------------------------------------------------------------------------------------------------------
# Erratum 1 (test_plant.cpp, Mixer.Erratum1ThrustIsKtTimesSumOfSquares)
# --------------------------------------------------------------------------------------------------------------


def test_mixer_erratum1_thrust_is_kt_times_sum_of_squares():
    p = _core.QuadrotorParams()
    w = np.full(4, p.hover_rotor_speed())
    u = _core.Mixer(p).wrench(w)
    assert u[0] == pytest.approx(p.mass * p.gravity, abs=1e-9)
    assert np.linalg.norm(u[1:]) == pytest.approx(0.0, abs=1e-12)
    # The printed row (l k_T) would carry only l = 0.24 of the weight.
    assert p.arm_length * u[0] == pytest.approx(0.24 * 9.81, abs=1e-9)
    assert p.arm_length * p.thrust_coefficient * np.sum(w**2) < 0.25 * p.mass * p.gravity

    # The reference: same thrust row, same matrix.
    rp = _ref_plant()
    w_ref = np.full(4, ref.hover_rotor_speed(rp))
    u_ref = ref.mix(w_ref, rp)
    assert u_ref[0] == pytest.approx(rp["m"] * rp["g"], abs=1e-9)
    assert u_ref[0] == pytest.approx(rp["kT"] * np.sum(w_ref**2), rel=1e-15)
    assert np.linalg.norm(u_ref[1:]) == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(_core.Mixer(p).matrix[0], rp["mixing"][0], rtol=1e-15)


# --------------------------------------------------------------------------------------------------------------
# Erratum 2 (test_adrc.cpp, Eso2.Erratum2PrintedEq23IsUnstable)
# --------------------------------------------------------------------------------------------------------------


def _printed_eq23_step(z1, z2, y, b, beta1, beta2, alpha, delta, h):
    """Eq 23 exactly as printed: z1 <- z1 - beta01 e + h (b + z2), the gain not multiplied by h."""
    e = z1 - y
    return z1 - beta1 * e + h * (b + z2), z2 - h * beta2 * ref.fal(e, alpha, delta)


def test_eso2_erratum2_printed_eq23_is_unstable():
    p = _core.Eso2Params()
    l2 = p.beta2 * p.delta ** (p.alpha - 1.0)
    printed = np.array([[1.0 - p.beta1, p.h], [-p.h * l2, 1.0]])
    assert np.max(np.abs(np.linalg.eigvals(printed))) > 90.0
    assert p.spectral_radius() < 1.0  # the corrected form
    assert ref.eso_spectral_radius_2(p.beta1, p.beta2, p.alpha, p.delta, p.h) == pytest.approx(
        p.spectral_radius(), rel=1e-12
    )

    # Simulated: a constant disturbance d on y' = b + d, observed from a small initial error.
    d, n = 0.5, 300
    args = (p.beta1, p.beta2, p.alpha, p.delta, p.h)
    eso = _core.Eso2(p)
    eso.reset(0.01)
    z_ref = (0.01, 0.0)
    z_printed = (0.01, 0.0)
    y = 0.0
    for _ in range(n):
        eso.step(y, 0.0)
        z_ref = ref.eso2_step(*z_ref, y, 0.0, *args)
        z_printed = _printed_eq23_step(*z_printed, y, 0.0, *args)
        y += p.h * d
        if not np.isfinite(z_printed[0]) or abs(z_printed[0]) > 1e6:
            break
    else:
        pytest.fail("eq 23 as printed did not diverge")
    # The printed form grows by ~|1 - beta1| per step; the corrected one (bound and reference) stays bounded.
    assert abs(z_printed[0]) > 1e6
    assert abs(eso.z1 - y) < 0.1 and abs(float(z_ref[0]) - y) < 0.1

    # Run long enough, the corrected observer estimates d.
    for _ in range(2000):
        eso.step(y, 0.0)
        z_ref = ref.eso2_step(*z_ref, y, 0.0, *args)
        y += p.h * d
    assert eso.z2 == pytest.approx(d, abs=1e-2)
    assert float(z_ref[1]) == pytest.approx(eso.z2, abs=1e-9)


# --------------------------------------------------------------------------------------------------------------
# Erratum 5 (test_adrc.cpp, Fal.ContinuousAtDeltaErratum5)
# --------------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("fal", [quadform.fal, ref.fal], ids=["bound", "reference"])
def test_fal_continuous_at_delta_erratum5(fal):
    for delta in (0.005, 0.2, 0.5):
        for alpha in (0.25, 0.65, 0.75):
            inside = float(fal(delta, alpha, delta))
            outside = float(fal(np.nextafter(delta, 1e9), alpha, delta))
            assert inside == pytest.approx(delta**alpha, abs=1e-12)
            assert outside == pytest.approx(inside, abs=1e-12)
    assert float(fal(4.0, 0.5, 0.5)) == pytest.approx(2.0, abs=1e-15)  # |e|^alpha outside
    assert float(fal(0.25, 0.5, 0.5)) == pytest.approx(0.25 / math.sqrt(0.5), abs=1e-15)  # e / delta^(1-alpha)
    # A garbled form that misses the delta^(1 - alpha) factor inside (e alone) jumps at |e| = delta.
    assert abs(0.2 - 0.2**0.65) > 1e-2


# --------------------------------------------------------------------------------------------------------------
# Erratum 3 (test_control.cpp, ControllerFixture.Erratum3AltitudeEsoSeesNoPhantomDisturbance)
# --------------------------------------------------------------------------------------------------------------


def test_controller_erratum3_altitude_eso_sees_no_phantom_disturbance():
    # Bound: a 1.5 kg vehicle in hover at z = 1, flown for 5 s by the controller on the same plant.
    plant = _core.QuadrotorParams()
    plant.mass = 1.5
    ctrl = _core.TrackingController(plant, _core.TrackingControllerParams(), H)
    quad = _core.Quadrotor(plant)
    s = np.zeros(12)
    s[2] = 1.0
    sp = _core.TrackingSetpoint([0.0, 0.0, 1.0], 0.0)
    ctrl.reset(s)
    for k in range(500):
        out = ctrl.step(s, sp)
        assert out.valid
        s = quad.integrate(s, out.rotor_speed, H * k, H)
    assert ctrl.inner_disturbance[0] == pytest.approx(0.0, abs=1e-6)
    assert s[2] == pytest.approx(1.0, abs=1e-6)

    # Reference: the same run, its z-ESO's z3.
    sc = ref.load_scenario(str(PRESETS / "tracking_paper.toml"))
    sc["plant"]["mass"] = 1.5
    sc["disturbance"] = {"gust_x": 0.0, "gust_y": 0.0, "gust_z": 0.0}
    sc["initial"] = {"position": [0.0, 0.0, 1.0]}
    sc["reference"] = {"position": [0.0, 0.0, 1.0], "psi_deg": 0.0}
    params = ref.tracking_params(sc)
    state = params["state0"].copy()
    memory = ref.controller_reset(state, params)
    for k in range(500):
        memory, out = ref.controller_step(memory, state, params["setpoint"], params)
        state = ref.rk4_step(state, out["wrench"], H * k, H, params["plant"])
    assert float(memory["inner_z3"][0]) == pytest.approx(0.0, abs=1e-6)
    assert state[2] == pytest.approx(1.0, abs=1e-6)

    # The printed gain m / (cos theta cos phi) makes the same ESO see m F / (c c) - F / m = 12.3 m/s^2.
    m, g = 1.5, 9.81
    force = m * g
    assert m * force - force / m == pytest.approx(12.26, abs=0.01)
    inner = params["inner"]
    z = (1.0, 0.0, 0.0)
    for _ in range(2000):
        z = ref.eso3_step(*z, 1.0, -g + m * force, inner["beta_1"], inner["beta_2"], inner["beta_3"],
                          inner["alpha_1"], inner["alpha_2"], inner["delta"], H)
    assert float(z[2]) == pytest.approx(-(m * force - force / m), abs=1e-3)


# --------------------------------------------------------------------------------------------------------------
# Erratum 6 (test_control.cpp, InnerLoop.Erratum6BacksteppingGivesTheErrorDynamicsOfEq32)
# --------------------------------------------------------------------------------------------------------------


def test_inner_loop_erratum6_backstepping_gives_the_error_dynamics_of_eq32():
    s = np.zeros(12)
    s[2], s[5], s[6], s[7] = 0.4, -0.3, 0.2, -0.1  # z, w, phi, theta: a tilted, sinking vehicle

    # Reference: eq 29-31 as in adrc_step, step 3, on z_d = 1, z_d' = 0.5, z_d'' = 0.2; the plant's own w'.
    rp = _ref_plant()
    params = ref.tracking_params(ref.load_scenario(str(PRESETS / "tracking_paper.toml")))
    k1, k2 = params["inner"]["k_z1"], params["inner"]["k_z2"]
    z_d, z_d1, z_d2 = 1.0, 0.5, 0.2

    def w_dot(a_z):
        mixed = control_steps.thrust_and_mixing(a_z, 0.0, 0.0, 0.0, s[6], s[7], params)
        return ref.plant_derivative(s, mixed["wrench_commanded"], 0.0, rp)[5]

    e1 = s[2] - z_d
    w_d = -k1 * e1 + z_d1
    e2 = s[5] - w_d
    w_d_dot = -k1 * (s[5] - z_d1) + z_d2  # d/dt w_d = -k1 (w - z_d') + z_d''
    a_z = params["plant"]["g"] + z_d2 - e1 - k1 * (s[5] - z_d1) - k2 * (s[5] - w_d)
    assert w_dot(a_z) - w_d_dot == pytest.approx(-e1 - k2 * e2, abs=1e-12)
    # Reading eq 31's (w - w_d) as a second (w - z_d') does not give eq 32.
    a_z_misread = params["plant"]["g"] + z_d2 - e1 - k1 * (s[5] - z_d1) - k2 * (s[5] - z_d1)
    assert abs(w_dot(a_z_misread) - w_d_dot - (-e1 - k2 * e2)) > 1.0

    # Bound: one step of the controller without ESO; its z reference is the TD's first step from z to z_sp.
    plant = _core.QuadrotorParams()
    cp = _core.TrackingControllerParams()
    cp.eso = False
    ctrl = _core.TrackingController(plant, cp, H)
    ctrl.reset(s)
    out = ctrl.step(s, _core.TrackingSetpoint([0.0, 0.0, 1.0], 0.0))
    assert out.valid and not out.saturated
    td = _core.TrackingDifferentiator(_core.TdParams(cp.td.r_z, cp.td.h0, H))
    td.reset(s[2])
    td.step(1.0)
    z_d, z_d1, z_d2 = td.x1, td.x2, td.acceleration
    k1, k2 = cp.inner.k_z1, cp.inner.k_z2
    ds = _core.Quadrotor(plant).derivative(s, out.wrench)
    e1 = s[2] - z_d
    e2 = s[5] - (-k1 * e1 + z_d1)
    w_d_dot = -k1 * (s[5] - z_d1) + z_d2
    assert ds[5] - w_d_dot == pytest.approx(-e1 - k2 * e2, abs=1e-9)


# --------------------------------------------------------------------------------------------------------------
# Erratum 7 (test_control.cpp, DesiredAttitude.Erratum7ThrustRealisesTheCommandedAcceleration)
# --------------------------------------------------------------------------------------------------------------


def test_desired_attitude_erratum7_thrust_realises_the_commanded_acceleration():
    m, g = 1.0, 9.81
    params = {"plant": {"m": m, "g": g}, "tilt_max": math.radians(30.0)}
    u1, u2, a_z = 0.8, -1.1, 10.3
    U1, U2, phi, theta, limited = control_steps.tilt_limit_eq25(u1, u2, a_z, params)
    assert not limited and (U1, U2) == (u1, u2)
    thrust = m * math.sqrt(U1**2 + U2**2 + a_z**2)  # F_att
    assert thrust * math.sin(phi) / m == pytest.approx(u1, abs=1e-12)  # eq 21, U1
    assert thrust * math.sin(theta) * math.cos(phi) / m == pytest.approx(u2, abs=1e-12)  # eq 21, U2
    assert thrust * math.cos(theta) * math.cos(phi) / m == pytest.approx(a_z, abs=1e-12)  # vertical
    # With the vertical thrust m a_z alone in eq 25 the command is not realised.
    phi_v = math.asin(m * u1 / (m * a_z))
    theta_v = math.asin(m * u2 / math.sqrt((m * a_z) ** 2 - (m * u1) ** 2))
    assert abs(thrust * math.sin(phi_v) - u1) > 1e-3 or abs(thrust * math.sin(theta_v) * math.cos(phi_v) - u2) > 1e-3

    # An absurd command: the arcsin arguments stay in range and the tilt limit bounds it.
    wild = {"plant": {"m": m, "g": g}, "tilt_max": 0.5}
    _, _, phi, theta, limited = control_steps.tilt_limit_eq25(1e6, -1e6, -50.0, wild)
    assert limited and math.isfinite(phi) and math.isfinite(theta)
    assert math.acos(math.cos(phi) * math.cos(theta)) == pytest.approx(0.5, abs=1e-9)
    assert abs(m * 1e6 / (m * 0.1 * g)) > 1.0  # with F = m a_att the arcsin argument would be far outside [-1, 1]

    # Bound: a near-step of 20 m in x; the commanded tilt stays finite and within tilt_max.
    plant = _core.QuadrotorParams()
    cp = _core.TrackingControllerParams()
    cp.tilt_max_deg = 20.0
    cp.td.r_xy = 50.0
    ctrl = _core.TrackingController(plant, cp, H)
    quad = _core.Quadrotor(plant)
    s = np.zeros(12)
    ctrl.reset(s)
    sp = _core.TrackingSetpoint([20.0, 0.0, 0.0], 0.0)
    tilt = 0.0
    for k in range(300):
        out = ctrl.step(s, sp)
        assert np.all(np.isfinite(out.attitude_ref))
        tilt = max(tilt, math.acos(math.cos(out.attitude_ref[0]) * math.cos(out.attitude_ref[1])))
        s = quad.integrate(s, out.rotor_speed, H * k, H)
    assert math.radians(19.0) < tilt <= math.radians(20.0) + 1e-9


# --------------------------------------------------------------------------------------------------------------
# Erratum 4 (test_formation.cpp, RelativeMotion.Eq7HoldsWithErratum4Fixed)
# --------------------------------------------------------------------------------------------------------------


def test_relative_motion_eq7_holds_with_erratum4_fixed():
    rng = np.random.default_rng(3)
    checked_printed = 0
    for _ in range(100):
        leader, follower = rng.uniform(-2.0, 2.0, size=(2, 12))
        lam = _core.relative_state(leader, follower)
        rate = _core.relative_rate(leader, follower)
        rhs = _core.formation_f(lam, leader) + _core.follower_input(leader, follower)
        assert np.linalg.norm(rate - rhs) < 1e-12
        # The reference: the same eq 7 = eq 3, and the same numbers as the bindings.
        ref_rhs = ref.formation_f(lam, leader) + ref.follower_input(leader, follower)
        assert np.linalg.norm(ref.relative_rate(leader, follower) - ref_rhs) < 1e-12
        np.testing.assert_allclose(ref.relative_state(leader, follower), lam, rtol=0, atol=1e-12)
        # The printed second row (cos psi_L u_L instead of sin psi_L u_L) does not give eq 3.
        psi, u = leader[8], leader[3]
        if abs(u * (math.cos(psi) - math.sin(psi))) > 1e-3:
            printed = ref.formation_f_as_printed(lam, leader) + ref.follower_input(leader, follower)
            assert np.linalg.norm(rate - printed) > 1e-4
            checked_printed += 1
    assert checked_printed > 50


# --------------------------------------------------------------------------------------------------------------
# DESIGN item 8 (test_formation.cpp, PairController.TableTwoInternalLoopIsUnstable)
# --------------------------------------------------------------------------------------------------------------


def _pair_run(params, n=3000):
    """lambda' = U + d (no delay) closed with the bound pair controller; |lambda - ref| every 1000 samples."""
    pc = _core.PairController(params, H, 0.0)
    lam = np.array([1.0, -2.0, 0.5, 0.1])
    target = np.array([-1.0, 1.0, 0.0, 0.0])
    d = np.array([0.3, -0.2, 0.1, 0.05])
    pc.reset(lam)
    errors = []
    for k in range(1, n + 1):
        u, _, _ = pc.step(lam, target)
        lam = lam + H * (np.asarray(u) + d)
        if k % 1000 == 0:
            errors.append(float(np.linalg.norm(lam - target)))
    return errors


def test_pair_controller_table_two_internal_loop_is_unstable():
    paper = _core.FormationParams()
    assert paper.validate(H) is None  # the observer alone is accepted (radius 0.9987)
    beta_1, beta_2 = np.asarray(paper.beta_1), np.asarray(paper.beta_2)
    assert beta_1[0] == 200.0
    radius = ref.eso_spectral_radius_2(beta_1[0], beta_2[0], paper.alpha_ob, paper.delta_ob, H)
    assert 0.99 < radius < 1.0
    multiplier = paper.internal_loop_multiplier(0, H)
    assert multiplier < -1.0
    # The multiplier of the ESO closed with law (9), from the Table 2 preset with NumPy.
    fp = ref.pair_params(ref.load_scenario(str(PRESETS / "formation_paper.toml"))["formation"], H)
    ref_multiplier = 1.0 - H * fp["beta_1"] - H * fp["k"] * fp["delta"] ** (fp["alpha"] - 1.0)
    assert ref_multiplier[0] == pytest.approx(multiplier, rel=1e-12)
    assert np.all(ref_multiplier < -1.0)

    tuned = _core.FormationParams()
    tuned.beta_1 = [30.0] * 4
    assert abs(tuned.internal_loop_multiplier(0, H)) < 1.0

    # Flown: with Table 2's gains the undelayed pair loop does not converge: the error grows (fal bounds the
    # oscillation's rate, so slower than the linear multiplier says: ~11, 65, 164 m after 10, 20, 30 s);
    # beta_1 = 30 (and k = 0.7, as the C++ convergence test) converges.
    errors = _pair_run(paper)
    assert errors[0] < errors[1] < errors[2] and errors[2] > 100.0
    tuned.k = [0.7] * 4
    assert tuned.validate(H) is None
    assert _pair_run(tuned)[-1] < 1e-3
