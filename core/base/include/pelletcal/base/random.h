// Deterministic 64-bit random numbers, the project's only generators.
//
// The standard engines' distributions, std::shuffle and std::uniform_int_distribution are
// specified only up to their statistical properties, so libstdc++, libc++ and MSVC give
// different sequences for the same seed. Packings, run orders, Sobol scrambling and campaign
// run seeds are part of the experiment record, so they are drawn here with generators whose
// every output is fixed by their published reference code (Blackman & Vigna,
// https://prng.di.unimi.it/):
//   * SplitMix64 (Steele, Lea & Flood 2014; Vigna's splitmix64.c), which also expands a
//     user seed into the 256-bit xoshiro state, as the xoshiro authors recommend;
//   * xoshiro256** 1.0 (Blackman & Vigna 2018).
// Only unsigned 64-bit arithmetic is used, whose results C++ defines exactly; the mapping to
// doubles (53 random bits) and to integers below a bound is done here, not by <random>.
#pragma once

#include <array>
#include <cstdint>

namespace pelletcal::base {

// One SplitMix64 output from state `x`: the state advanced by the golden-ratio increment,
// then mixed. A bijection of x, used as a 64-bit hash (e.g. seeds derived from a campaign
// seed); equal to SplitMix64(x).Next().
constexpr std::uint64_t SplitMixHash(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

class SplitMix64 {
 public:
  explicit constexpr SplitMix64(std::uint64_t seed) : state_(seed) {}
  constexpr std::uint64_t Next() {
    const std::uint64_t out = SplitMixHash(state_);
    state_ += 0x9e3779b97f4a7c15ULL;
    return out;
  }

 private:
  std::uint64_t state_;
};

class Xoshiro256StarStar {
 public:
  // Seeds the state from SplitMix64(seed). The SplitMix64 output is a bijection of its
  // counter, so four successive outputs are distinct and the forbidden all-zero state
  // cannot occur.
  explicit constexpr Xoshiro256StarStar(std::uint64_t seed) : s_{} {
    SplitMix64 expand(seed);
    for (std::uint64_t& word : s_) word = expand.Next();
  }
  // Raw state, for checking against the published test vector (state {1, 2, 3, 4}).
  explicit constexpr Xoshiro256StarStar(const std::array<std::uint64_t, 4>& state) : s_(state) {}

  constexpr std::uint64_t Next() {
    const std::uint64_t result = RotateLeft(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = RotateLeft(s_[3], 45);
    return result;
  }

  // Uniform in [0, 1) with 53 bits of resolution (the top 53 bits of Next()).
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  // Uniform in [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }

  // Uniform integer in [0, bound), bound >= 1, without modulo bias: outputs below
  // 2^64 mod bound are rejected, so each residue is hit by the same number of outputs.
  constexpr std::uint64_t UniformBelow(std::uint64_t bound) {
    const std::uint64_t threshold = (0 - bound) % bound;  // = 2^64 mod bound
    for (;;) {
      const std::uint64_t r = Next();
      if (r >= threshold) return r % bound;
    }
  }

 private:
  static constexpr std::uint64_t RotateLeft(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::array<std::uint64_t, 4> s_;
};

}  // namespace pelletcal::base
