// Han's time-optimal synthesis function fhan: the paper's `fst` of eq 11 (its reference [11]).
#pragma once

#include <cmath>

#include "quadform/detail/math.hpp"

namespace quadform {

/// fhan(x1, x2, r, h0): the acceleration, bounded by r, that drives the double integrator (x1, x2) to the
/// origin in minimum time for a discrete system with step h0. Requires r > 0, h0 > 0.
///
/// @note Paper eq 11 calls it `fst` and refers to [11] for its definition; this is the standard form
///       (d = r h0, d0 = h0 d). The other published form, with fsg and d = r h0^2, is the same function
///       (pinned by a test).
template <typename Scalar>
inline Scalar fhan(Scalar x1, Scalar x2, Scalar r, Scalar h0) noexcept {
  const Scalar d = r * h0;
  const Scalar d0 = h0 * d;
  const Scalar y = x1 + h0 * x2;
  const Scalar a = (std::abs(y) > d0)
                       ? x2 + (std::sqrt(d * d + Scalar(8) * r * std::abs(y)) - d) / Scalar(2) * sign(y)
                       : x2 + y / h0;
  return (std::abs(a) > d) ? -r * sign(a) : -r * a / d;
}

}  // namespace quadform
