// Second-order extended state observer (paper eq 8 and eq 23).
#pragma once

#include <cmath>
#include <sstream>

#include <Eigen/Core>

#include "quadform/adrc/fal.hpp"
#include "quadform/detail/stability.hpp"
#include "quadform/detail/validate.hpp"
#include "quadform/math.hpp"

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
template <typename Scalar>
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

  void reset(Scalar z1, Scalar z2 = Scalar(0)) noexcept {
    z1_ = z1;
    z2_ = z2;
  }

  /// One sample: measurement y, known input term b (the modelled derivative of y). Returns false and keeps the
  /// state if an input is not finite.
  bool step(Scalar y, Scalar b) noexcept {
    if (!std::isfinite(y) || !std::isfinite(b)) return false;
    const Scalar e = wrap_ ? wrap_angle(z1_ - y) : z1_ - y;
    const Scalar z2 = z2_;
    z2_ -= p_.h * p_.beta2 * fal_(e);
    z1_ += p_.h * (-p_.beta1 * e + b + z2);
    return true;
  }

  Scalar z1() const noexcept { return z1_; }  ///< estimate of y
  Scalar z2() const noexcept { return z2_; }  ///< estimate of the total disturbance
  const Eso2Params<Scalar>& params() const noexcept { return p_; }

 private:
  void set(const Eso2Params<Scalar>& p) noexcept {
    p_ = p;
    fal_ = Fal<Scalar>(p.alpha, p.delta);
  }
  Eso2Params<Scalar> p_{};
  Fal<Scalar> fal_{};
  bool wrap_{false};
  Scalar z1_{0}, z2_{0};
};

using Eso2d = Eso2<double>;
using Eso2f = Eso2<float>;

}  // namespace quadform
