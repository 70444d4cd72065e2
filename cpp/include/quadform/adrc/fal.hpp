// Han's nonlinear gain function fal (paper eq 8).
#pragma once

#include <cmath>

#include "quadform/math.hpp"
#include "quadform/simd/lanes.hpp"

namespace quadform {

/// fal with its parameters bound and delta^(alpha - 1) precomputed, for use inside an observer step.
///
/// @note Paper eq 8 (erratum 5: the print is garbled as `|e|^{|alpha}`). This is Han's fal:
///       `|e|^alpha sign(e)` for `|e| > delta`, `e / delta^(1 - alpha)` otherwise. Odd, and continuous at
///       `|e| = delta` where both branches give `delta^alpha`.
template <typename Scalar>
class Fal {
 public:
  Fal() = default;
  Fal(Scalar alpha, Scalar delta) noexcept
      : alpha_(alpha), delta_(delta), linear_gain_(std::pow(delta, alpha - Scalar(1))), kind_(kind_of(alpha)) {}

  /// fal(e) for a scalar or for lanes (simd/lanes.hpp: each lane takes its own branch).
  template <typename Value>
  Value operator()(const Value& e) const noexcept {
    const Value ae = simd::abs(e);
    return simd::choose(
        ae > Value(delta_), [&] { return Value(power(ae, alpha_, kind_) * simd::sign(e)); },
        [&] { return Value(e * Value(linear_gain_)); });
  }

  /// fal without a bound object: computes only the branch it needs (the free function below).
  static Scalar evaluate(Scalar e, Scalar alpha, Scalar delta) noexcept {
    const Scalar ae = std::abs(e);
    if (ae > delta) return power(ae, alpha, kind_of(alpha)) * sign(e);
    return e * std::pow(delta, alpha - Scalar(1));
  }

  /// Slope at e = 0: `delta^(alpha - 1)`, the gain of the linearised observer.
  Scalar linear_gain() const noexcept { return linear_gain_; }
  Scalar alpha() const noexcept { return alpha_; }
  Scalar delta() const noexcept { return delta_; }

 private:
  // |e|^alpha by square roots where alpha is 1/2, 1/4, 3/4 or 1 (Table 1 and 2 use all but 1): a few ns
  // instead of pow's tens, equal to pow within an ulp or two; other exponents by exp2 and log2.
  enum class Kind { kGeneral, kOne, kHalf, kQuarter, kThreeQuarters };
  static Kind kind_of(Scalar alpha) noexcept {
    if (alpha == Scalar(1)) return Kind::kOne;
    if (alpha == Scalar(0.5)) return Kind::kHalf;
    if (alpha == Scalar(0.25)) return Kind::kQuarter;
    if (alpha == Scalar(0.75)) return Kind::kThreeQuarters;
    return Kind::kGeneral;
  }
  template <typename Value>
  static Value power(const Value& x, Scalar alpha, Kind kind) noexcept {
    switch (kind) {
      case Kind::kOne:
        return x;
      case Kind::kHalf:
        return simd::sqrt(x);
      case Kind::kQuarter:
        return simd::sqrt(simd::sqrt(x));
      case Kind::kThreeQuarters: {
        const Value r = simd::sqrt(x);
        return r * simd::sqrt(r);
      }
      default:  // x > delta > 0 here: exp2(alpha log2 x) is x^alpha within a few ulps and ~25 % cheaper than pow
        return simd::exp2(Value(alpha * simd::log2(x)));
    }
  }

  Scalar alpha_{Scalar(0.5)};
  Scalar delta_{Scalar(0.5)};
  Scalar linear_gain_{Scalar(1.4142135623730951)};
  Kind kind_{Kind::kHalf};
};

/// fal(e, alpha, delta) of paper eq 8. Requires delta > 0.
template <typename Scalar>
inline Scalar fal(Scalar e, Scalar alpha, Scalar delta) noexcept {
  return Fal<Scalar>::evaluate(e, alpha, delta);
}

}  // namespace quadform
