// The plant: eq 5 dynamics, eq 6 mixing (erratum 1) and its saturated inverse, gusts, RK4.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "quadform/math.hpp"
#include "quadform/plant/gust.hpp"
#include "quadform/plant/mixer.hpp"
#include "quadform/plant/quadrotor.hpp"

namespace qf = quadform;

TEST(Plant, HoverRotorSpeedIs211WithTableOne) {
  const qf::QuadrotorParamsd p;
  EXPECT_NEAR(p.hover_rotor_speed(), 211.2, 0.05);
}

// Erratum 1: eq 6 prints l k_T in the thrust row (a torque's unit). Thrust is k_T sum(w^2).
TEST(Mixer, Erratum1ThrustIsKtTimesSumOfSquares) {
  const qf::QuadrotorParamsd p;
  const qf::Mixerd mixer(p);
  const qf::RotorSpeeds<double> w = qf::RotorSpeeds<double>::Constant(p.hover_rotor_speed());
  const auto u = mixer.wrench(w);
  EXPECT_NEAR(u(0), p.mass * p.gravity, 1e-9);
  EXPECT_NEAR(u.tail<3>().norm(), 0.0, 1e-12);
  // The printed row would carry only l = 0.24 of the weight.
  EXPECT_NEAR(p.arm_length * u(0), 0.24 * 9.81, 1e-9);
}

TEST(Mixer, InverseRoundTripsWithinLimits) {
  const qf::QuadrotorParamsd p;
  const qf::Mixerd mixer(p);
  const qf::RotorSpeeds<double> w(200.0, 230.0, 190.0, 250.0);
  bool sat = true;
  const auto back = mixer.rotor_speeds(mixer.wrench(w), &sat);
  EXPECT_FALSE(sat);
  EXPECT_NEAR((back - w).norm(), 0.0, 1e-9);
  // Signs of eq 6: rotor 4 faster than rotor 2 rolls positive, 1 faster than 3 pitches positive.
  const auto u = mixer.wrench(w);
  EXPECT_GT(u(1), 0.0);
  EXPECT_GT(u(2), 0.0);
}

TEST(Mixer, SaturatesEachRotorWithinItsLimits) {
  qf::QuadrotorParamsd p;
  p.rotor_speed_min = 50.0;
  const qf::Mixerd mixer(p);
  bool sat = false;
  qf::Wrench<double> u(100.0, 0.0, 0.0, 0.0);  // 10 g
  auto w = mixer.rotor_speeds(u, &sat);
  EXPECT_TRUE(sat);
  EXPECT_NEAR(w.maxCoeff(), p.rotor_speed_max, 1e-9);
  u << -5.0, 0.0, 0.0, 0.0;
  w = mixer.rotor_speeds(u, &sat);
  EXPECT_TRUE(sat);
  EXPECT_NEAR(w.minCoeff(), 50.0, 1e-9);
  u << NAN, 0.0, 0.0, 0.0;
  w = mixer.rotor_speeds(u, &sat);
  EXPECT_TRUE(w.allFinite());
  EXPECT_TRUE(sat);
}

TEST(Plant, HoverIsAnEquilibriumOfEq5) {
  const qf::QuadrotorParamsd p;
  const qf::Quadrotord quad(p);
  qf::State12<double> s = qf::State12<double>::Zero();
  s(qf::kZ) = 5.0;
  s(qf::kPsi) = 0.3;
  const qf::Wrench<double> u(p.mass * p.gravity, 0.0, 0.0, 0.0);
  EXPECT_NEAR(quad.derivative(s, u, qf::Vector3<double>::Zero()).norm(), 0.0, 1e-12);
  const auto none = [](double) { return qf::Vector3<double>::Zero().eval(); };
  const qf::RotorSpeeds<double> w = qf::RotorSpeeds<double>::Constant(p.hover_rotor_speed());
  const qf::State12<double> s0 = s;
  for (int k = 0; k < 1000; ++k) quad.integrate(s, w, 0.01 * k, 0.01, 2, none);
  EXPECT_NEAR((s - s0).norm(), 0.0, 1e-9);
}

