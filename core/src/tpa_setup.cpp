#include "tpa_setup.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>
#include <sstream>
#include <utility>
#include <vector>

namespace pelletcal::core::dem {

void PlateProfile::At(double t, double* z, double* vz) const {
  const double ts = stroke_time_s();
  if (t < ts) {
    *z = start_z_m - speed_m_s * t;
    *vz = -speed_m_s;
  } else if (t < 2.0 * ts) {
    *z = start_z_m - stroke_m + speed_m_s * (t - ts);
    *vz = speed_m_s;
  } else if (t < 2.0 * ts + wait_s) {
    *z = start_z_m;
    *vz = 0.0;
  } else if (t < 3.0 * ts + wait_s) {
    *z = start_z_m - speed_m_s * (t - 2.0 * ts - wait_s);
    *vz = -speed_m_s;
  } else if (t < total_time_s()) {
    *z = start_z_m - stroke_m + speed_m_s * (t - 3.0 * ts - wait_s);
    *vz = speed_m_s;
  } else {
    *z = start_z_m;
    *vz = 0.0;
  }
}

PlateDriver::PlateDriver(const PlateProfile& profile, double time_step_s, double clear_speed_factor,
                         double clearance_m)
    : profile_(profile), dt_(time_step_s), factor_(clear_speed_factor), clearance_m_(clearance_m),
      end_steps_(profile.total_time_s() / time_step_s - 1e-9) {}

bool PlateDriver::finished() const { return profile_steps() >= end_steps_; }

void PlateDriver::Advance(double highest_particle_top_m, PlateState* plates) {
  double z = 0.0, vz = 0.0;
  if (factor_ > 1.0) {
    // A fast step must stay inside one moving segment (a wait or a turn is never skipped over:
    // neighbouring segments differ in the sign of the velocity or one of them waits) and keep
    // the plate clear both now and at its end.
    const double fast_end = Steps(nominal_steps_, fast_steps_ + 1) * dt_;
    double z_now = 0.0, v_now = 0.0, v_end = 0.0;
    profile_.At(profile_time_s(), &z_now, &v_now);
    profile_.At(fast_end, &z, &v_end);
    const bool clear = std::min(z_now, z) - highest_particle_top_m > clearance_m_;
    if (v_now != 0.0 && v_end == v_now && clear && fast_end < profile_.total_time_s()) {
      ++fast_steps_;
      plates->top_z_m = z;
      plates->top_vz_m_s = factor_ * v_end;
      plates->clock_step_s = factor_ * dt_;
      return;
    }
  }
  ++nominal_steps_;
  profile_.At(profile_time_s(), &z, &vz);
  plates->top_z_m = z;
  plates->top_vz_m_s = vz;
  plates->clock_step_s = dt_;
}

WorldParams MakeWorldParams(const SimulationConfig& config, double mean_radius_m) {
  WorldParams params;
  const Material& mp = config.particle;
  const Material& mw = config.plate;
  // Particle-particle coefficients come from the particle material; the particle-plate
  // restitution and friction are the plate material's (the interaction values of the pair).
  params.pair = MakeHertzMindlinParams(mp, mp, mp.restitution, mp.friction_sliding, mp.friction_rolling);
  params.plate = MakeHertzMindlinParams(mp, mw, mw.restitution, mw.friction_sliding, mw.friction_rolling);
  params.plate_bridge = config.plate_bridge;
  params.bond.kn = config.bond.normal_stiffness_n_m3;
  params.bond.kt = config.bond.shear_stiffness_n_m3;
  params.bond.sigma_c = config.bond.critical_normal_stress_pa;
  params.bond.tau_c = config.bond.critical_shear_stress_pa;
  params.bond.disc_scale = config.bond.disc_scale;
  params.bond.damping_ratio = config.bond.damping_ratio;
  if (config.bond.YieldStress() > 0.0) params.bond.sigma_y = config.bond.YieldStress();
  params.bond.hardening = config.bond.hardening_ratio;
  params.bond.residual = config.bond.residual_ratio;
  params.bond.plateau = config.bond.plateau_ratio;
  params.bond.damage = config.bond.damage_ratio;
  params.bond.creep_ratio = config.bond.creep_ratio;
  // The simulation replays the instrument's test faster by plate speed / instrument speed, so a
  // retardation time given on the instrument's clock is that much shorter on the simulation's:
  // the creep then sees the same fraction of a stroke at any simulated plate speed.
  params.bond.creep_time_s = config.bond.creep_time_s * config.tpa.instrument_speed_m_s / config.tpa.plate_speed_m_s;
  params.gravity_m_s2 = config.numerics.gravity_m_s2;
  params.skin_m = config.numerics.skin_fraction * mean_radius_m;
  params.local_damping = config.numerics.local_damping;
  params.threads = config.numerics.threads;
  return params;
}

bool BuildTpaSetup(const SimulationConfig& config, TpaSetup* setup, std::string* error) {
  setup->packing = GeneratePacking(config.pellet);
  const Packing& pk = setup->packing;
  if (!pk.ok) {
    *error = pk.message;
    return false;
  }

  // Orientation: axial keeps the cylinder axis along z (perpendicular to the plates);
  // radial turns it to x (rotation by 90 degrees about y). Then the pellet is lowered onto
  // the bottom plate at z = 0.
  const auto n = pk.x.size();
  const double half_height = 0.5 * config.pellet.height_m;
  std::vector<Vec3> position(n);
  double z_min = std::numeric_limits<double>::max();
  for (std::size_t k = 0; k < n; ++k) {
    position[k] = config.pellet.loading == Loading::kAxial
                      ? Vec3{pk.x[k], pk.y[k], pk.z[k]}
                      : Vec3{pk.z[k] - half_height, pk.y[k], -pk.x[k]};
    z_min = std::min(z_min, position[k].z - pk.r[k]);
  }
  ParticleArrays particles;
  particles.Resize(static_cast<int>(n));
  double mean_radius = 0.0, r_min = std::numeric_limits<double>::max(), h0 = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    Vec3 x = position[k];
    x.z -= z_min;
    particles.SetSphere(static_cast<int>(k), x, pk.r[k], config.particle.density_kg_m3,
                        config.numerics.mass_scaling, config.numerics.rotational_inertia_scaling);
    mean_radius += pk.r[k];
    r_min = std::min(r_min, pk.r[k]);
    h0 = std::max(h0, x.z + pk.r[k]);
  }
  mean_radius /= static_cast<double>(n);

