// The time-stepping engine: particles, the Verlet contact list, bonds and two horizontal
// kinematic plates, advanced by velocity Verlet (docs/model.md §3.1):
//
//   v(n+1/2) = v(n) + dt/2m F(n),  w(n+1/2) = w(n) + dt/2I T(n)
//   x(n+1)   = x(n) + dt v(n+1/2)          plates moved to their prescribed position
//   forces from x(n+1), v(n+1/2), w(n+1/2)  (pairs, bonds, plates)
//   v(n+1)   = v(n+1/2) + dt/2m F(n+1),  w(n+1) = ...
//
// Using the half-step velocities in the incremental laws makes v dt the actual displacement
// of the step (docs/model.md §2.4). Each stage is one loop over a flat array; the law choices
// (rolling resistance, bond dashpot) are made once per step. No allocation happens in a
// step except when the neighbour list grows or a bond breaks.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "bonds.h"
#include "contact_laws.h"
#include "neighbor_search.h"
#include "particles.h"
#include "partition.h"
#include "pelletcal/core/simulate.h"

namespace pelletcal::core::dem {

struct PlateState {
  bool bottom_enabled = false;   // plate z = bottom_z, normal +z, at rest
  bool top_enabled = false;      // plate z = top_z, normal -z, moving with top_vz
  double bottom_z_m = 0.0;
  double top_z_m = 0.0;
  double top_vz_m_s = 0.0;
  // How far the test protocol's clock advances in this step, s; 0: one time step. Only the
  // time-dependent laws follow it (a creeping bond's Kelvin element, docs/model.md §2.17), so a
  // step in which the plate crosses the gap between the strokes faster (PlateDriver) lets the
  // pellet recover for as long as the protocol takes over that travel.
  double clock_step_s = 0.0;
};

struct WorldParams {
  HertzMindlinParams pair;       // particle-particle
  HertzMindlinParams plate;      // particle-plate
  PlateLiquidBridge plate_bridge;  // particle-plate liquid bridges; off by default
  BondLaw bond;
  double time_step_s = 0.0;
  double gravity_m_s2 = 0.0;     // along -z
  double skin_m = 0.0;           // Verlet skin
  // Cundall local (non-viscous) damping alpha in [0, 1): each force and torque component
  // is reduced by alpha |F| when it accelerates the particle, F -= alpha |F| sign(v)
  // (PFC; Potyondy & Cundall 2004 used 0.7 for quasi-static BPM tests). 0: off.
  double local_damping = 0.0;
  // Threads of one step. Any count gives the same bits as one thread (partition.h); parts
  // are never smaller than kMinParticlesPerPart particles.
  int threads = 1;
};

inline constexpr int kMinParticlesPerPart = 16;

// Work arrays of the pair loop: the touching contacts of a step and their geometry.
struct PairScratch {
  std::vector<std::int32_t> touching, ti, tj, slot;
  std::vector<double> nx, ny, nz, overlap, root, q;
  void Resize(std::size_t n);
};

class DemWorld {
 public:
  DemWorld(ParticleArrays particles, const WorldParams& params);

  // Bonds every pair closer than creation_scale (R_i + R_j) (docs/model.md §2.2).
  void CreateBonds(double creation_scale, double coordination = 0.0);  // dem::CreateBonds
  // Computes the forces of the current state (call after setting up, before Step).
  void Initialize(const PlateState& plates);
  // Advances by one time step; `plates` is the plate state at the end of the step.
  void Step(const PlateState& plates);
  // Threads of the following steps (the result does not depend on it).
  void SetThreads(int threads) { params_.threads = threads < 1 ? 1 : threads; }
  // Constant external force on particle k (added to gravity at every step).
  void SetExternalForce(int k, Vec3 force);

