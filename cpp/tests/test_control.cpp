// The tracking controller: DI outer loop (eq 21-24), eq 25, back-stepping inner loop (eq 26-31) and errata 3, 6, 7.
#include <cmath>

#include <gtest/gtest.h>

#include "quadform/control/desired_attitude.hpp"
#include "quadform/control/tracking_controller.hpp"
#include "quadform/plant/quadrotor.hpp"

namespace qf = quadform;
using State = qf::State12<double>;

// A named namespace: a gtest fixture's test classes derive from it, which GCC refuses for an anonymous-namespace
// base once the file is compiled as part of a unity build (-Wsubobject-linkage).
namespace control_tests {
const auto kCalm = [](double) { return qf::Vector3<double>::Zero().eval(); };

struct ControllerFixture : ::testing::Test {
  qf::QuadrotorParamsd plant{};
  qf::TrackingControllerParamsd params{};
  qf::TrackingControllerd ctrl{};
  State s{State::Zero()};
  qf::TrackingSetpoint<double> sp{};

  // GIVEN a configured controller, WHEN it flies `seconds` from the current state, THEN s is the end state.
  void run_controller(double seconds, const qf::QuadrotorParamsd& true_plant) {
    const qf::Quadrotord quad(true_plant);
    const int n = static_cast<int>(std::lround(seconds / 0.01));
    for (int k = 0; k < n; ++k) {
      const auto out = ctrl.step(s, sp);
      ASSERT_TRUE(out.valid);
      quad.integrate(s, out.rotor_speed, 0.01 * k, 0.01, 1, kCalm);
    }
  }
};
}  // namespace control_tests
using control_tests::ControllerFixture;
using control_tests::kCalm;

TEST_F(ControllerFixture, HoldsHover) {
  s(qf::kZ) = 2.0;
  sp.position << 0.0, 0.0, 2.0;
  ASSERT_FALSE(ctrl.configure(plant, params, 0.01));
  ctrl.reset(s);
  run_controller(10.0, plant);
  EXPECT_LT((s.head<3>() - sp.position).norm(), 1e-6);
  EXPECT_LT(s.segment<3>(qf::kPhi).norm(), 1e-6);
  const auto out = ctrl.step(s, sp);
  EXPECT_NEAR(out.wrench(0), plant.mass * plant.gravity, 1e-4);
  EXPECT_NEAR(out.rotor_speed.mean(), plant.hover_rotor_speed(), 1e-3);
}

// Erratum 3: the z-channel input gain of eq 26/27 is cos(theta) cos(phi) / m, not m / (cos theta cos phi).
// With a 1.5 kg vehicle in hover the ESO must see no disturbance; the printed gain would make it see
// m F / (c c) - F / m = 1.5 * 14.7 - 9.8 = 12.3 m/s^2 of phantom disturbance.
TEST_F(ControllerFixture, Erratum3AltitudeEsoSeesNoPhantomDisturbance) {
  plant.mass = 1.5;
  s(qf::kZ) = 1.0;
  sp.position << 0.0, 0.0, 1.0;
  ASSERT_FALSE(ctrl.configure(plant, params, 0.01));
  ctrl.reset(s);
  run_controller(5.0, plant);
  EXPECT_NEAR(ctrl.inner().eso(qf::InnerLoop<double>::kChZ).z3(), 0.0, 1e-6);
  EXPECT_NEAR(s(qf::kZ), 1.0, 1e-6);
}

// The ESOs estimate an unmodelled mass error and remove the steady-state altitude error it causes.
TEST_F(ControllerFixture, EsoRejectsAModelError) {
  s(qf::kZ) = 1.0;
  sp.position << 0.0, 0.0, 1.0;
  qf::QuadrotorParamsd heavier = plant;
  heavier.mass = 1.2;  // the controller believes 1.0 kg
  ASSERT_FALSE(ctrl.configure(plant, params, 0.01));
  ctrl.reset(s);
  run_controller(20.0, heavier);
  const double with_eso = std::abs(s(qf::kZ) - 1.0);
  EXPECT_LT(with_eso, 1e-3);
  // Hover thrust 1.2 g N; the model says w' = F / 1.0 - g, the truth 0: the ESO sees -0.2 g.
  EXPECT_NEAR(ctrl.inner().eso(qf::InnerLoop<double>::kChZ).z3(), -0.2 * 9.81, 1e-3);

  params.eso = false;
  s = State::Zero();
  s(qf::kZ) = 1.0;
  ASSERT_FALSE(ctrl.configure(plant, params, 0.01));
  ctrl.reset(s);
  run_controller(20.0, heavier);
  EXPECT_GT(std::abs(s(qf::kZ) - 1.0), 10.0 * with_eso);
}

