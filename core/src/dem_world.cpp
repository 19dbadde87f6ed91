#include "dem_world.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <utility>
#include <vector>

#include <omp.h>
#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "force_rows.h"

namespace pelletcal::core::dem {

static_assert(kForceRowStride == static_cast<std::size_t>(kForceStride));

namespace {

// Local damping of one force or torque component (PFC): reduced by alpha |F| when it
// accelerates the particle; sign(v) is the half-step velocity's, the one the forces were
// evaluated with.
inline double Damp(double f, double v, double alpha) {
  return v > 0.0 ? f - alpha * std::abs(f) : (v < 0.0 ? f + alpha * std::abs(f) : f);
}

// A half kick of one particle: a = dt/2m, b = dt/2I.
inline void HalfKick(const ForceRow& f, MotionRow& m, double a, double b) {
  m.vx += a * f.fx;
  m.vy += a * f.fy;
  m.vz += a * f.fz;
  m.wx += b * f.tx;
  m.wy += b * f.ty;
  m.wz += b * f.tz;
}

// The end of a step for one particle: its accumulated force damped in place (alpha > 0) and
// the second half kick from it.
template <bool kDamped>
inline void FinishKick(ForceRow& f, MotionRow& m, double a, double b, double alpha) {
  if constexpr (kDamped) {
    f.fx = Damp(f.fx, m.vx, alpha);
    f.fy = Damp(f.fy, m.vy, alpha);
    f.fz = Damp(f.fz, m.vz, alpha);
    f.tx = Damp(f.tx, m.wx, alpha);
    f.ty = Damp(f.ty, m.wy, alpha);
    f.tz = Damp(f.tz, m.wz, alpha);
  }
  HalfKick(f, m, a, b);
}

}  // namespace

DemWorld::DemWorld(ParticleArrays particles, const WorldParams& params)
    : p_(std::move(particles)), params_(params), neighbors_(params.skin_m) {
  const auto n = static_cast<std::size_t>(p_.size());
  for (std::vector<double>* column :
       {&bottom_hx_, &bottom_hy_, &bottom_hz_, &top_hx_, &top_hy_, &top_hz_}) {
    column->assign(n, 0.0);
  }
  bottom_bridged_.assign(n, 0);
  top_bridged_.assign(n, 0);
}

void DemWorld::CreateBonds(double creation_scale, double coordination) {
  SyncColumns();
  dem::CreateBonds(p_, creation_scale, &bond_grid_, &bonds_, coordination);
}

void DemWorld::SetExternalForce(int k, Vec3 force) {
  if (ext_fx_.empty()) {
    const auto n = static_cast<std::size_t>(p_.size());
    ext_fx_.assign(n, 0.0);
    ext_fy_.assign(n, 0.0);
    ext_fz_.assign(n, 0.0);
  }
  const auto u = static_cast<std::size_t>(k);
  ext_fx_[u] = force.x;
  ext_fy_[u] = force.y;
  ext_fz_[u] = force.z;
}

void DemWorld::Initialize(const PlateState& plates) {
  SyncColumns();
  plates_ = plates;
  creep_step_ = {};  // no step: the Kelvin elements keep their values
  neighbors_.Rebuild(p_, &contacts_);
  plate_list_build_ = -1;
  const int n = p_.size();
  const double g = params_.gravity_m_s2;
  packed_.Update(p_);
  for (int k = 0; k < n; ++k) {
    const auto u = static_cast<std::size_t>(k);
    packed_.force[u] = {0.0, 0.0, -p_.mass[u] * g, 0.0, 0.0, 0.0, 0.0, 0.0};
    if (!ext_fx_.empty()) {
      packed_.force[u].fx += ext_fx_[u];
      packed_.force[u].fy += ext_fy_[u];
      packed_.force[u].fz += ext_fz_[u];
    }
  }
  // No step has been taken: the incremental laws (tangential histories, bond shear force
  // and moments) must not advance, so the increment time is zero. The forces stay in the
  // rows for the first half kick.
  ComputeForces(0.0);
  rows_stale_ = false;
  columns_stale_ = true;
  kick_pending_ = false;
}

namespace {

// The rows' positions, velocities and forces into the columns; with kFinish the pending
// damping and second half kick are done on the copies first, with the same arithmetic as the
// next KickDriftPass on the rows (so the columns hold v(n+1) and the damped forces, as after
// an undeferred step).
template <bool kFinish, bool kDamped>
void CopyRowsToColumns(const PackedState& rows, ParticleArrays* p, double half_dt, double alpha) {
  for (std::size_t u = 0; u < rows.position.size(); ++u) {
    ForceRow f = rows.force[u];
    MotionRow m = rows.motion[u];
    if constexpr (kFinish) FinishKick<kDamped>(f, m, half_dt * p->inv_mass[u], half_dt * p->inv_inertia[u], alpha);
    p->x[u] = rows.position[u].x;
    p->y[u] = rows.position[u].y;
    p->z[u] = rows.position[u].z;
    p->vx[u] = m.vx;
    p->vy[u] = m.vy;
    p->vz[u] = m.vz;
    p->wx[u] = m.wx;
    p->wy[u] = m.wy;
    p->wz[u] = m.wz;
    p->fx[u] = f.fx;
    p->fy[u] = f.fy;
    p->fz[u] = f.fz;
    p->tx[u] = f.tx;
    p->ty[u] = f.ty;
    p->tz[u] = f.tz;
  }
}

}  // namespace

void DemWorld::SyncColumns() const {
  if (!columns_stale_) return;
  const double half_dt = 0.5 * params_.time_step_s;
  const double alpha = params_.local_damping;
  if (!kick_pending_) {
    CopyRowsToColumns<false, false>(packed_, &p_, half_dt, alpha);
  } else if (alpha > 0.0) {
    CopyRowsToColumns<true, true>(packed_, &p_, half_dt, alpha);
  } else {
    CopyRowsToColumns<true, false>(packed_, &p_, half_dt, alpha);
  }
  columns_stale_ = false;
}

void DemWorld::SyncPositionColumns() {
  for (std::size_t u = 0; u < packed_.position.size(); ++u) {
    p_.x[u] = packed_.position[u].x;
    p_.y[u] = packed_.position[u].y;
    p_.z[u] = packed_.position[u].z;
  }
}

void DemWorld::SyncRows() {
  if (!rows_stale_ && packed_.position.size() == static_cast<std::size_t>(p_.size())) return;
  packed_.Update(p_);
  rows_stale_ = false;
  kick_pending_ = false;  // the columns' velocities and forces are the finished step's
  plate_list_build_ = -1;  // positions may have been moved: list the plates' particles afresh
}

template <bool kFinish, bool kDamped>
double DemWorld::KickDriftPass(int begin, int end) {
  const double dt = params_.time_step_s;
  const double half_dt = 0.5 * dt;
  const double g = params_.gravity_m_s2;
  const double alpha = params_.local_damping;
  const double* __restrict mass = p_.mass.data();
  const double* __restrict inv_mass = p_.inv_mass.data();
  const double* __restrict inv_inertia = p_.inv_inertia.data();
  const double* __restrict x_ref = neighbors_.x_ref().data();
  const double* __restrict y_ref = neighbors_.y_ref().data();
  const double* __restrict z_ref = neighbors_.z_ref().data();
  PositionRow* __restrict position = packed_.position.data();
  MotionRow* __restrict motion = packed_.motion.data();
  ForceRow* __restrict force = packed_.force.data();

  // (kFinish: the last step's damping and second half kick,) the first half kick, drift, skin
  // test and force reset in one pass over each particle's three rows. With g = +0 the weight
  // (-m) g is -0 for every (finite) mass, so the mass is not read; g = -0 takes the product.
  const bool weightless = std::bit_cast<std::uint64_t>(g) == 0;
  double max_disp2 = 0.0;
  for (int k = begin; k < end; ++k) {
    const double a = half_dt * inv_mass[k];
    const double b = half_dt * inv_inertia[k];
    ForceRow& f = force[k];
    MotionRow& m = motion[k];
    PositionRow& q = position[k];
    if constexpr (kFinish) FinishKick<kDamped>(f, m, a, b, alpha);
    HalfKick(f, m, a, b);
    q.x += dt * m.vx;
    q.y += dt * m.vy;
    q.z += dt * m.vz;
    const double dx = q.x - x_ref[k], dy = q.y - y_ref[k], dz = q.z - z_ref[k];
    max_disp2 = std::max(max_disp2, dx * dx + dy * dy + dz * dz);
    f = {0.0, 0.0, weightless ? -0.0 : -mass[k] * g, 0.0, 0.0, 0.0, 0.0, 0.0};
  }
  if (!ext_fx_.empty()) {
    for (int k = begin; k < end; ++k) {
      force[k].fx += ext_fx_[static_cast<std::size_t>(k)];
      force[k].fy += ext_fy_[static_cast<std::size_t>(k)];
      force[k].fz += ext_fz_[static_cast<std::size_t>(k)];
    }
  }
  return max_disp2;
}

double DemWorld::KickDrift(int begin, int end) {
  if (!kick_pending_) return KickDriftPass<false, false>(begin, end);
  return params_.local_damping > 0.0 ? KickDriftPass<true, true>(begin, end)
                                     : KickDriftPass<true, false>(begin, end);
}

void DemWorld::Step(const PlateState& plates) {
  SyncRows();
  columns_stale_ = true;
  if (params_.threads > 1 && p_.size() >= 2 * kMinParticlesPerPart) {
    StepParts(plates);
    return;
  }
  const double max_disp2 = KickDrift(0, p_.size());
  TakePlates(plates);
  time_s_ += params_.time_step_s;
  ++steps_;
  const double half_skin = 0.5 * params_.skin_m;
  if (max_disp2 > half_skin * half_skin) {
    SyncPositionColumns();
    neighbors_.Rebuild(p_, &contacts_);
  }
  ComputeForces(params_.time_step_s);
  kick_pending_ = true;
}

void DemWorld::TakePlates(const PlateState& plates) {
  plates_ = plates;
  creep_step_ = MakeCreepStep(params_.bond, plates.clock_step_s > 0.0 ? plates.clock_step_s : params_.time_step_s);
}

void DemWorld::BuildParts() {
  const int n = p_.size();
  parts_ = std::max(1, std::min(params_.threads, n / kMinParticlesPerPart));
  part_begin_.resize(static_cast<std::size_t>(parts_) + 1);
  part_of_.resize(static_cast<std::size_t>(n));
  for (int t = 0; t <= parts_; ++t) {
    part_begin_[static_cast<std::size_t>(t)] =
        static_cast<int>(static_cast<std::int64_t>(n) * t / parts_);
  }
  for (int t = 0; t < parts_; ++t) {
    for (int k = part_begin_[static_cast<std::size_t>(t)]; k < part_begin_[static_cast<std::size_t>(t) + 1]; ++k) {
      part_of_[static_cast<std::size_t>(k)] = t;
    }
  }
  part_scratch_.resize(static_cast<std::size_t>(parts_));
  contact_parts_.Build(contacts_.i, contacts_.j, part_of_, parts_);
  parts_neighbor_build_ = neighbors_.builds();
  bond_parts_.Build(bonds_.i, bonds_.j, part_of_, parts_);
  bottom_fz_each_.assign(static_cast<std::size_t>(n), 0.0);
  top_fz_each_.assign(static_cast<std::size_t>(n), 0.0);
}

// The same step as Step(), part by part on several threads (partition.h). Serial sections:
// the neighbour rebuild, the plate force totals (summed in particle order, as on one
// thread) and the removal of broken bonds (in bond order).
void DemWorld::StepParts(const PlateState& plates) {
  const int n = p_.size();
  const int wanted = std::max(1, std::min(params_.threads, n / kMinParticlesPerPart));
  // The partition follows the contact list (rebuilt by the neighbour search) and the bond
  // list (which only shrinks, in this class); one-thread steps in between may have changed both.
  if (wanted != parts_ || part_of_.size() != static_cast<std::size_t>(n) ||
      parts_neighbor_build_ != neighbors_.builds() || bond_parts_.pair_count != bonds_.i.size()) {
    BuildParts();
  }
  const double dt = params_.time_step_s;
  if (bonds_.size() > 0) PrepareBondStep(p_, bonds_, params_.bond);
  const bool rolling_pairs = params_.pair.rolling_friction > 0.0;
  const int parts = parts_;

  // More threads than cores would spin at every barrier; the result does not depend on
  // the team size, so the team is capped and a thread may run several parts.
  const int team_size = std::max(1, std::min(params_.threads, omp_get_num_procs()));
#pragma omp parallel num_threads(team_size)
  {
    const int team = omp_get_num_threads();
    const int me = omp_get_thread_num();
    for (int t = me; t < parts; t += team) {
      const auto u = static_cast<std::size_t>(t);
      part_scratch_[u].max_disp2 = KickDrift(part_begin_[u], part_begin_[u + 1]);
    }
#pragma omp barrier
#pragma omp single
    {
      TakePlates(plates);
      plate_list_build_ = -1;  // the full plate loop runs: the serial list is rebuilt after it
      time_s_ += dt;
      ++steps_;
      double max_disp2 = 0.0;
      for (const PartScratch& s : part_scratch_) max_disp2 = std::max(max_disp2, s.max_disp2);
      const double half_skin = 0.5 * params_.skin_m;
      if (max_disp2 > half_skin * half_skin) {
        SyncPositionColumns();
        neighbors_.Rebuild(p_, &contacts_);
        contact_parts_.Build(contacts_.i, contacts_.j, part_of_, parts);
        parts_neighbor_build_ = neighbors_.builds();
      }
    }
    // Phase A: the pairs that cross to a later part, evaluated once by the part of i.
    for (int t = me; t < parts; t += team) {
      const auto u = static_cast<std::size_t>(t);
      PartScratch& s = part_scratch_[u];
      s.max_overlap = 0.0;
      s.bonds.broken_index.clear();
      s.breaks.clear();
      const int c0 = contact_parts_.cross_begin[u], c1 = contact_parts_.cross_begin[u + 1];
      s.max_overlap = rolling_pairs ? CrossPairForces<true>(dt, c0, c1, s.pairs)
                                    : CrossPairForces<false>(dt, c0, c1, s.pairs);
      if (bonds_.size() > 0) {
        const BondPass pass{&p_, &packed_, &bonds_, &params_.bond, dt, time_s_, &s.bonds, &s.breaks, creep_step_};
        BondForcesCross(pass, &bond_parts_, bond_parts_.cross_begin[u], bond_parts_.cross_begin[u + 1]);
      }
    }
#pragma omp barrier
    // Phase B: per part, its particles' sums in the one-thread order.
    for (int t = me; t < parts; t += team) {
      const auto u = static_cast<std::size_t>(t);
      PartScratch& s = part_scratch_[u];
      const int lo = part_begin_[u], hi = part_begin_[u + 1];
      double* f = packed_.forces();
      AddCrossToJ(contact_parts_.buffer, contact_parts_.cross, contacts_.j, contact_parts_.ghost_slots[u],
                  f);
      const int b0 = contact_parts_.begin[u], b1 = contact_parts_.begin[u + 1];
      s.max_overlap = std::max(s.max_overlap, rolling_pairs ? PairForces<true>(dt, b0, b1, hi, s.pairs)
                                                            : PairForces<false>(dt, b0, b1, hi, s.pairs));
      AddCrossToI(contact_parts_.buffer, contact_parts_.cross, contacts_.i, contact_parts_.cross_begin[u],
                  contact_parts_.cross_begin[u + 1], f);
      if (bonds_.size() > 0) {
        AddCrossToJ(bond_parts_.buffer, bond_parts_.cross, bonds_.j, bond_parts_.ghost_slots[u],
                    f);
        const BondPass pass{&p_, &packed_, &bonds_, &params_.bond, dt, time_s_, &s.bonds, &s.breaks, creep_step_};
        BondForcesInterior(pass, bond_parts_.begin[u], bond_parts_.begin[u + 1], hi);
        AddCrossToI(bond_parts_.buffer, bond_parts_.cross, bonds_.i, bond_parts_.cross_begin[u],
                    bond_parts_.cross_begin[u + 1], f);
      }
      double unused_bottom = 0.0, unused_top = 0.0;
      PlateForcesAll(dt, lo, hi, &unused_bottom, &unused_top, &s.max_overlap, bottom_fz_each_.data(),
                     top_fz_each_.data());
    }
  }
  kick_pending_ = true;

  // Serial epilogue: the plate totals in particle order, the overlap record, and the bonds
  // that failed, in bond order (the order one thread finds them in).
  double bottom = 0.0, top = 0.0;
  if (plates_.bottom_enabled) {
    for (int k = 0; k < n; ++k) bottom -= bottom_fz_each_[static_cast<std::size_t>(k)];
  }
  if (plates_.top_enabled) {
    for (int k = 0; k < n; ++k) top -= top_fz_each_[static_cast<std::size_t>(k)];
  }
  bottom_force_z_ = bottom;
  top_force_z_ = top;
  std::size_t failed = 0;
  for (const PartScratch& s : part_scratch_) {
    max_overlap_m_ = std::max(max_overlap_m_, s.max_overlap);
    failed += s.bonds.broken_index.size();
  }
  if (failed > 0) {
    std::vector<std::pair<std::int32_t, BreakEvent>> found;
    for (const PartScratch& s : part_scratch_) {
      for (std::size_t e = 0; e < s.breaks.size(); ++e) found.emplace_back(s.bonds.broken_index[e], s.breaks[e]);
    }
    std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    BondScratch& merged = part_scratch_[0].bonds;
    merged.broken_index.clear();
    for (const auto& [index, event] : found) {
      merged.broken_index.push_back(index);
      breaks_.push_back(event);
    }
    RemoveBrokenBonds(bonds_, &merged);
    bond_parts_.Build(bonds_.i, bonds_.j, part_of_, parts_);
  }
}

void DemWorld::ComputeForces(double dt) {
  // Law variants chosen once per step (style guide 5.4), never per contact.
  const int n = p_.size();
  const double overlap = params_.pair.rolling_friction > 0.0
                             ? PairForces<true>(dt, 0, contacts_.size(), n, pair_scratch_)
                             : PairForces<false>(dt, 0, contacts_.size(), n, pair_scratch_);
  max_overlap_m_ = std::max(max_overlap_m_, overlap);
  if (bonds_.size() > 0) {
    ApplyBondForces(p_, packed_, bonds_, params_.bond, dt, time_s_, &bond_scratch_, &breaks_, creep_step_);
  }
  double bottom = 0.0, top = 0.0;
  PlateForcesAll(dt, 0, n, &bottom, &top, &max_overlap_m_, nullptr, nullptr);
  bottom_force_z_ = bottom;
  top_force_z_ = top;
}

void DemWorld::PlateForcesAll(double dt, int begin, int end, double* bottom_fz, double* top_fz,
                              double* max_overlap, double* bottom_each, double* top_each) {
  if (params_.plate.rolling_friction > 0.0) {
    PlateForces<true>(dt, begin, end, bottom_fz, top_fz, max_overlap, bottom_each, top_each);
  } else {
    PlateForces<false>(dt, begin, end, bottom_fz, top_fz, max_overlap, bottom_each, top_each);
  }
}

namespace {

struct PairLoop {
  ParticleArrays* p;
  PackedState* packed;                  // positions and velocities in, forces out, row-wise
  ContactList* c;
  const HertzMindlinParams* law;
  const std::int32_t* touching;   // indices into the contact list
  const std::int32_t *ti, *tj;    // particle indices of the touching contacts
  const double *nx, *ny, *nz, *overlap, *root, *q;   // per touching contact
  double dt;
  const std::int32_t* slot = nullptr;   // kToBuffer: crossing-pair slot of each touching contact
  CrossBuffer* cross = nullptr;
};

// Hertz-Mindlin for touching contacts t .. t + width - 1 (width 1 for T = double, kLanes
// for Pack), then the scatter of their forces and torques in contact order, or (kToBuffer)
// their results stored in the crossing-pair buffer.
template <class T, bool kRolling, bool kToBuffer = false>
PELLETCAL_KERNEL void PairBlock(PairLoop& L, int t) {
  using IO = Lanes<T>;
  ParticleArrays& p = *L.p;
  ContactList& c = *L.c;
  const auto tu = static_cast<std::size_t>(t);
  const std::int32_t* kk = L.touching + tu;
  const std::int32_t* ii = L.ti + tu;
  const std::int32_t* jj = L.tj + tu;
  const Vec3T<T> n{IO::Load(L.nx + tu), IO::Load(L.ny + tu), IO::Load(L.nz + tu)};
  const T overlap = IO::Load(L.overlap + tu);
  const PackedState& q = *L.packed;
  constexpr int P = kPositionStride, M = kMotionStride;
  const T arm_i = IO::template Gather<P>(q.radius(), ii) - 0.5 * overlap;
  const T arm_j = IO::template Gather<P>(q.radius(), jj) - 0.5 * overlap;
  Vec3T<T> vi, vj, wi, wj;
  T unused;
  IO::template GatherRow4<M>(q.vx(), ii, &vi.x, &vi.y, &vi.z, &wi.x);
  IO::template GatherRow4<M>(q.vx(), jj, &vj.x, &vj.y, &vj.z, &wj.x);
  IO::template GatherRow4<M>(q.wy(), ii, &wi.y, &wi.z, &unused, &unused);
  IO::template GatherRow4<M>(q.wy(), jj, &wj.y, &wj.z, &unused, &unused);

  ContactGeometryT<T> g;
  g.overlap = overlap;
  g.n = n;
  g.v_rel = RelativeContactVelocity(vi, vj, wi, wj, arm_i, arm_j, n);
  g.spin_angle = (0.5 * L.dt) * Dot(wi + wj, n);
  g.r_eff = IO::Gather(c.r_eff.data(), kk);
  g.m_eff = IO::Gather(c.m_eff.data(), kk);
  Vec3T<T> h{IO::Gather(c.hx.data(), kk), IO::Gather(c.hy.data(), kk), IO::Gather(c.hz.data(), kk)};
  const ContactForceT<T> cf =
      HertzMindlin(g, HertzRootsT<T>{IO::Load(L.root + tu), IO::Load(L.q + tu)}, *L.law, L.dt, &h);

  // (c - x_i) = arm_i n, (c - x_j) = -arm_j n (docs/model.md §1.4).
  const Vec3T<T> nxf = Cross(n, cf.force);
  Vec3T<T> torque_j = -arm_j * nxf;
  Vec3T<T> torque_i = -arm_i * nxf;
  if constexpr (kRolling) {
    const auto i = static_cast<std::size_t>(ii[0]), j = static_cast<std::size_t>(jj[0]);
    const Vec3T<T> roll = RollingTorque(wj - wi, n, cf.fn, g.r_eff,
                                        p.inv_inertia[i] + p.inv_inertia[j], L.dt,
                                        L.law->rolling_friction);
    torque_j += roll;
    torque_i -= roll;
  }
  if constexpr (IO::kWidth > 1 && !kToBuffer) {
    LaneForceRows<T> rows;
    MakeLaneForceRows(cf.force, torque_i, torque_j, &rows);
    ForceRowRun run;
    double* force = &L.packed->force.data()->fx;
    for (int l = 0; l < IO::kWidth; ++l) {
      const auto k = static_cast<std::size_t>(kk[l]);
      c.hx[k] = IO::Lane(h.x, l);
      c.hy[k] = IO::Lane(h.y, l);
      c.hz[k] = IO::Lane(h.z, l);
      run.AddJ(force + static_cast<std::size_t>(jj[l]) * kForceStride, rows.j_lo[l], rows.j_hi[l]);
      run.AddI(force + static_cast<std::size_t>(ii[l]) * kForceStride, rows.i_lo[l], rows.i_hi[l]);
    }
    run.Flush();
    return;
  }
  for (int l = 0; l < IO::kWidth; ++l) {
    const auto k = static_cast<std::size_t>(kk[l]);
    const auto i = static_cast<std::size_t>(ii[l]), j = static_cast<std::size_t>(jj[l]);
    c.hx[k] = IO::Lane(h.x, l);
    c.hy[k] = IO::Lane(h.y, l);
    c.hz[k] = IO::Lane(h.z, l);
    if constexpr (kToBuffer) {
      CrossBuffer& out = *L.cross;
      const auto s = static_cast<std::size_t>(L.slot[tu + static_cast<std::size_t>(l)]);
      out.active[s] = 1;
      out.fx[s] = IO::Lane(cf.force.x, l);
      out.fy[s] = IO::Lane(cf.force.y, l);
      out.fz[s] = IO::Lane(cf.force.z, l);
      out.tix[s] = IO::Lane(torque_i.x, l);
      out.tiy[s] = IO::Lane(torque_i.y, l);
      out.tiz[s] = IO::Lane(torque_i.z, l);
      out.tjx[s] = IO::Lane(torque_j.x, l);
      out.tjy[s] = IO::Lane(torque_j.y, l);
      out.tjz[s] = IO::Lane(torque_j.z, l);
      continue;
    }
    ForceRow& fj = L.packed->force[j];
    ForceRow& fi = L.packed->force[i];
    fj.fx += IO::Lane(cf.force.x, l);
    fj.fy += IO::Lane(cf.force.y, l);
    fj.fz += IO::Lane(cf.force.z, l);
    fi.fx -= IO::Lane(cf.force.x, l);
    fi.fy -= IO::Lane(cf.force.y, l);
    fi.fz -= IO::Lane(cf.force.z, l);
    fj.tx += IO::Lane(torque_j.x, l);
    fj.ty += IO::Lane(torque_j.y, l);
    fj.tz += IO::Lane(torque_j.z, l);
    fi.tx += IO::Lane(torque_i.x, l);
    fi.ty += IO::Lane(torque_i.y, l);
    fi.tz += IO::Lane(torque_i.z, l);
  }
}

struct PairGeometry {
  const double *x, *y, *z, *radius;     // PackedState columns (stride kPositionStride)
  const double *r_eff, *m_eff;
  const std::int32_t *touching, *ti, *tj;
  double *nx, *ny, *nz, *overlap, *root, *q;
};

// Unit normal, overlap and Hertz square roots of touching contacts t .. t + width - 1;
// returns their largest overlap.
template <class T>
PELLETCAL_KERNEL double TouchingGeometryBlock(const PairGeometry& G, int t) {
  using IO = Lanes<T>;
  const auto tu = static_cast<std::size_t>(t);
  const std::int32_t* ii = G.ti + tu;
  const std::int32_t* jj = G.tj + tu;
  const std::int32_t* kk = G.touching + tu;
  constexpr int P = kPositionStride;
  T xi, yi, zi, ri, xj, yj, zj, rj;
  IO::template GatherRow4<P>(G.x, ii, &xi, &yi, &zi, &ri);
  IO::template GatherRow4<P>(G.x, jj, &xj, &yj, &zj, &rj);
  const T dx = xj - xi;
  const T dy = yj - yi;
  const T dz = zj - zi;
  const T distance = Sqrt(dx * dx + dy * dy + dz * dz);
  const T inv = 1.0 / distance;
  const T overlap = ri + rj - distance;
  const HertzRootsT<T> roots = MakeHertzRoots(overlap, IO::Gather(G.r_eff, kk), IO::Gather(G.m_eff, kk));
  IO::Store(G.nx + tu, dx * inv);
  IO::Store(G.ny + tu, dy * inv);
  IO::Store(G.nz + tu, dz * inv);
  IO::Store(G.overlap + tu, overlap);
  IO::Store(G.root + tu, roots.root);
  IO::Store(G.q + tu, roots.q);
  double max_overlap = 0.0;
  for (int l = 0; l < IO::kWidth; ++l) max_overlap = std::max(max_overlap, IO::Lane(overlap, l));
  return max_overlap;
}

// Four contacts at a time, the remainder one by one; compiled for AVX-512, AVX2 and the
// baseline ISA, chosen at load time (identical results, see simd.h). Eight lanes are slower
// here than four (the pair law gathers its history and radii lane by lane); the bond law
// uses them (bonds.cpp).
PELLETCAL_CLONES double TouchingGeometry(const PairGeometry& G, int m) {
  double max_overlap = 0.0;
  int t = 0;
  for (; t + kLanes <= m; t += kLanes) max_overlap = std::max(max_overlap, TouchingGeometryBlock<Pack>(G, t));
  for (; t < m; ++t) max_overlap = std::max(max_overlap, TouchingGeometryBlock<double>(G, t));
  return max_overlap;
}

PELLETCAL_CLONES void UnrolledPairLaw(PairLoop& L, int m) {
  int t = 0;
  for (; t + kLanes <= m; t += kLanes) PairBlock<Pack, false>(L, t);
  for (; t < m; ++t) PairBlock<double, false>(L, t);
}

// Pass 1 of PairForces on listed pairs [begin, end), eight at a time with AVX-512: which touch
// (the same comparison as the scalar loop, lane by lane), compressed into the touching lists in
// pair order; open pairs with a history left have it multiplied by 0 one by one, as there.
// Returns the count m of touching pairs and sets *done to the first pair not examined (the
// remainder, fewer than eight, is the scalar loop's).
#if defined(__x86_64__)
PELLETCAL_WIDE_TARGET int TouchingPairsWide(const PositionRow* row, const std::int32_t* ci, const std::int32_t* cj,
                                            double* hx, double* hy, double* hz, int begin, int end, int hi,
                                            std::int32_t* touching, std::int32_t* touching_i,
                                            std::int32_t* touching_j, int* done) {
  using IO = Lanes<WidePack>;
  constexpr int P = kPositionStride;
  const double* base = &row->x;
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256i limit = _mm256_set1_epi32(hi);
  int m = 0;
  int k = begin;
  for (; k + kWideLanes <= end; k += kWideLanes) {
    WidePack xi, yi, zi, ri, xj, yj, zj, rj;
    IO::GatherRow4<P>(base, ci + k, &xi, &yi, &zi, &ri);
    IO::GatherRow4<P>(base, cj + k, &xj, &yj, &zj, &rj);
    const WidePack dx = xj - xi, dy = yj - yi, dz = zj - zi;
    const WidePack sum_r = ri + rj;
    const WidePackMask in_contact = dx * dx + dy * dy + dz * dz < sum_r * sum_r;
    const __m256i j_index = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(cj + k));
    const __mmask8 own = _mm256_cmpgt_epi32_mask(limit, j_index);
    const __mmask8 touch = _mm512_movepi64_mask(reinterpret_cast<__m512i>(in_contact)) & own;
    const __m256i i_index = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(ci + k));
    _mm256_mask_compressstoreu_epi32(touching + m, touch, _mm256_add_epi32(lane, _mm256_set1_epi32(k)));
    _mm256_mask_compressstoreu_epi32(touching_i + m, touch, i_index);
    _mm256_mask_compressstoreu_epi32(touching_j + m, touch, j_index);
    m += std::popcount(static_cast<unsigned>(touch));
    // The histories are loaded with intrinsics, not through Lanes::Load: clang rejects a 64-byte
    // vector returned by a function without the AVX-512 target even where it is always inlined
    // (GatherRow4 above returns through pointers). Not-equal-or-unordered is the scalar `!=`.
    const __m512d zero = _mm512_setzero_pd();
    const __mmask8 kept = _mm512_cmp_pd_mask(_mm512_loadu_pd(hx + k), zero, _CMP_NEQ_UQ) |
                          _mm512_cmp_pd_mask(_mm512_loadu_pd(hy + k), zero, _CMP_NEQ_UQ) |
                          _mm512_cmp_pd_mask(_mm512_loadu_pd(hz + k), zero, _CMP_NEQ_UQ);
    unsigned open = kept & own & static_cast<__mmask8>(~touch);
    for (; open != 0; open &= open - 1) {
      const auto u = static_cast<std::size_t>(k + std::countr_zero(open));
      hx[u] *= 0.0;
      hy[u] *= 0.0;
      hz[u] *= 0.0;
    }
  }
  *done = k;
  return m;
}
#endif

}  // namespace

