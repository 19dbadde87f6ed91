#include "sobol.h"

#include <array>
#include <cstddef>

#include "pelletcal/base/random.h"

namespace pelletcal::optimize::internal {
namespace {

// Joe & Kuo (2008) primitive polynomials and initial direction numbers for dimensions
// 2-21: degree s, coefficient bits a, and m_1..m_s. Dimension 1 is the van der Corput
// sequence and needs none.
struct DirectionSeed {
  int s;
  std::uint32_t a;
  std::array<std::uint32_t, 7> m;
};
constexpr std::array<DirectionSeed, 20> kJoeKuo = {{
    {1, 0, {1}},
    {2, 1, {1, 3}},
    {3, 1, {1, 3, 1}},
    {3, 2, {1, 1, 1}},
    {4, 1, {1, 1, 3, 3}},
    {4, 4, {1, 3, 5, 13}},
    {5, 2, {1, 1, 5, 5, 17}},
    {5, 4, {1, 1, 5, 5, 5}},
    {5, 7, {1, 1, 7, 11, 19}},
    {5, 11, {1, 1, 5, 1, 1}},
    {5, 13, {1, 1, 1, 3, 11}},
    {5, 14, {1, 3, 5, 5, 31}},
    {6, 1, {1, 3, 3, 9, 7, 49}},
    {6, 13, {1, 1, 1, 15, 21, 21}},
    {6, 16, {1, 3, 1, 13, 27, 49}},
    {6, 19, {1, 1, 1, 15, 7, 5}},
    {6, 22, {1, 3, 1, 15, 13, 25}},
    {6, 25, {1, 1, 5, 5, 19, 61}},
    {7, 1, {1, 3, 7, 11, 23, 15, 103}},
    {7, 4, {1, 3, 7, 13, 13, 15, 69}},
}};

// Direction numbers v_b (b = 0..31) of one dimension as 32-bit fractions, most significant
// digit first (Joe & Kuo's recurrence, sobol.cc).
std::array<std::uint32_t, ScrambledSobol::kBits> Directions(int dim) {
  constexpr int L = ScrambledSobol::kBits;
  std::array<std::uint32_t, L> v{};
  if (dim == 0) {
    for (int b = 0; b < L; ++b) v[b] = 1u << (L - 1 - b);
    return v;
  }
  const DirectionSeed& seed = kJoeKuo[static_cast<std::size_t>(dim - 1)];
  const int s = seed.s;
  for (int b = 0; b < s; ++b) v[b] = seed.m[static_cast<std::size_t>(b)] << (L - 1 - b);
  for (int b = s; b < L; ++b) {
    v[b] = v[b - s] ^ (v[b - s] >> s);
    for (int k = 1; k < s; ++k)
      if ((seed.a >> (s - 1 - k)) & 1u) v[b] ^= v[b - k];
  }
  return v;
}

int Parity(std::uint32_t word) {
  word ^= word >> 16;
  word ^= word >> 8;
  word ^= word >> 4;
  word ^= word >> 2;
  word ^= word >> 1;
  return static_cast<int>(word & 1u);
}

}  // namespace

ScrambledSobol::ScrambledSobol(int dimension, std::uint64_t seed, bool scramble)
    : dimension_(dimension < 0 ? 0 : dimension),
      sobol_dimension_(dimension_ < kMaxSobolDimension ? dimension_ : kMaxSobolDimension),
      directions_(static_cast<std::size_t>(sobol_dimension_) * kBits, 0),
      shift_(static_cast<std::size_t>(sobol_dimension_), 0),
      extra_seed_(0) {
  base::SplitMix64 bits(seed);  // turns the user seed into scrambling bits
  for (int d = 0; d < sobol_dimension_; ++d) {
    const std::array<std::uint32_t, kBits> v = Directions(d);
    // Row r of the lower-triangular scrambling matrix (r = 0 is the most significant digit)
    // mixes input digits 0..r: the diagonal digit is 1, the digits above it random.
    std::array<std::uint32_t, kBits> rows{};
    for (int r = 0; r < kBits; ++r) {
      const std::uint32_t diagonal = 1u << (kBits - 1 - r);
      const std::uint32_t above = ~((diagonal << 1) - 1u);  // digits 0..r-1 (wraps to 0 at r = 0)
      const std::uint32_t random = scramble ? static_cast<std::uint32_t>(bits.Next() >> 32) : 0u;
      rows[static_cast<std::size_t>(r)] = diagonal | (r == 0 ? 0u : (random & above));
    }
    for (int b = 0; b < kBits; ++b) {
      std::uint32_t scrambled = 0;
      for (int r = 0; r < kBits; ++r)
        if (Parity(rows[static_cast<std::size_t>(r)] & v[static_cast<std::size_t>(b)]))
          scrambled |= 1u << (kBits - 1 - r);
      directions_[static_cast<std::size_t>(d * kBits + b)] = scrambled;
    }
    shift_[static_cast<std::size_t>(d)] =
        scramble ? static_cast<std::uint32_t>(bits.Next() >> 32) : 0u;
  }
  extra_seed_ = bits.Next();
}

std::vector<double> ScrambledSobol::Point(std::uint32_t index) const {
  std::vector<double> point(static_cast<std::size_t>(dimension_));
  constexpr double kScale = 1.0 / 4294967296.0;  // 2^-32
  for (int d = 0; d < sobol_dimension_; ++d) {
    std::uint32_t digits = shift_[static_cast<std::size_t>(d)];
    for (int b = 0; b < kBits; ++b)
      if ((index >> b) & 1u) digits ^= directions_[static_cast<std::size_t>(d * kBits + b)];
    point[static_cast<std::size_t>(d)] = (static_cast<double>(digits) + 0.5) * kScale;
  }
  for (int d = sobol_dimension_; d < dimension_; ++d) {
    base::SplitMix64 hash(extra_seed_ ^ (static_cast<std::uint64_t>(index) * 0xd1b54a32d192ed03ULL) ^
                          (static_cast<std::uint64_t>(d) * 0xabc98388fb8fac03ULL));
    point[static_cast<std::size_t>(d)] =
        (static_cast<double>(hash.Next() >> 32) + 0.5) * kScale;
  }
  return point;
}

}  // namespace pelletcal::optimize::internal