  // The particle columns. During steps the rows of packed_ hold the moving state (positions,
  // velocities, forces) and the columns are refreshed from them only when they are read, so
  // a step streams each particle's state once instead of twice. The mutable overload lets the
  // caller change the state (a velocity, a position): the next step copies the columns back
  // into the rows. A returned reference is good until the next Step (fetch it again after
  // stepping); even the const readers refresh the columns, so one world must not be read from
  // two threads at once.
  ParticleArrays& particles() {
    SyncColumns();
    rows_stale_ = true;
    return p_;
  }
  const ParticleArrays& particles() const {
    SyncColumns();
    return p_;
  }
  const BondArrays& bonds() const { return bonds_; }
  BondArrays& bonds() { return bonds_; }
  const ContactList& contacts() const { return contacts_; }
  const WorldParams& params() const { return params_; }
  double time_s() const { return time_s_; }
  std::int64_t steps() const { return steps_; }
  int neighbor_builds() const { return neighbors_.builds(); }
  // Parts the particles are split into for threaded steps (1 until a threaded step ran).
  int parts() const { return parts_; }

  // z-component of the force the particles exert on each plate at the last evaluation
  // (the bottom plate is pushed down, so compression gives a negative value there).
  double bottom_plate_force_z_n() const { return bottom_force_z_; }
  double top_plate_force_z_n() const { return top_force_z_; }
  // Largest particle-particle or particle-plate overlap since the last reset, m.
  double max_overlap_m() const { return max_overlap_m_; }
  void ResetMaxOverlap() { max_overlap_m_ = 0.0; }

  // Break events since the start (appended in time order).
  const std::vector<BreakEvent>& breaks() const { return breaks_; }

  double KineticEnergy() const;
  // Kinetic energy of the particles that are bonded or touch another particle (the specimen
  // without its debris; CurveSample::specimen_kinetic_energy_j).
  double SpecimenKineticEnergy() const;
  // Elastic energy of the Hertz contacts, (8/15) E* sqrt(R*) d^2.5 per contact (pairs and
  // plates; tangential springs and bonds not included).
  double HertzElasticEnergy() const;
  // Highest point of any particle, max (z_k + R_k), m: what a plate coming down meets first.
  // Reads the rows (no column refresh), so it is cheap enough to call every step.
  double HighestParticleTop() const;

 private:
  // Translational plus rotational kinetic energy of particle k (J); the columns must be current.
  double ParticleKineticEnergy(int k) const;
  // Copies the rows' positions, velocities and forces to the columns if a step has moved them.
  void SyncColumns() const;
  // Copies the rows' positions to the columns (the neighbour search reads the columns).
  void SyncPositionColumns();
  // Copies the columns to the rows if the caller may have changed them (particles()).
  void SyncRows();
  // dt: the time over which the incremental laws advance (0 for the initial evaluation).
  void ComputeForces(double dt);
  void StepParts(const PlateState& plates);
  // First half kick, drift and force reset of particles [begin, end), preceded by the last
  // step's damping and second half kick while that is pending; returns the largest squared
  // displacement since the last neighbour build.
  double KickDrift(int begin, int end);
  template <bool kFinish, bool kDamped>
  double KickDriftPass(int begin, int end);
  // Listed contacts [begin, end) whose j < hi (the others cross to a later part); returns
  // the largest overlap.
  template <bool kRolling>
  double PairForces(double dt, int begin, int end, int hi, PairScratch& s);
  template <bool kRolling>
  double CrossPairForces(double dt, int s_begin, int s_end, PairScratch& s);
  template <bool kRolling>
  double TouchingPairLaw(double dt, int m, PairScratch& s, CrossBuffer* cross);
  // Plate contacts of particles [begin, end): adds the plate forces to *bottom_fz/*top_fz
  // and, when given, stores each particle's share in bottom_each/top_each.
  template <bool kRolling>
  void PlateForces(double dt, int begin, int end, double* bottom_fz, double* top_fz,
                   double* max_overlap, double* bottom_each, double* top_each);
  void PlateForcesAll(double dt, int begin, int end, double* bottom_fz, double* top_fz,
                      double* max_overlap, double* bottom_each, double* top_each);
  void BuildParts();
  // The serial step's plate contacts visit only the particles that can reach a plate before the
  // list is rebuilt: at each neighbour build, and after half a skin of plate travel.
  void UpdatePlateCandidates();
  // PlateForces of the serial step without rolling resistance or bridges: the listed candidates'
  // touching contacts first, then the plate law four contacts at a time (the same bits).
  void PlateContactsInLanes(double dt, double* bottom_total, double* top_total, double* max_overlap);
  // The step's plate state, and from its protocol clock the Kelvin elements' step (creep_step_).
  void TakePlates(const PlateState& plates);