// Grows only: shrinking and growing again every step would zero-fill the arrays each time
// (the pair loops write every entry they read).
void PairScratch::Resize(std::size_t n) {
  if (touching.size() >= n) return;
  for (std::vector<std::int32_t>* column : {&touching, &ti, &tj, &slot}) column->resize(n);
  for (std::vector<double>* column : {&nx, &ny, &nz, &overlap, &root, &q}) column->resize(n);
}

template <bool kRolling>
double DemWorld::PairForces(double dt, int begin, int end, int hi, PairScratch& s) {
  const PositionRow* __restrict row = packed_.position.data();
  const std::int32_t* __restrict ci = contacts_.i.data();
  const std::int32_t* __restrict cj = contacts_.j.data();
  double* __restrict hx = contacts_.hx.data();
  double* __restrict hy = contacts_.hy.data();
  double* __restrict hz = contacts_.hz.data();

  // Pass 1: which listed pairs touch. Branch-free compaction into s.touching; open
  // contacts lose their history (docs/model.md §1.3). Pairs with j >= hi cross to another
  // part and were evaluated by CrossPairForces: left alone.
  s.Resize(static_cast<std::size_t>(std::max(0, end - begin)));
  std::int32_t* __restrict touching = s.touching.data();
  std::int32_t* __restrict touching_i = s.ti.data();
  std::int32_t* __restrict touching_j = s.tj.data();
  int m = 0;
  int first = begin;
#if defined(__x86_64__)
  if (UseWideLanes()) m = TouchingPairsWide(row, ci, cj, hx, hy, hz, begin, end, hi, touching, touching_i, touching_j, &first);
#endif
  for (int k = first; k < end; ++k) {
    const PositionRow& a = row[ci[k]];
    const PositionRow& b = row[cj[k]];
    const double dx = b.x - a.x, dy = b.y - a.y, dz = b.z - a.z;
    const double sum_r = a.radius + b.radius;
    const bool in_contact = dx * dx + dy * dy + dz * dz < sum_r * sum_r;
    const bool own = cj[k] < hi;
    touching[m] = k;
    touching_i[m] = ci[k];
    touching_j[m] = cj[k];
    m += (in_contact && own) ? 1 : 0;
    // Only an open contact's history is multiplied by 0 (the old branch-free form multiplied
    // every listed pair by 1 or 0; a negative component still becomes -0, as it did). A
    // contact seldom changes state, so the branch is predicted, and the touching ones are
    // not rewritten every step. A zero component is unchanged by the multiplication (+0 and
    // -0 stay), so a history that is already zero is not stored again: the open pairs, most
    // of a large pellet's list, then cost a read and no store.
    if (!in_contact && own && (hx[k] != 0.0 || hy[k] != 0.0 || hz[k] != 0.0)) {
      hx[k] *= 0.0;
      hy[k] *= 0.0;
      hz[k] *= 0.0;
    }
  }
  return TouchingPairLaw<kRolling>(dt, m, s, nullptr);
}

