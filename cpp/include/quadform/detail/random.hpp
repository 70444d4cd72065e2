// A portable random stream (SplitMix64) for the truth world, so that the C++ and the NumPy reference draw the
// same numbers (docs/algorithm.md section 6, "Random numbers").
#pragma once

#include <cmath>
#include <cstdint>

#include "quadform/detail/seed.hpp"

namespace quadform {
namespace detail {

constexpr std::uint64_t kGolden = 0x9E3779B97F4A7C15ull;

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
  /// Box-Muller from two consecutive uniforms, one normal per pair (nothing cached).
  double normal() noexcept {
    const double u1 = uniform();
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(1.0 - u1)) * std::cos(6.283185307179586 * u2);
  }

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
