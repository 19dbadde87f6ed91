// Small scenes for the DEM tests: spheres of the pellet material, a steel plate, and the
// engine parameters built from them through the same functions the run driver uses.
#pragma once

#include <cmath>
#include <numbers>
#include <vector>

#include "contact_laws.h"
#include "dem_world.h"
#include "particles.h"
#include "pelletcal/core/simulate.h"

namespace pelletcal::core::testing {

using dem::Vec3;

// The paper's feed material (docs/model.md §0.2) with the given restitution and friction.
inline Material Feed(double restitution = 1.0, double friction = 0.0) {
  Material m;
  m.density_kg_m3 = 860.0;
  m.youngs_modulus_pa = 3e9;
  m.poisson_ratio = 0.3;
  m.restitution = restitution;
  m.friction_sliding = friction;
  m.friction_rolling = 0.0;
  return m;
}

inline Material Steel(double restitution = 1.0, double friction = 0.0) {
  Material m;
  m.density_kg_m3 = 7800.0;
  m.youngs_modulus_pa = 210e9;
  m.poisson_ratio = 0.3;
  m.restitution = restitution;
  m.friction_sliding = friction;
  return m;
}

inline double SphereMass(double radius, double density) {
  return density * (4.0 / 3.0) * std::numbers::pi * radius * radius * radius;
}

inline dem::ParticleArrays Spheres(const std::vector<Vec3>& centres, double radius,
                                   double density = 860.0) {
  dem::ParticleArrays p;
  p.Resize(static_cast<int>(centres.size()));
  for (std::size_t k = 0; k < centres.size(); ++k) {
    p.SetSphere(static_cast<int>(k), centres[k], radius, density);
  }
  return p;
}

// Engine parameters: particle-particle from `particle`, particle-plate from `particle`
// against `plate` (restitution and friction of the plate material, as in the run driver).
inline dem::WorldParams Params(const Material& particle, const Material& plate, double dt,
                               double skin_m = 4e-5) {
  dem::WorldParams w;
  w.pair = dem::MakeHertzMindlinParams(particle, particle, particle.restitution,
                                       particle.friction_sliding, particle.friction_rolling);
  w.plate = dem::MakeHertzMindlinParams(particle, plate, plate.restitution,
                                        plate.friction_sliding, plate.friction_rolling);
  w.time_step_s = dt;
  w.skin_m = skin_m;
  return w;
}

inline dem::BondLaw Bond(double kn = 1e9, double kt = 1e9, double sigma_c = 40e3,
                         double tau_c = 40e3, double disc_scale = 1.1, double damping = 0.0) {
  dem::BondLaw b;
  b.kn = kn;
  b.kt = kt;
  b.sigma_c = sigma_c;
  b.tau_c = tau_c;
  b.disc_scale = disc_scale;
  b.damping_ratio = damping;
  return b;
}

inline dem::PlateState NoPlates() { return {}; }

inline dem::PlateState BottomPlate(double z = 0.0) {
  dem::PlateState s;
  s.bottom_enabled = true;
  s.bottom_z_m = z;
  return s;
}

}  // namespace pelletcal::core::testing
