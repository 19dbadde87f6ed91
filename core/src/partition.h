// Splitting one run over threads without changing a single bit of its result.
//
// Particles are cut into P contiguous index ranges, one per part; a part owns its
// particles, and a pair (contact or bond, always stored with i < j and sorted by (i, j)) is
// owned by the part of i. In the one-thread engine every force and torque sum of particle p
// is accumulated in pair order: first all pairs (x, p) with x < p, then p's own block
// (p, y) sorted by y. Over one part [lo, hi) that sequence is
//
//   ghost pairs (x < lo, p)  ->  interior pairs (both ends in [lo, hi))  ->  outgoing pairs (p, y >= hi)
//
// each in pair order. So a part can rebuild it exactly: the pairs that cross between parts
// are evaluated once by the part of i (phase A) into a buffer; after a barrier each part adds
// its ghost contributions from the buffer, evaluates and scatters its interior pairs, then
// adds the i-side of its outgoing pairs (phase B). Every pair is evaluated once, no two
// threads write the same particle, and each particle sees the same additions in the same
// order as on one thread, whatever P is and whichever thread runs which part.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace pelletcal::core::dem {

// Results of the pairs that cross between parts, one slot per crossing pair.
struct CrossBuffer {
  std::vector<double> fx, fy, fz;      // force on j (i receives the negative)
  std::vector<double> tix, tiy, tiz;   // torque on i
  std::vector<double> tjx, tjy, tjz;   // torque on j
  std::vector<std::uint8_t> active;    // 0: no force this step (apart, or the bond broke)

  void Resize(std::size_t slots);
};

// One kind of pair list (contacts or bonds) cut into parts.
struct PairPartition {
  std::vector<int> begin;                // pairs with i in part t: [begin[t], begin[t + 1])
  std::vector<std::int32_t> cross;       // indices of the crossing pairs, ascending
  std::vector<int> cross_begin;          // crossing pairs of part t (by i): [cross_begin[t], cross_begin[t + 1])
  std::vector<std::vector<std::int32_t>> ghost_slots;  // slots in `cross` whose j is in part t, ascending
  CrossBuffer buffer;
  std::size_t pair_count = 0;            // list size the partition was built for

  // `first`/`second`: the pair list (sorted by (i, j)); `part_of`: part of each particle.
  void Build(const std::vector<std::int32_t>& first, const std::vector<std::int32_t>& second,
             const std::vector<int>& part_of, int parts);
};

// Force rows: fx fy fz tx ty tz per particle, kForceRowStride doubles apart (particles.h).
inline constexpr std::size_t kForceRowStride = 8;

// Adds the j-side (force and torque on j) of the crossing pairs at `slots` (ascending).
void AddCrossToJ(const CrossBuffer& b, const std::vector<std::int32_t>& cross_pairs,
                 const std::vector<std::int32_t>& pair_j, const std::vector<std::int32_t>& slots,
                 double* force_rows);
// Adds the i-side of the crossing pairs in slots [s_begin, s_end).
void AddCrossToI(const CrossBuffer& b, const std::vector<std::int32_t>& cross_pairs,
                 const std::vector<std::int32_t>& pair_i, int s_begin, int s_end,
                 double* force_rows);

}  // namespace pelletcal::core::dem