template <bool kRolling>
double DemWorld::CrossPairForces(double dt, int s_begin, int s_end, PairScratch& s) {
  const PositionRow* __restrict row = packed_.position.data();
  CrossBuffer& out = contact_parts_.buffer;
  s.Resize(static_cast<std::size_t>(std::max(0, s_end - s_begin)));
  int m = 0;
  for (int slot = s_begin; slot < s_end; ++slot) {
    const std::int32_t k = contact_parts_.cross[static_cast<std::size_t>(slot)];
    const auto ku = static_cast<std::size_t>(k);
    const PositionRow& a = row[contacts_.i[ku]];
    const PositionRow& b = row[contacts_.j[ku]];
    const double dx = b.x - a.x, dy = b.y - a.y, dz = b.z - a.z;
    const double sum_r = a.radius + b.radius;
    if (dx * dx + dy * dy + dz * dz < sum_r * sum_r) {
      const auto mu = static_cast<std::size_t>(m++);
      s.touching[mu] = k;
      s.ti[mu] = contacts_.i[ku];
      s.tj[mu] = contacts_.j[ku];
      s.slot[mu] = slot;
    } else {
      contacts_.hx[ku] = 0.0;
      contacts_.hy[ku] = 0.0;
      contacts_.hz[ku] = 0.0;
      out.active[static_cast<std::size_t>(slot)] = 0;
    }
  }
  return TouchingPairLaw<kRolling>(dt, m, s, &out);
}

