// Small scalar helpers shared by every layer, public (users of the blocks need wrap_angle and deg_to_rad too).
#pragma once

#include <cmath>
#include <cstdint>
#include <type_traits>

namespace quadform {

/// sign(x) with sign(0) = 0, as in Han's ADRC functions.
template <typename Scalar>
constexpr Scalar sign(Scalar x) noexcept {
  return static_cast<Scalar>((Scalar(0) < x) - (x < Scalar(0)));
}

/// sign(sin(x)), bit for bit what sign(std::sin(x)) gives (sign(0) = +0), for any x: the gust's square wave
/// (Section V) at every RK4 stage, where libm's sine was most of its cost.
///
/// For a double with |x| <= 1e6 it is the parity of k = round(x / pi) and the sign of d = x - k pi, with pi in two
/// parts (Cody and Waite): pi1, pi cut to 33 bits (31 significant), makes k pi1 exact (|k| < 2^19 here) and
/// x - k pi1 exact (Sterbenz: x and k pi1 are within a factor of 2), and pi2 = pi - pi1 rounded leaves 7e-27 of
/// pi. So the exact (x - k pi1) - fl(k pi2) is within 7e-21 of x - k pi (the rounding of k pi2, 4.3e-21, and k
/// times that 7e-27). Its rounding to d keeps its sign, and 1e-18 is a double, so where |d| > 1e-18 the sign of d
/// is the sign of x - k pi; sin(x) = (-1)^k sin(x - k pi) then has the sign that libm's sine (faithful: within an
/// ulp, so of the right sign) returns. Fused multiply-adds (-mfma) only drop the rounding of k pi2. Within 1e-18
/// of a multiple of pi (no double in the range is, but those within 1e-18 of 0), beyond 1e6 and for a value that
/// is not finite it takes libm's sine itself; any other Scalar takes it always.
template <typename Scalar>
inline Scalar sign_of_sine(Scalar x) noexcept {
  if constexpr (std::is_same_v<Scalar, double>) {
    constexpr double kInvPi = 0x1.45f306dc9c883p-2;  // 1/pi rounded
    constexpr double kPi1 = 0x1.921fb544p+1;          // pi to 33 bits
    constexpr double kPi2 = 0x1.0b4611a626331p-33;    // pi - kPi1, rounded
    if (std::fabs(x) <= 1e6) {
      const double y = x * kInvPi;
      const auto k = static_cast<std::int64_t>(y + (y < 0.0 ? -0.5 : 0.5));  // |k| <= 318,310
      const double kd = static_cast<double>(k);
      const double d = (x - kd * kPi1) - kd * kPi2;
      if (std::fabs(d) > 1e-18) return (d > 0.0) == ((k & 1) == 0) ? 1.0 : -1.0;
    }
  }
  return sign(static_cast<Scalar>(std::sin(x)));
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
