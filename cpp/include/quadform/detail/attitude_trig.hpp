// Sines and cosines of the three Euler angles of a state, computed once per step and shared.
#pragma once

#include <cmath>

#include "quadform/plant/types.hpp"

namespace quadform {
namespace detail {

template <typename Scalar>
struct AttitudeTrig {
  Scalar sphi, cphi, sth, cth, spsi, cpsi;

  explicit AttitudeTrig(const State12<Scalar>& s) noexcept
      : sphi(std::sin(s(kPhi))),
        cphi(std::cos(s(kPhi))),
        sth(std::sin(s(kTheta))),
        cth(std::cos(s(kTheta))),
        spsi(std::sin(s(kPsi))),
        cpsi(std::cos(s(kPsi))) {}

  /// cos(theta) cos(phi): the vertical component of the thrust axis.
  Scalar tilt_cos() const noexcept { return cth * cphi; }
};

}  // namespace detail
}  // namespace quadform