// Passes 2 and 3 over the m touching contacts listed in s: geometry and the Hertz square
// roots (short independent iterations: the square roots and the division of successive
// contacts overlap), then the contact law; scattered, or stored in `cross` by slot.
template <bool kRolling>
double DemWorld::TouchingPairLaw(double dt, int m, PairScratch& s, CrossBuffer* cross) {
  PairGeometry geometry{packed_.x(), packed_.y(), packed_.z(), packed_.radius(),
                        contacts_.r_eff.data(), contacts_.m_eff.data(), s.touching.data(),
                        s.ti.data(), s.tj.data(), s.nx.data(), s.ny.data(), s.nz.data(),
                        s.overlap.data(), s.root.data(), s.q.data()};
  const double max_overlap = TouchingGeometry(geometry, m);
  PairLoop loop{&p_, &packed_, &contacts_, &params_.pair, s.touching.data(), s.ti.data(), s.tj.data(),
                s.nx.data(), s.ny.data(), s.nz.data(), s.overlap.data(), s.root.data(),
                s.q.data(), dt, s.slot.data(), cross};
  if (cross != nullptr) {
    for (int t = 0; t < m; ++t) PairBlock<double, kRolling, true>(loop, t);
  } else if constexpr (kRolling) {
    for (int t = 0; t < m; ++t) PairBlock<double, true>(loop, t);
  } else {
    UnrolledPairLaw(loop, m);
  }
  return max_overlap;
}

