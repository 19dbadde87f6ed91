// Cell-list neighbour search and the Verlet list of potential contacts.
//
// The Verlet list holds every pair closer than r_i + r_j + skin; it is rebuilt only when
// some particle has moved more than skin/2 since the last build (then no pair outside the
// list can have come into contact). Each list entry is also the contact's storage: the
// tangential displacement history lives next to the pair indices, and a rebuild carries the
// history of persisting pairs over by merging the old and new lists, both sorted by (i, j).
// A rebuild is O(N): counting sort into cells of size >= the largest cutoff, then a scan of
// the 27 surrounding cells.
#pragma once

#include <cstdint>
#include <vector>

#include "particles.h"

namespace pelletcal::core::dem {

// Pairs i < j sorted by (i, j).
class CellGrid {
 public:
  // Every pair with |x_j - x_i| < r_i + r_j + margin_m.
  void FindPairs(const double* x, const double* y, const double* z, const double* r, int n,
                 double margin_m, std::vector<std::int32_t>* first,
                 std::vector<std::int32_t>* second);

 private:
  std::vector<int> cell_x_, cell_y_, cell_z_;
  std::vector<int> cell_start_, sorted_, buffer_;
};

struct ContactList {
  std::vector<std::int32_t> i, j;        // i < j
  std::vector<double> hx, hy, hz;        // tangential displacement history, m (0 when apart)
  std::vector<double> r_eff, m_eff;      // R* and m* of the pair, fixed while it is listed

  int size() const { return static_cast<int>(i.size()); }
};

class NeighborList {
 public:
  explicit NeighborList(double skin_m = 0.0) : skin_m_(skin_m) {}

  double skin_m() const { return skin_m_; }
  int builds() const { return builds_; }

  // Rebuilds *contacts from the current positions, keeping the history of pairs that were
  // already listed, and records the reference positions for the skin test.
  void Rebuild(const ParticleArrays& p, ContactList* contacts);

  // Positions at the last rebuild (the integrator compares against them while drifting).
  const std::vector<double>& x_ref() const { return x_ref_; }
  const std::vector<double>& y_ref() const { return y_ref_; }
  const std::vector<double>& z_ref() const { return z_ref_; }

 private:
  double skin_m_;
  int builds_ = 0;
  CellGrid grid_;
  ContactList next_;
  std::vector<double> x_ref_, y_ref_, z_ref_;
};

}  // namespace pelletcal::core::dem
