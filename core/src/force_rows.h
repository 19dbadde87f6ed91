// Adding a block of pair results (contacts or bonds) to the particles' force rows
// (particles.h, ForceRow {F, M_x | M_y, M_z, 0, 0}), in pair order, as two 4-wide additions
// per particle instead of six scalar ones.
#pragma once

#include "contact_laws.h"
#include "particles.h"
#include "simd.h"
#include "vec3.h"

namespace pelletcal::core::dem {

// Each lane's row halves for j (+F, M_j) and for i (-F, M_i): x - y and x + (-y) are the
// same IEEE result, so adding -F equals subtracting F.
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

// Pairs are sorted by i, so consecutive lanes of a block mostly share their i: that row is
// kept in registers while they do and stored once. Its additions stay the same and in the
// same order, provided the caller adds lanes in pair order and nothing else touches the row
// in between (true within a block: every j > i, and a run ends where i changes), so the sums
// are bit-identical to adding through memory lane by lane, minus a store-to-load round trip
// per lane.
class ForceRowRun {
 public:
  PELLETCAL_KERNEL void AddJ(double* row_j, Pack lo, Pack hi) {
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
