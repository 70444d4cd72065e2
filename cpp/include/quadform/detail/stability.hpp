// Spectral radius of a 2x2 or 3x3 real matrix: the discrete stability test of observers (configuration time).
//
// From the characteristic polynomial rather than Eigen::EigenSolver: the general solver (Hessenberg, real
// Schur) cost every translation unit that includes an observer about 15 s of compile time per matrix size,
// for a check that runs once per configure(). A cubic always has a real root, found by bisection inside
// Cauchy's bound (no starting guess, no division); the other two roots come from the deflated quadratic.
// NaN or overflowing entries give NaN, which every "rho < 1" test refuses.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Core>

#include "quadform/detail/finite.hpp"

namespace quadform {
namespace detail {

/// Largest |root| of x^2 - s x + q (real s, q).
template <typename Scalar>
Scalar quadratic_root_radius(Scalar s, Scalar q) {
  const Scalar half = s / Scalar(2);
  const Scalar disc = half * half - q;
  if (disc >= Scalar(0)) return std::abs(half) + std::sqrt(disc);  // two real roots half +- sqrt(disc)
  return std::sqrt(q);  // a complex pair, |root|^2 = their product q (> half^2 >= 0)
}

/// A real eigenvalue of the 3x3 matrix `a`: a root of its characteristic polynomial det(x I - a), bisected to
/// the last representable interval inside Cauchy's bound `bound`. The determinant is expanded from the entries
/// of x I - a at each x, not from the polynomial's coefficients: near a repeated eigenvalue (an observer
/// placed at one bandwidth has a triple one) the coefficients' rounding would move the root by eps^(1/3).
template <typename Scalar>
Scalar real_eigenvalue_3(const Eigen::Matrix<Scalar, 3, 3>& a, Scalar bound) {
  const auto p = [&](Scalar x) {
    const Eigen::Matrix<Scalar, 3, 3> b = Eigen::Matrix<Scalar, 3, 3>::Identity() * x - a;
    return b(0, 0) * (b(1, 1) * b(2, 2) - b(1, 2) * b(2, 1)) - b(0, 1) * (b(1, 0) * b(2, 2) - b(1, 2) * b(2, 0)) +
           b(0, 2) * (b(1, 0) * b(2, 1) - b(1, 1) * b(2, 0));
  };
  Scalar lo = -bound, hi = bound;  // p(lo) < 0 < p(hi); each halving keeps a sign change
  // Enough halvings to reach adjacent floats from any finite bound (a root near 1 takes about 55; the loop
  // ends there), so the cap is never what stops it.
  using Limits = std::numeric_limits<Scalar>;
  for (int i = 0; i < Limits::max_exponent - Limits::min_exponent + Limits::digits + 8; ++i) {
    const Scalar mid = lo + (hi - lo) / Scalar(2);
    if (!(mid > lo && mid < hi)) break;  // no representable point left between them
    if (p(mid) < Scalar(0)) lo = mid; else hi = mid;
  }
  return std::abs(p(lo)) < std::abs(p(hi)) ? lo : hi;
}

template <typename Scalar, int N>
Scalar spectral_radius(const Eigen::Matrix<Scalar, N, N>& a) {
  static_assert(N == 2 || N == 3, "spectral_radius: 2x2 and 3x3 matrices (the observers' error matrices)");
  if (!detail::all_finite(a)) return std::numeric_limits<Scalar>::quiet_NaN();
  if constexpr (N == 2) {
    return quadratic_root_radius(a.trace(), a.determinant());
  } else {
    // x^3 - t x^2 + m x - d: t the trace, m the sum of the principal 2x2 minors, d the determinant.
    const Scalar t = a.trace();
    const Scalar m = a(0, 0) * a(1, 1) - a(0, 1) * a(1, 0) + a(0, 0) * a(2, 2) - a(0, 2) * a(2, 0) +
                     a(1, 1) * a(2, 2) - a(1, 2) * a(2, 1);
    const Scalar d = a.determinant();
    const Scalar bound = Scalar(1) + std::max({std::abs(t), std::abs(m), std::abs(d)});  // Cauchy: |root| < bound
    if (!std::isfinite(bound)) return std::numeric_limits<Scalar>::quiet_NaN();
    const Scalar r = real_eigenvalue_3(a, bound);
    // The other two roots: their sum is t - r, their product m - r (t - r).
    const Scalar s = t - r;
    return std::max(std::abs(r), quadratic_root_radius(s, m - r * s));
  }
}

}  // namespace detail
}  // namespace quadform
