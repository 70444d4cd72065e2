// Whether every coefficient of a vector or matrix is finite, on the step path (controllers, the loops' verdicts).
#pragma once

#include <cmath>
#include <limits>

#include <Eigen/Core>

namespace quadform {
namespace detail {

/// Every coefficient of `x` finite (neither NaN nor infinite): Eigen's allFinite(), computed as one
/// branch-free pass (|x_i| <= max is false exactly for NaN and +-inf) that the compiler unrolls and packs.
/// allFinite() evaluates x - x == x - x through an unroller that GCC leaves out of line, with a branch per
/// coefficient: about 14 calls per formation vehicle-step took 5 % of its time.
template <typename Derived>
bool all_finite(const Eigen::DenseBase<Derived>& x) noexcept {
  using Scalar = typename Derived::Scalar;
  const Scalar most = std::numeric_limits<Scalar>::max();
  unsigned bad = 0;
  for (Eigen::Index j = 0; j < x.cols(); ++j)
    for (Eigen::Index i = 0; i < x.rows(); ++i) bad |= unsigned(!(std::abs(x.coeff(i, j)) <= most));
  return bad == 0;
}

}  // namespace detail
}  // namespace quadform
