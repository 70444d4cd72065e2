// Spectral radius of a small fixed-size matrix: the discrete stability test of observers (configuration time).
#pragma once

#include <Eigen/Eigenvalues>

namespace quadform {
namespace detail {

template <typename Scalar, int N>
Scalar spectral_radius(const Eigen::Matrix<Scalar, N, N>& a) {
  Eigen::EigenSolver<Eigen::Matrix<Scalar, N, N>> solver(a, /*computeEigenvectors=*/false);
  return solver.eigenvalues().cwiseAbs().maxCoeff();
}

}  // namespace detail
}  // namespace quadform
