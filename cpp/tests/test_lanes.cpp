// Issue 13, item 5: vehicles in SIMD lanes. Lanes<N>'s operations against the scalar ones they stand for
// (NaN and signed zeros included), simd::sincos against std::sin and std::cos, and TrackingLanes against N
// TrackingController<double> flying the same vehicles, whole runs, with hostile lanes among healthy ones.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "quadform/control/tracking_controller.hpp"
#include "quadform/control/tracking_lanes.hpp"
#include "quadform/plant/quadrotor.hpp"
#include "quadform/sim/presets.hpp"
#include "quadform/sim/tracking_sim.hpp"
#include "quadform/simd/lanes.hpp"

namespace qf = quadform;
namespace simd = quadform::simd;

// Built a second time with -mavx2 -mfma (quadform_lanes_avx2_tests): there, a core without them skips.
#if defined(__AVX2__) && defined(__GNUC__)
#define QUADFORM_NEEDS_THE_BUILDS_ISA()                                                 \
  if (!__builtin_cpu_supports("avx2") || !__builtin_cpu_supports("fma")) GTEST_SKIP() \
      << "this core has no AVX2 and FMA"
#else
#define QUADFORM_NEEDS_THE_BUILDS_ISA() (void)0
#endif

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

/// Distance in units in the last place of the expected value (0 when both are the same NaN-ness).
double ulps(double got, double want) {
  if (std::isnan(got) || std::isnan(want)) return std::isnan(got) == std::isnan(want) ? 0.0 : kInf;
  if (got == want) return 0.0;
  const double ulp = std::abs(std::nextafter(want, kInf) - want);
  return std::abs(got - want) / ulp;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0 || (std::isnan(a) && std::isnan(b)); }

template <int N>
qf::Lanes<N> lanes_of(const std::vector<double>& x, std::size_t at) {
  qf::Lanes<N> r;
  for (int l = 0; l < N; ++l) r[l] = x[(at + std::size_t(l)) % x.size()];
  return r;
}

}  // namespace

// GIVEN hostile values (NaN, +-inf, +-0, the extremes, subnormals) in every lane position, WHEN each lane
// operation runs, THEN every lane is bit for bit the scalar operation it stands for (std::min, std::max and
// std::clamp with their NaN rules, std::copysign, std::abs, std::sqrt, quadform::sign, std::isfinite).
TEST(Lanes, EveryLaneIsTheScalarOperationBitForBit) {
  QUADFORM_NEEDS_THE_BUILDS_ISA();
  const std::vector<double> v = {0.0, -0.0, 1.5, -2.25, kNan, kInf, -kInf, 1e-310, -1e-310,
                                 std::numeric_limits<double>::max(), -std::numeric_limits<double>::max(), 3.0,
                                 -7.0, 0.5, 1e300};
  for (std::size_t a = 0; a < v.size(); ++a) {
    for (std::size_t b = 0; b < v.size(); ++b) {
      const auto x = lanes_of<4>(v, a), y = lanes_of<4>(v, b), z = lanes_of<4>(v, a + b);
      const auto add = x + y, sub = x - y, mul = x * y, div = x / y, neg = -x;
      const auto mn = simd::min(x, y), mx = simd::max(x, y), cl = simd::clamp(x, qf::Lanes<4>(-1.0), y);
      const auto cs = simd::copysign(x, y), ab = simd::abs(x), sq = simd::sqrt(x), sg = simd::sign(x);
      const auto fin = simd::isfinite(x), lt = x < y, le = x <= y, ne = x != y;
      const auto sel = simd::select(lt, x, z);
      for (int l = 0; l < 4; ++l) {
        const double xs = x[l], ys = y[l], zs = z[l];
        SCOPED_TRACE(testing::Message() << "x = " << xs << ", y = " << ys << ", lane " << l);
        EXPECT_TRUE(same_bits(add[l], xs + ys));
        EXPECT_TRUE(same_bits(sub[l], xs - ys));
        EXPECT_TRUE(same_bits(mul[l], xs * ys));
        EXPECT_TRUE(same_bits(div[l], xs / ys));
        EXPECT_TRUE(same_bits(neg[l], -xs));
        EXPECT_TRUE(same_bits(mn[l], std::min(xs, ys)));
        EXPECT_TRUE(same_bits(mx[l], std::max(xs, ys)));
        if (!(ys < -1.0)) {  // std::clamp needs lo <= hi
          EXPECT_TRUE(same_bits(cl[l], std::clamp(xs, -1.0, ys)));
        }
        EXPECT_TRUE(same_bits(cs[l], std::copysign(xs, ys)));
        EXPECT_TRUE(same_bits(ab[l], std::abs(xs)));
        EXPECT_TRUE(same_bits(sq[l], std::sqrt(xs)));
        EXPECT_TRUE(same_bits(sg[l], qf::sign(xs)));
        EXPECT_EQ(fin[l], std::isfinite(xs));
        EXPECT_EQ(lt[l], xs < ys);
        EXPECT_EQ(le[l], xs <= ys);
        EXPECT_EQ(ne[l], xs != ys);
        EXPECT_TRUE(same_bits(sel[l], xs < ys ? xs : zs));
      }
      EXPECT_EQ(simd::any(lt), lt[0] || lt[1] || lt[2] || lt[3]);
      EXPECT_EQ(simd::all(lt), lt[0] && lt[1] && lt[2] && lt[3]);
    }
  }
}

