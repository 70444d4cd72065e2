// Han's time-optimal synthesis function fhan: the paper's `fst` of eq 11 (its reference [11]).
#pragma once

#include <algorithm>
#include <cmath>

#include "quadform/math.hpp"
#include "quadform/simd/lanes.hpp"

namespace quadform {

/// The constants of fhan for fixed (r, h0), computed once (a TD steps with the same r and h0 every sample).
///
/// fhan is evaluated as `-r u` with the unit value `u = fhan / (-r)` in [-1, 1]: dividing the standard form
/// (below) by d = r h0 gives, with k = 2 / (r h0^2),
///   `u = x2/d + sign(y) (sqrt(1/4 + k |y|) - 1/2)` if `|y| > d0` else `(x2 + y / h0) / d`, clamped to [-1, 1]
/// (`-r sign(a)` for `|a| > d`, `-r a / d` otherwise, is `-r clamp(a / d, -1, 1)`). It is the same function to
/// rounding (a few ulp; a test pins it against the textbook form). The square root is the longest latency on
/// a TD's sample-to-sample chain, so the work that does not need it (`x2/d - sign(y)/2`) is done beside it and
/// only a sign copy, an add and the clamp follow it.
template <typename Scalar>
struct FhanConstants {
  Scalar r{1}, h0{1}, d0{1}, inv_h0{1}, inv_d{1}, k{2};

  FhanConstants() = default;
  FhanConstants(Scalar r_, Scalar h0_) noexcept
      : r(r_), h0(h0_), d0(h0_ * r_ * h0_), inv_h0(Scalar(1) / h0_), inv_d(Scalar(1) / (r_ * h0_)),
        k(Scalar(2) / (r_ * h0_ * h0_)) {}

  /// fhan(x1, x2, r, h0) / (-r), in [-1, 1], for a scalar or for lanes (simd/lanes.hpp).
  template <typename Value>
  Value unit(const Value& x1, const Value& x2) const noexcept {
    const Value y = x1 + h0 * x2;
    const Value ay = simd::abs(y);
    const Value u = simd::choose(
        ay > Value(d0),
        [&] {
          const Value beside = x2 * inv_d - simd::copysign(Value(Scalar(0.5)), y);
          return Value(beside + simd::copysign(simd::sqrt(Value(Scalar(0.25) + k * ay)), y));
        },
        [&] { return Value((x2 + y * inv_h0) * inv_d); });
    return simd::clamp(u, Value(Scalar(-1)), Value(Scalar(1)));
  }

  /// fhan(x1, x2, r, h0) with these constants.
  template <typename Value>
  Value operator()(const Value& x1, const Value& x2) const noexcept {
    return -r * unit(x1, x2);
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
