// Counter-based random numbers (physics.md §4.9): a value is a pure function of
// (seed, stream, index), never of a per-thread generator, so fills are thread-independent.
#pragma once
#include <cmath>
#include <cstdint>

#include "lbdem/core/real.hpp"

namespace lbdem::dem {

inline std::uint64_t splitmix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// Uniform in (0, 1).
inline Real counter_uniform(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) {
  const std::uint64_t h = splitmix64(splitmix64(splitmix64(seed) ^ stream) ^ index);
  return (static_cast<Real>(h >> 11) + 0.5) * 0x1.0p-53;
}

/// Standard normal (Box-Muller on two counter uniforms).
inline Real counter_normal(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) {
  const Real u1 = counter_uniform(seed, stream, 2 * index);
  const Real u2 = counter_uniform(seed, stream, 2 * index + 1);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

}  // namespace lbdem::dem