// GIVEN 400,000 arguments over +-1e5 rad (dense near 0 and near multiples of pi/2, where the reduction loses
// the most), and lanes holding NaN, +-inf or a far argument beside ordinary ones, WHEN simd::sincos runs on
// lanes of 2 and 4, THEN every sine and cosine is within 2 ulp of std::sin and std::cos, and a NaN, an infinity
// or a far lane gives exactly what std::sin and std::cos give.
TEST(Lanes, SinCosAreWithinTwoUlpOfTheStandardLibrary) {
  QUADFORM_NEEDS_THE_BUILDS_ISA();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> wide(-1e5, 1e5), narrow(-4.0, 4.0), tiny(-1e-6, 1e-6);
  std::uniform_int_distribution<int> k(-60000, 60000);
  double worst = 0.0;
  for (int n = 0; n < 100000; ++n) {
    qf::Lanes<4> x;
    x[0] = wide(rng);
    x[1] = narrow(rng);
    x[2] = k(rng) * 1.5707963267948966 + tiny(rng);
    x[3] = tiny(rng);
    qf::Lanes<4> s, c;
    simd::sincos(x, &s, &c);
    for (int l = 0; l < 4; ++l) {
      worst = std::max({worst, ulps(s[l], std::sin(x[l])), ulps(c[l], std::cos(x[l]))});
    }
  }
  EXPECT_LE(worst, 2.0);
  RecordProperty("worst_ulp", (testing::Message() << worst).GetString());
  // Within a few ulp of a multiple of pi/2 the result is tiny and the reduction's own error (pi/2 in three
  // parts) is what is left: there the bound is 1e-29 absolute (measured: up to tens of ulp of results near 1e-19).
  double worst_near = 0.0;
  for (int n = 0; n < 20000; ++n) {
    qf::Lanes<4> x;
    for (int l = 0; l < 4; ++l) {
      double v = k(rng) * 1.5707963267948966;
      for (int u = 0; u < (n + l) % 4; ++u) v = std::nextafter(v, l % 2 ? kInf : -kInf);
      x[l] = v;
    }
    qf::Lanes<4> s, c;
    simd::sincos(x, &s, &c);
    for (int l = 0; l < 4; ++l) {
      const double es = std::sin(x[l]), ec = std::cos(x[l]);
      EXPECT_TRUE(ulps(s[l], es) <= 2.0 || std::abs(s[l] - es) <= 1e-29) << x[l];
      EXPECT_TRUE(ulps(c[l], ec) <= 2.0 || std::abs(c[l] - ec) <= 1e-29) << x[l];
      if (ulps(s[l], es) > 2.0) worst_near = std::max(worst_near, std::abs(s[l] - es));
      if (ulps(c[l], ec) > 2.0) worst_near = std::max(worst_near, std::abs(c[l] - ec));
    }
  }
  RecordProperty("worst_near_multiples", (testing::Message() << worst_near).GetString());
  // sin(+-0) = +-0 bit for bit; a lane's result never depends on its neighbours (a far or NaN neighbour
  // sends only itself to libm).
  qf::Lanes<4> zeros, s0, c0;
  zeros[0] = -0.0;
  zeros[1] = 0.0;
  zeros[2] = 1.0;
  zeros[3] = -1.0;
  simd::sincos(zeros, &s0, &c0);
  EXPECT_TRUE(std::signbit(s0[0]) && s0[0] == 0.0);
  EXPECT_TRUE(!std::signbit(s0[1]) && s0[1] == 0.0);
  for (double neighbour : {kNan, kInf, 2e5, 1e300}) {
    qf::Lanes<2> alone(0.7), mixed(0.7), sa, ca, sm, cm;
    mixed[1] = neighbour;
    simd::sincos(alone, &sa, &ca);
    simd::sincos(mixed, &sm, &cm);
    EXPECT_TRUE(same_bits(sa[0], sm[0]) && same_bits(ca[0], cm[0])) << neighbour;
  }
  const std::vector<double> hostile = {kNan, kInf, -kInf, 2e5, -1e300, 0.0, -0.0, 1.0};
  for (std::size_t a = 0; a < hostile.size(); ++a) {
    const auto x = lanes_of<2>(hostile, a);
    qf::Lanes<2> s, c;
    simd::sincos(x, &s, &c);
    for (int l = 0; l < 2; ++l) {
      EXPECT_LE(ulps(s[l], std::sin(x[l])), 2.0) << x[l];
      EXPECT_LE(ulps(c[l], std::cos(x[l])), 2.0) << x[l];
      if (!std::isfinite(x[l]) || std::abs(x[l]) > 1e5) {
        EXPECT_TRUE(same_bits(s[l], std::sin(x[l])));
        EXPECT_TRUE(same_bits(c[l], std::cos(x[l])));
      }
    }
  }
}

