// Seeds of independent generators derived from one run seed (SplitMix64), so that each link and the noise
// have their own reproducible stream.
#pragma once

#include <cstdint>

namespace quadform {
namespace detail {

constexpr std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t stream) noexcept {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace detail
}  // namespace quadform