namespace {

// Sets an open plate contact's tangential history to +0, storing only if some component is not
// +0 already (bit for bit): most particles touch no plate, and their histories are not rewritten.
inline void ClearHistory(std::size_t j, double* hx, double* hy, double* hz) {
  if ((std::bit_cast<std::uint64_t>(hx[j]) | std::bit_cast<std::uint64_t>(hy[j]) |
       std::bit_cast<std::uint64_t>(hz[j])) != 0) {
    hx[j] = 0.0;
    hy[j] = 0.0;
    hz[j] = 0.0;
  }
}

// The touching contacts of one plate (listed in the serial step's candidate order) for the plate
// law in lanes.
struct PlateLoop {
  const PackedState* packed;
  ForceRow* force;
  const double *radius, *mass;               // ParticleArrays columns
  const HertzMindlinParams* law;
  double dt;
  double normal_z;                           // the plate's normal into the particles, +-1
  double plate_vz;                           // the plate's velocity
  const std::int32_t* touching;              // particle of each touching contact
  const double* overlap;
  double* fz;                                // out: each contact's z force on its particle
  double *hx, *hy, *hz;                      // the plate's tangential histories, per particle
};

// The plate law for touching contacts t .. t + width - 1: what the scalar contact in
// DemWorld::PlateForces computes, with the same operations lane by lane (the plate is body i:
// zero spin and arm, R* = R_j, m* = m_j), then the particles' rows and histories lane by lane.
template <class T>
PELLETCAL_KERNEL void PlateBlock(const PlateLoop& L, int t) {
  using IO = Lanes<T>;
  const auto tu = static_cast<std::size_t>(t);
  const std::int32_t* jj = L.touching + tu;
  const T zero{};
  const T overlap = IO::Load(L.overlap + tu);
  const T rj = IO::Gather(L.radius, jj);
  const T arm_j = rj - 0.5 * overlap;
  Vec3T<T> vj, wj;
  T unused;
  constexpr int M = kMotionStride;
  IO::template GatherRow4<M>(L.packed->vx(), jj, &vj.x, &vj.y, &vj.z, &wj.x);
  IO::template GatherRow4<M>(L.packed->wy(), jj, &wj.y, &wj.z, &unused, &unused);
  // v - (+0) is v for every v, -0 included (where +0 + v would make a -0 velocity +0).
  const Vec3T<T> normal{zero, zero, L.normal_z - zero};
  ContactGeometryT<T> g;
  g.overlap = overlap;
  g.n = normal;
  g.v_rel = RelativeContactVelocity(Vec3T<T>{zero, zero, L.plate_vz - zero}, vj, Vec3T<T>{}, wj, zero, arm_j, normal);
  g.spin_angle = (0.5 * L.dt) * Dot(wj, normal);
  g.r_eff = rj;
  g.m_eff = IO::Gather(L.mass, jj);
  Vec3T<T> h{IO::Gather(L.hx, jj), IO::Gather(L.hy, jj), IO::Gather(L.hz, jj)};
  const ContactForceT<T> cf = HertzMindlin(g, MakeHertzRoots(g.overlap, g.r_eff, g.m_eff), *L.law, L.dt, &h);
  const Vec3T<T> torque = -arm_j * Cross(normal, cf.force);
  IO::Store(L.fz + tu, cf.force.z);
  for (int l = 0; l < IO::kWidth; ++l) {
    const auto j = static_cast<std::size_t>(jj[l]);
    L.hx[j] = IO::Lane(h.x, l);
    L.hy[j] = IO::Lane(h.y, l);
    L.hz[j] = IO::Lane(h.z, l);
    ForceRow& f = L.force[j];
    f.fx += IO::Lane(cf.force.x, l);
    f.fy += IO::Lane(cf.force.y, l);
    f.fz += IO::Lane(cf.force.z, l);
    f.tx += IO::Lane(torque.x, l);
    f.ty += IO::Lane(torque.y, l);
    f.tz += IO::Lane(torque.z, l);
  }
}

// Four contacts at a time, the remainder one by one (AVX-512, AVX2 or the baseline ISA).
PELLETCAL_CLONES void PlateLaw(const PlateLoop& L, int m) {
  int t = 0;
  for (; t + kLanes <= m; t += kLanes) PlateBlock<Pack>(L, t);
  for (; t < m; ++t) PlateBlock<double>(L, t);
}

}  // namespace

