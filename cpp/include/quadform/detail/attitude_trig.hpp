// Sines and cosines of the three Euler angles of a state, computed once per step and shared.
#pragma once

#include <cmath>

#include "quadform/plant/types.hpp"
#include "quadform/simd/lanes.hpp"

namespace quadform {
namespace detail {

/// `Scalar` may be Lanes<N> (simd/lanes.hpp: its sines and cosines in packed arithmetic).
template <typename Scalar>
struct AttitudeTrig {
  Scalar sphi, cphi, sth, cth, spsi, cpsi;

  explicit AttitudeTrig(const State12<Scalar>& s) noexcept {
    simd::sincos(s(kPhi), &sphi, &cphi);
    simd::sincos(s(kTheta), &sth, &cth);
    simd::sincos(s(kPsi), &spsi, &cpsi);
  }

  /// cos(theta) cos(phi): the vertical component of the thrust axis.
  Scalar tilt_cos() const noexcept { return cth * cphi; }
};

}  // namespace detail
}  // namespace quadform
