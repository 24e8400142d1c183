// Counter-based hashing for deterministic, rank-independent set-up (random insertion, radius
// draws, test packings, sample hashes): Steele, Lea & Flood's splitmix64 finaliser.
#pragma once
#include <cstdint>

namespace wetpack {

/// Splitmix64 hash of `x` (a bijection of 64-bit integers).
constexpr std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

/// Uniform double in [0, 1) from a hash value (its top 53 bits).
constexpr double unit_real(std::uint64_t h) {
  return static_cast<double>(h >> 11) * 0x1.0p-53;
}

} // namespace wetpack