namespace {

/// N vehicles of Simulation 1's family, each its own start and setpoint: TrackingLanes<N> and N scalar
/// controllers side by side, on the same plant (eq 5, RK4, the scenario's gusts).
template <int N>
struct SideBySide {
  using L = qf::Lanes<N>;
  qf::TrackingScenario<double> sc;
  qf::Quadrotor<double> plant{sc.plant};
  qf::TrackingLanes<N> lanes;
  qf::State12<L> S;
  qf::TrackingSetpoint<L> SP;
  qf::TrackingController<double> ctrl[N];
  qf::State12<double> s[N];
  qf::State12<double> off[N];  ///< added to the true state to give the measurement (a sensor fault)
  qf::TrackingSetpoint<double> sp[N];
  qf::Vector3<double> base[N];  ///< a fed-forward trajectory's position and yaw at t = 0
  double base_yaw[N] = {};
  int invalid[N] = {}, rejected[N] = {}, reinitialised[N] = {};  ///< steps with each flag, per lane
  /// A lane whose scalar vehicle has diverged (is_diverged: the verdict that ends a run): no longer compared. A
  /// tumbling vehicle's flight is chaotic; any two roundings of it part.
  bool gone[N] = {};
  int gone_at[N] = {};
  int gone_count() const {
    int n = 0;
    for (bool g : gone) n += g;
    return n;
  }

