// Han's time-optimal synthesis function fhan: the paper's `fst` of eq 11 (its reference [11]).
#pragma once

#include <cmath>

#include "quadform/detail/math.hpp"

namespace quadform {

/// The constants of fhan for fixed (r, h0), computed once (a TD steps with the same r and h0 every sample).
template <typename Scalar>
struct FhanConstants {
  Scalar r{1}, h0{1}, d{1}, d0{1}, inv_h0{1}, inv_d{1}, d2{1}, r8{8};

  FhanConstants() = default;
  FhanConstants(Scalar r_, Scalar h0_) noexcept
      : r(r_), h0(h0_), d(r_ * h0_), d0(h0_ * r_ * h0_), inv_h0(Scalar(1) / h0_), inv_d(Scalar(1) / (r_ * h0_)),
        d2(r_ * h0_ * r_ * h0_), r8(Scalar(8) * r_) {}

  /// fhan(x1, x2, r, h0) with these constants.
  Scalar operator()(Scalar x1, Scalar x2) const noexcept {
    const Scalar y = x1 + h0 * x2;
    const Scalar ay = std::abs(y);
    const Scalar a = (ay > d0) ? x2 + (std::sqrt(d2 + r8 * ay) - d) * Scalar(0.5) * sign(y) : x2 + y * inv_h0;
    return (std::abs(a) > d) ? -r * sign(a) : -r * a * inv_d;
  }
};

/// fhan(x1, x2, r, h0): the acceleration, bounded by r, that drives the double integrator (x1, x2) to the
/// origin in minimum time for a discrete system with step h0. Requires r > 0, h0 > 0.
///
/// @note Paper eq 11 calls it `fst` and refers to [11] for its definition; this is the standard form
///       (d = r h0, d0 = h0 d):
///       `y = x1 + h0 x2`, `a = x2 + (sqrt(d^2 + 8 r |y|) - d)/2 sign(y)` if `|y| > d0` else `x2 + y / h0`,
///       `fhan = -r sign(a)` if `|a| > d` else `-r a / d`. The other published form, with fsg and
///       d = r h0^2, is the same function (pinned by a test).
template <typename Scalar>
inline Scalar fhan(Scalar x1, Scalar x2, Scalar r, Scalar h0) noexcept {
  return FhanConstants<Scalar>(r, h0)(x1, x2);
}

}  // namespace quadform
