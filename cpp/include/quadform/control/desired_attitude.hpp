// Desired roll and pitch from the horizontal virtual control (eq 25), with the tilt limit.
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Core>

namespace quadform {

template <typename Scalar>
struct DesiredAttitude {
  Scalar phi{0};                        ///< [rad] phi_d of eq 25
  Scalar theta{0};                      ///< [rad] theta_d of eq 25
  Scalar thrust{0};                     ///< [N] the thrust F used in eq 25
  Eigen::Matrix<Scalar, 2, 1> u_limited;  ///< (U1, U2) after the tilt limit [m/s^2]
  bool tilt_limited{false};
};

/// Eq 25 with the thrust that realises the commanded acceleration vector (erratum 7).
///
/// @note The paper uses "the feedback thrust F" in eq 25; with eq 31 that is an algebraic loop. We use
///       `F = m |(U1, U2, a_z)|`, with `a_z` the vertical specific force that eq 31 asks for (at least
///       `0.1 g`), which keeps both arcsin arguments in [-1, 1] by construction. `(U1, U2)` is first scaled so
///       that the tilt `acos(cos phi_d cos theta_d)` stays within `tilt_max` (a documented saturation).
template <typename Scalar>
DesiredAttitude<Scalar> desired_attitude(const Eigen::Matrix<Scalar, 2, 1>& u, Scalar a_z, Scalar mass,
                                         Scalar gravity, Scalar tan_tilt_max) noexcept {
  DesiredAttitude<Scalar> out;
  const Scalar a_v = std::max(a_z, Scalar(0.1) * gravity);
  const Scalar horizontal_max = a_v * tan_tilt_max;
  const Scalar norm = u.norm();
  out.u_limited = u;
  if (norm > horizontal_max) {
    out.u_limited *= horizontal_max / norm;
    out.tilt_limited = true;
  }
  const Scalar u1 = out.u_limited(0), u2 = out.u_limited(1);
  out.thrust = mass * std::sqrt(u1 * u1 + u2 * u2 + a_v * a_v);
  const Scalar mu1 = mass * u1;
  const auto clamp1 = [](Scalar x) { return std::min(Scalar(1), std::max(Scalar(-1), x)); };
  out.phi = std::asin(clamp1(mu1 / out.thrust));
  out.theta = std::asin(clamp1(mass * u2 / std::sqrt(out.thrust * out.thrust - mu1 * mu1)));
  return out;
}

}  // namespace quadform
