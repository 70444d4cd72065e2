// The world the controller does not know (docs/algorithm.md section 6): the portable random streams, the true
// vehicle drawn from [truth], motors, drag, the Dryden wind, rigid-body dynamics, sensors, the vehicle block,
// and the defaults that leave the ideal world bit for bit.
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "quadform/detail/random.hpp"
#include "quadform/plant/drag.hpp"
#include "quadform/plant/rigid_body.hpp"
#include "quadform/plant/sensors.hpp"
#include "quadform/plant/true_plant.hpp"
#include "quadform/plant/truth.hpp"
#include "quadform/plant/wind.hpp"
#include "quadform/sim/batch.hpp"
#include "quadform/sim/formation_metrics.hpp"
#include "quadform/sim/presets.hpp"
#include "quadform/sim/tracking_metrics.hpp"
#include "testing.hpp"

namespace qf = quadform;
using State = qf::State12<double>;
using V3 = qf::Vector3<double>;

namespace {
/// Mean and standard deviation of a series.
std::pair<double, double> mean_std(const std::vector<double>& x) {
  double s = 0, s2 = 0;
  for (double v : x) s += v;
  const double m = s / double(x.size());
  for (double v : x) s2 += (v - m) * (v - m);
  return {m, std::sqrt(s2 / double(x.size()))};
}
}  // namespace

// ------------------------------------------------------------------------------------------ random streams

// SplitMix64's published test vector (seed 1234567): the stream is the generator, bit for bit.
TEST(Stream, IsSplitMix64) {
  qf::detail::Stream s(1234567u);
  const std::uint64_t want[5] = {6457827717110365317ull, 3203168211198807973ull, 9817491932198370423ull,
                                 4593380528125082431ull, 16408922859458223821ull};
  for (std::uint64_t w : want) EXPECT_EQ(s.next(), w);
  s.reset();
  EXPECT_EQ(s.next(), want[0]);
}

TEST(Stream, UniformsAndNormalsHaveTheirMoments) {
  qf::detail::Stream s(42u);
  std::vector<double> u(200000), n(200000);
  for (double& v : u) v = s.uniform();
  for (double& v : n) v = s.normal();
  for (double v : u) ASSERT_TRUE(v >= 0.0 && v < 1.0);
  const auto [mu, su] = mean_std(u);
  EXPECT_NEAR(mu, 0.5, 0.003);
  EXPECT_NEAR(su, std::sqrt(1.0 / 12.0), 0.002);
  const auto [mn, sn] = mean_std(n);
  EXPECT_NEAR(mn, 0.0, 0.01);
  EXPECT_NEAR(sn, 1.0, 0.01);
}

// Phi^-1 by AS 241 against scipy.special.ndtri (Cephes: another algorithm), in all three branches and at the
// extreme draws p = 2^-53 and 1 - 2^-53: a leading digit of a coefficient copied wrong moves these by more than
// 2e-15 (a low-order digit does not: the next test pins the values bit for bit).
TEST(Stream, NormalQuantileIsPhiInverse) {
  struct Point { double p, x; };
  const Point points[] = {{0x1.0p-53, -8.209536151601387}, {1e-12, -7.034483825301131},
                          {1e-6, -4.753424308822899},      {0.01, -2.3263478740408408},
                          {0.075, -1.4395314709384563},    {0.3, -0.5244005127080409},
                          {0.9, 1.2815515655446004},       {0.975, 1.959963984540054},
                          {1.0 - 0x1.0p-53, 8.209536151601387}};
  for (const Point& pt : points) EXPECT_NEAR(qf::detail::normal_quantile(pt.p), pt.x, 2e-15 * std::fabs(pt.x)) << pt.p;
  EXPECT_EQ(qf::detail::normal_quantile(0.5), 0.0);
  // The branches meet: |q| = 0.425 (p = 0.075) and r = 5 (p = exp(-25)), to the approximations' 1e-16 (separate
  // fits, so not monotone across a join by an ulp or two).
  for (double edge : {0.075, 0.925, std::exp(-25.0)}) {
    const double below = qf::detail::normal_quantile(std::nextafter(edge, 0.0));
    const double above = qf::detail::normal_quantile(std::nextafter(edge, 1.0));
    EXPECT_NEAR(below, above, 4e-15 * std::fabs(above)) << edge;
  }
}

// And bit for bit: the values that the NumPy reference and CPython's own AS 241 (statistics.NormalDist().inv_cdf)
// give, in every branch (p = 1e-9: r = 4.55; p = 0.0775 just outside the centre). A coefficient one ulp off, a
// threshold moved or a multiply-add fused by the compiler (random.hpp keeps them unfused) changes some of them.
TEST(Stream, NormalQuantileIsTheReferencesBitForBit) {
  struct Point { double p, x; };
  const Point points[] = {{0x1.0p-53, -0x1.06b48528cea51p+3}, {1e-12, -0x1.c234fba57a32ap+2},
                          {1e-9, -0x1.7fdc11f44b5a7p+2},     {1e-6, -0x1.30381a9799f7ep+2},
                          {0.01, -0x1.29c5c4630ff0ep+1},     {0.0775, -0x1.6c0e1e59eb7cep+0},
                          {0.3, -0x1.0c7e39582c5fap-1},      {0.9, 0x1.4813c36e26d34p+0},
                          {0.975, 0x1.f5c0331eeff82p+0},     {1.0 - 0x1.0p-53, 0x1.06b48528cea51p+3}};
  for (const Point& pt : points) EXPECT_EQ(qf::detail::normal_quantile(pt.p), pt.x) << pt.p;
}

