// Tracking differentiator (paper eq 11): arranges a transient for a reference and gives its derivatives.
#pragma once

#include <cmath>

#include "quadform/adrc/fhan.hpp"
#include "quadform/detail/validate.hpp"
#include "quadform/math.hpp"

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
template <typename Scalar>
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

  void reset(Scalar x1, Scalar x2 = Scalar(0)) noexcept {
    x1_ = x1;
    x2_ = x2;
    a_ = Scalar(0);
  }

  /// Overwrites the state (a reference given from outside, e.g. fed forward): x1, x2 and the acceleration.
  void set(Scalar x1, Scalar x2, Scalar acceleration) noexcept {
    x1_ = x1;
    x2_ = x2;
    a_ = acceleration;
  }

  /// One sample with input v. Returns false (and leaves the state unchanged) if v is not finite.
  bool step(Scalar v) noexcept {
    if (!std::isfinite(v)) return false;
    Scalar e = x1_ - v;
    if (wrap_) e = wrap_angle(e);
    const Scalar u = fhan_.unit(e, x2_);  // fst = -r u
    a_ = -p_.r * u;
    x1_ += p_.h * x2_;
    x2_ += minus_rh_ * u;  // h fst, with -r h formed once: one multiply less on the sample-to-sample chain
    return true;
  }

  Scalar x1() const noexcept { return x1_; }            ///< arranged signal
  Scalar x2() const noexcept { return x2_; }            ///< its derivative
  Scalar acceleration() const noexcept { return a_; }   ///< fhan value used in the last step
  const TdParams<Scalar>& params() const noexcept { return p_; }

 private:
  TdParams<Scalar> p_{};
  FhanConstants<Scalar> fhan_{Scalar(1), Scalar(0.05)};
  Scalar minus_rh_{Scalar(-0.01)};
  bool wrap_{false};
  Scalar x1_{0}, x2_{0}, a_{0};
};

using TrackingDifferentiatord = TrackingDifferentiator<double>;
using TrackingDifferentiatorf = TrackingDifferentiator<float>;

}  // namespace quadform