  explicit SideBySide(bool feedforward) {
    EXPECT_FALSE(lanes.configure(sc.plant, sc.control, sc.sim.control_period));
    SP.feedforward = feedforward;
    for (int l = 0; l < N; ++l) {
      off[l].setZero();
      s[l] = sc.initial.state();
      s[l](qf::kX) += 0.4 * l;
      s[l](qf::kY) -= 0.3 * l;
      s[l](qf::kPsi) += 0.5 * l - 1.0;  // yaw errors of either sign, beyond pi for the last lanes
      s[l](qf::kP) += 0.05 * l;
      sp[l].position = sc.reference.position + qf::Vector3<double>(0.5 * l, -0.2 * l, 0.1 * l);
      sp[l].yaw = qf::deg_to_rad(sc.reference.psi_deg) + 2.0 * l;
      sp[l].feedforward = feedforward;
      if (feedforward) {
        // A trajectory fed forward: a ramp at this velocity and yaw rate (step() moves it), starting near the
        // vehicle. (Fed-forward steps of a metre or more put Table 1's controller into a limit cycle of
        // several metres, the attitude TDs' rate limits acting as a lag: a chaotic flight, in which any two
        // roundings part, whatever computes them.)
        sp[l].velocity = qf::Vector3<double>(0.1 * l, -0.05 * l, 0.02);
        sp[l].yaw_rate = 0.05 * (l - 1);
        base[l] = s[l].template head<3>() + qf::Vector3<double>(0.2, -0.1 * l, 0.3);
        base_yaw[l] = s[l](qf::kPsi) + 0.2 * (l - 1.5);
        sp[l].position = base[l];
        sp[l].yaw = base_yaw[l];
      }
      ctrl[l].configure(sc.plant, sc.control, sc.sim.control_period);
      ctrl[l].reset(s[l]);
      put(l);
    }
    lanes.reset(S);
  }
  void put(int l) {
    for (int i = 0; i < 12; ++i) S(i)[l] = s[l](i);
    put_setpoint(l);
  }
  void put_setpoint(int l) {
    for (int i = 0; i < 3; ++i) {
      SP.position(i)[l] = sp[l].position(i);
      SP.velocity(i)[l] = sp[l].velocity(i);
      SP.acceleration(i)[l] = sp[l].acceleration(i);
    }
    SP.yaw[l] = sp[l].yaw;
    SP.yaw_rate[l] = sp[l].yaw_rate;
    SP.yaw_acceleration[l] = sp[l].yaw_acceleration;
  }
  /// One period of both; returns the largest difference over the lanes (of states and rotor speeds, relative
  /// beyond 1) and checks the flags.
  double step(int k) {
    for (int l = 0; l < N && SP.feedforward; ++l) {
      sp[l].position = base[l] + sp[l].velocity * (k * 0.01);
      sp[l].yaw = base_yaw[l] + sp[l].yaw_rate * (k * 0.01);
      put_setpoint(l);
    }
    qf::State12<L> measured = S;
    for (int l = 0; l < N; ++l) {
      for (int i = 0; i < 12; ++i) measured(i)[l] += off[l](i);
    }
    const auto out = lanes.step(measured, SP);
    plant.integrate(S, out.rotor_speed, k * 0.01, 0.01, 1, sc.disturbance);
    double worst = 0.0;
    for (int l = 0; l < N; ++l) {
      const auto o = ctrl[l].step(qf::State12<double>(s[l] + off[l]), sp[l]);
      plant.integrate(s[l], o.rotor_speed, k * 0.01, 0.01, 1, sc.disturbance);
      if (gone[l]) continue;
      gone[l] = qf::detail::all_finite(sp[l].position) && qf::is_diverged(s[l], sp[l].position);
      if (gone[l]) gone_at[l] = k;
      EXPECT_EQ(out.valid[l], o.valid) << "step " << k << " lane " << l;
      invalid[l] += !out.valid[l];
      rejected[l] += out.rejected[std::size_t(l)] != 0;
      reinitialised[l] += out.reinitialised[l];
      EXPECT_EQ(out.saturated[l], o.saturated) << "step " << k << " lane " << l;
      EXPECT_EQ(out.reinitialised[l], o.reinitialised) << "step " << k << " lane " << l;
      EXPECT_EQ(out.rejected[std::size_t(l)], o.rejected) << "step " << k << " lane " << l;
      for (int i = 0; i < 4; ++i) {  // relative: rotor speeds are hundreds of rad/s
        const double w = o.rotor_speed(i);
        worst = std::max(worst, std::abs(out.rotor_speed(i)[l] - w) / std::max(1.0, std::abs(w)));
      }
      for (int i = 0; i < 12; ++i) {  // relative beyond 1 (a lane may fly far after a fault)
        const double d = std::abs(S(i)[l] - s[l](i)) / std::max(1.0, std::abs(s[l](i)));
        worst = std::max(worst, std::isnan(d) ? kInf : d);
      }
    }
    return worst;
  }
};

}  // namespace

