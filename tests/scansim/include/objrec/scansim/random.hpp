// Random numbers of objrec-scansim: its own generator (xoshiro256**) and its own uniform and normal draws
// (Box-Muller), so that a seed gives the same files with any C++ standard library and any thread count. Every
// model view and every query draws from a stream of its own, keyed by (dataset seed, name or index).
#pragma once

#include <cmath>
#include <cstdint>
#include <string>

namespace objrec::scansim {

/// 64-bit mixing step of SplitMix64 (used to expand seeds, never as the generator itself).
inline std::uint64_t splitMix(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// A stable 64-bit key of a text (the dataset's stream names, object names): 64-bit djb2 variant, then mixed.
inline std::uint64_t textKey(const std::string& s) {
  std::uint64_t h = 5381;
  for (unsigned char c : s) h = h * 33 + c;
  return splitMix(h);
}

/// The seed of stream `key` of the dataset seed `seed`.
inline std::uint64_t streamSeed(std::uint64_t seed, std::uint64_t key) {
  std::uint64_t s = seed * 0xD1B54A32D192ED03ull + 0x8CB92BA72F3D8DD7ull;
  const std::uint64_t a = splitMix(s);
  std::uint64_t k = key ^ a;
  return splitMix(k);
}
inline std::uint64_t streamSeed(std::uint64_t seed, const std::string& key) { return streamSeed(seed, textKey(key)); }

/// xoshiro256** (Blackman and Vigna), seeded through SplitMix64.
class Random {
 public:
  explicit Random(std::uint64_t seed) {
    for (auto& w : s_) w = splitMix(seed);
  }
  std::uint64_t next() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }
  /// Uniform in [0, 1).
  double uniform() { return double(next() >> 11) * (1.0 / 9007199254740992.0); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Uniform integer in [0, n).
  std::uint64_t below(std::uint64_t n) { return n ? std::uint64_t(uniform() * double(n)) % n : 0; }
  bool chance(double p) { return uniform() < p; }
  /// Standard normal (Box-Muller; both values of a pair are used).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u1 = uniform();
    while (u1 <= 0) u1 = uniform();
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2.0 * M_PI * u2);
    has_spare_ = true;
    return r * std::cos(2.0 * M_PI * u2);
  }
  double normal(double sigma) { return sigma * normal(); }
  /// Exponential with mean `mean`.
  double exponential(double mean) { return -mean * std::log1p(-uniform()); }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4];
  double spare_ = 0;
  bool has_spare_ = false;
};

}  // namespace objrec::scansim