// A normal is Phi^-1 of one output's odd multiple of 2^-53: the next output is the stream's next number, the
// draws are exactly symmetric (1 - p is drawn as often as p) and never infinite.
TEST(Stream, ANormalIsTheQuantileOfOneOutput) {
  qf::detail::Stream s(2024u), raw(2024u);
  for (int i = 0; i < 20000; ++i) {
    const std::uint64_t o = raw.next();
    const double p = double(2 * (o >> 12) + 1) * 0x1.0p-53;
    const double n = s.normal();
    ASSERT_EQ(n, qf::detail::normal_quantile(p)) << i;
    ASSERT_EQ(qf::detail::normal_quantile(1.0 - p), -n) << i;
  }
  EXPECT_EQ(s.next(), raw.next());
  // The smallest and largest outputs give the extreme draws, finite.
  EXPECT_EQ(qf::detail::normal_quantile(0x1.0p-53), -qf::detail::normal_quantile(1.0 - 0x1.0p-53));
  EXPECT_GT(qf::detail::normal_quantile(0x1.0p-53), -8.21);
}

TEST(Stream, VehiclesAndPurposesDrawIndependentStreams) {
  using P = qf::detail::VehiclePurpose;
  const double a = qf::detail::vehicle_stream(0, 0, P::kTruth).uniform();
  EXPECT_NE(a, qf::detail::vehicle_stream(0, 1, P::kTruth).uniform());
  EXPECT_NE(a, qf::detail::vehicle_stream(0, 0, P::kWind).uniform());
  EXPECT_NE(a, qf::detail::vehicle_stream(1, 0, P::kTruth).uniform());
  EXPECT_EQ(a, qf::detail::vehicle_stream(0, 0, P::kTruth).uniform());
}

// ------------------------------------------------------------------------------------------------ truth

TEST(Truth, DefaultsAreTheNominalVehicleExactly) {
  const qf::QuadrotorParamsd nominal;
  const qf::TruthParams<double> t;
  ASSERT_FALSE(t.validate());
  for (std::size_t i = 0; i < 5; ++i) {
    const auto v = qf::draw_vehicle_truth(nominal, t, 3, i);
    EXPECT_EQ(v.params.mass, nominal.mass);
    EXPECT_EQ(v.params.inertia_x, nominal.inertia_x);
    EXPECT_EQ(v.params.inertia_z, nominal.inertia_z);
    EXPECT_EQ(v.params.thrust_coefficient, nominal.thrust_coefficient);
    EXPECT_EQ(v.params.drag_torque_coefficient, nominal.drag_torque_coefficient);
    EXPECT_EQ(v.params.arm_length, nominal.arm_length);
    EXPECT_EQ(v.dynamics, qf::Dynamics::kPaper);
  }
}

TEST(Truth, SpreadDrawsEachVehicleWithinItsBand) {
  const qf::QuadrotorParamsd nominal;
  qf::TruthParams<double> t;
  t.mass_scale = 1.3;
  t.spread = 0.2;
  std::vector<double> masses;
  for (std::size_t i = 0; i < 2000; ++i) {
    const auto v = qf::draw_vehicle_truth(nominal, t, 5, i);
    ASSERT_GE(v.params.mass, 1.3 * 0.8 - 1e-12);
    ASSERT_LE(v.params.mass, 1.3 * 1.2 + 1e-12);
    ASSERT_GE(v.params.arm_length, 0.24 * 0.8 - 1e-12);
    masses.push_back(v.params.mass);
  }
  const auto [m, s] = mean_std(masses);
  EXPECT_NEAR(m, 1.3, 0.01);
  EXPECT_NEAR(s, 1.3 * 0.2 / std::sqrt(3.0), 0.01);  // uniform on +-0.26
  // Two vehicles of one run differ; the same seed draws the same fleet.
  EXPECT_NE(qf::draw_vehicle_truth(nominal, t, 5, 0).params.mass, qf::draw_vehicle_truth(nominal, t, 5, 1).params.mass);
  EXPECT_EQ(qf::draw_vehicle_truth(nominal, t, 5, 7).params.inertia_y,
            qf::draw_vehicle_truth(nominal, t, 5, 7).params.inertia_y);
}

