#include "bonds.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <initializer_list>
#include <type_traits>

#include "force_rows.h"

namespace pelletcal::core::dem {

void BondArrays::Add(int a, int b, double distance_m) {
  i.push_back(a);
  j.push_back(b);
  length0.push_back(distance_m);
  for (std::vector<double>* column : {&ftx, &fty, &ftz, &mn, &mtx, &mty, &mtz, &kappa, &creep}) {
    column->push_back(0.0);
  }
}

void BondArrays::Compact(const std::vector<std::uint8_t>& broken) {
  std::size_t out = 0;
  for (std::size_t k = 0; k < i.size(); ++k) {
    if (broken[k]) continue;
    i[out] = i[k];
    j[out] = j[k];
    length0[out] = length0[k];
    ftx[out] = ftx[k];
    fty[out] = fty[k];
    ftz[out] = ftz[k];
    mn[out] = mn[k];
    mtx[out] = mtx[k];
    mty[out] = mty[k];
    mtz[out] = mtz[k];
    kappa[out] = kappa[k];
    creep[out] = creep[k];
    ++out;
  }
  if (!c_normal.empty()) {
    std::size_t d = 0;
    for (std::size_t k = 0; k < broken.size(); ++k) {
      if (broken[k]) continue;
      c_normal[d] = c_normal[k];
      c_shear[d] = c_shear[k];
      c_twist[d] = c_twist[k];
      c_bend[d] = c_bend[k];
      ++d;
    }
    for (std::vector<double>* column : {&c_normal, &c_shear, &c_twist, &c_bend}) column->resize(out);
  }
  for (std::vector<std::int32_t>* column : {&i, &j}) column->resize(out);
  for (std::vector<double>* column : {&length0, &ftx, &fty, &ftz, &mn, &mtx, &mty, &mtz, &kappa, &creep}) {
    column->resize(out);
  }
}

void BondArrays::PrepareDashpots(const ParticleArrays& p, const BondLaw& law) {
  const std::size_t count = i.size();
  for (std::vector<double>* column : {&c_normal, &c_shear, &c_twist, &c_bend}) column->resize(count);
  for (std::size_t k = 0; k < count; ++k) {
    const auto a = static_cast<std::size_t>(i[k]);
    const auto b = static_cast<std::size_t>(j[k]);
    const BondSection s = MakeBondSection(law.disc_scale * std::min(p.radius[a], p.radius[b]));
    const double m_eff = p.mass[a] * p.mass[b] / (p.mass[a] + p.mass[b]);
    const double inertia_eff = p.inertia[a] * p.inertia[b] / (p.inertia[a] + p.inertia[b]);
    const BondDashpot d = MakeBondDashpot(s, law, m_eff, inertia_eff);
    c_normal[k] = d.normal;
    c_shear[k] = d.shear;
    c_twist[k] = d.twist;
    c_bend[k] = d.bend;
  }
}

void CreateBonds(const ParticleArrays& p, double creation_scale, CellGrid* grid,
                 BondArrays* bonds, double coordination) {
  *bonds = BondArrays{};
  const int n = p.size();
  double r_max = 0.0;
  for (const double r : p.radius) r_max = std::max(r_max, r);
  // Candidates within r_i + r_j + margin, with margin covering (scale - 1)(r_i + r_j).
  const double margin = std::max(0.0, (creation_scale - 1.0) * 2.0 * r_max) + 1e-12;
  std::vector<std::int32_t> first, second;
  grid->FindPairs(p.x.data(), p.y.data(), p.z.data(), p.radius.data(), n, margin, &first,
                  &second);
  struct Candidate {
    int a, b;
    double distance, ratio;  // ratio = d / (r_a + r_b)
  };
  std::vector<Candidate> candidates;
  for (std::size_t k = 0; k < first.size(); ++k) {
    const int a = first[k], b = second[k];
    const double distance = Norm(p.Position(b) - p.Position(a));
    const double contact = p.radius[static_cast<std::size_t>(a)] + p.radius[static_cast<std::size_t>(b)];
    if (distance <= creation_scale * contact) candidates.push_back({a, b, distance, distance / contact});
  }
  std::vector<char> keep(candidates.size(), 1);
  if (coordination > 0.0) {
    // The closest round(Z n / 2) pairs (relative gap, ties by pair order), added in pair
    // order: a mean coordination Z whatever the packing's density, up to the candidates.
    const std::size_t wanted = static_cast<std::size_t>(std::llround(0.5 * coordination * n));
    if (wanted < candidates.size()) {
      std::vector<std::size_t> order(candidates.size());
      for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
      std::stable_sort(order.begin(), order.end(),
                       [&](std::size_t u, std::size_t v) { return candidates[u].ratio < candidates[v].ratio; });
      std::fill(keep.begin(), keep.end(), 0);
      for (std::size_t k = 0; k < wanted; ++k) keep[order[k]] = 1;
    }
  }
  for (std::size_t k = 0; k < candidates.size(); ++k)
    if (keep[k]) bonds->Add(candidates[k].a, candidates[k].b, candidates[k].distance);
}

namespace {

// Raw column pointers for the bond loop (loaded once, not re-read through the vectors).
// Positions, radii and velocities are PackedState columns (strides kPositionStride and
// kMotionStride).
struct BondLoop {
  const double *x, *y, *z, *vx, *vy, *vz, *wx, *wy, *wz, *radius;
  const std::int32_t *bi, *bj;
  double* length0;             // rest length, moved by yield (docs/model.md §2.13)
  const double *c_normal, *c_shear, *c_twist, *c_bend;
  double *ftx, *fty, *ftz, *mn, *mtx, *mty, *mtz;
  double* kappa;               // accumulated plastic displacement (hardening bonds only)
  double* creep;               // Kelvin element shortening (creeping bonds only)
  double* force;               // PackedState force rows (stride kForceStride)
  const ParticleArrays* p;
  const BondArrays* b;
  const BondLaw* law;
  BondScratch* scratch;
  std::vector<BreakEvent>* breaks;
  double dt;
  double time_s;
  CreepStep creep_step;
  int hi = 0;                  // kInterior: bonds with j >= hi cross to another part
  CrossBuffer* cross = nullptr;  // kCross: where the results go
};

// What a bond block does with its result: scatter it (the whole list on one thread, or a
// part's interior bonds, skipping those that cross), or store it in the crossing-pair
// buffer (partition.h).
enum class BondMode { kAll, kInterior, kCross };

// Records a failed bond (no force is applied in the step it fails, docs/model.md §2.8).
void RecordBreak(BondLoop& L, std::size_t k) {
  const ParticleArrays& p = *L.p;
  const BondArrays& b = *L.b;
  const auto i = static_cast<std::size_t>(b.i[k]);
  const auto j = static_cast<std::size_t>(b.j[k]);
  // Positions from the rows: the columns are not refreshed during a step (DemWorld).
  auto position = [&L](std::size_t q) {
    const double* row = L.x + q * kPositionStride;
    return Vec3{row[0], row[1], row[2]};
  };
  const Vec3 d = position(j) - position(i);
  const double distance = Norm(d);
  const Vec3 n = (1.0 / distance) * d;
  const BondSection s = MakeBondSection(L.law->disc_scale * Min(p.radius[i], p.radius[j]));
  const BondState state{{b.ftx[k], b.fty[k], b.ftz[k]}, b.mn[k], {b.mtx[k], b.mty[k], b.mtz[k]}, b.kappa[k], b.creep[k]};
  BondLoad load;
  load.fn = -L.law->kn * s.area * (distance - (b.length0[k] - b.creep[k]));
  if (L.law->Plastic()) {
    const double yield_stress = L.law->YieldStress(b.kappa[k], s.radius);
    // A damaged bond's normal spring has lost stiffness with its strength (docs/model.md §2.18).
    if (L.law->Damaging()) load.fn *= StiffnessFraction(*L.law, yield_stress);
    const double yield_force = yield_stress * s.area;
    load.fn = std::clamp(load.fn, -yield_force, yield_force);
  }
  load.tension_excess = 0.0;  // a break was signalled: classify by the stress ratios
  const BondCheck check = ClassifyBond(load, state, s, *L.law);
  L.scratch->broken_index.push_back(static_cast<std::int32_t>(k));
  const double arm_i = p.radius[i] + 0.5 * (distance - p.radius[i] - p.radius[j]);
  const Vec3 c = position(i) + arm_i * n;
  L.breaks->push_back({L.time_s, c.x, c.y, c.z,
                       check == BondCheck::kShear ? BreakMode::kShear : BreakMode::kTension,
                       b.i[k], b.j[k]});
}

// The bond law for bonds k .. k + width - 1 (1 for double, 4 for Pack, 8 for WidePack), then
// the scatter of their forces and torques lane by lane, i.e. in bond order whatever the
// blocking. kDamped adds the optional dashpot.
template <class T, bool kDamped, BondMode kMode = BondMode::kAll>
PELLETCAL_KERNEL void BondBlock(BondLoop& L, std::size_t k, std::size_t slot = 0) {
  using IO = Lanes<T>;
  const BondLaw& law = *L.law;
  const std::int32_t* bi = L.bi + k;
  const std::int32_t* bj = L.bj + k;

  constexpr int P = kPositionStride, M = kMotionStride;
  T xi, yi, zi, ri, xj, yj, zj, rj;
  IO::template GatherRow4<P>(L.x, bi, &xi, &yi, &zi, &ri);
  IO::template GatherRow4<P>(L.x, bj, &xj, &yj, &zj, &rj);
  const T dx = xj - xi;
  const T dy = yj - yi;
  const T dz = zj - zi;
  const T distance = Sqrt(dx * dx + dy * dy + dz * dz);
  const T inv = 1.0 / distance;
  const Vec3T<T> n{dx * inv, dy * inv, dz * inv};
  const T half_gap = 0.5 * (distance - ri - rj);
  const T arm_i = ri + half_gap, arm_j = rj + half_gap;  // bond point at mid-gap (docs/model.md §2.4)
  Vec3T<T> vi, vj, wi, wj;
  T unused;
  IO::template GatherRow4<M>(L.vx, bi, &vi.x, &vi.y, &vi.z, &wi.x);
  IO::template GatherRow4<M>(L.vx, bj, &vj.x, &vj.y, &vj.z, &wj.x);
  IO::template GatherRow4<M>(L.wy, bi, &wi.y, &wi.z, &unused, &unused);
  IO::template GatherRow4<M>(L.wy, bj, &wj.y, &wj.z, &unused, &unused);

  BondKinematicsT<T> kin;
  kin.n = n;
  kin.distance = distance;
  kin.v_rel = RelativeContactVelocity(vi, vj, wi, wj, arm_i, arm_j, n);
  kin.w_rel = wj - wi;
  kin.spin_angle = (0.5 * L.dt) * Dot(wi + wj, n);

  const BondSectionT<T> section = MakeBondSection(law.disc_scale * Min(ri, rj));
  BondStateT<T> state{{IO::Load(L.ftx + k), IO::Load(L.fty + k), IO::Load(L.ftz + k)},
                      IO::Load(L.mn + k),
                      {IO::Load(L.mtx + k), IO::Load(L.mty + k), IO::Load(L.mtz + k)}};
  if (law.Hardening()) state.kappa = IO::Load(L.kappa + k);  // otherwise zero and never stored
  if (law.Creeping()) state.creep = IO::Load(L.creep + k);    // likewise
  const BondStateT<T> old = state;
  const T old_rest = IO::Load(L.length0 + k);
  T rest = old_rest;
  const BondLoadT<T> load = UpdateBond(kin, section, law, &rest, L.dt, &state, L.creep_step);
  if constexpr (kMode == BondMode::kInterior) {
    // Crossing bonds were advanced by their part's crossing pass: keep what it stored.
    const auto own = IO::Below(bj, L.hi);
    state = {{Select(own, state.ft.x, old.ft.x), Select(own, state.ft.y, old.ft.y),
              Select(own, state.ft.z, old.ft.z)},
             Select(own, state.mn, old.mn),
             {Select(own, state.mt.x, old.mt.x), Select(own, state.mt.y, old.mt.y),
              Select(own, state.mt.z, old.mt.z)},
             Select(own, state.kappa, old.kappa), Select(own, state.creep, old.creep)};
    rest = Select(own, rest, old_rest);
  }
  // Elastic bonds never change their rest length: no store (a uniform branch per run).
  if (law.Plastic()) IO::Store(L.length0 + k, rest);
  IO::Store(L.ftx + k, state.ft.x);
  IO::Store(L.fty + k, state.ft.y);
  IO::Store(L.ftz + k, state.ft.z);
  IO::Store(L.mn + k, state.mn);
  IO::Store(L.mtx + k, state.mt.x);
  IO::Store(L.mty + k, state.mt.y);
  IO::Store(L.mtz + k, state.mt.z);
  if (law.Hardening()) IO::Store(L.kappa + k, state.kappa);
  if (law.Creeping()) IO::Store(L.creep + k, state.creep);

  Vec3T<T> force = load.fn * n + load.ft;
  Vec3T<T> couple = load.couple;
  if constexpr (kDamped) {
    const BondDashpotT<T> dashpot{IO::Load(L.c_normal + k), IO::Load(L.c_shear + k),
                                  IO::Load(L.c_twist + k), IO::Load(L.c_bend + k)};
    force += BondDamping(kin, dashpot, &couple);
  }
  // Torques: (c - x_j) x F = -arm_j n x F on j and (c - x_i) x (-F) = -arm_i n x F on i,
  // plus the bond couple on j and its negative on i (docs/model.md §2.6).
  const Vec3T<T> nxf = Cross(n, force);
  const Vec3T<T> torque_j = couple - arm_j * nxf;
  const Vec3T<T> torque_i = -arm_i * nxf - couple;
  if constexpr (kMode == BondMode::kCross) {
    static_assert(std::is_same_v<T, double>, "crossing bonds are evaluated one by one");
    CrossBuffer& out = *L.cross;
    if (load.tension_excess >= 0.0 || load.shear_excess >= 0.0) [[unlikely]] {
      RecordBreak(L, k);
      out.active[slot] = 0;
      return;
    }
    out.active[slot] = 1;
    out.fx[slot] = force.x;
    out.fy[slot] = force.y;
    out.fz[slot] = force.z;
    out.tix[slot] = torque_i.x;
    out.tiy[slot] = torque_i.y;
    out.tiz[slot] = torque_i.z;
    out.tjx[slot] = torque_j.x;
    out.tjy[slot] = torque_j.y;
    out.tjz[slot] = torque_j.z;
    return;
  }
  if constexpr (IO::kWidth > 1) {
    LaneForceRows<T> rows;
    MakeLaneForceRows(force, torque_i, torque_j, &rows);
    ForceRowRun run;
    for (int l = 0; l < IO::kWidth; ++l) {
      if constexpr (kMode == BondMode::kInterior) {
        if (bj[l] >= L.hi) continue;
      }
      if (load.tension_excess[l] >= 0.0 || load.shear_excess[l] >= 0.0) [[unlikely]] {
        RecordBreak(L, k + static_cast<std::size_t>(l));
        continue;
      }
      run.AddJ(L.force + static_cast<std::size_t>(bj[l]) * kForceStride, rows.j_lo[l], rows.j_hi[l]);
      run.AddI(L.force + static_cast<std::size_t>(bi[l]) * kForceStride, rows.i_lo[l], rows.i_hi[l]);
    }
    run.Flush();
    return;
  }
  for (int l = 0; l < IO::kWidth; ++l) {
    if constexpr (kMode == BondMode::kInterior) {
      if (bj[l] >= L.hi) continue;
    }
    if (IO::Lane(load.tension_excess, l) >= 0.0 || IO::Lane(load.shear_excess, l) >= 0.0) [[unlikely]] {
      RecordBreak(L, k + static_cast<std::size_t>(l));
      continue;
    }
    double* fi = L.force + static_cast<std::size_t>(bi[l]) * kForceStride;
    double* fj = L.force + static_cast<std::size_t>(bj[l]) * kForceStride;
    fj[0] += IO::Lane(force.x, l);
    fj[1] += IO::Lane(force.y, l);
    fj[2] += IO::Lane(force.z, l);
    fi[0] -= IO::Lane(force.x, l);
    fi[1] -= IO::Lane(force.y, l);
    fi[2] -= IO::Lane(force.z, l);
    fj[3] += IO::Lane(torque_j.x, l);
    fj[4] += IO::Lane(torque_j.y, l);
    fj[5] += IO::Lane(torque_j.z, l);
    fi[3] += IO::Lane(torque_i.x, l);
    fi[4] += IO::Lane(torque_i.y, l);
    fi[5] += IO::Lane(torque_i.z, l);
  }
}

// Bonds [begin, end): a pack of P's width at a time, the remainder one by one. The lanes
// compute exactly what the scalar instantiation computes, so every width gives identical
// results.
template <class P, bool kDamped, BondMode kMode>
PELLETCAL_KERNEL void BondRange(BondLoop& L, std::size_t begin, std::size_t end) {
  constexpr std::size_t kWidth = Lanes<P>::kWidth;
  std::size_t k = begin;
  for (; k + kWidth <= end; k += kWidth) BondBlock<P, kDamped, kMode>(L, k);
  for (; k < end; ++k) BondBlock<double, kDamped, kMode>(L, k);
}

// The law variants are chosen once per call, never per bond.
template <class P>
PELLETCAL_KERNEL void BondRangeOf(BondLoop& L, std::size_t begin, std::size_t end, bool damped,
                                  bool masked) {
  if (damped) {
    if (masked) {
      BondRange<P, true, BondMode::kInterior>(L, begin, end);
    } else {
      BondRange<P, true, BondMode::kAll>(L, begin, end);
    }
  } else if (masked) {
    BondRange<P, false, BondMode::kInterior>(L, begin, end);
  } else {
    BondRange<P, false, BondMode::kAll>(L, begin, end);
  }
}

// Eight lanes where the processor has AVX-512 (simd.h, UseWideLanes); four, compiled for
// AVX2 and for the baseline ISA and chosen at load time, elsewhere.
PELLETCAL_WIDE_TARGET void RunBondLawWide(BondLoop& L, std::size_t begin, std::size_t end, bool damped,
                                          bool masked) {
  BondRangeOf<WidePack>(L, begin, end, damped, masked);
}
__attribute__((target_clones("avx2", "default"))) void RunBondLawNarrow(BondLoop& L, std::size_t begin,
                                                                        std::size_t end, bool damped,
                                                                        bool masked) {
  BondRangeOf<Pack>(L, begin, end, damped, masked);
}
void RunBondLaw(BondLoop& L, std::size_t begin, std::size_t end, bool damped, bool masked) {
  if (UseWideLanes()) {
    RunBondLawWide(L, begin, end, damped, masked);
  } else {
    RunBondLawNarrow(L, begin, end, damped, masked);
  }
}

BondLoop MakeBondLoop(const BondPass& pass) {
  ParticleArrays& p = *pass.p;
  BondArrays& bonds = *pass.bonds;
  PackedState& q = *pass.packed;
  return BondLoop{q.x(), q.y(), q.z(), q.vx(), q.vy(), q.vz(), q.wx(), q.wy(), q.wz(), q.radius(), bonds.i.data(),
                  bonds.j.data(), bonds.length0.data(), bonds.c_normal.data(),
                  bonds.c_shear.data(), bonds.c_twist.data(), bonds.c_bend.data(),
                  bonds.ftx.data(), bonds.fty.data(), bonds.ftz.data(), bonds.mn.data(),
                  bonds.mtx.data(), bonds.mty.data(), bonds.mtz.data(), bonds.kappa.data(), bonds.creep.data(), q.forces(), &p,
                  &bonds, pass.law, pass.scratch, pass.breaks, pass.dt, pass.time_s, pass.creep_step};
}

}  // namespace

void PrepareBondStep(ParticleArrays& p, BondArrays& bonds, const BondLaw& law) {
  if (law.damping_ratio > 0.0 && bonds.c_normal.size() != bonds.i.size()) {
    bonds.PrepareDashpots(p, law);
  }
}

void BondForcesInterior(const BondPass& pass, int begin, int end, int hi) {
  BondLoop loop = MakeBondLoop(pass);
  loop.hi = hi;
  RunBondLaw(loop, static_cast<std::size_t>(begin), static_cast<std::size_t>(end),
          pass.law->damping_ratio > 0.0, hi < pass.p->size());
}

void BondForcesCross(const BondPass& pass, PairPartition* partition, int s_begin, int s_end) {
  BondLoop loop = MakeBondLoop(pass);
  loop.cross = &partition->buffer;
  const bool damped = pass.law->damping_ratio > 0.0;
  for (int s = s_begin; s < s_end; ++s) {
    const auto slot = static_cast<std::size_t>(s);
    const auto k = static_cast<std::size_t>(partition->cross[slot]);
    if (damped) {
      BondBlock<double, true, BondMode::kCross>(loop, k, slot);
    } else {
      BondBlock<double, false, BondMode::kCross>(loop, k, slot);
    }
  }
}

void RemoveBrokenBonds(BondArrays& bonds, BondScratch* scratch) {
  if (scratch->broken_index.empty()) return;
  scratch->broken.assign(bonds.i.size(), 0);
  for (const std::int32_t k : scratch->broken_index) scratch->broken[static_cast<std::size_t>(k)] = 1;
  bonds.Compact(scratch->broken);
}

int ApplyBondForces(ParticleArrays& p, PackedState& packed, BondArrays& bonds,
                    const BondLaw& law, double dt, double time_s, BondScratch* scratch,
                    std::vector<BreakEvent>* breaks, CreepStep creep_step) {
  PrepareBondStep(p, bonds, law);
  scratch->broken_index.clear();
  const BondPass pass{&p, &packed, &bonds, &law, dt, time_s, scratch, breaks, creep_step};
  BondForcesInterior(pass, 0, bonds.size(), p.size());
  const int broken = static_cast<int>(scratch->broken_index.size());
  RemoveBrokenBonds(bonds, scratch);
  return broken;
}

}  // namespace pelletcal::core::dem