// Erratum 6: with w_d = -k1 e1 + z_d' (eq 29) the closed loop of eq 31 obeys e2' = -e1 - k2 e2 exactly
// (eq 32), where e2 = w - w_d. Checked against the plant's own w' on a tilted vehicle with no disturbance.
TEST(InnerLoop, Erratum6BacksteppingGivesTheErrorDynamicsOfEq32) {
  const qf::QuadrotorParamsd plant;
  qf::InnerLoopParams<double> p;
  qf::InnerLoop<double> inner;
  inner.configure(p, plant, 0.01);
  State s = State::Zero();
  s(qf::kZ) = 0.4;
  s(qf::kW) = -0.3;
  s(qf::kPhi) = 0.2;
  s(qf::kTheta) = -0.1;
  const qf::ChannelReference<double> z_ref{1.0, 0.5, 0.2};  // z_d, z_d', z_d''
  const double a_z = inner.vertical_acceleration(s, z_ref, /*use_eso=*/false);
  const double thrust = plant.mass * a_z / (std::cos(0.1) * std::cos(0.2));
  const qf::Quadrotord quad(plant);
  const State ds = quad.derivative(s, qf::Wrench<double>(thrust, 0, 0, 0), qf::Vector3<double>::Zero());
  const double e1 = s(qf::kZ) - z_ref.value;
  const double w_d = -p.k_z1 * e1 + z_ref.rate;
  const double e2 = s(qf::kW) - w_d;
  // d/dt w_d = -k1 (w - z_d') + z_d''
  const double w_d_dot = -p.k_z1 * (s(qf::kW) - z_ref.rate) + z_ref.acceleration;
  EXPECT_NEAR(ds(qf::kW) - w_d_dot, -e1 - p.k_z2 * e2, 1e-12);
}

// Erratum 7: eq 25 with F = m |(U1, U2, a_z)| reproduces the commanded acceleration through eq 5 and keeps the
// arcsin arguments in range even for an absurd command (which the tilt limit then bounds).
TEST(DesiredAttitude, Erratum7ThrustRealisesTheCommandedAcceleration) {
  const Eigen::Vector2d u(0.8, -1.1);
  const auto att = qf::desired_attitude(u, 10.3, 1.0, 9.81, std::tan(qf::deg_to_rad(30.0)));
  ASSERT_FALSE(att.tilt_limited);
  EXPECT_NEAR(att.thrust * std::sin(att.phi), u(0), 1e-12);                           // eq 21, U1
  EXPECT_NEAR(att.thrust * std::sin(att.theta) * std::cos(att.phi), u(1), 1e-12);     // eq 21, U2
  EXPECT_NEAR(att.thrust * std::cos(att.theta) * std::cos(att.phi), 10.3, 1e-12);     // vertical
  const auto wild = qf::desired_attitude(Eigen::Vector2d(1e6, -1e6), -50.0, 1.0, 9.81, std::tan(0.5));
  EXPECT_TRUE(wild.tilt_limited);
  EXPECT_TRUE(std::isfinite(wild.phi) && std::isfinite(wild.theta));
  EXPECT_NEAR(std::acos(std::cos(wild.phi) * std::cos(wild.theta)), 0.5, 1e-9);
}

TEST_F(ControllerFixture, TiltLimitHoldsOnALargeStep) {
  params.tilt_max_deg = 20.0;
  params.td.r_xy = 50.0;  // a near-step reference in x
  sp.position << 20.0, 0.0, 0.0;
  ASSERT_FALSE(ctrl.configure(plant, params, 0.01));
  ctrl.reset(s);
  double max_cmd = 0.0;
  const qf::Quadrotord quad(plant);
  for (int k = 0; k < 300; ++k) {
    const auto out = ctrl.step(s, sp);
    max_cmd = std::max(max_cmd, std::acos(std::cos(out.attitude_ref(0)) * std::cos(out.attitude_ref(1))));
    quad.integrate(s, out.rotor_speed, 0.01 * k, 0.01, 1, kCalm);
  }
  EXPECT_LE(max_cmd, qf::deg_to_rad(20.0) + 1e-9);
  EXPECT_GT(max_cmd, qf::deg_to_rad(19.0));
}

TEST_F(ControllerFixture, NonFiniteInputGivesTheSafeCommand) {
  ctrl.reset(s);
  State bad = s;
  bad(qf::kQ) = NAN;
  const auto out = ctrl.step(bad, sp);
  EXPECT_FALSE(out.valid);
  EXPECT_TRUE(out.rotor_speed.allFinite());
  EXPECT_NEAR(out.rotor_speed(0), plant.hover_rotor_speed(), 1e-9);
  sp.yaw = INFINITY;
  EXPECT_FALSE(ctrl.step(s, sp).valid);
}

