// ADRC building blocks: fal (eq 8), fhan (fst of eq 11), the TD (eq 11), the ESOs (eq 8, 23, 27).
#include <cmath>
#include <limits>
#include <random>

#include <Eigen/LU>

#include <gtest/gtest.h>

#include "quadform/adrc/eso2.hpp"
#include "quadform/adrc/eso3.hpp"
#include "quadform/adrc/fal.hpp"
#include "quadform/adrc/fhan.hpp"
#include "quadform/adrc/tracking_differentiator.hpp"

namespace qf = quadform;

TEST(Fal, IsOdd) {
  for (double e : {0.001, 0.1, 0.5, 0.7, 3.0, 100.0}) {
    for (double alpha : {0.25, 0.5, 0.75, 1.0}) {
      EXPECT_DOUBLE_EQ(qf::fal(-e, alpha, 0.5), -qf::fal(e, alpha, 0.5));
    }
  }
  EXPECT_EQ(qf::fal(0.0, 0.5, 0.5), 0.0);
}

// Erratum 5: the printed eq 8 is garbled; Han's fal is continuous at |e| = delta, where both branches give
// delta^alpha.
TEST(Fal, ContinuousAtDeltaErratum5) {
  for (double delta : {0.005, 0.2, 0.5}) {
    for (double alpha : {0.25, 0.65, 0.75}) {
      const double inside = qf::fal(delta, alpha, delta);
      const double outside = qf::fal(std::nextafter(delta, 1e9), alpha, delta);
      EXPECT_NEAR(inside, std::pow(delta, alpha), 1e-12);
      EXPECT_NEAR(outside, inside, 1e-12);
    }
  }
  EXPECT_NEAR(qf::fal(4.0, 0.5, 0.5), 2.0, 1e-15);           // |e|^alpha outside
  EXPECT_NEAR(qf::fal(0.25, 0.5, 0.5), 0.25 / std::sqrt(0.5), 1e-15);  // e / delta^(1-alpha) inside
}

namespace {
// The other published form of fhan (Han 2009), written with fsg and d = r h0^2.
double fsg(double x, double d) { return (qf::sign(x + d) - qf::sign(x - d)) / 2.0; }
double fhan_fsg(double x1, double x2, double r, double h0) {
  const double d = r * h0 * h0;
  const double a0 = h0 * x2;
  const double y = x1 + a0;
  const double a1 = std::sqrt(d * (d + 8.0 * std::abs(y)));
  const double a2 = a0 + qf::sign(y) * (a1 - d) / 2.0;
  const double a = (a0 + y) * fsg(y, d) + a2 * (1.0 - fsg(y, d));
  return -r * (a / d) * fsg(a, d) - r * qf::sign(a) * (1.0 - fsg(a, d));
}
// The textbook form with d = r h0, d0 = h0 d, as fhan.hpp's note prints it (the library evaluates it
// divided by d).
double fhan_textbook(double x1, double x2, double r, double h0) {
  const double d = r * h0, d0 = h0 * d;
  const double y = x1 + h0 * x2;
  const double a = std::abs(y) > d0 ? x2 + (std::sqrt(d * d + 8.0 * r * std::abs(y)) - d) / 2.0 * qf::sign(y)
                                    : x2 + y / h0;
  return std::abs(a) > d ? -r * qf::sign(a) : -r * a / d;
}
}  // namespace

