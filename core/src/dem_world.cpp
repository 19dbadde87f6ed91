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

void DemWorld::CreateBonds(double creation_scale) {
  dem::CreateBonds(p_, creation_scale, &bond_grid_, &bonds_);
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
  }
  ComputeForces();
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

  const double half_skin = 0.5 * params_.skin_m;
  if (max_disp2 > half_skin * half_skin) neighbors_.Rebuild(p_, &contacts_);

  ComputeForces();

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

void DemWorld::ComputeForces() {
  // Law variants chosen once per step (style guide 5.4), never per contact.
  if (params_.pair.rolling_friction > 0.0) {
    ApplyPairForces<true>();
  } else {
    ApplyPairForces<false>();
  }
  if (bonds_.size() > 0) {
    ApplyBondForces(p_, bonds_, params_.bond, params_.time_step_s, time_s_, &broken_scratch_,
                    &breaks_);
  }
  if (params_.plate.rolling_friction > 0.0) {
    ApplyPlateForces<true>();
  } else {
    ApplyPlateForces<false>();
  }
}

template <bool kRolling>
void DemWorld::ApplyPairForces() {
  const double* __restrict x = p_.x.data();
  const double* __restrict y = p_.y.data();
  const double* __restrict z = p_.z.data();
  const double* __restrict vx = p_.vx.data();
  const double* __restrict vy = p_.vy.data();
  const double* __restrict vz = p_.vz.data();
  const double* __restrict wx = p_.wx.data();
  const double* __restrict wy = p_.wy.data();
  const double* __restrict wz = p_.wz.data();
  const double* __restrict radius = p_.radius.data();
  const double* __restrict mass = p_.mass.data();
  const double* __restrict inv_inertia = p_.inv_inertia.data();
  double* __restrict fx = p_.fx.data();
  double* __restrict fy = p_.fy.data();
  double* __restrict fz = p_.fz.data();
  double* __restrict tx = p_.tx.data();
  double* __restrict ty = p_.ty.data();
  double* __restrict tz = p_.tz.data();
  const std::int32_t* __restrict ci = contacts_.i.data();
  const std::int32_t* __restrict cj = contacts_.j.data();
  double* __restrict hx = contacts_.hx.data();
  double* __restrict hy = contacts_.hy.data();
  double* __restrict hz = contacts_.hz.data();
  const HertzMindlinParams law = params_.pair;
  const double dt = params_.time_step_s;
  const double half_dt = 0.5 * dt;
  double max_overlap = max_overlap_m_;

  const int count = contacts_.size();
  for (int k = 0; k < count; ++k) {
    const auto i = static_cast<std::size_t>(ci[k]);
    const auto j = static_cast<std::size_t>(cj[k]);
    const double dx = x[j] - x[i], dy = y[j] - y[i], dz = z[j] - z[i];
    const double d2 = dx * dx + dy * dy + dz * dz;
    const double ri = radius[i], rj = radius[j];
    const double sum_r = ri + rj;
    if (d2 >= sum_r * sum_r) {
      hx[k] = 0.0;  // the contact is open: its history is deleted (reference 1.3)
      hy[k] = 0.0;
      hz[k] = 0.0;
      continue;
    }
    const double distance = std::sqrt(d2);
    const Vec3 n = (1.0 / distance) * Vec3{dx, dy, dz};
    const double overlap = sum_r - distance;
    max_overlap = std::max(max_overlap, overlap);
    const double arm_i = ri - 0.5 * overlap, arm_j = rj - 0.5 * overlap;
    const Vec3 wi{wx[i], wy[i], wz[i]}, wj{wx[j], wy[j], wz[j]};

    ContactGeometry g;
    g.overlap = overlap;
    g.n = n;
    g.v_rel = RelativeContactVelocity({vx[i], vy[i], vz[i]}, {vx[j], vy[j], vz[j]}, wi, wj,
                                      arm_i, arm_j, n);
    g.spin_angle = half_dt * Dot(wi + wj, n);
    g.r_eff = ri * rj / sum_r;
    g.m_eff = mass[i] * mass[j] / (mass[i] + mass[j]);
    Vec3 h{hx[k], hy[k], hz[k]};
    const ContactForce cf = HertzMindlin(g, law, dt, &h);
    hx[k] = h.x;
    hy[k] = h.y;
    hz[k] = h.z;

    // (c - x_i) = arm_i n, (c - x_j) = -arm_j n (reference 1.4).
    const Vec3 nxf = Cross(n, cf.force);
    Vec3 torque_j = -arm_j * nxf;
    Vec3 torque_i = -arm_i * nxf;
    if constexpr (kRolling) {
      const Vec3 roll = RollingTorque(wj - wi, n, cf.fn, g.r_eff, inv_inertia[i] + inv_inertia[j],
                                      dt, law.rolling_friction);
      torque_j += roll;
      torque_i -= roll;
    }
    fx[j] += cf.force.x;
    fy[j] += cf.force.y;
    fz[j] += cf.force.z;
    fx[i] -= cf.force.x;
    fy[i] -= cf.force.y;
    fz[i] -= cf.force.z;
    tx[j] += torque_j.x;
    ty[j] += torque_j.y;
    tz[j] += torque_j.z;
    tx[i] += torque_i.x;
    ty[i] += torque_i.y;
    tz[i] += torque_i.z;
  }
  max_overlap_m_ = max_overlap;
}

template <bool kRolling>
void DemWorld::ApplyPlateForces() {
  bottom_force_z_ = 0.0;
  top_force_z_ = 0.0;
  if (!plates_.bottom_enabled && !plates_.top_enabled) return;

  const HertzMindlinParams law = params_.plate;
  const double dt = params_.time_step_s;
  const double half_dt = 0.5 * dt;
  const int n = p_.size();
  double max_overlap = max_overlap_m_;

  // One plate contact: the plate is body i (infinite radius and mass, R* = R_j, m* = m_j,
  // reference 1.7), n points from the plate into the particle. Returns the force on the
  // particle; the plate receives its negative.
  auto contact = [&](std::size_t j, double overlap, Vec3 n, Vec3 plate_velocity, double* hx,
                     double* hy, double* hz) {
    const double rj = p_.radius[j];
    const double arm_j = rj - 0.5 * overlap;
    const Vec3 wj = p_.Spin(static_cast<int>(j));
    ContactGeometry g;
    g.overlap = overlap;
    g.n = n;
    g.v_rel = RelativeContactVelocity(plate_velocity, p_.Velocity(static_cast<int>(j)), Vec3{},
                                      wj, 0.0, arm_j, n);
    g.spin_angle = half_dt * Dot(wj, n);
    g.r_eff = rj;
    g.m_eff = p_.mass[j];
    Vec3 h{hx[j], hy[j], hz[j]};
    const ContactForce cf = HertzMindlin(g, law, dt, &h);
    hx[j] = h.x;
    hy[j] = h.y;
    hz[j] = h.z;
    Vec3 torque = -arm_j * Cross(n, cf.force);
    if constexpr (kRolling) {
      torque += RollingTorque(wj, n, cf.fn, g.r_eff, p_.inv_inertia[j], dt, law.rolling_friction);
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
