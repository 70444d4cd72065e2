// The leader-follower relative motion of paper eq 1-3 and 7, and the conversion of eq 13.
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "quadform/math.hpp"
#include "quadform/plant/types.hpp"

namespace quadform {

template <typename Scalar>
using Vector4 = Eigen::Matrix<Scalar, 4, 1>;  ///< (x, y, z, psi) channels of the formation

/// The cosine and sine of a yaw angle (the leader's frame M of eq 1), computed once for all that turn by it:
/// the ground station's followers share their leader's.
template <typename Scalar>
struct YawFrame {
  Scalar c{1}, s{0};
  YawFrame() = default;
  explicit YawFrame(Scalar psi) noexcept : c(std::cos(psi)), s(std::sin(psi)) {}
};

/// Eq 2: the follower in the leader's yaw frame M (eq 1): (lambda_x, lambda_y, lambda_z, lambda_psi),
/// lambda_psi wrapped to (-pi, pi]. `m`: the frame of leader(kPsi).
template <typename Scalar>
Vector4<Scalar> relative_state(const State12<Scalar>& leader, const State12<Scalar>& follower,
                               const YawFrame<Scalar>& m) noexcept {
  const Scalar dx = follower(kX) - leader(kX), dy = follower(kY) - leader(kY);
  return Vector4<Scalar>(dx * m.c + dy * m.s, dy * m.c - dx * m.s, follower(kZ) - leader(kZ),
                         wrap_angle(follower(kPsi) - leader(kPsi)));
}
template <typename Scalar>
Vector4<Scalar> relative_state(const State12<Scalar>& leader, const State12<Scalar>& follower) noexcept {
  return relative_state(leader, follower, YawFrame<Scalar>(leader(kPsi)));
}

/// Eq 3: the derivative of eq 2.
template <typename Scalar>
Vector4<Scalar> relative_rate(const State12<Scalar>& leader, const State12<Scalar>& follower) noexcept {
  const Vector4<Scalar> lam = relative_state(leader, follower);
  const Scalar c = std::cos(leader(kPsi)), s = std::sin(leader(kPsi));
  const Scalar du = follower(kU) - leader(kU), dv = follower(kV) - leader(kV);
  const Scalar r1 = leader(kR);
  return Vector4<Scalar>(lam(1) * r1 + c * du + s * dv, -lam(0) * r1 + c * dv - s * du, follower(kW) - leader(kW),
                         follower(kR) - leader(kR));
}

/// Eq 7's u: the follower's velocity in the leader's frame, (cos psi1 u2 + sin psi1 v2, ..., w2, r2).
template <typename Scalar>
Vector4<Scalar> follower_input(const State12<Scalar>& leader, const State12<Scalar>& follower) noexcept {
  const Scalar c = std::cos(leader(kPsi)), s = std::sin(leader(kPsi));
  return Vector4<Scalar>(c * follower(kU) + s * follower(kV), c * follower(kV) - s * follower(kU), follower(kW),
                         follower(kR));
}

/// Eq 7's f(lambda), so that lambda' = f + u (without delay and disturbance).
///
/// @note Erratum 4: the paper prints `-lambda_x r1 - cos psi1 v1 + cos psi1 u1` in the second row;
///       differentiating eq 2 gives `+ sin psi1 u1`. The controller never evaluates f (its ESO estimates it);
///       this function is the model the tests check eq 3 against.
/// `m`: the frame of leader(kPsi).
template <typename Scalar>
Vector4<Scalar> formation_f(const Vector4<Scalar>& lam, const State12<Scalar>& leader,
                            const YawFrame<Scalar>& m) noexcept {
  const Scalar u1 = leader(kU), v1 = leader(kV), r1 = leader(kR);
  return Vector4<Scalar>(lam(1) * r1 - m.c * u1 - m.s * v1, -lam(0) * r1 - m.c * v1 + m.s * u1, -leader(kW), -r1);
}
template <typename Scalar>
Vector4<Scalar> formation_f(const Vector4<Scalar>& lam, const State12<Scalar>& leader) noexcept {
  return formation_f(lam, leader, YawFrame<Scalar>(leader(kPsi)));
}

/// Eq 13: a vector given in the leader's frame (x, y channels) back in the earth frame; z passes through.
template <typename Scalar>
Vector3<Scalar> to_earth_frame(const Vector4<Scalar>& v, const YawFrame<Scalar>& m) noexcept {
  return Vector3<Scalar>(v(0) * m.c - v(1) * m.s, v(0) * m.s + v(1) * m.c, v(2));
}
template <typename Scalar>
Vector3<Scalar> to_earth_frame(const Vector4<Scalar>& v, Scalar psi_leader) noexcept {
  return to_earth_frame(v, YawFrame<Scalar>(psi_leader));
}

/// The inverse of eq 13 on (x, y, z) with a yaw-rate fourth channel: earth-frame velocity into the leader frame.
template <typename Scalar>
Vector4<Scalar> to_leader_frame(const Vector3<Scalar>& v, Scalar yaw_rate, Scalar psi_leader) noexcept {
  const Scalar c = std::cos(psi_leader), s = std::sin(psi_leader);
  return Vector4<Scalar>(v(0) * c + v(1) * s, v(1) * c - v(0) * s, v(2), yaw_rate);
}

}  // namespace quadform
