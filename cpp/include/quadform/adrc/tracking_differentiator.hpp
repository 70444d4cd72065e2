// Tracking differentiator (paper eq 11): arranges a transient for a reference and gives its derivatives.
#pragma once

#include <cmath>

#include "quadform/adrc/fhan.hpp"
#include "quadform/detail/validate.hpp"
#include "quadform/math.hpp"
#include "quadform/simd/lanes.hpp"

namespace quadform {

template <typename Scalar>
struct TdParams {
  Scalar r{Scalar(1)};      ///< [unit/s^2] speed factor, (0, inf): the bound on the arranged acceleration
  Scalar h0{Scalar(0.05)};  ///< [s] filter factor, [h, inf)
  Scalar h{Scalar(0.01)};   ///< [s] sample period, (0, inf)

  Validation validate() const {
    detail::Checker c;
    c.positive("r", r).positive("h", h).positive("h0", h0);
    c.require(h0 >= h, "h0", [&] {
      return "= " + detail::num(double(h0)) + " is out of range: allowed [h, inf) with h = " +
             detail::num(double(h)) + " s (a filter factor below the sample period chatters)";
    });
    return c.result();
  }
};

/// x1 tracks the input v, x2 its derivative; `acceleration()` is the bounded second derivative of the step.
///
/// @note Paper eq 11: `x1(k+1) = x1(k) + h x2(k)`, `x2(k+1) = x2(k) + h fst(x1(k) - v, x2(k), r, h0)`.
///       With `wrap_error`, `x1 - v` is wrapped to (-pi, pi] (for yaw references).
///       `Value` is the state's type: Scalar, or Lanes<N> for N vehicles' TDs with the same parameters.
template <typename Scalar, typename Value = Scalar>
class TrackingDifferentiator {
 public:
  TrackingDifferentiator() = default;
  explicit TrackingDifferentiator(const TdParams<Scalar>& p, bool wrap_error = false) noexcept
      : p_(p), fhan_(p.r, p.h0), minus_rh_(-p.r * p.h), wrap_(wrap_error) {}

  /// Keeps the previous parameters and returns the error if `p` is invalid.
  Validation configure(const TdParams<Scalar>& p, bool wrap_error = false) {
    if (auto err = p.validate()) return err;
    p_ = p;
    fhan_ = FhanConstants<Scalar>(p.r, p.h0);
    minus_rh_ = -p.r * p.h;
    wrap_ = wrap_error;
    return std::nullopt;
  }

  void reset(const Value& x1, const Value& x2 = Value(Scalar(0))) noexcept {
    x1_ = x1;
    x2_ = x2;
    a_ = Value(Scalar(0));
  }

  /// Overwrites the state (a reference given from outside, e.g. fed forward): x1, x2 and the acceleration.
  void set(const Value& x1, const Value& x2, const Value& acceleration) noexcept {
    x1_ = x1;
    x2_ = x2;
    a_ = acceleration;
  }

  /// One sample with input v. Returns false (and leaves the state unchanged) if v is not finite (for lanes:
  /// lane by lane).
  simd::Mask<Value> step(const Value& v) noexcept {
    const simd::Mask<Value> ok = simd::isfinite(v);
    if (simd::none(ok)) return ok;
    Value e = x1_ - v;
    if (wrap_) e = simd::wrap_angle(e);
    const Value u = fhan_.unit(e, x2_);  // fst = -r u
    simd::assign_where(ok, a_, Value(-p_.r * u));
    simd::assign_where(ok, x1_, Value(x1_ + p_.h * x2_));
    // h fst, with -r h formed once: one multiply less on the sample-to-sample chain
    simd::assign_where(ok, x2_, Value(x2_ + minus_rh_ * u));
    return ok;
  }

  /// Where `m`, the state of `other` (a TD with the same parameters): lanes put back as they were.
  void keep_where(const simd::Mask<Value>& m, const TrackingDifferentiator& other) noexcept {
    simd::assign_where(m, x1_, other.x1_);
    simd::assign_where(m, x2_, other.x2_);
    simd::assign_where(m, a_, other.a_);
  }

  Value x1() const noexcept { return x1_; }            ///< arranged signal
  Value x2() const noexcept { return x2_; }            ///< its derivative
  Value acceleration() const noexcept { return a_; }   ///< fhan value used in the last step
  const TdParams<Scalar>& params() const noexcept { return p_; }

 private:
  TdParams<Scalar> p_{};
  FhanConstants<Scalar> fhan_{Scalar(1), Scalar(0.05)};
  Scalar minus_rh_{Scalar(-0.01)};
  bool wrap_{false};
  Value x1_{Scalar(0)}, x2_{Scalar(0)}, a_{Scalar(0)};
};

using TrackingDifferentiatord = TrackingDifferentiator<double>;
using TrackingDifferentiatorf = TrackingDifferentiator<float>;

}  // namespace quadform
