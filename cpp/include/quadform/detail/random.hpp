// A portable random stream (SplitMix64) for the truth world, so that the C++ and the NumPy reference draw the
// same numbers (docs/algorithm.md section 6, "Random numbers").
#pragma once

#include <cmath>
#include <cstdint>

#include "quadform/detail/seed.hpp"

namespace quadform {
namespace detail {

constexpr std::uint64_t kGolden = 0x9E3779B97F4A7C15ull;

// The normals must be the NumPy reference's bit for bit (section 6), so their arithmetic is never fused into
// multiply-adds, whatever the build allows elsewhere (GCC's default -ffp-contract=fast fuses them under -mfma or
// -march=native; that moves half the draws by an ulp).
#if defined(__clang__)
#define QUADFORM_EXACT_FP_BEGIN _Pragma("clang fp contract(off)")
#define QUADFORM_EXACT_FP_FN
#elif defined(__GNUC__)
#define QUADFORM_EXACT_FP_BEGIN
#define QUADFORM_EXACT_FP_FN __attribute__((optimize("fp-contract=off")))
#else
#define QUADFORM_EXACT_FP_BEGIN
#define QUADFORM_EXACT_FP_FN
#endif

/// Horner's rule from the highest coefficient: (((c[7] x + c[6]) x + ...) x + c[0].
QUADFORM_EXACT_FP_FN inline double horner8(const double (&c)[8], double x) noexcept {
  QUADFORM_EXACT_FP_BEGIN
  double v = c[7];
  for (int i = 6; i >= 0; --i) v = v * x + c[i];
  return v;
}

/// Phi^-1(p) for p in (0, 1): Wichura's AS 241 (PPND16, Applied Statistics 37(3), 1988; relative error about
/// 1e-16), with its coefficients c0..c7 (docs/algorithm.md section 6). Outside (0, 1) (and at its ends) the
/// result is NaN; the streams never draw such a p.
QUADFORM_EXACT_FP_FN inline double normal_quantile(double p) noexcept {
  QUADFORM_EXACT_FP_BEGIN
  static constexpr double a[8] = {3.3871328727963666080e0,  1.3314166789178437745e2, 1.9715909503065514427e3,
                                  1.3731693765509461125e4,  4.5921953931549871457e4, 6.7265770927008700853e4,
                                  3.3430575583588128105e4,  2.5090809287301226727e3};
  static constexpr double b[8] = {1.0,                      4.2313330701600911252e1, 6.8718700749205790830e2,
                                  5.3941960214247511077e3,  2.1213794301586595867e4, 3.9307895800092710610e4,
                                  2.8729085735721942674e4,  5.2264952788528545610e3};
  static constexpr double c[8] = {1.42343711074968357734e0, 4.63033784615654529590e0, 5.76949722146069140550e0,
                                  3.64784832476320460504e0, 1.27045825245236838258e0, 2.41780725177450611770e-1,
                                  2.27238449892691845833e-2, 7.74545014278341407640e-4};
  static constexpr double d[8] = {1.0,                       2.05319162663775882187e0, 1.67638483018380384940e0,
                                  6.89767334985100004550e-1, 1.48103976427480074590e-1, 1.51986665636164571966e-2,
                                  5.47593808499534494600e-4, 1.05075007164441684324e-9};
  static constexpr double e[8] = {6.65790464350110377720e0,  5.46378491116411436990e0, 1.78482653991729133580e0,
                                  2.96560571828504891230e-1, 2.65321895265761230930e-2, 1.24266094738807843860e-3,
                                  2.71155556874348757815e-5, 2.01033439929228813265e-7};
  static constexpr double f[8] = {1.0,                       5.99832206555887937690e-1, 1.36929880922735805310e-1,
                                  1.48753612908506148525e-2, 7.86869131145613259100e-4, 1.84631831751005468180e-5,
                                  1.42151175831644588870e-7, 2.04426310338993978564e-15};
  const double q = p - 0.5;
  if (std::fabs(q) <= 0.425) {
    const double r = 0.180625 - q * q;
    return q * horner8(a, r) / horner8(b, r);
  }
  double r = std::sqrt(-std::log(q < 0.0 ? p : 1.0 - p));
  double n;
  if (r <= 5.0) {
    r -= 1.6;
    n = horner8(c, r) / horner8(d, r);
  } else {
    r -= 5.0;
    n = horner8(e, r) / horner8(f, r);
  }
  return q < 0.0 ? -n : n;
}

#undef QUADFORM_EXACT_FP_BEGIN  // this header's own
#undef QUADFORM_EXACT_FP_FN

/// The j-th output of a stream with key s is mix(s + kGolden (j + 1)): counter-based, so a stream costs one
/// 64-bit state and restarts exactly from its key.
class Stream {
 public:
  constexpr Stream() = default;
  explicit constexpr Stream(std::uint64_t key) noexcept : key_(key), state_(key) {}

  void reset() noexcept { state_ = key_; }

  std::uint64_t next() noexcept {
    state_ += kGolden;
    std::uint64_t z = state_;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  /// In [0, 1), 53 bits.
  double uniform() noexcept { return double(next() >> 11) * 0x1.0p-53; }
  /// One output: Phi^-1 of the odd multiple (2 (o >> 12) + 1) 2^-53 of 2^-53, in (0, 1) and exact (section 6).
  double normal() noexcept { return normal_quantile(double(2 * (next() >> 12) + 1) * 0x1.0p-53); }

 private:
  std::uint64_t key_{0};
  std::uint64_t state_{0};
};

/// What a vehicle's stream is for (docs/algorithm.md section 6).
enum class VehiclePurpose : std::uint64_t { kTruth = 0, kGustPhase = 1, kWind = 2, kSensors = 3 };

/// The stream of vehicle i (0-based) for one purpose: key derive_seed(seed, 2^32 + 16 i + purpose).
inline Stream vehicle_stream(long long seed, std::size_t vehicle, VehiclePurpose purpose) noexcept {
  const std::uint64_t id = (std::uint64_t(1) << 32) + 16u * std::uint64_t(vehicle) + std::uint64_t(purpose);
  return Stream(derive_seed(static_cast<std::uint64_t>(seed), id));
}

}  // namespace detail
}  // namespace quadform
