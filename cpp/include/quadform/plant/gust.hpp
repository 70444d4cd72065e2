// Gust disturbance of Section V: Delta f = (a_x, a_y, a_z) sign(sin(omega t)).
#pragma once

#include <cmath>

#include "quadform/detail/validate.hpp"
#include "quadform/math.hpp"
#include "quadform/plant/types.hpp"

namespace quadform {

template <typename Scalar>
struct GustParams {
  Scalar gust_x{Scalar(0.1)};          ///< [m/s^2] amplitude on x'', finite
  Scalar gust_y{Scalar(0.1)};          ///< [m/s^2] amplitude on y'', finite
  Scalar gust_z{Scalar(0.2)};          ///< [m/s^2] amplitude on z'', finite
  Scalar gust_frequency{Scalar(1.0)};  ///< [rad/s] omega, [0, inf)
  bool independent{false};  ///< true: each vehicle its own seeded phase (docs/algorithm.md section 6); false: one gust

  Validation validate() const {
    detail::Checker c;
    c.finite("gust_x", gust_x).finite("gust_y", gust_y).finite("gust_z", gust_z);
    c.non_negative("gust_frequency", gust_frequency);
    return c.result();
  }

  /// The acceleration disturbance at time t (Delta f_x, Delta f_y, Delta f_z of eq 5).
  Vector3<Scalar> operator()(Scalar t) const noexcept { return at(t, Scalar(0)); }

  /// The disturbance of a vehicle whose square wave is shifted by `phase` [rad]: sign(sin(omega t + phase)).
  Vector3<Scalar> at(Scalar t, Scalar phase) const noexcept {
    const Scalar s = sign_of_sine(gust_frequency * t + phase);  // = sign(std::sin(...)), bit for bit
    return Vector3<Scalar>(gust_x * s, gust_y * s, gust_z * s);
  }
};

}  // namespace quadform