// GIVEN four vehicles with different starts, setpoints and yaw errors, arranged and fed forward, WHEN
// TrackingLanes<4> and four TrackingController<double> fly them for Simulation 1's 30 s, THEN every lane's
// validity, saturation, gate and re-initialisation flags are the scalar controller's at every step, and its
// states and rotor speeds (relative) agree to 1e-11: the lanes' sines differ from libm's by an ulp or two, and
// with -mavx2 the scalar Eigen products sum in another order. Measured 6e-15 (arranged) and 3e-13 (fed
// forward) in the default build, 7e-15 and 7e-13 with -mavx2 -mfma.
TEST(TrackingLanes, EachLaneFliesAsItsOwnTrackingController) {
  QUADFORM_NEEDS_THE_BUILDS_ISA();
  for (bool feedforward : {false, true}) {
    SideBySide<4> run(feedforward);
    double worst = 0.0;
    for (int k = 0; k < 3000; ++k) worst = std::max(worst, run.step(k));
    EXPECT_LE(worst, 1e-11) << "feedforward " << feedforward;
    EXPECT_EQ(run.gone_count(), 0);  // every lane compared to the end
    RecordProperty(feedforward ? "worst_feedforward" : "worst_arranged", (testing::Message() << worst).GetString());
  }
}

// GIVEN a run of four lanes, WHEN lane 2's measurement is NaN for 3 steps, lane 1's setpoint is infinite for
// 2, lane 3 is measured 5 m off for 30 steps (the gate rejects 20, then re-initialises) and lane 0 is measured
// at 1e307 m/s for 25 steps (rejected, then accepted: its wrench overflows), THEN each lane does at every step
// what its own TrackingController does with the same input (valid, saturated, rejected, re-initialised; the
// safe command), the other lanes are bit for bit those of a run without the faults, and every lane's state
// goes on agreeing with its scalar controller's to 1e-10.
TEST(TrackingLanes, AHostileLaneNeitherStopsNorTouchesItsNeighbours) {
  QUADFORM_NEEDS_THE_BUILDS_ISA();
  SideBySide<4> faulty(false), clean(false);
  double worst = 0.0;
  for (int k = 0; k < 1500; ++k) {
    faulty.off[2](qf::kZ) = (k >= 400 && k < 403) ? kNan : 0.0;
    faulty.sp[1].position(qf::kX) = (k >= 500 && k < 502) ? kInf : clean.sp[1].position(qf::kX);
    faulty.put_setpoint(1);
    faulty.off[3](qf::kX) = (k >= 600 && k < 630) ? 5.0 : 0.0;
    faulty.off[0](qf::kW) = (k >= 700 && k < 725) ? 1e307 : 0.0;
    worst = std::max(worst, faulty.step(k));
    clean.step(k);
    for (int l = 0; l < 4; ++l) {
      const bool touched = (l == 2 && k >= 400) || (l == 1 && k >= 500) || (l == 3 && k >= 600) ||
                           (l == 0 && k >= 700);
      if (touched) continue;
      for (int i = 0; i < 12; ++i) {
        ASSERT_TRUE(same_bits(faulty.S(i)[l], clean.S(i)[l])) << "step " << k << " lane " << l << " state " << i;
      }
    }
  }
  EXPECT_LE(worst, 1e-10);  // measured 2e-12 (default build), 5e-12 (-mavx2 -mfma): lane 0 flies saturated
  RecordProperty("worst", (testing::Message() << worst).GetString());
  // The faults took the paths they were meant to (counted on the lanes' flags, equal to the scalar ones).
  EXPECT_EQ(faulty.invalid[2], 3);
  EXPECT_EQ(faulty.invalid[1], 2);
  EXPECT_GE(faulty.rejected[3], 20);
  EXPECT_GE(faulty.reinitialised[3], 1);
  EXPECT_GE(faulty.invalid[0], 1);  // the overflow
  EXPECT_GE(faulty.reinitialised[0], 1);
  for (int l = 0; l < 4; ++l) EXPECT_EQ(clean.invalid[l], 0);
  EXPECT_EQ(faulty.gone_count(), 0);  // every lane compared to the end
}

