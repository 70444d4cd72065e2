// Small scalar helpers shared by every layer, public (users of the blocks need wrap_angle and deg_to_rad too).
#pragma once

#include <cmath>

namespace quadform {

/// sign(x) with sign(0) = 0, as in Han's ADRC functions.
template <typename Scalar>
constexpr Scalar sign(Scalar x) noexcept {
  return static_cast<Scalar>((Scalar(0) < x) - (x < Scalar(0)));
}

/// Angle wrapped to (-pi, pi].
template <typename Scalar>
inline Scalar wrap_angle(Scalar a) noexcept {
  const Scalar pi = Scalar(3.14159265358979323846);
  const Scalar two_pi = Scalar(2) * pi;
  if (a > -pi && a <= pi) return a;  // the common case, exact
  a = std::fmod(a + pi, two_pi);
  if (a <= Scalar(0)) a += two_pi;
  return a - pi;
}

template <typename Scalar>
constexpr Scalar deg_to_rad(Scalar deg) noexcept {
  return deg * Scalar(3.14159265358979323846 / 180.0);
}

template <typename Scalar>
constexpr Scalar rad_to_deg(Scalar rad) noexcept {
  return rad * Scalar(180.0 / 3.14159265358979323846);
}

/// Tolerance on event times: a sample time t_k = k h that misses an event time by rounding still counts.
template <typename Scalar>
constexpr Scalar kEventTimeTolerance = Scalar(1e-9);

}  // namespace quadform