TEST(Plant, Eq5TranslationalRowsMatchTheThrustDirection) {
  const qf::QuadrotorParamsd p;
  const qf::Quadrotord quad(p);
  qf::State12<double> s = qf::State12<double>::Zero();
  s(qf::kPhi) = 0.1;
  s(qf::kTheta) = -0.2;
  s(qf::kPsi) = 0.7;
  const qf::Wrench<double> u(12.0, 0.0, 0.0, 0.0);
  const auto ds = quad.derivative(s, u, qf::Vector3<double>(0.1, -0.1, 0.2));
  const double sp = std::sin(0.7), cp = std::cos(0.7), sf = std::sin(0.1), cf = std::cos(0.1);
  const double st = std::sin(-0.2), ct = std::cos(-0.2);
  EXPECT_NEAR(ds(qf::kU), (sp * sf + cp * st * cf) * 12.0 + 0.1, 1e-12);
  EXPECT_NEAR(ds(qf::kV), (-cp * sf + sp * st * cf) * 12.0 - 0.1, 1e-12);
  EXPECT_NEAR(ds(qf::kW), ct * cf * 12.0 - 9.81 + 0.2, 1e-12);
  // Unit thrust vector.
  EXPECT_NEAR(std::hypot(std::hypot(ds(qf::kU) - 0.1, ds(qf::kV) + 0.1), ds(qf::kW) + 9.81 - 0.2), 12.0, 1e-12);
}

TEST(Plant, GyroscopicTermsOfEq5) {
  qf::QuadrotorParamsd p;
  const qf::Quadrotord quad(p);
  qf::State12<double> s = qf::State12<double>::Zero();
  s(qf::kP) = 1.0;
  s(qf::kQ) = 2.0;
  s(qf::kR) = 3.0;
  const auto ds = quad.derivative(s, qf::Wrench<double>(0.0, 0.01, 0.02, 0.03), qf::Vector3<double>::Zero());
  EXPECT_NEAR(ds(qf::kP), (p.inertia_y - p.inertia_z) / p.inertia_x * 6.0 + 0.01 / p.inertia_x, 1e-12);
  EXPECT_NEAR(ds(qf::kQ), (p.inertia_z - p.inertia_x) / p.inertia_y * 3.0 + 0.02 / p.inertia_y, 1e-12);
  EXPECT_NEAR(ds(qf::kR), (p.inertia_x - p.inertia_y) / p.inertia_z * 2.0 + 0.03 / p.inertia_z, 1e-12);
  EXPECT_DOUBLE_EQ(ds(qf::kPhi), 1.0);  // xi' = Omega as eq 5 prints
}

TEST(Plant, Rk4IsFourthOrder) {
  // Unequal rotor speeds: the vehicle climbs, rolls, pitches and yaws. The error must drop ~16x when h halves.
  const qf::QuadrotorParamsd p;
  const qf::Quadrotord quad(p);
  const auto none = [](double) { return qf::Vector3<double>::Zero().eval(); };
  const qf::RotorSpeeds<double> w(230.0, 200.0, 190.0, 215.0);
  auto run = [&](int substeps) {
    qf::State12<double> s = qf::State12<double>::Zero();
    for (int k = 0; k < 50; ++k) quad.integrate(s, w, 0.01 * k, 0.01, substeps, none);
    return s;
  };
  const auto fine = run(64);
  const double e1 = (run(1) - fine).norm(), e2 = (run(2) - fine).norm();
  EXPECT_GT(e1 / e2, 10.0);
  EXPECT_LT(e1 / e2, 22.0);
}

// detail::rk4_with_input takes the time-only input once per distinct stage time (three a sub-step) and is the
// classical RK4 of a derivative evaluated at every stage, bit for bit: x' = cos(t) x + t on a 2-vector.
TEST(Plant, Rk4TakesTheTimeInputThreeTimesASubStepAndIsTheClassicalRk4) {
  using V2 = Eigen::Vector2d;
  const auto rhs = [](const V2& x, double c, double t) { return V2(c * x(0) + t, -c * x(1)); };
  std::vector<double> taken;
  const auto input = [&](double t) {
    taken.push_back(t);
    return std::cos(t);
  };
  V2 x(1.0, -2.0);
  const double t0 = 0.37, period = 0.1;
  const int substeps = 3;
  qf::detail::rk4_with_input(
      x, t0, period, substeps, input,
      [&](const V2& s, double c) { return rhs(s, c, std::acos(c)); }, [](V2&) {});
  // By hand: four stages, each evaluating cos at its own time.
  V2 y(1.0, -2.0);
  const double dt = period / substeps, half = dt / 2;
  std::vector<double> expected;
  for (int j = 0; j < substeps; ++j) {
    const double tj = t0 + j * dt;
    const auto f = [&](const V2& s, double t) { return rhs(s, std::cos(t), std::acos(std::cos(t))); };
    const V2 k1 = f(y, tj), k2 = f(V2(y + half * k1), tj + half), k3 = f(V2(y + half * k2), tj + half),
             k4 = f(V2(y + dt * k3), tj + dt);
    y += (dt / 6) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    expected.insert(expected.end(), {tj, tj + half, tj + dt});
  }
  EXPECT_EQ(taken, expected);  // three times a sub-step, at t_j, t_j + dt/2, t_j + dt
  EXPECT_EQ(x(0), y(0));
  EXPECT_EQ(x(1), y(1));
  // rk4 with f(x, t) is the same integrator.
  V2 z(1.0, -2.0);
  qf::detail::rk4(z, t0, period, substeps, [&](const V2& s, double t) {
    return rhs(s, std::cos(t), std::acos(std::cos(t)));
  });
  EXPECT_EQ(z(0), y(0));
  EXPECT_EQ(z(1), y(1));
}