  // Positions, velocities and forces in p_ are a view of packed_'s rows, refreshed on reading
  // (SyncColumns), hence mutable; the other columns (radius, mass, inertia) are only p_'s.
  mutable ParticleArrays p_;
  mutable bool columns_stale_ = false;   // the rows are newer than the columns
  bool rows_stale_ = true;               // the columns may be newer than the rows
  // The last step's damping and second half kick are not yet applied to the rows: they are
  // done in the next step's first pass (one pass over the rows per step instead of two), or
  // on the columns' copies when those are read.
  bool kick_pending_ = false;
  WorldParams params_;
  PlateState plates_;
  CreepStep creep_step_;  // this step's decay of the bonds' Kelvin elements (from plates_)
  NeighborList neighbors_;
  ContactList contacts_;
  CellGrid bond_grid_;
  BondArrays bonds_;
  BondScratch bond_scratch_;
  PackedState packed_;   // the moving state row-wise: what the step reads and writes
  PairScratch pair_scratch_;
  // Threaded steps (partition.h): particles of part t are [part_begin_[t], part_begin_[t + 1]).
  struct PartScratch {
    PairScratch pairs;
    BondScratch bonds;
    std::vector<BreakEvent> breaks;
    double max_disp2 = 0.0, max_overlap = 0.0;
  };
  int parts_ = 1;
  int parts_neighbor_build_ = -1;   // neighbour build the contact partition was made for
  std::vector<int> part_begin_, part_of_;
  PairPartition contact_parts_, bond_parts_;
  std::vector<PartScratch> part_scratch_;
  std::vector<double> bottom_fz_each_, top_fz_each_;
  std::vector<BreakEvent> breaks_;
  std::vector<double> ext_fx_, ext_fy_, ext_fz_;   // empty unless SetExternalForce was used
  // Tangential history of particle-plate contacts, one per particle and plate.
  std::vector<double> bottom_hx_, bottom_hy_, bottom_hz_;
  std::vector<double> top_hx_, top_hy_, top_hz_;
  // 1 while a liquid bridge joins particle k to the bottom / top plate (params_.plate_bridge).
  std::vector<char> bottom_bridged_, top_bridged_;
  // UpdatePlateCandidates: the particles listed (sorted) and what the list was made for (-1:
  // nothing; a mutable access to the particles and a threaded step invalidate it).
  std::vector<int> plate_candidates_;
  int plate_list_build_ = -1;
  double plate_list_bottom_z_ = 0.0, plate_list_top_z_ = 0.0;
  bool plate_list_bottom_ = false, plate_list_top_ = false;
  // PlateContactsInLanes' work arrays: each plate's touching particles, their overlaps, and the
  // z force of each contact (reused between steps).
  std::vector<std::int32_t> plate_touch_bottom_, plate_touch_top_;
  std::vector<double> plate_overlap_bottom_, plate_overlap_top_, plate_fz_;
  double time_s_ = 0.0;
  std::int64_t steps_ = 0;
  double bottom_force_z_ = 0.0;
  double top_force_z_ = 0.0;
  double max_overlap_m_ = 0.0;
};

}  // namespace pelletcal::core::dem