TEST(Fhan, EqualsBothPublishedFormsOnRandomPoints) {
  // The textbook form to rounding (the library evaluates it divided by d); the fsg form, a different sequence
  // of operations around the zone boundaries, to 1e-9 r.
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> x(-5.0, 5.0), logr(-2.0, 2.0), h0(0.005, 0.2);
  for (int i = 0; i < 200000; ++i) {
    const double r = std::pow(10.0, logr(rng));
    // Scale the points so that both the linear and the saturated zones are visited.
    const double scale = std::pow(10.0, logr(rng) - 1.0);
    const double a = x(rng) * scale, b = x(rng) * scale, hh = h0(rng);
    const double f = qf::fhan(a, b, r, hh);
    ASSERT_NEAR(f, fhan_textbook(a, b, r, hh), 1e-13 * r) << "x1=" << a << " x2=" << b << " r=" << r << " h0=" << hh;
    ASSERT_NEAR(f, fhan_fsg(a, b, r, hh), 1e-9 * r) << "x1=" << a << " x2=" << b << " r=" << r << " h0=" << hh;
    ASSERT_LE(std::abs(f), r);  // -r u with u clamped to [-1, 1]: the bound holds exactly
  }
  // On the zone boundaries: |y| = d0 (linear side) and |a| = d (the clamp is the identity there).
  const double r = 0.5, hh = 0.05, d = r * hh, d0 = hh * d;
  EXPECT_NEAR(qf::fhan(d0, 0.0, r, hh), fhan_textbook(d0, 0.0, r, hh), 1e-15);
  EXPECT_NEAR(qf::fhan(0.0, d, r, hh), fhan_textbook(0.0, d, r, hh), 1e-15);
  EXPECT_TRUE(std::isnan(qf::fhan(std::nan(""), 0.0, r, hh)));  // NaN in, NaN out: the TD refuses it first
}

TEST(TrackingDifferentiator, ConvergesToAStepWithZeroRateAndBoundedAcceleration) {
  qf::TdParams<double> p{2.0, 0.05, 0.01};
  qf::TrackingDifferentiatord td(p);
  td.reset(0.0);
  double max_acc = 0.0, max_rate = 0.0;
  for (int k = 0; k < 500; ++k) {
    td.step(3.0);
    max_acc = std::max(max_acc, std::abs(td.acceleration()));
    max_rate = std::max(max_rate, td.x2());
  }
  EXPECT_NEAR(td.x1(), 3.0, 1e-6);
  EXPECT_NEAR(td.x2(), 0.0, 1e-6);
  EXPECT_LE(max_acc, 2.0 + 1e-12);
  // Time-optimal with acceleration bound r: peak rate at most sqrt(r * 3) (accelerate half-way, then brake);
  // the discrete filter (h0) rounds the corner a little.
  EXPECT_LE(max_rate, std::sqrt(2.0 * 3.0));
  EXPECT_GE(max_rate, 0.95 * std::sqrt(2.0 * 3.0));
}

TEST(TrackingDifferentiator, TracksARampWithItsSlope) {
  qf::TrackingDifferentiatord td(qf::TdParams<double>{5.0, 0.02, 0.01});
  td.reset(0.0);
  for (int k = 0; k < 1000; ++k) td.step(0.4 * 0.01 * k);
  EXPECT_NEAR(td.x2(), 0.4, 1e-3);
  // In the linear zone fhan = 0 needs x1 - v = -2 h0 x2: a lag of 2 h0 slope = 0.016, plus a sample or two.
  const double lag = 0.4 * 0.01 * 999 - td.x1();
  EXPECT_GT(lag, 0.016);
  EXPECT_LT(lag, 0.016 + 3 * 0.004);
}

TEST(TrackingDifferentiator, WrapsTheYawError) {
  qf::TrackingDifferentiatord td(qf::TdParams<double>{1.0, 0.05, 0.01}, /*wrap_error=*/true);
  td.reset(3.1);
  td.step(-3.1);  // 0.083 rad away across the wrap, not 6.2 rad
  EXPECT_GT(td.acceleration(), 0.0);  // pushes upward through pi
}

TEST(TrackingDifferentiator, RefusesBadParamsByName) {
  qf::TrackingDifferentiatord td;
  auto err = td.configure(qf::TdParams<double>{-1.0, 0.05, 0.01});
  ASSERT_TRUE(err);
  EXPECT_EQ(err->field, "r");
  EXPECT_NE(err->message.find("(0, inf)"), std::string::npos);
  err = td.configure(qf::TdParams<double>{1.0, 0.001, 0.01});
  ASSERT_TRUE(err);
  EXPECT_EQ(err->field, "h0");
  EXPECT_FALSE(td.step(NAN));
}