// GIVEN a configuration that is not the ADRC one, or is invalid, WHEN TrackingLanes is configured, THEN it is
// refused with one line naming the field, and the previous configuration stays.
TEST(TrackingLanes, OnlyTheAdrcControllerFliesInLanes) {
  QUADFORM_NEEDS_THE_BUILDS_ISA();
  qf::TrackingLanes<2> lanes;
  qf::TrackingScenario<double> sc;
  auto p = sc.control;
  p.kind = "pid";
  const auto err = lanes.configure(sc.plant, p, 0.01);
  ASSERT_TRUE(err);
  EXPECT_NE(err->what().find("control.kind"), std::string::npos) << err->what();
  EXPECT_NE(err->what().find("adrc"), std::string::npos) << err->what();
  p.kind = "adrc";
  p.outer.k_x1 = -1.0;
  const auto bad = lanes.configure(sc.plant, p, 0.01);
  ASSERT_TRUE(bad);
  EXPECT_NE(bad->what().find("k_x1"), std::string::npos) << bad->what();
}

// GIVEN a reset whose lane 1 is not finite, WHEN the lanes step, THEN lane 1 gives the safe command with
// valid = false until a finite reset, lane 0 flies (valid), and a later finite reset brings lane 1 in.
TEST(TrackingLanes, ALaneResetOnANonFiniteStateWaitsForAFiniteOne) {
  QUADFORM_NEEDS_THE_BUILDS_ISA();
  qf::TrackingScenario<double> sc;
  qf::TrackingLanes<2> lanes;
  ASSERT_FALSE(lanes.configure(sc.plant, sc.control, 0.01));
  qf::State12<qf::Lanes<2>> s;
  const qf::State12<double> s0 = sc.initial.state();
  for (int i = 0; i < 12; ++i) s(i) = qf::Lanes<2>(s0(i));
  s(qf::kPhi)[1] = kNan;
  const auto reset = lanes.reset(s);
  EXPECT_TRUE(reset[0]);
  EXPECT_FALSE(reset[1]);
  s(qf::kPhi)[1] = 0.0;
  qf::TrackingSetpoint<qf::Lanes<2>> sp;
  const auto out = lanes.step(s, sp);
  EXPECT_TRUE(out.valid[0]);
  EXPECT_FALSE(out.valid[1]);
  const auto safe = qf::Mixer<double>::safe_rotor_speeds(sc.plant);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(out.rotor_speed(i)[1], safe(i));
  // Lane 0 is bit for bit what it is beside a lane that was reset on a finite state.
  qf::TrackingLanes<2> healthy;
  ASSERT_FALSE(healthy.configure(sc.plant, sc.control, 0.01));
  healthy.reset(s);
  const auto beside = healthy.step(s, sp);
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(same_bits(out.rotor_speed(i)[0], beside.rotor_speed(i)[0]));
  EXPECT_TRUE(lanes.reset(s)[1]);
  EXPECT_TRUE(lanes.step(s, sp).valid[1]);
}