void DemWorld::PlateContactsInLanes(double dt, double* bottom_total, double* top_total, double* max_overlap_io) {
  // Pass 1 in candidate order: each plate's touching particles and their overlaps; an open
  // contact's history is cleared as PlateForces clears it.
  const PositionRow* position = packed_.position.data();
  double max_overlap = *max_overlap_io;
  plate_touch_bottom_.clear();
  plate_touch_top_.clear();
  plate_overlap_bottom_.clear();
  plate_overlap_top_.clear();
  auto list = [&](int k, double overlap, std::vector<std::int32_t>& touch, std::vector<double>& overlaps,
                  double* hx, double* hy, double* hz) {
    if (overlap > 0.0) {
      max_overlap = std::max(max_overlap, overlap);
      touch.push_back(k);
      overlaps.push_back(overlap);
    } else {
      ClearHistory(static_cast<std::size_t>(k), hx, hy, hz);
    }
  };
  for (const int k : plate_candidates_) {
    const auto j = static_cast<std::size_t>(k);
    const double r = p_.radius[j];
    if (plates_.bottom_enabled) {
      list(k, r - (position[j].z - plates_.bottom_z_m), plate_touch_bottom_, plate_overlap_bottom_,
           bottom_hx_.data(), bottom_hy_.data(), bottom_hz_.data());
    }
    if (plates_.top_enabled) {
      list(k, r - (plates_.top_z_m - position[j].z), plate_touch_top_, plate_overlap_top_, top_hx_.data(),
           top_hy_.data(), top_hz_.data());
    }
  }
  *max_overlap_io = max_overlap;
  // Pass 2: the law per plate. A particle's row gets its bottom contact before its top one, and
  // each plate's total sums its contacts in candidate order, as the one-pass loop does.
  auto plate = [&](const std::vector<std::int32_t>& touching, const std::vector<double>& overlap, double normal_z,
                   double plate_vz, double* hx, double* hy, double* hz, double* total) {
    const int m = static_cast<int>(touching.size());
    plate_fz_.resize(touching.size());
    const PlateLoop loop{&packed_, packed_.force.data(), p_.radius.data(), p_.mass.data(), &params_.plate, dt,
                         normal_z, plate_vz, touching.data(), overlap.data(), plate_fz_.data(), hx, hy, hz};
    PlateLaw(loop, m);
    double sum = *total;
    for (int t = 0; t < m; ++t) sum -= plate_fz_[static_cast<std::size_t>(t)];
    *total = sum;
  };
  if (plates_.bottom_enabled) {
    plate(plate_touch_bottom_, plate_overlap_bottom_, 1.0, 0.0, bottom_hx_.data(), bottom_hy_.data(),
          bottom_hz_.data(), bottom_total);
  }
  if (plates_.top_enabled) {
    plate(plate_touch_top_, plate_overlap_top_, -1.0, plates_.top_vz_m_s, top_hx_.data(), top_hy_.data(),
          top_hz_.data(), top_total);
  }
}