// Plant x' = b + d with an unknown constant d: z1 -> x, z2 -> d.
TEST(Eso2, ConvergesOnAConstantDisturbance) {
  qf::Eso2d eso(qf::Eso2Params<double>{});  // Table 1 outer-loop gains
  const double h = 0.01, d = 0.7;
  double x = 0.0;
  eso.reset(x);
  for (int k = 0; k < 1000; ++k) {
    const double b = std::sin(0.01 * k);
    eso.step(x, b);
    x += h * (b + d);
  }
  EXPECT_NEAR(eso.z2(), d, 1e-3);
  EXPECT_NEAR(eso.z1(), x, 1e-3);
}

// Double integrator x'' = b + d: z1 -> x, z2 -> x', z3 -> d.
TEST(Eso3, ConvergesOnAConstantDisturbance) {
  qf::Eso3d eso(qf::Eso3Params<double>{});  // Table 1 inner-loop gains
  const double h = 0.001, d = -1.3;
  qf::Eso3Params<double> p;
  p.h = h;
  ASSERT_FALSE(eso.configure(p));
  double x = 0.0, v = 0.0;
  eso.reset(x, v);
  for (int k = 0; k < 20000; ++k) {
    const double b = std::cos(0.001 * k);
    eso.step(x, b);
    x += h * v;
    v += h * (b + d);
  }
  EXPECT_NEAR(eso.z3(), d, 2e-2);
  EXPECT_NEAR(eso.z2(), v, 1e-2);
}

TEST(Eso, TableOneGainsAreStableAtTheirSamplePeriod) {
  EXPECT_LT(qf::Eso2Params<double>{}.spectral_radius(), 1.0);
  const double rho3 = qf::Eso3Params<double>{}.spectral_radius();
  EXPECT_LT(rho3, 1.0);
  EXPECT_GT(rho3, 0.9);  // h beta1 = 2 sits close to the forward-Euler edge (DESIGN.md item 8)
}

// Erratum 2: eq 23 as printed, z1 = z1 - beta01 e + h(...), leaves the gain unmultiplied by h.
TEST(Eso2, Erratum2PrintedEq23IsUnstable) {
  const qf::Eso2Params<double> p{};
  const double l2 = p.beta2 * std::pow(p.delta, p.alpha - 1.0);
  Eigen::Matrix2d printed;
  printed << 1.0 - p.beta1, p.h, -p.h * l2, 1.0;
  EXPECT_GT(qf::detail::spectral_radius(printed), 90.0);
  EXPECT_LT(p.spectral_radius(), 1.0);  // the corrected form
}

TEST(Eso, UnstableConfigurationIsRefusedNamingGainsAndH) {
  qf::Eso2d eso2;
  qf::Eso2Params<double> p2;
  p2.beta1 = 250.0;  // h beta1 = 2.5 > 2
  auto err = eso2.configure(p2);
  ASSERT_TRUE(err);
  EXPECT_EQ(err->field, "beta1");
  EXPECT_NE(err->message.find("h = 0.01"), std::string::npos) << err->message;
  EXPECT_NE(err->message.find("beta2 = 300"), std::string::npos) << err->message;
  qf::Eso3d eso3;
  qf::Eso3Params<double> p3;
  p3.beta3 = 1e6;
  err = eso3.configure(p3);
  ASSERT_TRUE(err);
  EXPECT_NE(err->message.find("unstable"), std::string::npos);
  p3 = qf::Eso3Params<double>{};
  p3.alpha2 = -0.5;
  err = eso3.configure(p3);
  ASSERT_TRUE(err);
  EXPECT_EQ(err->field, "alpha2");
  EXPECT_NE(err->message.find("(0, 1]"), std::string::npos);
}

TEST(Eso, NonFiniteInputLeavesStateUnchanged) {
  qf::Eso3d eso;
  eso.reset(1.0, 2.0, 3.0);
  EXPECT_FALSE(eso.step(NAN, 0.0));
  EXPECT_FALSE(eso.step(0.0, INFINITY));
  EXPECT_EQ(eso.z1(), 1.0);
  EXPECT_EQ(eso.z3(), 3.0);
}