TEST(Truth, ValidationNamesTheFieldAndTheRange) {
  auto field = [](auto mutate) {
    qf::TruthParams<double> t;
    mutate(t);
    const auto err = t.validate();
    return err ? err->field + " " + err->message : std::string("ok");
  };
  EXPECT_EQ(field([](auto& t) { t.mass_scale = 0.0; }), "mass_scale = 0 is out of range: allowed (0, 100]");
  EXPECT_EQ(field([](auto& t) { t.inertia_scale(2) = NAN; }), "inertia_scale[2] = nan is out of range: allowed (0, 100]");
  EXPECT_EQ(field([](auto& t) { t.spread = 1.0; }), "spread = 1 is out of range: allowed [0, 1)");
  EXPECT_EQ(field([](auto& t) { t.motor_time_constant = -0.01; }),
            "motor_time_constant = -0.01 is out of range: allowed [0, 1]");
  EXPECT_EQ(field([](auto& t) { t.drag(1) = INFINITY; }), "drag[1] = inf is out of range: allowed [0, 100]");
  EXPECT_EQ(field([](auto& t) { t.dynamics = "euler"; }),
            "dynamics = \"euler\" is not one of: \"paper\", \"rigid_body\"");
  qf::WindParams<double> w;
  w.model = "gusty";
  EXPECT_EQ(w.validate()->field, "model");
  w.model = "dryden";
  w.altitude = 1.0;
  EXPECT_EQ(w.validate()->what(), "altitude = 1 is out of range: allowed [3.048, 304.8]");
  qf::TrackingScenario<double> sc;
  sc.sensors.rate_std_deg = -1.0;
  EXPECT_EQ(sc.validate()->field, "sensors.rate_std_deg");
  qf::FormationScenario<double> fsc;
  fsc.wind.turbulence = 11.0;
  EXPECT_EQ(fsc.validate()->what(), "wind.turbulence = 11 is out of range: allowed [0, 10]");
  // What only makes sense together: wind needs drag to act; the Dryden filters need h V / L_w <= 0.1.
  fsc.wind.turbulence = 1.0;
  fsc.wind.model = "dryden";
  ASSERT_TRUE(fsc.validate());
  EXPECT_EQ(fsc.validate()->field, "wind.model");
  fsc.truth.drag << 0.1, 0.1, 0.1;
  EXPECT_FALSE(fsc.validate());
  fsc.wind.mean << 60.0, 0.0, 0.0;  // 0.01 * 60 / 5 = 0.12
  ASSERT_TRUE(fsc.validate());
  EXPECT_EQ(fsc.validate()->field, "wind.mean");
  fsc.wind.altitude = 6.0;  // 0.1: the edge is allowed
  EXPECT_FALSE(fsc.validate());
}

// ----------------------------------------------------------------------------------------------- motors

TEST(TruePlant, DefaultTruthIntegratesExactlyLikeEq5) {
  const qf::QuadrotorParamsd nominal;
  const qf::GustParams<double> gust;
  qf::Quadrotord quad(nominal);
  qf::TruePlant<double> plant;
  plant.configure(qf::draw_vehicle_truth(nominal, qf::TruthParams<double>{}, 0, 0), gust, 0.0);
  State s = State::Zero();
  s(qf::kPhi) = 0.1;
  s(qf::kQ) = 0.3;
  plant.reset(s);
  const qf::RotorSpeeds<double> w(215.0, 205.0, 212.0, 209.0);
  for (int k = 0; k < 100; ++k) {
    quad.integrate(s, w, 0.01 * k, 0.01, 2, gust);
    plant.advance(w, 0.01 * k, 0.01, 2, V3(3.0, 0.0, 0.0));  // wind without drag does nothing
  }
  for (int i = 0; i < 12; ++i) EXPECT_EQ(plant.state()(i), s(i)) << i;
}

TEST(TruePlant, MotorLagIsTheExactFirstOrderResponseWithinTheLimits) {
  qf::QuadrotorParamsd nominal;
  qf::TruthParams<double> t;
  t.motor_time_constant = 0.04;
  qf::TruePlant<double> plant;
  plant.configure(qf::draw_vehicle_truth(nominal, t, 0, 0), qf::GustParams<double>{0, 0, 0, 0}, 0.0);
  plant.reset(State::Zero());
  const qf::RotorSpeeds<double> w0 = qf::RotorSpeeds<double>::Constant(200.0);
  plant.advance(w0, 0.0, 0.01, 1, V3(V3::Zero()));  // the motors start at the first command
  EXPECT_EQ(plant.rotor_speed(), w0);
  const qf::RotorSpeeds<double> w1(350.0, 0.0, 250.0, 200.0);
  for (int k = 1; k <= 10; ++k) {
    plant.advance(w1, 0.01 * k, 0.01, 1, V3(V3::Zero()));
    const double decay = std::exp(-0.01 * k / 0.04);
    for (int i = 0; i < 4; ++i) {
      EXPECT_NEAR(plant.rotor_speed()(i), w1(i) + (w0(i) - w1(i)) * decay, 1e-9);
      EXPECT_GE(plant.rotor_speed()(i), nominal.rotor_speed_min);
      EXPECT_LE(plant.rotor_speed()(i), nominal.rotor_speed_max);
    }
  }
}