// GIVEN four lanes flown beside four scalar controllers, WHEN lanes 1-3 meet random hostile input lasting 1-40
// steps, overlapping (a NaN or infinite measurement or setpoint, a measurement of 1e307, a 5 m measurement
// offset, a yaw measured a turn off, as a sensor that wraps it), THEN every lane's flags are its scalar
// controller's at every step, states and rotor speeds agree to 1e-7 (relative beyond 1; measured 4e-8, 8e-9
// with AVX2: the faults' saturated transients part the roundings), and lane 0, always healthy, is bit for bit
// lane 0 of a run in which no lane met anything.
TEST(TrackingLanes, FuzzedHostileLanesAgreeWithTheirScalarControllersAndLeaveLaneZeroAlone) {
  QUADFORM_NEEDS_THE_BUILDS_ISA();
  SideBySide<4> faulty(false), clean(false);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  // Per lane, a measurement fault and a setpoint fault, each lasting 1-40 steps, that may overlap.
  struct Fault {
    int left = 0, kind = 0, field = 0;
  };
  Fault meas[4], setp[4];
  double worst = 0.0;
  for (int k = 0; k < 3000; ++k) {
    for (int l = 1; l < 4; ++l) {
      if (meas[l].left == 0 && u(rng) < 0.04) {
        meas[l] = {1 + int(u(rng) * 40.0), int(u(rng) * 5.0), int(u(rng) * 12.0)};
        // A measurement of 1e307 for fewer steps than the gate's reinit_after (20) is always rejected; one the
        // gate gives in to puts 1e307 into the predictions, where the two roundings decide which products
        // overflow (the hostile test above flies that once, deterministically).
        if (meas[l].kind == 1) meas[l].left = 1 + meas[l].left % 15;
      }
      if (setp[l].left == 0 && u(rng) < 0.02) setp[l] = {1 + int(u(rng) * 10.0), int(u(rng) * 2.0), int(u(rng) * 3.0)};
      faulty.off[l].setZero();
      faulty.sp[l].position = clean.sp[l].position;
      if (meas[l].left > 0) {
        --meas[l].left;
        const int f = meas[l].field;
        if (meas[l].kind == 0) faulty.off[l](f) = kNan;
        if (meas[l].kind == 1) faulty.off[l](f) = 1e307;
        if (meas[l].kind == 2) faulty.off[l](qf::kX) = 5.0;
        if (meas[l].kind == 3) faulty.off[l](qf::kPsi) = (f % 2 ? -6.283185307179586 : 6.283185307179586);
        if (meas[l].kind == 4) faulty.off[l](f) = (f % 2 ? -kInf : kInf);
      }
      if (setp[l].left > 0) {
        --setp[l].left;
        faulty.sp[l].position(setp[l].field) = setp[l].kind ? kInf : kNan;
      }
      faulty.put_setpoint(l);
    }
    worst = std::max(worst, faulty.step(k));
    clean.step(k);
    for (int i = 0; i < 12; ++i) {
      ASSERT_TRUE(same_bits(faulty.S(i)[0], clean.S(i)[0])) << "step " << k << " state " << i;
    }
  }
  EXPECT_LE(worst, 1e-7);
  RecordProperty("worst", (testing::Message() << worst).GetString());
  int hostile = 0;
  for (int l = 1; l < 4; ++l) hostile += faulty.invalid[l] + faulty.rejected[l] + faulty.reinitialised[l];
  EXPECT_GT(hostile, 100);  // the faults reached the paths they were meant for
  EXPECT_EQ(faulty.invalid[0] + faulty.rejected[0], 0);
  RecordProperty("lanes_diverged", faulty.gone_count());
  for (int l = 1; l < 4; ++l) EXPECT_TRUE(!faulty.gone[l] || faulty.gone_at[l] > 1000) << "lane " << l;
}

