// Robustness: every combination of valid / NaN inputs (in the manner of PX4's position-control test),
// 10^6 random steps per controller, saturation without observer wind-up, and an hour of noisy hover.
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "quadform/formation/pair_controller.hpp"
#include "quadform/plant/gust.hpp"
#include "quadform/plant/quadrotor.hpp"
#include "quadform/control/tracking_controller.hpp"

namespace qf = quadform;
using State = qf::State12<double>;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

State hover_state() {
  State s = State::Zero();
  s(qf::kZ) = 2.0;
  s(qf::kPsi) = 0.3;
  return s;
}

void expect_safe(const qf::TrackingOutput<double>& out, const qf::QuadrotorParamsd& plant) {
  ASSERT_TRUE(out.rotor_speed.allFinite());
  ASSERT_TRUE(out.wrench.allFinite());
  ASSERT_TRUE(out.attitude_ref.allFinite());
  EXPECT_GE(out.rotor_speed.minCoeff(), plant.rotor_speed_min);
  EXPECT_LE(out.rotor_speed.maxCoeff(), plant.rotor_speed_max);
}
// Every observer state of the controller is finite (an overflow inside would poison every later step).
bool observers_finite(const qf::TrackingControllerd& c) {
  bool ok = std::isfinite(c.outer().eso_x().z1()) && std::isfinite(c.outer().eso_x().z2()) &&
            std::isfinite(c.outer().eso_y().z1()) && std::isfinite(c.outer().eso_y().z2());
  for (int ch = 0; ch < 4; ++ch) {
    const auto& e = c.inner().eso(static_cast<qf::InnerLoop<double>::Channel>(ch));
    ok = ok && std::isfinite(e.z1()) && std::isfinite(e.z2()) && std::isfinite(e.z3());
  }
  return ok;
}
}  // namespace

// GIVEN a configured controller, WHEN any subset of its nine input groups is NaN, THEN the step reports itself
// invalid and gives the documented safe command (every rotor at hover speed); with all valid, a valid command.
TEST(TrackingController, EveryCombinationOfValidAndNanInputs) {
  const qf::QuadrotorParamsd plant;
  qf::TrackingControllerd ctrl;
  ASSERT_FALSE(ctrl.configure(plant, qf::TrackingControllerParamsd{}, 0.01));
  constexpr int kGroups = 9;
  for (int mask = 0; mask < (1 << kGroups); ++mask) {
    State s = hover_state();
    qf::TrackingSetpoint<double> sp;
    sp.feedforward = true;
    sp.position << 0.5, -0.2, 2.1;
    sp.velocity << 0.1, 0.0, 0.0;
    sp.yaw = 0.3;
    ctrl.reset(hover_state());
    const auto bad = [&](int g) { return (mask >> g) & 1; };
    if (bad(0)) s.segment<3>(qf::kX).setConstant(kNaN);
    if (bad(1)) s.segment<3>(qf::kU).setConstant(kNaN);
    if (bad(2)) s.segment<3>(qf::kPhi).setConstant(kNaN);
    if (bad(3)) s.segment<3>(qf::kP).setConstant(kNaN);
    if (bad(4)) sp.position.setConstant(kNaN);
    if (bad(5)) sp.yaw = kNaN;
    if (bad(6)) sp.velocity.setConstant(kNaN);
    if (bad(7)) sp.acceleration.setConstant(kNaN);
    if (bad(8)) sp.yaw_rate = kNaN;
    const auto out = ctrl.step(s, sp);
    SCOPED_TRACE(mask);
    expect_safe(out, plant);
    EXPECT_EQ(out.valid, mask == 0);
    if (mask != 0) {
      EXPECT_NEAR(out.rotor_speed.minCoeff(), plant.hover_rotor_speed(), 1e-9);
      EXPECT_NEAR(out.rotor_speed.maxCoeff(), plant.hover_rotor_speed(), 1e-9);
      // The controller's state was not touched: the next valid step is the same as from a fresh reset.
      const auto after = ctrl.step(hover_state(), qf::TrackingSetpoint<double>{});
      ctrl.reset(hover_state());
      const auto fresh = ctrl.step(hover_state(), qf::TrackingSetpoint<double>{});
      EXPECT_EQ(after.rotor_speed, fresh.rotor_speed);
    }
  }
}

TEST(PairController, EveryCombinationOfValidAndNanInputs) {
  qf::FormationParams<double> p;
  p.beta_1.setConstant(30.0);
  for (int mask = 0; mask < (1 << 8); ++mask) {  // each channel of lambda and of lambda_ref
    qf::PairController<double> pc;
    pc.configure(p, 0.01, 0.15);
    pc.reset(qf::Vector4<double>(1.0, -1.0, 0.5, 0.1), qf::Vector4<double>(0.2, 0.0, 0.0, 0.0));
    qf::Vector4<double> lam(1.0, -1.0, 0.5, 0.1), ref(-5.0, -5.0, 0.0, 0.0);
    for (int c = 0; c < 4; ++c) {
      if ((mask >> c) & 1) lam(c) = kNaN;
      if ((mask >> (4 + c)) & 1) ref(c) = kNaN;
    }
    const auto out = pc.step(lam, ref);
    SCOPED_TRACE(mask);
    ASSERT_TRUE(out.u.allFinite() && out.u_rate.allFinite());
    EXPECT_EQ(out.valid, mask == 0);
    if (mask != 0) {
      EXPECT_DOUBLE_EQ(out.u(0), 0.2);  // the last command, held
    }
  }
}

