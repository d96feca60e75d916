// Deterministic seeding: every random decision of the generator draws from a std::mt19937_64 seeded from the
// dataset seed and a name or index, so output does not depend on thread scheduling or standard-library hashes.
#pragma once

#include <cstdint>
#include <random>
#include <string>

namespace objrec::datagen {

using Rng = std::mt19937_64;

/// SplitMix64 finaliser: a well-mixed 64-bit function of x.
inline std::uint64_t mix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/// FNV-1a hash of a name (stable across platforms, unlike std::hash).
inline std::uint64_t hashName(const std::string& s) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : s) h = (h ^ c) * 0x100000001b3ull;
  return h;
}

/// Seed of sub-stream `index` of stream `seed`.
inline std::uint64_t seedFor(std::uint64_t seed, std::uint64_t index) { return mix64(mix64(seed) ^ mix64(index + 0x51ed27ull)); }

inline float uniform(Rng& rng, float lo, float hi) { return std::uniform_real_distribution<float>(lo, hi)(rng); }

}  // namespace objrec::datagen
