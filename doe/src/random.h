// Fixed 64-bit generators for reproducible run orders.
//
// std::shuffle and std::uniform_int_distribution are specified only up to their statistical
// properties, so libstdc++, libc++ and MSVC give different permutations for the same seed.
// The run order of a design is part of the experiment record, so it is drawn here with
// generators whose every output is fixed by their published reference code:
//   * SplitMix64 (Steele, Lea & Flood 2014; Vigna's splitmix64.c) expands the user seed into
//     the 256-bit xoshiro state, as the xoshiro authors recommend;
//   * xoshiro256** 1.0 (Blackman & Vigna 2018) draws the numbers.
// Only unsigned 64-bit arithmetic is used, whose results C++ defines exactly.
#pragma once

#include <array>
#include <cstdint>

namespace pelletcal::doe::internal {

class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t Next() {
    std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }

 private:
  std::uint64_t state_;
};

class Xoshiro256StarStar {
 public:
  // Seeds the state from SplitMix64(seed). The SplitMix64 output is a bijection of its
  // counter, so four successive outputs are distinct and the forbidden all-zero state
  // cannot occur.
  explicit Xoshiro256StarStar(std::uint64_t seed) {
    SplitMix64 expand(seed);
    for (std::uint64_t& word : s_) word = expand.Next();
  }
  // Raw state, for checking against the published test vector (state {1, 2, 3, 4}).
  explicit Xoshiro256StarStar(const std::array<std::uint64_t, 4>& state) : s_(state) {}

  std::uint64_t Next() {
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

  // Uniform integer in [0, bound), bound >= 1, without modulo bias: outputs below
  // 2^64 mod bound are rejected, so each residue is hit by the same number of outputs.
  std::uint64_t UniformBelow(std::uint64_t bound) {
    const std::uint64_t threshold = (0 - bound) % bound;  // = 2^64 mod bound
    for (;;) {
      const std::uint64_t r = Next();
      if (r >= threshold) return r % bound;
    }
  }

 private:
  static std::uint64_t RotateLeft(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::array<std::uint64_t, 4> s_;
};

}  // namespace pelletcal::doe::internal
