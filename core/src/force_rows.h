// Adding a block of pair results (contacts or bonds) to the particles' force rows
// (particles.h, ForceRow {F, M_x | M_y, M_z, 0, 0}), in pair order, as two 4-wide additions
// per particle instead of six scalar ones.
#pragma once

#include "contact_laws.h"
#include "particles.h"
#include "simd.h"
#include "vec3.h"

namespace pelletcal::core::dem {

// Each lane's row halves for j (+F, M_j) and for i (-F, M_i): for every non-NaN value x - y
// and x + (-y) are the same IEEE result, so adding -F equals subtracting F (a NaN, which
// only a diverged run has, may come out with the other sign).
template <class T>
struct LaneForceRows {
  static constexpr int kWidth = Lanes<T>::kWidth;
  Pack j_lo[kWidth], j_hi[kWidth], i_lo[kWidth], i_hi[kWidth];
};

template <class T>
PELLETCAL_KERNEL void MakeLaneForceRows(const Vec3T<T>& force, const Vec3T<T>& torque_i,
                                        const Vec3T<T>& torque_j, LaneForceRows<T>* rows) {
  const T zero{};
  Transpose4(force.x, force.y, force.z, torque_j.x, rows->j_lo);
  Transpose4(torque_j.y, torque_j.z, zero, zero, rows->j_hi);
  Transpose4(-force.x, -force.y, -force.z, torque_i.x, rows->i_lo);
  Transpose4(torque_i.y, torque_i.z, zero, zero, rows->i_hi);
}

// Pairs are sorted by (i, j), so consecutive lanes of a block mostly share their i: that row
// is kept in registers while they do and stored once. The caller adds the lanes in pair
// order, j before i as before; an addition to the held row (a j equal to the run's i, which
// sorted pairs with i < j never give) goes to the registers too. So every row receives the
// same additions in the same order as through memory lane by lane, bit for bit, whatever
// the pair order, minus a store-to-load round trip per lane.
class ForceRowRun {
 public:
  PELLETCAL_KERNEL void AddJ(double* row_j, Pack lo, Pack hi) {
    if (row_j == row_) [[unlikely]] {
      lo_ += lo;
      hi_ += hi;
      return;
    }
    AddToRow(row_j, lo);
    AddToRow(row_j + 4, hi);
  }
  PELLETCAL_KERNEL void AddI(double* row_i, Pack lo, Pack hi) {
    if (row_i != row_) {
      Flush();
      row_ = row_i;
      lo_ = Lanes<Pack>::Load(row_i);
      hi_ = Lanes<Pack>::Load(row_i + 4);
    }
    lo_ += lo;
    hi_ += hi;
  }
  PELLETCAL_KERNEL void Flush() {
    if (row_ == nullptr) return;
    Lanes<Pack>::Store(row_, lo_);
    Lanes<Pack>::Store(row_ + 4, hi_);
    row_ = nullptr;
  }

 private:
  double* row_ = nullptr;
  Pack lo_{}, hi_{};
};

}  // namespace pelletcal::core::dem
