// Bond state in its own flat arrays (docs/model.md §2). Bonds are created once between
// pellet particles closer than creation_scale (R_i + R_j) and are never re-created; a
// broken bond is removed and the pair falls back to Hertz-Mindlin contact (overlay: bonded
// pairs that overlap also carry Hertz-Mindlin forces, as in EDEM, docs/model.md §2.7).
#pragma once

#include <cstdint>
#include <vector>

#include "contact_laws.h"
#include "neighbor_search.h"
#include "partition.h"
#include "particles.h"
#include "pelletcal/core/simulate.h"

namespace pelletcal::core::dem {

struct BondArrays {
  std::vector<std::int32_t> i, j;        // i < j, sorted by (i, j)
  std::vector<double> length0;           // L_r, rest length: centre distance at creation, moved by yield (model.md §2.13), m
  std::vector<double> ftx, fty, ftz;     // shear force on j, N
  std::vector<double> mn;                // twisting moment on j along n, N m
  std::vector<double> mtx, mty, mtz;     // bending moment on j, N m
  std::vector<double> kappa;             // accumulated plastic displacement of a hardening bond (model.md §2.14), m
  std::vector<double> creep;             // shortening of a creeping bond's Kelvin element (model.md §2.17), m
  // Dashpot coefficients (only when the bond law has damping; see MakeBondDashpot).
  std::vector<double> c_normal, c_shear, c_twist, c_bend;

  int size() const { return static_cast<int>(i.size()); }
  void Add(int a, int b, double distance_m);
  // Removes the bonds flagged in `broken`, keeping the order of the rest.
  void Compact(const std::vector<std::uint8_t>& broken);
  // Computes the dashpot coefficients of every bond (once, at the first damped step).
  void PrepareDashpots(const ParticleArrays& p, const BondLaw& law);
};

// Work arrays of the bond loop (reused between steps).
struct BondScratch {
  std::vector<std::int32_t> broken_index;  // bonds that failed in the step, in the order found
  std::vector<std::uint8_t> broken;        // the same as flags, for BondArrays::Compact
};

// Bonds every pair with |x_j - x_i| <= creation_scale (R_i + R_j) (docs/model.md §2.2), with
// zero initial force and moments. With coordination Z > 0 only the round(Z n / 2) pairs of
// smallest |x_j - x_i| / (R_i + R_j) among those are bonded (all of them if there are fewer),
// so the mean bonds per particle is Z at any packing density.
void CreateBonds(const ParticleArrays& p, double creation_scale, CellGrid* grid,
                 BondArrays* bonds, double coordination = 0.0);

// Adds bond forces and torques to the particle arrays. Bonds whose stress reaches a critical
// value are removed (no force in that step) and appended to *breaks. Returns the number of
// bonds broken.
// `packed` holds the current positions and velocities of p row-wise (particles.h); the
// forces and torques are added to its force rows.
// `creep_step` advances creeping bonds' Kelvin elements (the step of the protocol clock).
int ApplyBondForces(ParticleArrays& p, PackedState& packed, BondArrays& bonds,
                    const BondLaw& law, double dt, double time_s, BondScratch* scratch,
                    std::vector<BreakEvent>* breaks, CreepStep creep_step = {});

// The pieces of ApplyBondForces for a run split into parts (partition.h). A failed bond is
// appended to scratch->broken_index and *breaks and gets no force; RemoveBrokenBonds drops
// the bonds listed in scratch->broken_index once every part is done.
struct BondPass {
  ParticleArrays* p;
  PackedState* packed;
  BondArrays* bonds;
  const BondLaw* law;
  double dt;
  double time_s;
  BondScratch* scratch;
  std::vector<BreakEvent>* breaks;
  CreepStep creep_step;          // the Kelvin elements' decay over this step (contact_laws.h)
};
// Dashpot coefficients at the first damped step (call once per step before the parts).
void PrepareBondStep(ParticleArrays& p, BondArrays& bonds, const BondLaw& law);
// Bonds [begin, end) of a part whose particles end at index hi: those with j < hi are
// evaluated and scattered, the others (crossing to a later part) are left alone.
void BondForcesInterior(const BondPass& pass, int begin, int end, int hi);
// The crossing bonds in slots [s_begin, s_end) of `partition`: state advanced, force and
// torques stored in partition->buffer.
void BondForcesCross(const BondPass& pass, PairPartition* partition, int s_begin, int s_end);
void RemoveBrokenBonds(BondArrays& bonds, BondScratch* scratch);

}  // namespace pelletcal::core::dem
