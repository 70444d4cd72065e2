// Third-order extended state observer (paper eq 27).
#pragma once

#include <cmath>
#include <sstream>

#include <Eigen/Core>

#include "quadform/adrc/fal.hpp"
#include "quadform/detail/stability.hpp"
#include "quadform/detail/validate.hpp"
#include "quadform/simd/lanes.hpp"

namespace quadform {

template <typename Scalar>
struct Eso3Params {
  Scalar beta1{Scalar(200)};    ///< [1/s] (0, inf)
  Scalar beta2{Scalar(600)};    ///< (0, inf)
  Scalar beta3{Scalar(2000)};   ///< (0, inf)
  Scalar alpha1{Scalar(0.5)};   ///< fal exponent of the z2 update, (0, 1]
  Scalar alpha2{Scalar(0.25)};  ///< fal exponent of the z3 update, (0, 1]
  Scalar delta{Scalar(0.5)};    ///< fal linear zone half-width, (0, inf)
  Scalar h{Scalar(0.01)};       ///< [s] sample period, (0, inf)

  /// Error matrix of the observer linearised about e = 0 (docs/algorithm.md section 1).
  Eigen::Matrix<Scalar, 3, 3> linearised_error_matrix() const {
    const Scalar l2 = beta2 * std::pow(delta, alpha1 - Scalar(1));
    const Scalar l3 = beta3 * std::pow(delta, alpha2 - Scalar(1));
    Eigen::Matrix<Scalar, 3, 3> a;
    a << Scalar(1) - h * beta1, h, Scalar(0), -h * l2, Scalar(1), h, -h * l3, Scalar(0), Scalar(1);
    return a;
  }
  Scalar spectral_radius() const { return detail::spectral_radius(linearised_error_matrix()); }

  /// The names the fields have where these parameters come from (see Eso2Params::Names).
  struct Names {
    const char* beta1 = "beta1";
    const char* beta2 = "beta2";
    const char* beta3 = "beta3";
    const char* alpha1 = "alpha1";
    const char* alpha2 = "alpha2";
    const char* delta = "delta";
  };

  Validation validate(const Names& n = Names{}) const {
    detail::Checker c;
    c.positive(n.beta1, beta1).positive(n.beta2, beta2).positive(n.beta3, beta3);
    c.in_range(n.alpha1, alpha1, 0.0, 1.0, true, false).in_range(n.alpha2, alpha2, 0.0, 1.0, true, false);
    c.positive(n.delta, delta).positive("h", h);
    if (c.ok()) {
      const Scalar rho = spectral_radius();
      c.require(rho < Scalar(1), n.beta1, [&] {
        std::ostringstream s;
        s << "= " << double(beta1) << ": with " << n.beta2 << " = " << double(beta2) << ", " << n.beta3 << " = "
          << double(beta3) << ", " << n.alpha1 << " = " << double(alpha1) << ", " << n.alpha2 << " = "
          << double(alpha2) << ", " << n.delta << " = " << double(delta) << " the observer is unstable at h = "
          << double(h) << " s (spectral radius " << double(rho) << ", must be < 1)";
        return s.str();
      });
    }
    return c.result();
  }
};

/// z1 tracks the measurement y, z2 its derivative, z3 the unmodelled part of its second derivative.
///
/// @note Paper eq 27. The known input term `b = f(x) + g(x) u` is the caller's (erratum 3: for the z channel
///       the input gain is `cos(theta) cos(phi) / m`; the paper prints it inverted).
///
///       `Value` is the state's type: Scalar, or Lanes<N> for N vehicles' observers with the same parameters.
template <typename Scalar, typename Value = Scalar>
class Eso3 {
 public:
  Eso3() = default;
  explicit Eso3(const Eso3Params<Scalar>& p) noexcept { set(p); }

  Validation configure(const Eso3Params<Scalar>& p) {
    if (auto err = p.validate()) return err;
    set(p);
    return std::nullopt;
  }

  void reset(const Value& z1, const Value& z2 = Value(Scalar(0)), const Value& z3 = Value(Scalar(0))) noexcept {
    z1_ = z1;
    z2_ = z2;
    z3_ = z3;
  }

  /// One sample: measurement y, known input term b. Returns false and keeps the state if an input is not finite
  /// (for lanes: lane by lane).
  simd::Mask<Value> step(const Value& y, const Value& b) noexcept {
    const simd::Mask<Value> ok = simd::isfinite(y) & simd::isfinite(b);
    if (simd::none(ok)) return ok;
    const Value e = z1_ - y;
    const Value z2 = z2_;
    const Value z3 = z3_;
    simd::assign_where(ok, z3_, Value(z3_ - p_.h * p_.beta3 * fal2_(e)));
    simd::assign_where(ok, z2_, Value(z2_ + p_.h * (-p_.beta2 * fal1_(e) + b + z3)));
    simd::assign_where(ok, z1_, Value(z1_ + p_.h * (-p_.beta1 * e + z2)));
    return ok;
  }

  /// Where `m`, the state of `other` (an observer with the same parameters).
  void keep_where(const simd::Mask<Value>& m, const Eso3& other) noexcept {
    simd::assign_where(m, z1_, other.z1_);
    simd::assign_where(m, z2_, other.z2_);
    simd::assign_where(m, z3_, other.z3_);
  }

  Value z1() const noexcept { return z1_; }  ///< estimate of y
  Value z2() const noexcept { return z2_; }  ///< estimate of y'
  Value z3() const noexcept { return z3_; }  ///< estimate of the total disturbance on y''
  const Eso3Params<Scalar>& params() const noexcept { return p_; }

 private:
  void set(const Eso3Params<Scalar>& p) noexcept {
    p_ = p;
    fal1_ = Fal<Scalar>(p.alpha1, p.delta);
    fal2_ = Fal<Scalar>(p.alpha2, p.delta);
  }
  Eso3Params<Scalar> p_{};
  Fal<Scalar> fal1_{}, fal2_{};
  Value z1_{Scalar(0)}, z2_{Scalar(0)}, z3_{Scalar(0)};
};

using Eso3d = Eso3<double>;
using Eso3f = Eso3<float>;

}  // namespace quadform