// detail::spectral_radius (the observers' stability test) against matrices built with known eigenvalues:
// S J S^-1 with J a real block (a complex pair a +- bi and a real c, or three reals).
namespace {
Eigen::Matrix3d WithEigenvalues(const Eigen::Matrix3d& j) {
  Eigen::Matrix3d s;
  s << 1.0, 0.3, -0.2, 0.5, 2.0, 0.1, -0.7, 0.4, 1.5;
  return s * j * s.inverse();
}
}  // namespace

TEST(SpectralRadius, KnownEigenvalues) {
  Eigen::Matrix3d j;
  j << 0.6, -0.7, 0.0, 0.7, 0.6, 0.0, 0.0, 0.0, -0.5;  // 0.6 +- 0.7i and -0.5
  EXPECT_NEAR(qf::detail::spectral_radius(WithEigenvalues(j)), std::hypot(0.6, 0.7), 1e-13);
  j << 0.2, 0.0, 0.0, 0.0, -1.7, 0.0, 0.0, 0.0, 0.9;  // three reals, the largest negative
  EXPECT_NEAR(qf::detail::spectral_radius(WithEigenvalues(j)), 1.7, 1e-13);
  j << 0.2, -3.0, 0.0, 3.0, 0.2, 0.0, 0.0, 0.0, 1.1;  // the pair is the largest
  EXPECT_NEAR(qf::detail::spectral_radius(WithEigenvalues(j)), std::hypot(0.2, 3.0), 1e-12);
  Eigen::Matrix2d a;
  a << 0.5, -2.0, 1.0, 0.5;  // 0.5 +- sqrt(2) i
  EXPECT_NEAR(qf::detail::spectral_radius(a), std::sqrt(2.25), 1e-15);
  a << 3.0, 1.0, 0.0, -4.0;  // triangular: 3 and -4
  EXPECT_NEAR(qf::detail::spectral_radius(a), 4.0, 1e-15);
}

// An observer placed at one bandwidth w (beta = 3w, 3w^2, w^3, linear) has the triple eigenvalue 1 - w h:
// the worst case for any eigenvalue solver. Rounding the entries alone perturbs the matrix by eps |A|, which
// moves a triple eigenvalue by up to (eps |A|)^(1/3) (5e-6 at |A| = 1; Eigen's EigenSolver is off by 3e-8 ..
// 1.5e-5 here, this test's matrices).
TEST(SpectralRadius, TripleEigenvalueOfABandwidthObserverWithinItsConditioning) {
  for (const double w : {1.0, 10.0, 50.0}) {
    for (const double h : {0.001, 0.01}) {
      Eigen::Matrix3d a;
      a << 1.0 - 3.0 * w * h, h, 0.0, -3.0 * w * w * h, 1.0, h, -w * w * w * h, 0.0, 1.0;
      const double conditioning = std::cbrt(std::numeric_limits<double>::epsilon() * a.lpNorm<Eigen::Infinity>());
      EXPECT_NEAR(qf::detail::spectral_radius(a), 1.0 - w * h, conditioning) << "w = " << w << ", h = " << h;
    }
  }
}

TEST(SpectralRadius, NonFiniteEntriesGiveNanWhichEveryStabilityTestRefuses) {
  Eigen::Matrix3d a = Eigen::Matrix3d::Identity();
  a(1, 2) = NAN;
  EXPECT_TRUE(std::isnan(qf::detail::spectral_radius(a)));
  a(1, 2) = 1e300;  // finite entries whose polynomial overflows
  a(2, 1) = 1e300;
  EXPECT_FALSE(qf::detail::spectral_radius(a) < 1.0);
  qf::Eso3Params<double> p;
  p.beta1 = 1e305;  // positive and finite, but h beta1 l2 overflows
  EXPECT_TRUE(qf::Eso3d{}.configure(p));
}