TEST(TrackingController, RefusesBadConfigurationByName) {
  qf::TrackingControllerd ctrl;
  qf::QuadrotorParamsd plant;
  qf::TrackingControllerParamsd p;
  p.outer.beta_02 = -3.0;
  auto err = ctrl.configure(plant, p, 0.01);
  ASSERT_TRUE(err);
  EXPECT_EQ(err->field, "control.outer.beta_02");
  p = qf::TrackingControllerParamsd{};
  p.inner.beta_1 = 400.0;  // h beta1 = 4: outside the forward-Euler disc
  err = ctrl.configure(plant, p, 0.01);
  ASSERT_TRUE(err);
  EXPECT_EQ(err->field, "control.inner.beta_1");
  EXPECT_NE(err->message.find("unstable at h = 0.01"), std::string::npos) << err->message;
  err = ctrl.configure(plant, qf::TrackingControllerParamsd{}, 0.1);  // h0 = 0.05 < h
  ASSERT_TRUE(err);
  EXPECT_EQ(err->field, "control.td.h0");
  plant.inertia_x = -1.0;
  err = ctrl.configure(plant, qf::TrackingControllerParamsd{}, 0.01);
  ASSERT_TRUE(err);
  EXPECT_EQ(err->field, "plant.inertia_x");
}

// ---------------------------------------------------------------------------------------------------------------
// The baselines of docs/algorithm.md section 7: linear ADRC (control.kind = "ladrc") and the PX4-style cascade
// ("pid"), through the same controller, references, eq 25, thrust and mixing.

namespace {
qf::TrackingControllerParamsd with_kind(const std::string& kind) {
  qf::TrackingControllerParamsd p;
  p.kind = kind;
  p.td.r_xi = 10.0;  // the tuned attitude TDs (the paper's r_xi = 1 lags every loop into oscillation)
  p.td.r_omega = 20.0;
  return p;
}
}  // namespace

TEST(Baselines, RefuseAnUnknownKindAndAnUnstableObserverByName) {
  qf::TrackingControllerd ctrl;
  qf::QuadrotorParamsd plant;
  auto p = with_kind("lqr");
  auto err = ctrl.configure(plant, p, 0.01);
  ASSERT_TRUE(err);
  EXPECT_EQ(err->field, "control.kind");
  EXPECT_NE(err->message.find("\"adrc\", \"ladrc\", \"pid\""), std::string::npos) << err->message;
  p = with_kind("ladrc");
  p.ladrc.omega_o_att = 210.0;  // h w_o = 2.1: the Euler observer's poles 1 - h w_o leave the unit disc
  err = ctrl.configure(plant, p, 0.01);
  ASSERT_TRUE(err);
  EXPECT_EQ(err->field, "control.ladrc.omega_o_att");
  EXPECT_NE(err->message.find("(0, 200)"), std::string::npos) << err->message;
  p.ladrc.omega_o_att = 190.0;
  EXPECT_FALSE(ctrl.configure(plant, p, 0.01));
  p = with_kind("pid");
  p.pid.ki_vel_xy = -0.1;
  err = ctrl.configure(plant, p, 0.01);
  ASSERT_TRUE(err);
  EXPECT_EQ(err->field, "control.pid.ki_vel_xy");
  p.pid.ki_vel_xy = 0.0;  // an I gain may be zero, a P gain may not
  p.pid.kp_att = 0.0;
  err = ctrl.configure(plant, p, 0.01);
  ASSERT_TRUE(err);
  EXPECT_EQ(err->field, "control.pid.kp_att");
}

// Each kind flies from the ground to the setpoint of Simulation 1 and holds it; the heavier true vehicle (1.2 kg
// for a 1 kg model) is what the linear ESO and the PID's integrator must find.
TEST_F(ControllerFixture, EveryKindReachesAndHoldsTheSetpointOfAHeavierVehicle) {
  qf::QuadrotorParamsd heavier = plant;
  heavier.mass = 1.2;
  for (const char* kind : {"adrc", "ladrc", "pid"}) {
    SCOPED_TRACE(kind);
    params = with_kind(kind);
    params.td.r_xy = 0.5;
    s = State::Zero();
    sp.position << 3.0, 2.0, 2.0;
    sp.yaw = qf::deg_to_rad(10.0);
    ASSERT_FALSE(ctrl.configure(plant, params, 0.01));
    ctrl.reset(s);
    run_controller(40.0, heavier);
    EXPECT_LT((s.head<3>() - sp.position).norm(), 2e-3);
    EXPECT_NEAR(s(qf::kPsi), sp.yaw, 1e-3);
  }
  // The linear ESO's z3 is the unmodelled -0.2 g of the altitude channel (w' = F / 1.0 - g vs the truth 0).
  EXPECT_EQ(ctrl.kind(), qf::ControlKind::kPid);
  params = with_kind("ladrc");
  s = State::Zero();
  s(qf::kZ) = 1.0;
  sp.position << 0.0, 0.0, 1.0;
  sp.yaw = 0.0;
  ASSERT_FALSE(ctrl.configure(plant, params, 0.01));
  ctrl.reset(s);
  run_controller(20.0, heavier);
  EXPECT_NEAR(ctrl.inner_disturbance()(0), -0.2 * 9.81, 1e-3);
  EXPECT_NEAR(ctrl.ladrc().eso(qf::LinearAdrc<double>::kChZ).z3(), -0.2 * 9.81, 1e-3);
}