  WorldParams params = MakeWorldParams(config, mean_radius);
  BondArrays bonds;
  {
    CellGrid grid;
    CreateBonds(particles, config.bond.creation_scale, &grid, &bonds, config.bond.coordination);
  }
  setup->limits = EstimateTimeStepLimits(particles, config.particle, params.pair, params.plate,
                                         bonds, params.bond, config.numerics.rotational_inertia_scaling);
  params.time_step_s = config.numerics.time_step_s > 0.0
                           ? config.numerics.time_step_s
                           : config.numerics.safety_factor * setup->limits.Smallest();
  if (params.bond.Creeping()) {
    // The Kelvin element is advanced once per step from the step's length: it must close only a
    // small part of its gap per step, or the lag couples with the integrator and narrows its
    // stable step (docs/model.md §2.17). A fast clear-travel step advances it by the factor.
    const double closing = (1.0 + params.bond.creep_ratio) * config.tpa.clear_speed_factor * params.time_step_s /
                           params.bond.creep_time_s;
    if (closing > 0.1) {
      std::ostringstream message;
      message << "bond.creep_time_s = " << config.bond.creep_time_s << " is too short for this run's time step: "
              << "(1 + creep_ratio) x clear_speed_factor x time step / creep time on the simulation's clock = "
              << closing << " > 0.1";
      *error = message.str();
      return false;
    }
  }

  setup->world = std::make_unique<DemWorld>(std::move(particles), params);
  setup->world->bonds() = std::move(bonds);

  setup->h0_m = h0;
  setup->mean_radius_m = mean_radius;
  setup->min_radius_m = r_min;
  setup->profile.start_z_m = h0;
  setup->profile.stroke_m = config.tpa.strain * h0;
  setup->profile.speed_m_s = config.tpa.plate_speed_m_s;
  setup->profile.wait_s = config.tpa.wait_s;
  // The plate may travel faster only where nothing can reach it: a grain radius of margin, plus
  // the reach of a liquid bridge to the plate (its rupture distance, for the largest grain).
  double r_max = 0.0;
  for (std::size_t k = 0; k < n; ++k) r_max = std::max(r_max, pk.r[k]);
  setup->clearance_m = mean_radius;
  if (config.plate_bridge.enabled()) {
    const double grain_volume = (4.0 / 3.0) * std::numbers::pi * r_max * r_max * r_max;
    setup->clearance_m += std::cbrt(config.plate_bridge.volume_fraction * grain_volume);
  }

  setup->plates.bottom_enabled = true;
  setup->plates.top_enabled = true;
  setup->plates.bottom_z_m = 0.0;
  setup->plates.top_z_m = h0;
  setup->plates.top_vz_m_s = -config.tpa.plate_speed_m_s;
  setup->world->Initialize(setup->plates);
  return true;
}

}  // namespace pelletcal::core::dem