// GIVEN motor lag, drag in a wind, a shifted gust, t != 0 and 3 RK4 sub-steps, WHEN TruePlant advances, THEN it
// is bit for bit the classical RK4 written out here, in which every stage evaluates the lagged rotors' wrench,
// the gust, the attitude and the drag at its own time and state (docs/algorithm.md sections 2 and 6), for both
// dynamics; and the rotors end each period at w_cmd + (w0 - w_cmd) exp(-period / T_m).
TEST(TruePlant, EveryStageIsTheClassicalRk4OfTheLaggedWrenchGustAndDrag) {
  const qf::QuadrotorParamsd nominal;
  const qf::GustParams<double> gust{0.3, -0.2, 0.25, 2.0};
  const double phase = -0.6, h = 0.01, t0 = 0.37;  // the gust is positive here, negative at times near 0
  const int n = 3;
  const V3 w_air(2.0, -1.0, 0.5);
  for (const double tm : {0.03, 0.0})
  for (const char* dynamics : {"paper", "rigid_body"}) {
    SCOPED_TRACE(std::string(dynamics) + ", motor time constant " + std::to_string(tm));
    qf::TruthParams<double> tp;
    tp.dynamics = dynamics;
    tp.motor_time_constant = tm;
    tp.drag = V3(0.1, 0.15, 0.2);
    const auto truth = qf::draw_vehicle_truth(nominal, tp, 0, 0);
    const bool rigid = truth.dynamics == qf::Dynamics::kRigidBody;
    qf::TruePlant<double> plant;
    ASSERT_FALSE(plant.configure(truth, gust, phase));
    State s = State::Zero();
    s(qf::kZ) = 2.0;
    s(qf::kPhi) = 0.2;
    s(qf::kTheta) = -0.1;
    s(qf::kPsi) = 0.5;
    s(qf::kU) = 1.0;
    s(qf::kQ) = 0.4;
    plant.reset(s);
    const qf::Quadrotord quad(truth.params);
    State ref = s;
    qf::RigidState<double> rb = qf::rigid_from_state12(s);
    qf::RotorSpeeds<double> motor = qf::RotorSpeeds<double>::Zero();
    for (int k = 0; k < 6; ++k) {
      const qf::RotorSpeeds<double> w_cmd(215.0 + 20.0 * k, 200.0 - 5.0 * k, 230.0, 190.0 + 9.0 * k);
      const double t = t0 + h * k;
      const qf::RotorSpeeds<double> w0 = k == 0 ? w_cmd : motor;  // the motors spin at the first command
      auto wrench = [&](double tj) {
        if (tm == 0.0) return quad.mixer().wrench(w_cmd);
        return quad.mixer().wrench(qf::RotorSpeeds<double>(w_cmd + (w0 - w_cmd) * std::exp(-(tj - t) / tm)));
      };
      auto eq5 = [&](const State& x, double tj) {
        const qf::detail::AttitudeTrig<double> a(x);
        const V3 d = gust.at(tj, phase) + qf::drag_acceleration(qf::rotation_from_euler(a), V3(x.segment<3>(qf::kU)),
                                                                  w_air, truth.drag, truth.params.mass);
        return quad.derivative(x, wrench(tj), d);
      };
      auto newton_euler = [&](const qf::RigidState<double>& x, double tj) {
        const V3 d = gust.at(tj, phase) + qf::drag_acceleration(qf::rotation_from_quaternion(x),
                                                                  V3(x.segment<3>(qf::kRbVel)), w_air, truth.drag,
                                                                  truth.params.mass);
        return qf::rigid_body_derivative(x, wrench(tj), d, truth.params);
      };
      const double dt = h / n, half = dt / 2;
      for (int j = 0; j < n; ++j) {
        const double tj = t + j * dt;
        if (rigid) {
          const auto k1 = newton_euler(rb, tj);
          const auto k2 = newton_euler(qf::RigidState<double>(rb + half * k1), tj + half);
          const auto k3 = newton_euler(qf::RigidState<double>(rb + half * k2), tj + half);
          const auto k4 = newton_euler(qf::RigidState<double>(rb + dt * k3), tj + dt);
          rb += (dt / 6) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
          rb.segment<4>(qf::kRbQuat).normalize();
        } else {
          const State k1 = eq5(ref, tj), k2 = eq5(State(ref + half * k1), tj + half),
                      k3 = eq5(State(ref + half * k2), tj + half), k4 = eq5(State(ref + dt * k3), tj + dt);
          ref += (dt / 6) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
      }
      if (rigid) ref = qf::state12_from_rigid(rb, ref(qf::kPsi));
      motor = tm == 0.0 ? w_cmd : qf::RotorSpeeds<double>(w_cmd + (w0 - w_cmd) * std::exp(-h / tm));
      plant.advance(w_cmd, t, h, n, w_air);
      for (int i = 0; i < 12; ++i) ASSERT_EQ(plant.state()(i), ref(i)) << "period " << k << ", state " << i;
      for (int i = 0; i < 4; ++i) ASSERT_EQ(plant.rotor_speed()(i), motor(i)) << "period " << k << ", rotor " << i;
    }
    EXPECT_GT((plant.state() - s).norm(), 0.01);  // it flew
  }
}

// The decay over a whole period is kept between periods: a period of another length, or a plant configured
// again with another time constant, must not reuse it.
TEST(TruePlant, MotorLagFollowsAChangeOfPeriodAndOfTimeConstant) {
  const qf::QuadrotorParamsd nominal;
  const qf::RotorSpeeds<double> w0 = qf::RotorSpeeds<double>::Constant(200.0);
  const qf::RotorSpeeds<double> w1 = qf::RotorSpeeds<double>::Constant(300.0);
  qf::TruePlant<double> plant;
  auto configure = [&](double tm) {
    qf::TruthParams<double> t;
    t.motor_time_constant = tm;
    ASSERT_FALSE(plant.configure(qf::draw_vehicle_truth(nominal, t, 0, 0), qf::GustParams<double>{0, 0, 0, 0}, 0.0));
    plant.reset(State::Zero());
    plant.advance(w0, 0.0, 0.01, 1, V3(V3::Zero()));  // the motors start at w0
  };
  configure(0.04);
  plant.advance(w1, 0.01, 0.03, 1, V3(V3::Zero()));  // a period three times as long as the first
  const double after_03 = 300.0 - 100.0 * std::exp(-0.03 / 0.04);
  EXPECT_NEAR(plant.rotor_speed()(0), after_03, 1e-9);
  plant.advance(w1, 0.04, 0.01, 1, V3(V3::Zero()));
  EXPECT_NEAR(plant.rotor_speed()(0), 300.0 - (300.0 - after_03) * std::exp(-0.01 / 0.04), 1e-9);
  configure(0.01);  // another motor, the same period as the last
  plant.advance(w1, 0.01, 0.01, 1, V3(V3::Zero()));
  EXPECT_NEAR(plant.rotor_speed()(0), 300.0 - 100.0 * std::exp(-1.0), 1e-9);
}

TEST(TruePlant, MotorLagDelaysTheClimb) {
  qf::QuadrotorParamsd nominal;
  auto climb = [&](double tm) {
    qf::TruthParams<double> t;
    t.motor_time_constant = tm;
    qf::TruePlant<double> plant;
    plant.configure(qf::draw_vehicle_truth(nominal, t, 0, 0), qf::GustParams<double>{0, 0, 0, 0}, 0.0);
    plant.reset(State::Zero());
    plant.advance(qf::RotorSpeeds<double>::Constant(nominal.hover_rotor_speed()), 0.0, 0.01, 1, V3(V3::Zero()));
    for (int k = 1; k < 20; ++k) plant.advance(qf::RotorSpeeds<double>::Constant(300.0), 0.01 * k, 0.01, 1, V3(V3::Zero()));
    return plant.state()(qf::kW);
  };
  EXPECT_GT(climb(0.0), climb(0.03) + 0.1);
  EXPECT_GT(climb(0.03), 0.0);
}

// ------------------------------------------------------------------------------------------------- drag

TEST(Drag, OpposesTheAirRelativeVelocityAndIsQuadratic) {
  const qf::detail::AttitudeTrig<double> level(State::Zero());
  const auto r = qf::rotation_from_euler(level);
  const V3 c(0.1, 0.2, 0.3);
  const V3 a1 = qf::drag_acceleration(r, V3(2.0, 0.0, 0.0), V3(V3::Zero()), c, 1.0);
  EXPECT_NEAR(a1(0), -0.1 * 2.0 * 2.0, 1e-15);
  const V3 a2 = qf::drag_acceleration(r, V3(4.0, 0.0, 0.0), V3(V3::Zero()), c, 1.0);
  EXPECT_NEAR(a2(0), 4.0 * a1(0), 1e-14);  // quadratic
  // Still air and a vehicle at rest in a 3 m/s wind: the wind pushes it along.
  const V3 a3 = qf::drag_acceleration(r, V3(V3::Zero()), V3(0.0, 3.0, 0.0), c, 2.0);
  EXPECT_NEAR(a3(1), 0.2 * 9.0 / 2.0, 1e-14);
  EXPECT_EQ(qf::drag_acceleration(r, V3(1.0, 1.0, 1.0), V3(1.0, 1.0, 1.0), c, 1.0).norm(), 0.0);
  // Body axes: yawed 90 deg, earth x is the body's -y axis, so c_y acts on it.
  State s = State::Zero();
  s(qf::kPsi) = M_PI / 2;
  const qf::detail::AttitudeTrig<double> yawed(s);
  const V3 a4 = qf::drag_acceleration(qf::rotation_from_euler(yawed), V3(2.0, 0.0, 0.0), V3(V3::Zero()), c, 1.0);
  EXPECT_NEAR(a4(0), -0.2 * 4.0, 1e-12);
  // Eq 5's thrust direction is R's third column.
  s(qf::kPhi) = 0.3;
  s(qf::kTheta) = -0.2;
  const qf::detail::AttitudeTrig<double> a(s);
  const auto rr = qf::rotation_from_euler(a);
  EXPECT_NEAR(rr(0, 2), a.spsi * a.sphi + a.cpsi * a.sth * a.cphi, 1e-15);
  EXPECT_NEAR(rr(1, 2), -a.cpsi * a.sphi + a.spsi * a.sth * a.cphi, 1e-15);
  EXPECT_NEAR((rr.transpose() * rr - qf::Matrix3<double>::Identity()).norm(), 0.0, 1e-15);
}

// -------------------------------------------------------------------------------------------------- wind

TEST(Wind, DrydenHasTheStandardsIntensitiesAndIsStationaryFromTheStart) {
  qf::WindParams<double> p;
  p.model = "dryden";
  p.mean << 5.0, 0.0, 0.0;
  p.turbulence = 1.5;
  p.altitude = 10.0;
  const double h_ft = 10.0 / 0.3048;
  const double sigma_u = 1.5 / std::pow(0.177 + 0.000823 * h_ft, 0.4);
  // Many short realisations from their initial state (stationary start) and one long one.
  std::vector<double> u0, w0, u, w;
  for (std::size_t i = 0; i < 4000; ++i) {
    qf::Wind<double> wind;
    wind.configure(p, qf::detail::vehicle_stream(9, i, qf::detail::VehiclePurpose::kWind), 0.01);
    const V3 v = wind.velocity();
    u0.push_back(v(0) - 5.0);
    w0.push_back(v(2));
  }
  qf::Wind<double> wind;
  wind.configure(p, qf::detail::vehicle_stream(9, 0, qf::detail::VehiclePurpose::kWind), 0.01);
  for (long k = 0; k < 2000000; ++k) {
    const V3 v = wind.velocity();
    u.push_back(v(0) - 5.0);
    w.push_back(v(2));
    wind.advance();
  }
  EXPECT_NEAR(mean_std(u0).second, sigma_u, 0.05 * sigma_u);
  EXPECT_NEAR(mean_std(w0).second, 1.5, 0.05 * 1.5);
  EXPECT_NEAR(mean_std(w).second, 1.5, 0.08 * 1.5);
  EXPECT_NEAR(mean_std(u).second, sigma_u, 0.15 * sigma_u);  // L_u / V = 13 s: fewer independent samples
  // The vertical scale length is the altitude: at lag T_w = L_w / V the u-like correlation has decayed.
  const long lag = std::lround((10.0 / 5.0) / 0.01);
  double c0 = 0, c1 = 0;
  for (std::size_t k = 0; k + std::size_t(lag) < w.size(); ++k) {
    c0 += w[k] * w[k];
    c1 += w[k] * w[k + std::size_t(lag)];
  }
  EXPECT_GT(c1 / c0, 0.1);
  EXPECT_LT(c1 / c0, 0.6);
}

TEST(Wind, NoneAndConstant) {
  qf::WindParams<double> p;
  qf::Wind<double> wind;
  wind.configure(p, qf::detail::Stream(1u), 0.01);
  EXPECT_EQ(wind.velocity(), V3(V3::Zero()));
  p.model = "constant";
  p.mean << 1.0, -2.0, 0.5;
  p.turbulence = 3.0;  // ignored without dryden
  wind.configure(p, qf::detail::Stream(1u), 0.01);
  wind.advance();
  EXPECT_EQ(wind.velocity(), p.mean);
}

// ------------------------------------------------------------------------------------------- rigid body

TEST(RigidBody, EulerQuaternionConversionsRoundTrip) {
  State s = State::Zero();
  s << 1, 2, 3, 0.1, 0.2, 0.3, 0.4, -0.3, 2.9, 0.5, -0.7, 1.1;
  const auto x = qf::rigid_from_state12(s);
  EXPECT_NEAR(x.segment<4>(qf::kRbQuat).norm(), 1.0, 1e-15);
  const State back = qf::state12_from_rigid(x, s(qf::kPsi));
  for (int i = 0; i < 12; ++i) EXPECT_NEAR(back(i), s(i), 1e-12) << i;
  // The quaternion's rotation is eq 5's (ZYX) rotation.
  const qf::detail::AttitudeTrig<double> a(s);
  EXPECT_NEAR((qf::rotation_from_quaternion(x) - qf::rotation_from_euler(a)).norm(), 0.0, 1e-14);
  // psi is unwrapped: near +pi, a yaw of 3.3 rad stays 3.3, not 3.3 - 2 pi.
  s(qf::kPsi) = 3.3;
  EXPECT_NEAR(qf::state12_from_rigid(qf::rigid_from_state12(s), 3.1)(qf::kPsi), 3.3, 1e-12);
  EXPECT_NEAR(qf::state12_from_rigid(qf::rigid_from_state12(s), 3.1 + 4 * M_PI)(qf::kPsi), 3.3 + 4 * M_PI, 1e-12);
}

TEST(RigidBody, FreeSpinConservesAngularMomentumAndEnergy) {
  qf::QuadrotorParamsd p;
  p.gravity = 9.81;
  qf::RigidState<double> x = qf::rigid_from_state12(State(State::Zero()));
  x.segment<3>(qf::kRbRate) << 3.0, 0.5, 2.0;  // an asymmetric tumble: gyroscopic coupling at work
  const V3 j(p.inertia_x, p.inertia_y, p.inertia_z);
  auto momentum = [&](const qf::RigidState<double>& s) {
    return V3(qf::rotation_from_quaternion(s) * j.cwiseProduct(s.segment<3>(qf::kRbRate)));
  };
  auto energy = [&](const qf::RigidState<double>& s) {
    const V3 w = s.segment<3>(qf::kRbRate);
    return 0.5 * w.dot(j.cwiseProduct(w));
  };
  const V3 l0 = momentum(x);
  const double e0 = energy(x);
  const qf::Wrench<double> free(0.0, 0.0, 0.0, 0.0);
  for (int k = 0; k < 1000; ++k) {
    qf::detail::rk4(
        x, 0.001 * k, 0.001, 1,
        [&](const qf::RigidState<double>& s, double) { return qf::rigid_body_derivative(s, free, V3(V3::Zero()), p); },
        [](qf::RigidState<double>& s) { s.segment<4>(qf::kRbQuat).normalize(); });
  }
  EXPECT_NEAR((momentum(x) - l0).norm(), 0.0, 1e-9);
  EXPECT_NEAR(energy(x), e0, 1e-9);
  EXPECT_GT((x.segment<3>(qf::kRbRate) - V3(3.0, 0.5, 2.0)).norm(), 0.1);  // the rates did change
}

TEST(RigidBody, AgreesWithEq5NearHoverAndDiffersAtLargeRates) {
  const qf::QuadrotorParamsd nominal;
  qf::TruthParams<double> rigid;
  rigid.dynamics = "rigid_body";
  auto fly = [&](const qf::TruthParams<double>& t, const State& s0, const qf::RotorSpeeds<double>& w) {
    qf::TruePlant<double> plant;
    plant.configure(qf::draw_vehicle_truth(nominal, t, 0, 0), qf::GustParams<double>{0, 0, 0, 0}, 0.0);
    plant.reset(s0);
    for (int k = 0; k < 50; ++k) plant.advance(w, 0.01 * k, 0.01, 1, V3(V3::Zero()));
    return plant.state();
  };
  // Rotor speeds off hover by `e`: the motion is first order in e, the difference of the two models second.
  const double hover = nominal.hover_rotor_speed();
  auto diff = [&](double e) {
    const qf::RotorSpeeds<double> w = hover * qf::RotorSpeeds<double>(1 + 2 * e, 1 - e, 1, 1 + e);
    State s0 = State::Zero();
    s0(qf::kZ) = 1.0;
    const State a = fly(qf::TruthParams<double>{}, s0, w), b = fly(rigid, s0, w);
    return std::make_pair((a - b).head<9>().cwiseAbs().maxCoeff(), (a - s0).head<9>().cwiseAbs().maxCoeff());
  };
  const auto [d1, moved1] = diff(4e-4);
  const auto [d2, moved2] = diff(2e-4);
  EXPECT_GT(moved1, 0.01);
  EXPECT_LT(d1, 0.01 * moved1);
  EXPECT_NEAR(moved1 / moved2, 2.0, 0.2);
  EXPECT_NEAR(d1 / d2, 4.0, 0.6);
  State s0 = State::Zero();
  const qf::RotorSpeeds<double> w = qf::RotorSpeeds<double>::Constant(hover);
  s0(qf::kPhi) = 0.5;
  s0(qf::kTheta) = 0.4;
  s0(qf::kR) = 3.0;  // spinning fast and tilted: Euler-angle rates are not body rates
  const State c = fly(qf::TruthParams<double>{}, s0, w), d = fly(rigid, s0, w);
  EXPECT_GT((c - d).segment<3>(qf::kPhi).cwiseAbs().maxCoeff(), 0.05);
}

// --------------------------------------------------------------------------------------------- sensors

TEST(Sensors, NoiseOnEveryColumnWithItsStd) {
  qf::SensorParams<double> p;
  qf::Sensors<double> off;
  off.configure(p, qf::detail::Stream(3u));
  State s = State::Constant(0.5);
  EXPECT_EQ(off.measure(s), s);
  p.position_std = 0.01;
  p.velocity_std = 0.02;
  p.attitude_std_deg = 1.0;
  p.rate_std_deg = 2.0;
  qf::Sensors<double> on;
  on.configure(p, qf::detail::Stream(3u));
  std::vector<std::vector<double>> cols(12);
  for (int k = 0; k < 40000; ++k) {
    const State m = on.measure(s);
    for (int i = 0; i < 12; ++i) cols[std::size_t(i)].push_back(m(i) - s(i));
  }
  const double want[4] = {0.01, 0.02, qf::deg_to_rad(1.0), qf::deg_to_rad(2.0)};
  for (int i = 0; i < 12; ++i) EXPECT_NEAR(mean_std(cols[std::size_t(i)]).second, want[i / 3], 0.02 * want[i / 3]) << i;
}

// ------------------------------------------------------------------------------------- whole simulations

TEST(TruthWorld, TheControllerStillAssumesTheNominalVehicle) {
  qf::TrackingScenario<double> sc;
  sc.truth.mass_scale = 1.3;
  sc.disturbance = qf::GustParams<double>{0.0, 0.0, 0.0, 0.0};
  sc.sim.duration = 20.0;
  const auto rec = qf::simulate(sc);
  const auto m = qf::tracking_metrics(rec, 0.0, 350.0);
  EXPECT_FALSE(rec.diverged);
  // The controller's commanded hover thrust is the true weight: its ESO found the extra 30 %.
  EXPECT_NEAR(m.thrust_mean_ss, 1.3 * 9.81, 0.05);
  // Measured = true without sensors.
  EXPECT_EQ(rec.measured, rec.state);
}

TEST(TruthWorld, IndependentGustsNoLongerCancelInTheFormation) {
  auto worst_rms = [](bool independent, double scale) {
    qf::FormationScenario<double> sc = qf::presets::formation_tuned();
    sc.disturbance.independent = independent;
    sc.disturbance.gust_x *= scale;
    sc.disturbance.gust_y *= scale;
    sc.disturbance.gust_z *= scale;
    sc.sim.duration = 29.0;  // not 30: the row at 30 s would belong to the next formation
    const auto rec = qf::simulate(sc);
    double worst = 0;  // the held formation of 15-29 s, its last 5 s
    for (const auto& p : qf::formation_metrics(rec, sc).pairs)
      for (const auto& iv : p.intervals)
        for (int c = 0; c < 3; ++c) worst = std::max(worst, iv.t0 >= 15.0 ? iv.axes[c].rms_last5 : 0.0);
    return worst;
  };
  // One gust for all: 5x the gust barely moves the relative error. Each its own: it does.
  const double common1 = worst_rms(false, 1.0), common5 = worst_rms(false, 5.0);
  EXPECT_LT(std::abs(common5 - common1), 0.2 * common1);
  EXPECT_GT(worst_rms(true, 5.0), 2.0 * common5);
}

TEST(TruthWorld, SensorsFeedTheControllerAndTheTruthIsRecorded) {
  qf::FormationScenario<double> sc = qf::presets::formation_tuned();
  sc.sensors.position_std = 0.01;
  sc.sim.duration = 2.0;
  sc.sim.seed = 4;
  const auto rec = qf::simulate(sc);
  const double noise = (rec.measured - rec.state).leftCols(3).array().abs().maxCoeff();
  EXPECT_GT(noise, 0.01);
  EXPECT_LT(noise, 0.07);
  EXPECT_EQ((rec.measured - rec.state).col(3).cwiseAbs().maxCoeff(), 0.0);  // no velocity noise asked
  // The same seed flies the same run; another seed another.
  EXPECT_EQ(qf::simulate(sc).state, rec.state);
  sc.sim.seed = 5;
  EXPECT_NE(qf::simulate(sc).state, rec.state);
}

TEST(TruthWorld, GroundViolationAndCollisionsAreReported) {
  qf::TrackingScenario<double> sc;
  sc.reference.position << 0.0, 0.0, 1.0;
  sc.sim.duration = 20.0;
  auto rec = qf::simulate(sc);
  EXPECT_TRUE(std::isnan(qf::tracking_metrics(rec, 0.0, 350.0).ground_violation_at));
  // After take-off, a z below 0 is reported at its first row.
  for (long k = 1500; k < rec.rows; ++k) rec.state(k, qf::kZ) = -0.01;
  EXPECT_DOUBLE_EQ(qf::tracking_metrics(rec, 0.0, 350.0).ground_violation_at, 15.0);
  // A vehicle that never lifts off is reported once it is 5 cm under the ground, not before.
  for (long k = 0; k < rec.rows; ++k) rec.state(k, qf::kZ) = k < 300 ? -0.001 * double(k) / 6.0 : -0.06;
  EXPECT_DOUBLE_EQ(qf::tracking_metrics(rec, 0.0, 350.0).ground_violation_at, 3.0);

  qf::FormationScenario<double> fsc = qf::presets::formation_tuned();
  fsc.sim.duration = 5.0;
  auto frec = qf::simulate(fsc);
  EXPECT_EQ(qf::formation_metrics(frec, fsc).collisions, 0);
  for (long k = 100; k < 110; ++k) frec.separation(k) = 0.3;
  EXPECT_EQ(qf::formation_metrics(frec, fsc).collisions, 10);
  fsc.sim.collision_distance = 0.2;
  EXPECT_EQ(qf::formation_metrics(frec, fsc).collisions, 0);
}

TEST(TruthWorld, EveryEffectAtOnceStaysFiniteAndDeterministicOnAnyThreadCount) {
  std::vector<qf::FormationScenario<double>> runs(4, qf::presets::formation_tuned());
  for (std::size_t i = 0; i < runs.size(); ++i) {
    auto& sc = runs[i];
    sc.truth.mass_scale = 1.1;
    sc.truth.spread = 0.1;
    sc.truth.motor_time_constant = 0.02;
    sc.truth.drag << 0.1, 0.1, 0.1;
    sc.truth.dynamics = i % 2 ? "rigid_body" : "paper";
    sc.wind.model = "dryden";
    sc.wind.turbulence = 0.77;
    sc.sensors.position_std = 0.005;
    sc.sensors.attitude_std_deg = 0.2;
    sc.disturbance.independent = true;
    sc.sim.duration = 10.0;
    sc.sim.seed = static_cast<long long>(i);
    ASSERT_FALSE(sc.validate());
  }
  const auto one = qf::summarize_batch(runs, 1);
  const auto two = qf::summarize_batch(runs, 2);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    EXPECT_FALSE(one[i].diverged);
    EXPECT_EQ(one[i].metrics.min_separation, two[i].metrics.min_separation);
    EXPECT_EQ(one[i].metrics.pairs[0].intervals[0].axes[0].rms_last5, two[i].metrics.pairs[0].intervals[0].axes[0].rms_last5);
    const auto rec = qf::simulate(runs[i]);
    EXPECT_TRUE(rec.state.topRows(rec.rows).allFinite());
  }
}