void DemWorld::UpdatePlateCandidates() {
  const double travel = 0.5 * params_.skin_m;  // plate travel allowed before the list is rebuilt
  if (plate_list_build_ == neighbors_.builds() && plate_list_bottom_ == plates_.bottom_enabled &&
      plate_list_top_ == plates_.top_enabled && std::abs(plates_.bottom_z_m - plate_list_bottom_z_) <= travel &&
      std::abs(plates_.top_z_m - plate_list_top_z_) <= travel) {
    return;
  }
  // Until the next neighbour build every particle stays within half a skin of its reference
  // position, and until the next list each plate within `travel` of where it is now: a particle
  // farther than both from a plate now cannot touch it before then (the reach is padded by a
  // part in 10^9 against the rounding of the three tests). One off the list is clear of the
  // plates now, so its histories with the enabled plates are cleared now, as the full loop does
  // in every step; a threaded step (the full loop) invalidates the list.
  const double reach = (0.5 * params_.skin_m + travel) * (1.0 + 1e-9);
  const std::vector<double>& z = neighbors_.z_ref();
  const auto n = static_cast<std::size_t>(p_.size());
  plate_candidates_.clear();
  for (std::size_t j = 0; j < n; ++j) {
    const double r = p_.radius[j];
    const bool near = (plates_.bottom_enabled && z[j] - r - plates_.bottom_z_m <= reach) ||
                      (plates_.top_enabled && plates_.top_z_m - z[j] - r <= reach);
    if (near) {
      plate_candidates_.push_back(static_cast<int>(j));
      continue;
    }
    if (plates_.bottom_enabled) ClearHistory(j, bottom_hx_.data(), bottom_hy_.data(), bottom_hz_.data());
    if (plates_.top_enabled) ClearHistory(j, top_hx_.data(), top_hy_.data(), top_hz_.data());
  }
  plate_list_build_ = neighbors_.builds();
  plate_list_bottom_z_ = plates_.bottom_z_m;
  plate_list_top_z_ = plates_.top_z_m;
  plate_list_bottom_ = plates_.bottom_enabled;
  plate_list_top_ = plates_.top_enabled;
}