TEST(Gust, IsTheSquareWaveOfSectionV) {
  const qf::GustParams<double> g;
  EXPECT_NEAR((g(1.0) - qf::Vector3<double>(0.1, 0.1, 0.2)).norm(), 0.0, 1e-15);
  EXPECT_NEAR((g(4.0) + qf::Vector3<double>(0.1, 0.1, 0.2)).norm(), 0.0, 1e-15);
  EXPECT_EQ(g(0.0).norm(), 0.0);
}

// sign_of_sine (math.hpp) stands in for sign(std::sin(x)) in the gust: it must be libm's bit for bit, or every
// gusty record changes. Where it could differ is next to a multiple of pi, so every multiple within its range
// (|x| <= 1e6) is tried with the 8 doubles on each side of it, then multiples beyond it (where its reduction
// would no longer be exact, from 2^24: libm's sine must answer there) and random values. Its 1e-18 guard is a
// margin that no double in the range reaches but those within 1e-18 of 0 (the nearest to another multiple of pi
// is 1.24e-18 from 29 pi, and that one is among those tried).
TEST(Gust, TheSignOfTheSineIsLibmsBitForBit) {
  auto libm = [](double x) { return qf::sign(std::sin(x)); };
  auto bits = [](double v) {
    std::uint64_t b;
    std::memcpy(&b, &v, sizeof b);
    return b;
  };
  auto same = [&](double x) {  // the same bits (a -0 is not a +0), or both NaN
    const double ours = qf::sign_of_sine(x), theirs = libm(x);
    return bits(ours) == bits(theirs) || (std::isnan(ours) && std::isnan(theirs));
  };
  long differ = 0, tried = 0;
  auto around_multiples = [&](long from, long to) {
    for (long k = from; k <= to; ++k) {
      double x = double(k) * 3.14159265358979323846;
      for (int i = 0; i < 8; ++i) x = std::nextafter(x, -1e300);
      for (int i = 0; i <= 16; ++i, x = std::nextafter(x, 1e300), ++tried) differ += !same(x);
    }
  };
  around_multiples(-320000, 320000);  // |x| up to 1.005e6
  for (int e = 20; e <= 30; ++e) {     // from 2^20 to 2^30: k pi1 is inexact from 2^24
    const long k = long(std::ldexp(1.0, e) / 3.14159265358979323846);
    around_multiples(k, k + 5000);
  }
  std::mt19937_64 gen(13);
  for (double range : {1.0, 10.0, 1e3, 1e6, 2e6, 1e9}) {
    std::uniform_real_distribution<double> u(-range, range);
    for (int i = 0; i < 400000; ++i, ++tried) differ += !same(u(gen));
  }
  const double inf = std::numeric_limits<double>::infinity();
  for (double x : {0.0, -0.0, 5e-324, -5e-324, 1e-300, 1e6, -1e6, std::nextafter(1e6, 2e6), 1e7, 1e300, -1e300,
                   inf, -inf, std::numeric_limits<double>::quiet_NaN()}) {
    ++tried;
    differ += !same(x);
  }
  EXPECT_EQ(differ, 0) << "of " << tried;
  EXPECT_EQ(qf::sign_of_sine(0.0), 0.0);  // sign(0) = 0, as the gust at t = 0 has it
  EXPECT_FALSE(std::signbit(qf::sign_of_sine(-0.0)));
  EXPECT_EQ(qf::sign_of_sine(3.0), 1.0);
  EXPECT_EQ(qf::sign_of_sine(-3.0), -1.0);
  EXPECT_EQ(qf::sign_of_sine(3.2), -1.0);
  EXPECT_EQ(qf::sign_of_sine(7.0), 1.0);
}

TEST(Plant, RefusesBadParamsByName) {
  qf::QuadrotorParamsd p;
  p.mass = 0.0;
  auto err = p.validate();
  ASSERT_TRUE(err);
  EXPECT_EQ(err->field, "mass");
  EXPECT_NE(err->message.find("(0, inf)"), std::string::npos);
  p = qf::QuadrotorParamsd{};
  p.inertia_z = NAN;
  err = p.validate();
  ASSERT_TRUE(err);
  EXPECT_EQ(err->field, "inertia_z");
  p = qf::QuadrotorParamsd{};
  p.rotor_speed_max = -1.0;
  ASSERT_TRUE(p.validate());
  EXPECT_EQ(p.validate()->field, "rotor_speed_max");
}
