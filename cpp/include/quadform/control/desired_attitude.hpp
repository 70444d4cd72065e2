// Desired roll and pitch from the horizontal virtual control (eq 25), with the tilt limit.
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Core>

#include "quadform/simd/lanes.hpp"

namespace quadform {

template <typename Value>
struct DesiredAttitude {
  Value phi{0.0};                        ///< [rad] phi_d of eq 25
  Value theta{0.0};                      ///< [rad] theta_d of eq 25
  Value thrust{0.0};                     ///< [N] the thrust F used in eq 25
  Eigen::Matrix<Value, 2, 1> u_limited;  ///< (U1, U2) after the tilt limit [m/s^2]
  simd::Mask<Value> tilt_limited{false};
};

/// Eq 25 with the thrust that realises the commanded acceleration vector (erratum 7).
///
/// @note The paper uses "the feedback thrust F" in eq 25; with eq 31 that is an algebraic loop. We use
///       `F = m |(U1, U2, a_z)|`, with `a_z` the vertical specific force that eq 31 asks for (at least
///       `0.1 g`), which keeps both arcsin arguments in [-1, 1] by construction. `(U1, U2)` is first scaled so
///       that the tilt `acos(cos phi_d cos theta_d)` stays within `tilt_max` (a documented saturation).
///       `Value` is Scalar, or Lanes<N> for N vehicles (simd/lanes.hpp).
template <typename Value, typename Scalar>
DesiredAttitude<Value> desired_attitude(const Eigen::Matrix<Value, 2, 1>& u, const Value& a_z, Scalar mass,
                                        Scalar gravity, Scalar tan_tilt_max) noexcept {
  DesiredAttitude<Value> out;
  const Value a_v = simd::max(a_z, Value(Scalar(0.1) * gravity));
  const Value horizontal_max = a_v * tan_tilt_max;
  const Value norm = u.norm();
  out.u_limited = u;
  out.tilt_limited = norm > horizontal_max;
  if (simd::any(out.tilt_limited)) {
    const Value scale = horizontal_max / norm;
    for (int i = 0; i < 2; ++i) simd::assign_where(out.tilt_limited, out.u_limited(i), Value(u(i) * scale));
  }
  const Value u1 = out.u_limited(0), u2 = out.u_limited(1);
  out.thrust = mass * simd::sqrt(Value(u1 * u1 + u2 * u2 + a_v * a_v));
  const Value mu1 = mass * u1;
  const auto clamp1 = [](const Value& x) { return simd::min(Value(Scalar(1)), simd::max(Value(Scalar(-1)), x)); };
  out.phi = simd::asin(clamp1(Value(mu1 / out.thrust)));
  out.theta = simd::asin(clamp1(Value(mass * u2 / simd::sqrt(Value(out.thrust * out.thrust - mu1 * mu1)))));
  return out;
}

}  // namespace quadform
