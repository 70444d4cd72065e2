// Fixed-size vector types shared by the plant and the controllers.
#pragma once

#include <Eigen/Core>

namespace quadform {

/// Index of each of the 12 states of eq 5 (earth frame): X, V, xi, Omega.
enum StateIndex : int { kX = 0, kY, kZ, kU, kV, kW, kPhi, kTheta, kPsi, kP, kQ, kR, kStateSize };

template <typename Scalar>
using State12 = Eigen::Matrix<Scalar, 12, 1>;  ///< x y z u v w phi theta psi p q r  [m, m/s, rad, rad/s]
template <typename Scalar>
using Wrench = Eigen::Matrix<Scalar, 4, 1>;  ///< F [N], tau_phi, tau_theta, tau_psi [N m]
template <typename Scalar>
using RotorSpeeds = Eigen::Matrix<Scalar, 4, 1>;  ///< w1..w4 [rad/s]
template <typename Scalar>
using Vector3 = Eigen::Matrix<Scalar, 3, 1>;

}  // namespace quadform
