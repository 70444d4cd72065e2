// Rigid-body (Newton-Euler) dynamics of the true vehicle (truth.dynamics = "rigid_body"; docs/algorithm.md
// section 6): body rates, gyroscopic coupling of the body, a unit-quaternion attitude. The controller still
// sees the 12-vector of eq 5 (Euler angles and Euler-angle rates) computed from it.
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross()

#include "quadform/math.hpp"
#include "quadform/plant/quadrotor_params.hpp"
#include "quadform/plant/types.hpp"

namespace quadform {

/// Position, earth-frame velocity, quaternion q0..q3 (body to earth, scalar first), body rates.
template <typename Scalar>
using RigidState = Eigen::Matrix<Scalar, 13, 1>;

enum RigidIndex : int { kRbPos = 0, kRbVel = 3, kRbQuat = 6, kRbRate = 10 };

/// Body to earth rotation of a unit quaternion.
template <typename Scalar>
Eigen::Matrix<Scalar, 3, 3> rotation_from_quaternion(const RigidState<Scalar>& x) noexcept {
  const Scalar w = x(kRbQuat), a = x(kRbQuat + 1), b = x(kRbQuat + 2), c = x(kRbQuat + 3);
  Eigen::Matrix<Scalar, 3, 3> r;
  r << 1 - 2 * (b * b + c * c), 2 * (a * b - w * c), 2 * (a * c + w * b),  //
      2 * (a * b + w * c), 1 - 2 * (a * a + c * c), 2 * (b * c - w * a),   //
      2 * (a * c - w * b), 2 * (b * c + w * a), 1 - 2 * (a * a + b * b);
  return r;
}

/// Newton-Euler: p' = v; v' = (F/m) R e_z - g e_z + accel; q' = q (x) (0, omega) / 2;
/// omega' = J^-1 (tau - omega x J omega). `accel` holds the gust and the drag;
/// `r` = rotation_from_quaternion(x) (a caller that needs it too, for the drag, computes it once).
template <typename Scalar>
RigidState<Scalar> rigid_body_derivative(const RigidState<Scalar>& x, const Eigen::Matrix<Scalar, 3, 3>& r,
                                         const Wrench<Scalar>& u, const Vector3<Scalar>& accel,
                                         const QuadrotorParams<Scalar>& p) noexcept {
  RigidState<Scalar> dx;
  dx.template segment<3>(kRbPos) = x.template segment<3>(kRbVel);
  Vector3<Scalar> acc = (u(0) / p.mass) * r.col(2) + accel;
  acc(2) -= p.gravity;
  dx.template segment<3>(kRbVel) = acc;
  const Scalar w = x(kRbQuat), a = x(kRbQuat + 1), b = x(kRbQuat + 2), c = x(kRbQuat + 3);
  const Scalar wp = x(kRbRate), wq = x(kRbRate + 1), wr = x(kRbRate + 2);
  const Scalar half(0.5);
  dx(kRbQuat) = half * (-a * wp - b * wq - c * wr);
  dx(kRbQuat + 1) = half * (w * wp + b * wr - c * wq);
  dx(kRbQuat + 2) = half * (w * wq + c * wp - a * wr);
  dx(kRbQuat + 3) = half * (w * wr + a * wq - b * wp);
  const Vector3<Scalar> j(p.inertia_x, p.inertia_y, p.inertia_z);
  const Vector3<Scalar> omega = x.template segment<3>(kRbRate);
  const Vector3<Scalar> gyro = omega.cross(j.cwiseProduct(omega));
  dx.template segment<3>(kRbRate) = (u.template tail<3>() - gyro).cwiseQuotient(j);
  return dx;
}

/// The same, the rotation computed here.
template <typename Scalar>
RigidState<Scalar> rigid_body_derivative(const RigidState<Scalar>& x, const Wrench<Scalar>& u,
                                         const Vector3<Scalar>& accel, const QuadrotorParams<Scalar>& p) noexcept {
  return rigid_body_derivative(x, rotation_from_quaternion(x), u, accel, p);
}

/// The rigid state of a 12-vector of eq 5 (ZYX Euler angles, Euler-angle rates).
template <typename Scalar>
RigidState<Scalar> rigid_from_state12(const State12<Scalar>& s) noexcept {
  const Scalar hp = s(kPhi) / 2, ht = s(kTheta) / 2, hs = s(kPsi) / 2;
  const Scalar cp = std::cos(hp), sp = std::sin(hp), ct = std::cos(ht), st = std::sin(ht), cs = std::cos(hs),
               ss = std::sin(hs);
  RigidState<Scalar> x;
  x.template segment<3>(kRbPos) = s.template segment<3>(kX);
  x.template segment<3>(kRbVel) = s.template segment<3>(kU);
  x(kRbQuat) = cp * ct * cs + sp * st * ss;
  x(kRbQuat + 1) = sp * ct * cs - cp * st * ss;
  x(kRbQuat + 2) = cp * st * cs + sp * ct * ss;
  x(kRbQuat + 3) = cp * ct * ss - sp * st * cs;
  const Scalar sphi = std::sin(s(kPhi)), cphi = std::cos(s(kPhi)), sth = std::sin(s(kTheta)),
               cth = std::cos(s(kTheta));
  const Scalar dphi = s(kP), dth = s(kQ), dpsi = s(kR);
  x(kRbRate) = dphi - sth * dpsi;
  x(kRbRate + 1) = cphi * dth + sphi * cth * dpsi;
  x(kRbRate + 2) = -sphi * dth + cphi * cth * dpsi;
  return x;
}

/// The 12-vector of eq 5 of a rigid state; psi unwrapped against `psi_prev` so that it is continuous.
template <typename Scalar>
State12<Scalar> state12_from_rigid(const RigidState<Scalar>& x, Scalar psi_prev) noexcept {
  const Scalar w = x(kRbQuat), a = x(kRbQuat + 1), b = x(kRbQuat + 2), c = x(kRbQuat + 3);
  State12<Scalar> s;
  s.template segment<3>(kX) = x.template segment<3>(kRbPos);
  s.template segment<3>(kU) = x.template segment<3>(kRbVel);
  const Scalar phi = std::atan2(2 * (w * a + b * c), 1 - 2 * (a * a + b * b));
  const Scalar theta = std::asin(std::clamp(Scalar(2 * (w * b - c * a)), Scalar(-1), Scalar(1)));
  const Scalar psi_raw = std::atan2(2 * (w * c + a * b), 1 - 2 * (b * b + c * c));
  s(kPhi) = phi;
  s(kTheta) = theta;
  s(kPsi) = psi_prev + wrap_angle(psi_raw - psi_prev);
  const Scalar sphi = std::sin(phi), cphi = std::cos(phi), cth = std::cos(theta), tth = std::tan(theta);
  const Scalar wp = x(kRbRate), wq = x(kRbRate + 1), wr = x(kRbRate + 2);
  const Scalar m = wq * sphi + wr * cphi;
  s(kP) = wp + m * tth;
  s(kQ) = wq * cphi - wr * sphi;
  s(kR) = m / cth;
  return s;
}

}  // namespace quadform
