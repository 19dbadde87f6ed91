#include "partition.h"

#include <cstddef>
#include <initializer_list>

namespace pelletcal::core::dem {

void CrossBuffer::Resize(std::size_t slots) {
  for (std::vector<double>* column : {&fx, &fy, &fz, &tix, &tiy, &tiz, &tjx, &tjy, &tjz}) {
    column->resize(slots);
  }
  active.assign(slots, 0);
}

void PairPartition::Build(const std::vector<std::int32_t>& first,
                          const std::vector<std::int32_t>& second, const std::vector<int>& part_of,
                          int parts) {
  const std::size_t count = first.size();
  const auto p = static_cast<std::size_t>(parts);
  begin.assign(p + 1, 0);
  cross_begin.assign(p + 1, 0);
  cross.clear();
  ghost_slots.resize(p);
  for (std::vector<std::int32_t>& slots : ghost_slots) slots.clear();
  // Pairs are sorted by i, so the pairs of each part and its crossing pairs are contiguous.
  for (std::size_t k = 0; k < count; ++k) {
    const auto ti = static_cast<std::size_t>(part_of[static_cast<std::size_t>(first[k])]);
    const auto tj = static_cast<std::size_t>(part_of[static_cast<std::size_t>(second[k])]);
    ++begin[ti + 1];
    if (ti != tj) {
      ++cross_begin[ti + 1];
      ghost_slots[tj].push_back(static_cast<std::int32_t>(cross.size()));
      cross.push_back(static_cast<std::int32_t>(k));
    }
  }
  for (std::size_t t = 1; t <= p; ++t) {
    begin[t] += begin[t - 1];
    cross_begin[t] += cross_begin[t - 1];
  }
  buffer.Resize(cross.size());
  pair_count = count;
}

// The additions are written component by component in the order the one-thread scatter
// uses; components are independent sums, so only the order within each one matters.
void AddCrossToJ(const CrossBuffer& b, const std::vector<std::int32_t>& cross_pairs,
                 const std::vector<std::int32_t>& pair_j, const std::vector<std::int32_t>& slots,
                 double* force_rows) {
  for (const std::int32_t slot : slots) {
    const auto s = static_cast<std::size_t>(slot);
    if (!b.active[s]) continue;
    const auto j = static_cast<std::size_t>(pair_j[static_cast<std::size_t>(cross_pairs[s])]);
    double* f = force_rows + j * kForceRowStride;
    f[0] += b.fx[s];
    f[1] += b.fy[s];
    f[2] += b.fz[s];
    f[3] += b.tjx[s];
    f[4] += b.tjy[s];
    f[5] += b.tjz[s];
  }
}

void AddCrossToI(const CrossBuffer& b, const std::vector<std::int32_t>& cross_pairs,
                 const std::vector<std::int32_t>& pair_i, int s_begin, int s_end,
                 double* force_rows) {
  for (int slot = s_begin; slot < s_end; ++slot) {
    const auto s = static_cast<std::size_t>(slot);
    if (!b.active[s]) continue;
    const auto i = static_cast<std::size_t>(pair_i[static_cast<std::size_t>(cross_pairs[s])]);
    double* f = force_rows + i * kForceRowStride;
    f[0] -= b.fx[s];
    f[1] -= b.fy[s];
    f[2] -= b.fz[s];
    f[3] += b.tix[s];
    f[4] += b.tiy[s];
    f[5] += b.tiz[s];
  }
}

}  // namespace pelletcal::core::dem