// Without its ESOs the linear ADRC is a PD law on the measurement: the heavier vehicle sags below the setpoint
// by its unmodelled 0.2 g over kp = omega_c_z^2 (the ESO removes it, above).
TEST_F(ControllerFixture, LinearAdrcWithoutEsoIsAPdLawOnTheMeasurement) {
  qf::QuadrotorParamsd heavier = plant;
  heavier.mass = 1.2;
  params = with_kind("ladrc");
  params.eso = false;
  s(qf::kZ) = 1.0;
  sp.position << 0.0, 0.0, 1.0;
  ASSERT_FALSE(ctrl.configure(plant, params, 0.01));
  ctrl.reset(s);
  run_controller(20.0, heavier);
  // Steady state: F = 1.0 kg (g + kp e) must hold up 1.2 kg, so e = 0.2 g / kp.
  const double kp = params.ladrc.omega_c_z * params.ladrc.omega_c_z;
  EXPECT_NEAR(1.0 - s(qf::kZ), 0.2 * 9.81 / kp, 1e-4);
}

// Conditional integration: while the tilt limit holds the command (a 100 m step), the velocity integrators do
// not move; once it no longer does, they do.
TEST_F(ControllerFixture, PidVelocityIntegratorIsHeldWhileTheTiltLimitActs) {
  params = with_kind("pid");
  params.tilt_max_deg = 20.0;
  params.td.r_xy = 100.0;  // a near-step reference
  sp.position << 100.0, 0.0, 0.0;
  ASSERT_FALSE(ctrl.configure(plant, params, 0.01));
  ctrl.reset(s);
  const qf::Quadrotord quad(plant);
  int limited = 0;
  for (int k = 0; k < 100; ++k) {
    const auto out = ctrl.step(s, sp);
    ASSERT_TRUE(out.valid);
    limited += out.saturated ? 1 : 0;
    EXPECT_EQ(ctrl.pid().velocity_integrator()(0), 0.0) << "step " << k;
    quad.integrate(s, out.rotor_speed, 0.01 * k, 0.01, 1, kCalm);
  }
  EXPECT_EQ(limited, 100);
  s.tail<9>().setZero();  // at rest where it got to, a small step: no limit, so it integrates
  sp.position = s.head<3>() + qf::Vector3<double>(0.05, 0.0, 0.0);
  params.td.r_xy = 0.5;
  ASSERT_FALSE(ctrl.configure(plant, params, 0.01));
  ctrl.reset(s);
  for (int k = 0; k < 50; ++k) quad.integrate(s, ctrl.step(s, sp).rotor_speed, 0.01 * k, 0.01, 1, kCalm);
  EXPECT_GT(std::abs(ctrl.pid().velocity_integrator()(0)), 1e-4);
}

// The safe command for a non-finite input, for every kind; the state is left as it was.
TEST_F(ControllerFixture, EveryKindGivesTheSafeCommandForANonFiniteInput) {
  for (const char* kind : {"ladrc", "pid"}) {
    SCOPED_TRACE(kind);
    params = with_kind(kind);
    s = State::Zero();
    s(qf::kZ) = 1.0;
    sp.position << 0.0, 0.0, 1.0;
    ASSERT_FALSE(ctrl.configure(plant, params, 0.01));
    ctrl.reset(s);
    const auto first = ctrl.step(s, sp);
    ASSERT_TRUE(first.valid);
    ctrl.reset(s);
    State bad = s;
    bad(qf::kV) = NAN;
    const auto out = ctrl.step(bad, sp);
    EXPECT_FALSE(out.valid);
    EXPECT_NEAR(out.rotor_speed(0), plant.hover_rotor_speed(), 1e-9);
    const auto again = ctrl.step(s, sp);  // as if the bad sample had never come
    EXPECT_EQ(again.rotor_speed, first.rotor_speed);
  }
}
