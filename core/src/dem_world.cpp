#include "dem_world.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <initializer_list>
#include <utility>

namespace pelletcal::core::dem {

DemWorld::DemWorld(ParticleArrays particles, const WorldParams& params)
    : p_(std::move(particles)), params_(params), neighbors_(params.skin_m) {
  const auto n = static_cast<std::size_t>(p_.size());
  for (std::vector<double>* column :
       {&bottom_hx_, &bottom_hy_, &bottom_hz_, &top_hx_, &top_hy_, &top_hz_}) {
    column->assign(n, 0.0);
  }
}

void DemWorld::CreateBonds(double creation_scale, double coordination) {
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
  plates_ = plates;
  neighbors_.Rebuild(p_, &contacts_);
  const int n = p_.size();
  const double g = params_.gravity_m_s2;
  for (int k = 0; k < n; ++k) {
    const auto u = static_cast<std::size_t>(k);
    p_.fx[u] = 0.0;
    p_.fy[u] = 0.0;
    p_.fz[u] = -p_.mass[u] * g;
    p_.tx[u] = 0.0;
    p_.ty[u] = 0.0;
    p_.tz[u] = 0.0;
    if (!ext_fx_.empty()) {
      p_.fx[u] += ext_fx_[u];
      p_.fy[u] += ext_fy_[u];
      p_.fz[u] += ext_fz_[u];
    }
  }
  // No step has been taken: the incremental laws (tangential histories, bond shear force
  // and moments) must not advance, so the increment time is zero.
  ComputeForces(0.0);
}

void DemWorld::Step(const PlateState& plates) {
  const double dt = params_.time_step_s;
  const double half_dt = 0.5 * dt;
  const double g = params_.gravity_m_s2;
  const int n = p_.size();
  double* __restrict x = p_.x.data();
  double* __restrict y = p_.y.data();
  double* __restrict z = p_.z.data();
  double* __restrict vx = p_.vx.data();
  double* __restrict vy = p_.vy.data();
  double* __restrict vz = p_.vz.data();
  double* __restrict wx = p_.wx.data();
  double* __restrict wy = p_.wy.data();
  double* __restrict wz = p_.wz.data();
  double* __restrict fx = p_.fx.data();
  double* __restrict fy = p_.fy.data();
  double* __restrict fz = p_.fz.data();
  double* __restrict tx = p_.tx.data();
  double* __restrict ty = p_.ty.data();
  double* __restrict tz = p_.tz.data();
  const double* __restrict mass = p_.mass.data();
  const double* __restrict inv_mass = p_.inv_mass.data();
  const double* __restrict inv_inertia = p_.inv_inertia.data();
  const double* __restrict x_ref = neighbors_.x_ref().data();
  const double* __restrict y_ref = neighbors_.y_ref().data();
  const double* __restrict z_ref = neighbors_.z_ref().data();

  // First half kick, drift, skin test and force reset in one pass.
  double max_disp2 = 0.0;
  for (int k = 0; k < n; ++k) {
    const double a = half_dt * inv_mass[k];
    const double b = half_dt * inv_inertia[k];
    vx[k] += a * fx[k];
    vy[k] += a * fy[k];
    vz[k] += a * fz[k];
    wx[k] += b * tx[k];
    wy[k] += b * ty[k];
    wz[k] += b * tz[k];
    x[k] += dt * vx[k];
    y[k] += dt * vy[k];
    z[k] += dt * vz[k];
    const double dx = x[k] - x_ref[k], dy = y[k] - y_ref[k], dz = z[k] - z_ref[k];
    max_disp2 = std::max(max_disp2, dx * dx + dy * dy + dz * dz);
    fx[k] = 0.0;
    fy[k] = 0.0;
    fz[k] = -mass[k] * g;
    tx[k] = 0.0;
    ty[k] = 0.0;
    tz[k] = 0.0;
  }
  plates_ = plates;
  time_s_ += dt;
  ++steps_;

  if (!ext_fx_.empty()) {
    for (int k = 0; k < n; ++k) {
      fx[k] += ext_fx_[static_cast<std::size_t>(k)];
      fy[k] += ext_fy_[static_cast<std::size_t>(k)];
      fz[k] += ext_fz_[static_cast<std::size_t>(k)];
    }
  }

  const double half_skin = 0.5 * params_.skin_m;
  if (max_disp2 > half_skin * half_skin) neighbors_.Rebuild(p_, &contacts_);

  ComputeForces(dt);

  const double alpha = params_.local_damping;
  if (alpha > 0.0) {
    // sign(v) is taken from the half-step velocity, the one the forces were evaluated with.
    auto damp = [alpha](double f, double v) {
      return v > 0.0 ? f - alpha * std::abs(f) : (v < 0.0 ? f + alpha * std::abs(f) : f);
    };
    for (int k = 0; k < n; ++k) {
      fx[k] = damp(fx[k], vx[k]);
      fy[k] = damp(fy[k], vy[k]);
      fz[k] = damp(fz[k], vz[k]);
      tx[k] = damp(tx[k], wx[k]);
      ty[k] = damp(ty[k], wy[k]);
      tz[k] = damp(tz[k], wz[k]);
    }
  }
  for (int k = 0; k < n; ++k) {
    const double a = half_dt * inv_mass[k];
    const double b = half_dt * inv_inertia[k];
    vx[k] += a * fx[k];
    vy[k] += a * fy[k];
    vz[k] += a * fz[k];
    wx[k] += b * tx[k];
    wy[k] += b * ty[k];
    wz[k] += b * tz[k];
  }
}

void DemWorld::ComputeForces(double dt) {
  // Law variants chosen once per step (style guide 5.4), never per contact.
  if (params_.pair.rolling_friction > 0.0) {
    ApplyPairForces<true>(dt);
  } else {
    ApplyPairForces<false>(dt);
  }
  if (bonds_.size() > 0) {
    ApplyBondForces(p_, bonds_, params_.bond, dt, time_s_, &bond_scratch_,
                    &breaks_);
  }
  if (params_.plate.rolling_friction > 0.0) {
    ApplyPlateForces<true>(dt);
  } else {
    ApplyPlateForces<false>(dt);
  }
}

namespace {

struct PairLoop {
  ParticleArrays* p;
  ContactList* c;
  const HertzMindlinParams* law;
  const std::int32_t* touching;   // indices into the contact list
  const std::int32_t *ti, *tj;    // particle indices of the touching contacts
  const double *nx, *ny, *nz, *overlap, *root, *q;   // per touching contact
  double dt;
};

// Hertz-Mindlin for touching contacts t .. t + width - 1 (width 1 for T = double, kLanes
// for Pack), then the scatter of their forces and torques in contact order.
template <class T, bool kRolling>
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
  const T arm_i = IO::Gather(p.radius.data(), ii) - 0.5 * overlap;
  const T arm_j = IO::Gather(p.radius.data(), jj) - 0.5 * overlap;
  const Vec3T<T> vi{IO::Gather(p.vx.data(), ii), IO::Gather(p.vy.data(), ii), IO::Gather(p.vz.data(), ii)};
  const Vec3T<T> vj{IO::Gather(p.vx.data(), jj), IO::Gather(p.vy.data(), jj), IO::Gather(p.vz.data(), jj)};
  const Vec3T<T> wi{IO::Gather(p.wx.data(), ii), IO::Gather(p.wy.data(), ii), IO::Gather(p.wz.data(), ii)};
  const Vec3T<T> wj{IO::Gather(p.wx.data(), jj), IO::Gather(p.wy.data(), jj), IO::Gather(p.wz.data(), jj)};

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
  for (int l = 0; l < IO::kWidth; ++l) {
    const auto k = static_cast<std::size_t>(kk[l]);
    const auto i = static_cast<std::size_t>(ii[l]), j = static_cast<std::size_t>(jj[l]);
    c.hx[k] = IO::Lane(h.x, l);
    c.hy[k] = IO::Lane(h.y, l);
    c.hz[k] = IO::Lane(h.z, l);
    p.fx[j] += IO::Lane(cf.force.x, l);
    p.fy[j] += IO::Lane(cf.force.y, l);
    p.fz[j] += IO::Lane(cf.force.z, l);
    p.fx[i] -= IO::Lane(cf.force.x, l);
    p.fy[i] -= IO::Lane(cf.force.y, l);
    p.fz[i] -= IO::Lane(cf.force.z, l);
    p.tx[j] += IO::Lane(torque_j.x, l);
    p.ty[j] += IO::Lane(torque_j.y, l);
    p.tz[j] += IO::Lane(torque_j.z, l);
    p.tx[i] += IO::Lane(torque_i.x, l);
    p.ty[i] += IO::Lane(torque_i.y, l);
    p.tz[i] += IO::Lane(torque_i.z, l);
  }
}

struct PairGeometry {
  const double *x, *y, *z, *radius, *r_eff, *m_eff;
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
  const T dx = IO::Gather(G.x, jj) - IO::Gather(G.x, ii);
  const T dy = IO::Gather(G.y, jj) - IO::Gather(G.y, ii);
  const T dz = IO::Gather(G.z, jj) - IO::Gather(G.z, ii);
  const T distance = Sqrt(dx * dx + dy * dy + dz * dz);
  const T inv = 1.0 / distance;
  const T overlap = IO::Gather(G.radius, ii) + IO::Gather(G.radius, jj) - distance;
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

__attribute__((target_clones("avx2", "default"))) double TouchingGeometry(const PairGeometry& G, int m) {
  double max_overlap = 0.0;
  int t = 0;
  for (; t + kLanes <= m; t += kLanes) max_overlap = std::max(max_overlap, TouchingGeometryBlock<Pack>(G, t));
  for (; t < m; ++t) max_overlap = std::max(max_overlap, TouchingGeometryBlock<double>(G, t));
  return max_overlap;
}

// kLanes contacts at a time, the remainder one by one; compiled for AVX2 and the baseline
// ISA (identical results, see simd.h).
__attribute__((target_clones("avx2", "default"))) void UnrolledPairLaw(PairLoop& L, int m) {
  int t = 0;
  for (; t + kLanes <= m; t += kLanes) PairBlock<Pack, false>(L, t);
  for (; t < m; ++t) PairBlock<double, false>(L, t);
}

}  // namespace

template <bool kRolling>
void DemWorld::ApplyPairForces(double dt) {
  const double* __restrict x = p_.x.data();
  const double* __restrict y = p_.y.data();
  const double* __restrict z = p_.z.data();
  const double* __restrict radius = p_.radius.data();
  const std::int32_t* __restrict ci = contacts_.i.data();
  const std::int32_t* __restrict cj = contacts_.j.data();
  const double* __restrict c_reff = contacts_.r_eff.data();
  const double* __restrict c_meff = contacts_.m_eff.data();
  double* __restrict hx = contacts_.hx.data();
  double* __restrict hy = contacts_.hy.data();
  double* __restrict hz = contacts_.hz.data();

  // Pass 1: which listed pairs touch. Branch-free compaction into touching_; open
  // contacts lose their history (docs/model.md §1.3).
  const int count = contacts_.size();
  touching_.resize(static_cast<std::size_t>(count));
  touching_i_.resize(static_cast<std::size_t>(count));
  touching_j_.resize(static_cast<std::size_t>(count));
  std::int32_t* __restrict touching = touching_.data();
  std::int32_t* __restrict touching_i = touching_i_.data();
  std::int32_t* __restrict touching_j = touching_j_.data();
  int m = 0;
  for (int k = 0; k < count; ++k) {
    const auto i = static_cast<std::size_t>(ci[k]);
    const auto j = static_cast<std::size_t>(cj[k]);
    const double dx = x[j] - x[i], dy = y[j] - y[i], dz = z[j] - z[i];
    const double sum_r = radius[i] + radius[j];
    const bool in_contact = dx * dx + dy * dy + dz * dz < sum_r * sum_r;
    touching[m] = k;
    touching_i[m] = ci[k];
    touching_j[m] = cj[k];
    m += in_contact ? 1 : 0;
    const double keep = in_contact ? 1.0 : 0.0;
    hx[k] *= keep;
    hy[k] *= keep;
    hz[k] *= keep;
  }

  // Pass 2: geometry and the Hertz square roots of the touching pairs (short independent
  // iterations: the square roots and the division of successive contacts overlap).
  for (std::vector<double>* column : {&t_nx_, &t_ny_, &t_nz_, &t_overlap_, &t_root_, &t_q_}) {
    column->resize(static_cast<std::size_t>(m));
  }
  double* __restrict tnx = t_nx_.data();
  double* __restrict tny = t_ny_.data();
  double* __restrict tnz = t_nz_.data();
  double* __restrict toverlap = t_overlap_.data();
  double* __restrict troot = t_root_.data();
  double* __restrict tq = t_q_.data();
  PairGeometry geometry{x, y, z, radius, c_reff, c_meff, touching, touching_i, touching_j,
                        tnx, tny, tnz, toverlap, troot, tq};
  max_overlap_m_ = std::max(max_overlap_m_, TouchingGeometry(geometry, m));

  // Pass 3: the contact law.
  PairLoop loop{&p_, &contacts_, &params_.pair, touching, touching_i, touching_j,
                tnx, tny, tnz, toverlap, troot, tq, dt};
  if constexpr (kRolling) {
    for (int t = 0; t < m; ++t) PairBlock<double, true>(loop, t);
  } else {
    UnrolledPairLaw(loop, m);
  }
}

template <bool kRolling>
void DemWorld::ApplyPlateForces(double dt) {
  bottom_force_z_ = 0.0;
  top_force_z_ = 0.0;
  if (!plates_.bottom_enabled && !plates_.top_enabled) return;

  const HertzMindlinParams law = params_.plate;
  const double half_dt = 0.5 * dt;
  const int n = p_.size();
  double max_overlap = max_overlap_m_;

  // One plate contact: the plate is body i (infinite radius and mass, R* = R_j, m* = m_j,
  // docs/model.md §1.7), n points from the plate into the particle. Returns the force on the
  // particle; the plate receives its negative.
  auto contact = [&](std::size_t j, double overlap, Vec3 normal, Vec3 plate_velocity, double* hx,
                     double* hy, double* hz) {
    const double rj = p_.radius[j];
    const double arm_j = rj - 0.5 * overlap;
    const Vec3 wj = p_.Spin(static_cast<int>(j));
    ContactGeometry g;
    g.overlap = overlap;
    g.n = normal;
    g.v_rel = RelativeContactVelocity(plate_velocity, p_.Velocity(static_cast<int>(j)), Vec3{},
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
    p_.fx[j] += cf.force.x;
    p_.fy[j] += cf.force.y;
    p_.fz[j] += cf.force.z;
    p_.tx[j] += torque.x;
    p_.ty[j] += torque.y;
    p_.tz[j] += torque.z;
    return cf.force;
  };

  double bottom_fz = 0.0, top_fz = 0.0;
  for (int k = 0; k < n; ++k) {
    const auto j = static_cast<std::size_t>(k);
    const double r = p_.radius[j];
    if (plates_.bottom_enabled) {
      const double overlap = r - (p_.z[j] - plates_.bottom_z_m);
      if (overlap > 0.0) {
        max_overlap = std::max(max_overlap, overlap);
        bottom_fz -= contact(j, overlap, {0.0, 0.0, 1.0}, Vec3{}, bottom_hx_.data(),
                             bottom_hy_.data(), bottom_hz_.data())
                         .z;
      } else {
        bottom_hx_[j] = 0.0;
        bottom_hy_[j] = 0.0;
        bottom_hz_[j] = 0.0;
      }
    }
    if (plates_.top_enabled) {
      const double overlap = r - (plates_.top_z_m - p_.z[j]);
      if (overlap > 0.0) {
        max_overlap = std::max(max_overlap, overlap);
        top_fz -= contact(j, overlap, {0.0, 0.0, -1.0}, {0.0, 0.0, plates_.top_vz_m_s},
                          top_hx_.data(), top_hy_.data(), top_hz_.data())
                      .z;
      } else {
        top_hx_[j] = 0.0;
        top_hy_[j] = 0.0;
        top_hz_[j] = 0.0;
      }
    }
  }
  bottom_force_z_ = bottom_fz;
  top_force_z_ = top_fz;
  max_overlap_m_ = max_overlap;
}

double DemWorld::KineticEnergy() const {
  double e = 0.0;
  for (int k = 0; k < p_.size(); ++k) {
    const auto u = static_cast<std::size_t>(k);
    e += 0.5 * p_.mass[u] * Norm2(p_.Velocity(k)) + 0.5 * p_.inertia[u] * Norm2(p_.Spin(k));
  }
  return e;
}

double DemWorld::HertzElasticEnergy() const {
  // U = integral of (4/3) E* sqrt(R*) d^1.5 dd = (8/15) E* sqrt(R*) d^2.5.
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
