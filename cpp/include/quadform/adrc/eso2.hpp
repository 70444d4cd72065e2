// Second-order extended state observer (paper eq 8 and eq 23).
#pragma once

#include <cmath>
#include <sstream>

#include <Eigen/Core>

#include "quadform/adrc/fal.hpp"
#include "quadform/detail/stability.hpp"
#include "quadform/detail/validate.hpp"
#include "quadform/math.hpp"
#include "quadform/simd/lanes.hpp"

namespace quadform {

template <typename Scalar>
struct Eso2Params {
  Scalar beta1{Scalar(100)};  ///< [1/s] observer gain on the error, (0, inf)
  Scalar beta2{Scalar(300)};  ///< [1/s^2 per fal unit] disturbance gain, (0, inf)
  Scalar alpha{Scalar(0.5)};  ///< fal exponent, (0, 1]
  Scalar delta{Scalar(0.5)};  ///< fal linear zone half-width, (0, inf)
  Scalar h{Scalar(0.01)};     ///< [s] sample period, (0, inf)

  /// Error matrix of the observer linearised about e = 0 (docs/algorithm.md section 1).
  Eigen::Matrix<Scalar, 2, 2> linearised_error_matrix() const {
    const Scalar l2 = beta2 * std::pow(delta, alpha - Scalar(1));
    Eigen::Matrix<Scalar, 2, 2> a;
    a << Scalar(1) - h * beta1, h, -h * l2, Scalar(1);
    return a;
  }
  Scalar spectral_radius() const { return detail::spectral_radius(linearised_error_matrix()); }

  /// The names the fields have where these parameters come from (e.g. Table 1's beta_01 for beta1), so that a
  /// refusal names the field the user wrote.
  struct Names {
    const char* beta1 = "beta1";
    const char* beta2 = "beta2";
    const char* alpha = "alpha";
    const char* delta = "delta";
  };

  Validation validate(const Names& n = Names{}) const {
    detail::Checker c;
    c.positive(n.beta1, beta1).positive(n.beta2, beta2);
    c.in_range(n.alpha, alpha, 0.0, 1.0, true, false).positive(n.delta, delta).positive("h", h);
    if (c.ok()) {
      const Scalar rho = spectral_radius();
      c.require(rho < Scalar(1), n.beta1, [&] {
        std::ostringstream s;
        s << "= " << double(beta1) << ": with " << n.beta2 << " = " << double(beta2) << ", " << n.alpha << " = "
          << double(alpha) << ", " << n.delta << " = " << double(delta) << " the observer is unstable at h = "
          << double(h) << " s (spectral radius " << double(rho) << ", must be < 1)";
        return s.str();
      });
    }
    return c.result();
  }
};

/// z1 tracks the measurement y, z2 the unmodelled part of its derivative.
///
/// @note Paper eq 8 (formation) and eq 23 (outer loop), erratum 2: eq 23 prints
///       `z_x1 = z_x1 - beta01 e + h(...)`, the gain not multiplied by h (eigenvalue 1 - beta01 = -99, diverges
///       at once). We multiply it by h as eq 8 does: `z1 += h(-beta1 e + b + z2)`, `z2 -= h beta2 fal(e)`.
///
///       `Value` is the state's type: Scalar, or Lanes<N> for N vehicles' observers with the same parameters.
template <typename Scalar, typename Value = Scalar>
class Eso2 {
 public:
  Eso2() = default;
  /// With `wrap_error`, the error z1 - y is wrapped to (-pi, pi] (for an angle measurement).
  explicit Eso2(const Eso2Params<Scalar>& p, bool wrap_error = false) noexcept : wrap_(wrap_error) { set(p); }

  Validation configure(const Eso2Params<Scalar>& p, bool wrap_error = false) {
    if (auto err = p.validate()) return err;
    set(p);
    wrap_ = wrap_error;
    return std::nullopt;
  }

  void reset(const Value& z1, const Value& z2 = Value(Scalar(0))) noexcept {
    z1_ = z1;
    z2_ = z2;
  }

  /// One sample: measurement y, known input term b (the modelled derivative of y). Returns false and keeps the
  /// state if an input is not finite (for lanes: lane by lane).
  simd::Mask<Value> step(const Value& y, const Value& b) noexcept {
    const simd::Mask<Value> ok = simd::isfinite(y) & simd::isfinite(b);
    if (simd::none(ok)) return ok;
    const Value e = wrap_ ? simd::wrap_angle(Value(z1_ - y)) : Value(z1_ - y);
    const Value z2 = z2_;
    simd::assign_where(ok, z2_, Value(z2_ - p_.h * p_.beta2 * fal_(e)));
    simd::assign_where(ok, z1_, Value(z1_ + p_.h * (-p_.beta1 * e + b + z2)));
    return ok;
  }

  /// Where `m`, the state of `other` (an observer with the same parameters).
  void keep_where(const simd::Mask<Value>& m, const Eso2& other) noexcept {
    simd::assign_where(m, z1_, other.z1_);
    simd::assign_where(m, z2_, other.z2_);
  }

  Value z1() const noexcept { return z1_; }  ///< estimate of y
  Value z2() const noexcept { return z2_; }  ///< estimate of the total disturbance
  const Eso2Params<Scalar>& params() const noexcept { return p_; }

 private:
  void set(const Eso2Params<Scalar>& p) noexcept {
    p_ = p;
    fal_ = Fal<Scalar>(p.alpha, p.delta);
  }
  Eso2Params<Scalar> p_{};
  Fal<Scalar> fal_{};
  bool wrap_{false};
  Value z1_{Scalar(0)}, z2_{Scalar(0)};
};

using Eso2d = Eso2<double>;
using Eso2f = Eso2<float>;

}  // namespace quadform
