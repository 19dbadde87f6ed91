// Scrambled Sobol points for the multistart of the target search.
//
// Sobol's sequence with the direction numbers of Joe & Kuo (2008, "new-joe-kuo-6.21201",
// dimensions 1-21), randomised from a seed by Matousek's linear matrix scrambling (each
// generator matrix C_j is replaced by L_j C_j with L_j a random non-singular lower-triangular
// binary matrix) followed by a random digital shift. Both operations keep the net
// properties of the unscrambled sequence: the first 2^m points still put exactly one point
// in each of the 2^m intervals [a/2^m, (a+1)/2^m) of every coordinate, and dimensions 1-2
// still form a (0, m, 2)-net. So the starts cover the region evenly, differ from seed to
// seed, and are reproduced exactly for a given seed (only unsigned integer arithmetic).
//
// Dimensions beyond 21 (not needed for the designs of this project) take their coordinates
// from the seeded generator directly.
#pragma once

#include <cstdint>
#include <vector>

namespace pelletcal::optimize::internal {

class ScrambledSobol {
 public:
  static constexpr int kMaxSobolDimension = 21;
  static constexpr int kBits = 32;

  // scramble = false gives the plain Sobol sequence (used by tests of the net property).
  ScrambledSobol(int dimension, std::uint64_t seed, bool scramble = true);

  int dimension() const { return dimension_; }
  // Point `index` (0-based) in the open unit cube: coordinate = (digits + 1/2) / 2^32.
  std::vector<double> Point(std::uint32_t index) const;

 private:
  int dimension_;
  int sobol_dimension_;                         // min(dimension, kMaxSobolDimension)
  std::vector<std::uint32_t> directions_;       // [sobol_dimension_ * kBits], MSB first
  std::vector<std::uint32_t> shift_;            // digital shift per Sobol dimension
  std::uint64_t extra_seed_;                    // coordinates past kMaxSobolDimension
};

}  // namespace pelletcal::optimize::internal
