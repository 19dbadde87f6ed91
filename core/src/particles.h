// Particle state as flat structure-of-arrays. Hot loops take raw pointers to the columns
// they need; the arrays are sized once and never reallocated during a run.
#pragma once

#include <cstddef>
#include <initializer_list>
#include <numbers>
#include <vector>

#include "vec3.h"

namespace pelletcal::core::dem {

struct ParticleArrays {
  std::vector<double> x, y, z;        // position, m
  std::vector<double> vx, vy, vz;     // velocity, m/s
  std::vector<double> wx, wy, wz;     // angular velocity, rad/s
  std::vector<double> fx, fy, fz;     // force, N
  std::vector<double> tx, ty, tz;     // torque, N m
  std::vector<double> radius;         // m
  std::vector<double> mass;           // kg (kept for kinetic energy and gravity)
  std::vector<double> inv_mass;       // 1/kg (0: kinematic, velocity prescribed)
  std::vector<double> inertia;        // kg m^2, 2/5 m R^2
  std::vector<double> inv_inertia;    // 0: kinematic rotation

  int size() const { return static_cast<int>(x.size()); }

  void Resize(int n) {
    const auto count = static_cast<std::size_t>(n);
    for (std::vector<double>* column : {&x, &y, &z, &vx, &vy, &vz, &wx, &wy, &wz, &fx, &fy, &fz,
                                        &tx, &ty, &tz, &radius, &mass, &inv_mass, &inertia,
                                        &inv_inertia}) {
      column->assign(count, 0.0);
    }
  }

  // Solid sphere of the given density; mass_scale multiplies mass and inertia (s^2).
  // mass_scale multiplies the mass (and so the moment of inertia); inertia_scale multiplies the
  // moment of inertia alone (numerics.rotational_inertia_scaling, docs/dem.md).
  void SetSphere(int k, Vec3 position, double r, double density_kg_m3, double mass_scale = 1.0,
                 double inertia_scale = 1.0) {
    const auto u = static_cast<std::size_t>(k);
    x[u] = position.x;
    y[u] = position.y;
    z[u] = position.z;
    radius[u] = r;
    mass[u] = mass_scale * density_kg_m3 * (4.0 / 3.0) * std::numbers::pi * r * r * r;
    inv_mass[u] = 1.0 / mass[u];
    inertia[u] = 0.4 * mass[u] * r * r * inertia_scale;  // x 1 is exact: the unscaled sphere's bits
    inv_inertia[u] = 1.0 / inertia[u];
  }

  // Velocity and spin are prescribed by the caller and not changed by forces.
  void MakeKinematic(int k) {
    const auto u = static_cast<std::size_t>(k);
    inv_mass[u] = 0.0;
    inv_inertia[u] = 0.0;
  }

  Vec3 Position(int k) const {
    const auto u = static_cast<std::size_t>(k);
    return {x[u], y[u], z[u]};
  }
  Vec3 Velocity(int k) const {
    const auto u = static_cast<std::size_t>(k);
    return {vx[u], vy[u], vz[u]};
  }
  Vec3 Spin(int k) const {
    const auto u = static_cast<std::size_t>(k);
    return {wx[u], wy[u], wz[u]};
  }
  Vec3 Force(int k) const {
    const auto u = static_cast<std::size_t>(k);
    return {fx[u], fy[u], fz[u]};
  }
  Vec3 Torque(int k) const {
    const auto u = static_cast<std::size_t>(k);
    return {tx[u], ty[u], tz[u]};
  }
  void SetVelocity(int k, Vec3 v) {
    const auto u = static_cast<std::size_t>(k);
    vx[u] = v.x;
    vy[u] = v.y;
    vz[u] = v.z;
  }
  void SetSpin(int k, Vec3 w) {
    const auto u = static_cast<std::size_t>(k);
    wx[u] = w.x;
    wy[u] = w.y;
    wz[u] = w.z;
  }
};

// The moving state row by row: a pair or bond gathers each of its particles' positions in one
// half cache line and its velocities in one line instead of one line per column, so the hardware
// prefetchers follow 2 streams per neighbour offset instead of 10 (the cost per particle-step
// grew 2x from 10^3 to 10^6 particles with the columns). DemWorld integrates on these rows and
// copies them to the ParticleArrays columns only when those are read; copies of the same
// values, so results do not depend on which is read.
struct alignas(32) PositionRow {
  double x, y, z, radius;
};
struct alignas(64) MotionRow {
  double vx, vy, vz, wx, wy, wz, unused0, unused1;
};
// Force and torque accumulated row-wise during the force evaluation (every pair adds to
// two rows instead of twelve columns); after the step they are the (damped) forces the next
// half kick uses.
struct alignas(64) ForceRow {
  double fx, fy, fz, tx, ty, tz, unused0, unused1;
};
inline constexpr int kPositionStride = sizeof(PositionRow) / sizeof(double);
inline constexpr int kForceStride = sizeof(ForceRow) / sizeof(double);
inline constexpr int kMotionStride = sizeof(MotionRow) / sizeof(double);

struct PackedState {
  std::vector<PositionRow> position;
  std::vector<MotionRow> motion;
  std::vector<ForceRow> force;

  // Copies the positions, velocities, forces and torques of p (the arrays are sized to p first).
  void Update(const ParticleArrays& p) {
    const auto n = static_cast<std::size_t>(p.size());
    if (position.size() != n) {
      position.assign(n, PositionRow{});
      motion.assign(n, MotionRow{});
      force.assign(n, ForceRow{});
    }
    for (std::size_t u = 0; u < n; ++u) {
      position[u] = {p.x[u], p.y[u], p.z[u], p.radius[u]};
      motion[u] = {p.vx[u], p.vy[u], p.vz[u], p.wx[u], p.wy[u], p.wz[u], 0.0, 0.0};
      force[u] = {p.fx[u], p.fy[u], p.fz[u], p.tx[u], p.ty[u], p.tz[u], 0.0, 0.0};
    }
  }
  const double* x() const { return &position.data()->x; }
  const double* y() const { return &position.data()->y; }
  const double* z() const { return &position.data()->z; }
  const double* radius() const { return &position.data()->radius; }
  const double* vx() const { return &motion.data()->vx; }
  const double* vy() const { return &motion.data()->vy; }
  const double* vz() const { return &motion.data()->vz; }
  const double* wx() const { return &motion.data()->wx; }
  const double* wy() const { return &motion.data()->wy; }
  const double* wz() const { return &motion.data()->wz; }
  double* forces() { return &force.data()->fx; }
};

}  // namespace pelletcal::core::dem