// GIVEN 10^6 random states and setpoints (some with NaN / inf, some with a finite but absurd 1e300), THEN
// `valid` is false exactly where an input was not finite or the controller had to start afresh (and said
// so), the observers stay finite, and an absurd sample is never used unreported: its step rejects it (the
// gate) or re-initialises, unless the gate had already given way to such a value (then it is no news). (The rotor limits hold by construction of the mixer; checked as well.)
TEST(TrackingController, MillionRandomStepsKeepValidMeaningful) {
  const qf::QuadrotorParamsd plant;
  qf::TrackingControllerd ctrl;
  ASSERT_FALSE(ctrl.configure(plant, qf::TrackingControllerParamsd{}, 0.01));
  ctrl.reset(hover_state());
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> pick(0, 99);
  const double scales[12] = {1e3, 1e3, 1e3, 50, 50, 50, 1.39, 1.39, 10, 20, 20, 20};
  long invalid = 0, rejected = 0, reinitialised = 0;
  for (long k = 0; k < 1'000'000; ++k) {
    State s;
    for (int j = 0; j < 12; ++j) s(j) = scales[j] * u(rng);
    qf::TrackingSetpoint<double> sp;
    sp.feedforward = pick(rng) < 50;
    sp.position << 1e3 * u(rng), 1e3 * u(rng), 1e3 * u(rng);
    sp.velocity << 20 * u(rng), 20 * u(rng), 20 * u(rng);
    sp.acceleration << 20 * u(rng), 20 * u(rng), 20 * u(rng);
    sp.yaw = 10 * u(rng);
    sp.yaw_rate = 5 * u(rng);
    const int r = pick(rng);
    if (r == 0) s(qf::kP) = kNaN;                                      // sometimes garbage
    if (r == 1) sp.position(0) = std::numeric_limits<double>::infinity();
    if (r == 2) s(qf::kX) = 1e300;                                     // finite but absurd
    if (r == 3) ctrl.reset(hover_state());
    const double predicted_x = ctrl.gate().predict()(qf::kX);
    const auto out = ctrl.step(s, sp);
    invalid += out.valid ? 0 : 1;
    rejected += out.rejected != 0 ? 1 : 0;
    reinitialised += out.reinitialised ? 1 : 0;
    const bool non_finite_input = r == 0 || r == 1;
    if (non_finite_input) {
      ASSERT_FALSE(out.valid) << k;
    } else if (!out.valid) {
      ASSERT_TRUE(out.reinitialised) << k;  // an overflow, reported
    }
    if (r == 2 && out.valid) {  // rejected, or a re-initialisation, or the gate had accepted such an x before
      ASSERT_TRUE(((out.rejected >> qf::kX) & 1u) || out.reinitialised || std::abs(predicted_x) > 1e299) << k;
    }
    ASSERT_TRUE(observers_finite(ctrl)) << k;
    ASSERT_TRUE(out.rotor_speed.allFinite() && out.wrench.allFinite()) << k;
    ASSERT_GE(out.rotor_speed.minCoeff(), plant.rotor_speed_min) << k;
    ASSERT_LE(out.rotor_speed.maxCoeff(), plant.rotor_speed_max) << k;
  }
  EXPECT_GT(invalid, 10'000);   // the NaN / inf cases were seen and refused
  EXPECT_LT(invalid, 40'000);
  EXPECT_GT(rejected, 500'000);     // random states are wild samples: the gate saw them
  EXPECT_GT(reinitialised, 10'000);  // and gave way to them after reinit_after steps
}

TEST(PairController, MillionRandomStepsStayFinite) {
  qf::FormationParams<double> p;  // the paper's, whose loop diverges: the outputs must still be finite
  qf::PairController<double> pc;
  pc.configure(p, 0.01, 0.15);
  pc.reset(qf::Vector4<double>::Zero());
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (long k = 0; k < 1'000'000; ++k) {
    qf::Vector4<double> lam, ref;
    for (int c = 0; c < 4; ++c) {
      lam(c) = 1e3 * u(rng);
      ref(c) = 1e2 * u(rng);
    }
    if (k % 97 == 0) lam(1) = kNaN;
    if (k % 10'000 == 0) pc.reset(lam.allFinite() ? lam : qf::Vector4<double>::Zero());
    const auto out = pc.step(lam, ref);
    ASSERT_EQ(out.valid, lam.allFinite()) << k;  // invalid exactly when the input was
    for (int c = 0; c < 4; ++c) ASSERT_TRUE(std::isfinite(pc.eso(c).z1()) && std::isfinite(pc.eso(c).z2())) << k;
    ASSERT_TRUE(out.u.allFinite() && out.u_rate.allFinite()) << k;
  }
}

// Rotor limits that cannot lift the commanded climb: the applied input is what the ESOs see, so the altitude
// observer's disturbance estimate does not wind up while the rotors sit at their limit.
TEST(TrackingController, SaturationDoesNotWindUpTheObservers) {
  qf::QuadrotorParamsd plant;
  plant.rotor_speed_max = 1.05 * plant.hover_rotor_speed();  // 10 % more thrust than the weight
  qf::TrackingControllerParamsd p;
  p.td.r_z = 50.0;  // ask for a hard climb
  qf::TrackingControllerd ctrl;
  ASSERT_FALSE(ctrl.configure(plant, p, 0.01));
  const qf::Quadrotord quad(plant);
  State s = State::Zero();
  ctrl.reset(s);
  qf::TrackingSetpoint<double> sp;
  sp.position << 0.0, 0.0, 30.0;
  const auto calm = [](double) { return qf::Vector3<double>::Zero().eval(); };
  int saturated = 0;
  double worst = 0.0;
  for (int k = 0; k < 500; ++k) {
    const auto out = ctrl.step(s, sp);
    saturated += out.saturated ? 1 : 0;
    worst = std::max(worst, std::abs(ctrl.inner().eso(qf::InnerLoop<double>::kChZ).z3()));
    quad.integrate(s, out.rotor_speed, 0.01 * k, 0.01, 1, calm);
  }
  EXPECT_GT(saturated, 400);
  EXPECT_LT(worst, 0.1);  // no disturbance exists; an observer fed the commanded input would see ~10 m/s^2
}

// One simulated hour of hover with gusts and sensor noise on every state: everything stays finite, the
// observers stay bounded and do not drift (the last ten minutes are no worse than the first ten).
TEST(TrackingController, AnHourOfNoisyGustyHover) {
  const qf::QuadrotorParamsd plant;
  for (bool eso : {true, false}) {
    qf::TrackingControllerParamsd p;
    p.eso = eso;
    qf::TrackingControllerd ctrl;
    ASSERT_FALSE(ctrl.configure(plant, p, 0.01));
    const qf::Quadrotord quad(plant);
    const qf::GustParams<double> gust;
    State s = hover_state();
    ctrl.reset(s);
    qf::TrackingSetpoint<double> sp;
    sp.position << 0.0, 0.0, 2.0;
    sp.yaw = 0.3;
    std::mt19937_64 rng(3);
    std::normal_distribution<double> n(0.0, 1.0);
    const double sigma[12] = {0.01, 0.01, 0.01, 0.02, 0.02, 0.02, 0.003, 0.003, 0.003, 0.01, 0.01, 0.01};
    double worst_pos = 0.0, first_obs = 0.0, last_obs = 0.0;
    long gated = 0;
    constexpr long kSteps = 360'000, kTenMinutes = 60'000;
    for (long k = 0; k < kSteps; ++k) {
      State measured = s;
      for (int j = 0; j < 12; ++j) measured(j) += sigma[j] * n(rng);
      const auto out = ctrl.step(measured, sp);
      ASSERT_TRUE(out.valid) << k;
      gated += out.rejected != 0 ? 1 : 0;
      quad.integrate(s, out.rotor_speed, 0.01 * double(k), 0.01, 1, gust);
      ASSERT_TRUE(s.allFinite()) << k;
      worst_pos = std::max(worst_pos, (s.head<3>() - sp.position).norm());
      double obs = ctrl.outer().disturbance().cwiseAbs().maxCoeff();
      for (int c = 0; c < 4; ++c) {
        obs = std::max(obs, std::abs(ctrl.inner().eso(static_cast<qf::InnerLoop<double>::Channel>(c)).z3()));
      }
      if (k < kTenMinutes) first_obs = std::max(first_obs, obs);
      if (k >= kSteps - kTenMinutes) last_obs = std::max(last_obs, obs);
    }
    SCOPED_TRACE(eso);
    // The README reports the wander (5.3 m with the ESOs, 0.08 m without: the paper's r_xi limit cycle); a
    // bound at 4x that (the old 20 m) could not see it double.
    EXPECT_LT(worst_pos, eso ? 6.0 : 0.1);
    EXPECT_LT(last_obs, 100.0);
    EXPECT_EQ(gated, 0);  // noise of this size is never mistaken for a wild sample
    EXPECT_LE(last_obs, 2.0 * first_obs + 1.0);
    std::printf("hour of noisy hover, eso=%d: worst position error %.3f m, largest observer state %.2f / %.2f\n",
                eso, worst_pos, first_obs, last_obs);
  }
}