// GIVEN a lane whose gate would reject its stand-in (its last used state climbs at 500 m/s, 5 m a period) and
// whose setpoint is NaN, WHEN the lanes step, THEN that lane reports what its TrackingController reports for an
// invalid step: no rejections, no re-initialisation, valid = false.
TEST(TrackingLanes, AnInvalidLaneReportsNoRejectionsOfItsStandIn) {
  QUADFORM_NEEDS_THE_BUILDS_ISA();
  qf::TrackingScenario<double> sc;
  qf::TrackingLanes<2> lanes;
  qf::TrackingController<double> ctrl;
  ASSERT_FALSE(lanes.configure(sc.plant, sc.control, 0.01));
  ctrl.configure(sc.plant, sc.control, 0.01);
  qf::State12<double> s = sc.initial.state();
  s(qf::kW) = 500.0;
  qf::State12<qf::Lanes<2>> S;
  for (int i = 0; i < 12; ++i) S(i) = qf::Lanes<2>(s(i));
  lanes.reset(S);
  ctrl.reset(s);
  qf::TrackingSetpoint<qf::Lanes<2>> SP;
  qf::TrackingSetpoint<double> sp;
  SP.position(qf::kX)[1] = kNan;
  sp.position(qf::kX) = kNan;
  const auto out = lanes.step(S, SP);
  const auto o = ctrl.step(s, sp);
  EXPECT_FALSE(out.valid[1]);
  EXPECT_EQ(out.rejected[1], o.rejected);
  EXPECT_EQ(out.reinitialised[1], o.reinitialised);
  EXPECT_TRUE(out.valid[0]);
  EXPECT_NE(out.rejected[0], 0);  // lane 0, the same state with a finite setpoint: its gate does reject
}

// GIVEN two lanes measured at z = 0 while claiming w = 500 m/s (every period the gate rejects z: it predicted
// 5 m higher), WHEN at the 21st step lane 1's setpoint is NaN, THEN lane 0's gate gives in (re-initialises) and
// lane 1, invalid, reports no re-initialisation and no rejection, as its TrackingController does.
TEST(TrackingLanes, AnInvalidLaneReportsNoReinitialisationOfItsStandIn) {
  QUADFORM_NEEDS_THE_BUILDS_ISA();
  qf::TrackingScenario<double> sc;
  qf::TrackingLanes<2> lanes;
  ASSERT_FALSE(lanes.configure(sc.plant, sc.control, 0.01));
  qf::State12<double> s = sc.initial.state();
  s(qf::kW) = 500.0;
  qf::State12<qf::Lanes<2>> S;
  for (int i = 0; i < 12; ++i) S(i) = qf::Lanes<2>(s(i));
  lanes.reset(S);
  qf::TrackingSetpoint<qf::Lanes<2>> SP;
  for (int k = 0; k < sc.control.gate.reinit_after; ++k) {
    const auto out = lanes.step(S, SP);
    ASSERT_NE(out.rejected[0], 0) << k;
    ASSERT_FALSE(out.reinitialised[0]) << k;
  }
  SP.position(qf::kX)[1] = kNan;
  const auto out = lanes.step(S, SP);
  EXPECT_TRUE(out.reinitialised[0]);  // the path is reached: lane 0 re-initialises
  EXPECT_FALSE(out.valid[1]);
  EXPECT_FALSE(out.reinitialised[1]);
  EXPECT_EQ(out.rejected[1], 0);
}