template <bool kRolling>
void DemWorld::PlateForces(double dt, int begin, int end, double* bottom_total, double* top_total,
                           double* max_overlap_io, double* bottom_each, double* top_each) {
  if (!plates_.bottom_enabled && !plates_.top_enabled) return;

  const HertzMindlinParams law = params_.plate;
  const double half_dt = 0.5 * dt;
  double max_overlap = *max_overlap_io;

  // One plate contact: the plate is body i (infinite radius and mass, R* = R_j, m* = m_j,
  // docs/model.md §1.7), n points from the plate into the particle. Returns the force on the
  // particle; the plate receives its negative.
  auto contact = [&](std::size_t j, double overlap, Vec3 normal, Vec3 plate_velocity, double* hx,
                     double* hy, double* hz) {
    const double rj = p_.radius[j];
    const double arm_j = rj - 0.5 * overlap;
    const MotionRow& motion = packed_.motion[j];
    const Vec3 wj{motion.wx, motion.wy, motion.wz};
    ContactGeometry g;
    g.overlap = overlap;
    g.n = normal;
    g.v_rel = RelativeContactVelocity(plate_velocity, Vec3{motion.vx, motion.vy, motion.vz}, Vec3{},
                                      wj, 0.0, arm_j, normal);
    g.spin_angle = half_dt * Dot(wj, normal);
    g.r_eff = rj;
    g.m_eff = p_.mass[j];
    Vec3 h{hx[j], hy[j], hz[j]};
    const ContactForce cf = HertzMindlin(g, law, dt, &h);
    hx[j] = h.x;
    hy[j] = h.y;
    hz[j] = h.z;
    Vec3 torque = -arm_j * Cross(normal, cf.force);
    if constexpr (kRolling) {
      torque += RollingTorque(wj, normal, cf.fn, g.r_eff, p_.inv_inertia[j], dt, law.rolling_friction);
    }
    ForceRow& f = packed_.force[j];
    f.fx += cf.force.x;
    f.fy += cf.force.y;
    f.fz += cf.force.z;
    f.tx += torque.x;
    f.ty += torque.y;
    f.tz += torque.z;
    return cf.force;
  };

  // A liquid bridge (docs/model.md §1.8) forms at a touch and pulls the grain towards the plate,
  // a central force along -normal, until the gap passes its rupture distance. Returns the z force
  // on the particle (0 without a bridge).
  const bool bridges = params_.plate_bridge.enabled();
  auto bridge = [&](std::size_t j, double overlap, double normal_z, char* bridged) {
    if (overlap <= 0.0 && !bridged[j]) return 0.0;  // most grains: no bridge to this plate
    const double rj = p_.radius[j];
    const LiquidBridge b = MakeLiquidBridge(rj, params_.plate_bridge);
    if (overlap > 0.0) {
      bridged[j] = 1;
    } else if (-overlap > b.rupture_distance_m) {
      bridged[j] = 0;
      return 0.0;
    }
    const double fz = -normal_z * LiquidBridgePull(-overlap, rj, b);
    packed_.force[j].fz += fz;
    return fz;
  };

  double bottom_fz = *bottom_total, top_fz = *top_total;
  auto visit = [&](std::size_t j) {
    const double r = p_.radius[j];
    if (plates_.bottom_enabled) {
      const double overlap = r - (packed_.position[j].z - plates_.bottom_z_m);
      double fz = 0.0;
      if (overlap > 0.0) {
        max_overlap = std::max(max_overlap, overlap);
        fz = contact(j, overlap, {0.0, 0.0, 1.0}, Vec3{}, bottom_hx_.data(), bottom_hy_.data(), bottom_hz_.data()).z;
      } else {
        ClearHistory(j, bottom_hx_.data(), bottom_hy_.data(), bottom_hz_.data());
      }
      if (bridges) fz += bridge(j, overlap, 1.0, bottom_bridged_.data());
      bottom_fz -= fz;
      if (bottom_each != nullptr) bottom_each[j] = fz;
    }
    if (plates_.top_enabled) {
      const double overlap = r - (plates_.top_z_m - packed_.position[j].z);
      double fz = 0.0;
      if (overlap > 0.0) {
        max_overlap = std::max(max_overlap, overlap);
        fz = contact(j, overlap, {0.0, 0.0, -1.0}, {0.0, 0.0, plates_.top_vz_m_s}, top_hx_.data(), top_hy_.data(),
                     top_hz_.data())
                 .z;
      } else {
        ClearHistory(j, top_hx_.data(), top_hy_.data(), top_hz_.data());
      }
      if (bridges) fz += bridge(j, overlap, -1.0, top_bridged_.data());
      top_fz -= fz;
      if (top_each != nullptr) top_each[j] = fz;
    }
  };
  // The serial step visits only the particles that can touch a plate (UpdatePlateCandidates):
  // every other one adds exactly 0 to the totals and has no history to clear. The threaded step
  // (each particle's share stored) and liquid bridges (a reach beyond the touch) visit them all.
  const bool serial = bottom_each == nullptr && top_each == nullptr && begin == 0 && end == p_.size();
  if (serial && !bridges && neighbors_.z_ref().size() == static_cast<std::size_t>(p_.size())) {
    UpdatePlateCandidates();
    if constexpr (!kRolling) {
      PlateContactsInLanes(dt, bottom_total, top_total, max_overlap_io);  // the same bits, four contacts at a time
      return;
    }
    for (const int k : plate_candidates_) visit(static_cast<std::size_t>(k));
  } else {
    for (int k = begin; k < end; ++k) visit(static_cast<std::size_t>(k));
  }
  *bottom_total = bottom_fz;
  *top_total = top_fz;
  *max_overlap_io = max_overlap;
}

double DemWorld::ParticleKineticEnergy(int k) const {
  const auto u = static_cast<std::size_t>(k);
  return 0.5 * p_.mass[u] * Norm2(p_.Velocity(k)) + 0.5 * p_.inertia[u] * Norm2(p_.Spin(k));
}

double DemWorld::KineticEnergy() const {
  SyncColumns();
  double e = 0.0;
  for (int k = 0; k < p_.size(); ++k) e += ParticleKineticEnergy(k);
  return e;
}

double DemWorld::SpecimenKineticEnergy() const {
  SyncColumns();
  std::vector<char> in_specimen(static_cast<std::size_t>(p_.size()), 0);
  for (int b = 0; b < bonds_.size(); ++b) {
    in_specimen[static_cast<std::size_t>(bonds_.i[static_cast<std::size_t>(b)])] = 1;
    in_specimen[static_cast<std::size_t>(bonds_.j[static_cast<std::size_t>(b)])] = 1;
  }
  for (int k = 0; k < contacts_.size(); ++k) {
    const auto i = static_cast<std::size_t>(contacts_.i[static_cast<std::size_t>(k)]);
    const auto j = static_cast<std::size_t>(contacts_.j[static_cast<std::size_t>(k)]);
    // A pair whose particles are both in already cannot add one: most of a bonded pellet's.
    if (in_specimen[i] && in_specimen[j]) continue;
    const double gap = Norm(p_.Position(static_cast<int>(j)) - p_.Position(static_cast<int>(i))) - p_.radius[i] - p_.radius[j];
    if (gap < 0.0) in_specimen[i] = in_specimen[j] = 1;
  }
  double e = 0.0;
  for (int k = 0; k < p_.size(); ++k)
    if (in_specimen[static_cast<std::size_t>(k)]) e += ParticleKineticEnergy(k);
  return e;
}

double DemWorld::HighestParticleTop() const {
  double top = -std::numeric_limits<double>::infinity();
  if (rows_stale_ || packed_.position.size() != static_cast<std::size_t>(p_.size())) {
    for (int k = 0; k < p_.size(); ++k) top = std::max(top, p_.z[static_cast<std::size_t>(k)] + p_.radius[static_cast<std::size_t>(k)]);
    return top;
  }
  for (const PositionRow& row : packed_.position) top = std::max(top, row.z + row.radius);
  return top;
}

double DemWorld::HertzElasticEnergy() const {
  // U = integral of (4/3) E* sqrt(R*) d^1.5 dd = (8/15) E* sqrt(R*) d^2.5.
  SyncColumns();
  double e = 0.0;
  for (int k = 0; k < contacts_.size(); ++k) {
    const int i = contacts_.i[static_cast<std::size_t>(k)];
    const int j = contacts_.j[static_cast<std::size_t>(k)];
    const double ri = p_.radius[static_cast<std::size_t>(i)];
    const double rj = p_.radius[static_cast<std::size_t>(j)];
    const double overlap = ri + rj - Norm(p_.Position(j) - p_.Position(i));
    if (overlap > 0.0) {
      e += 0.4 * overlap * HertzElasticForce(overlap, ri * rj / (ri + rj), params_.pair.e_star_pa);
    }
  }
  for (int k = 0; k < p_.size(); ++k) {
    const auto u = static_cast<std::size_t>(k);
    const double r = p_.radius[u];
    if (plates_.bottom_enabled) {
      const double overlap = r - (p_.z[u] - plates_.bottom_z_m);
      if (overlap > 0.0) e += 0.4 * overlap * HertzElasticForce(overlap, r, params_.plate.e_star_pa);
    }
    if (plates_.top_enabled) {
      const double overlap = r - (plates_.top_z_m - p_.z[u]);
      if (overlap > 0.0) e += 0.4 * overlap * HertzElasticForce(overlap, r, params_.plate.e_star_pa);
    }
  }
  return e;
}

}  // namespace pelletcal::core::dem
