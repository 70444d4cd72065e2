// Body-frame quadratic parasitic drag on the air-relative velocity (truth.drag; docs/algorithm.md section 6),
// as RotorPy models it: D_b = -|v_b| c . v_b with v_b = R^T (v - w_air).
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "quadform/detail/attitude_trig.hpp"
#include "quadform/plant/types.hpp"

namespace quadform {

template <typename Scalar>
using Matrix3 = Eigen::Matrix<Scalar, 3, 3>;

/// R = R_z(psi) R_y(theta) R_x(phi), body to earth (z up); its third column is eq 5's thrust direction.
template <typename Scalar>
Matrix3<Scalar> rotation_from_euler(const detail::AttitudeTrig<Scalar>& a) noexcept {
  Matrix3<Scalar> r;
  r << a.cpsi * a.cth, a.cpsi * a.sth * a.sphi - a.spsi * a.cphi, a.cpsi * a.sth * a.cphi + a.spsi * a.sphi,  //
      a.spsi * a.cth, a.spsi * a.sth * a.sphi + a.cpsi * a.cphi, a.spsi * a.sth * a.cphi - a.cpsi * a.sphi,   //
      -a.sth, a.cth * a.sphi, a.cth * a.cphi;
  return r;
}

/// The drag acceleration [m/s^2, earth frame] of a vehicle of mass m with attitude R, velocity v, in wind w_air.
template <typename Scalar>
Vector3<Scalar> drag_acceleration(const Matrix3<Scalar>& r, const Vector3<Scalar>& v, const Vector3<Scalar>& w_air,
                                  const Vector3<Scalar>& c, Scalar mass) noexcept {
  const Vector3<Scalar> vb = r.transpose() * (v - w_air);
  return -(vb.norm() / mass) * (r * c.cwiseProduct(vb));
}

}  // namespace quadform
