// Presets, the calibration-factor mapping and configuration validation.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <string>

#include "bonds.h"
#include "contact_laws.h"
#include "particles.h"
#include "pellet_generator.h"
#include "pelletcal/core/simulate.h"
#include "time_step.h"

namespace pelletcal::core {

BondParameters ToBondParameters(const CalibrationFactors& factors, BondParameters base) {
  // The paper varies one "stiffness", one "critical stress" and one "bonding radius"
  // (docs/model.md §2.11-2.12): k_n = k_t (per unit area), sigma_c = tau_c, and lambda_B.
  base.normal_stiffness_n_m3 = factors.bond_stiffness_n_m3;
  base.shear_stiffness_n_m3 = factors.bond_stiffness_n_m3;
  base.critical_normal_stress_pa = factors.critical_stress_pa;
  base.critical_shear_stress_pa = factors.critical_stress_pa;
  base.disc_scale = factors.bond_radius_scale;
  return base;
}

PelletOptions SamplePelletPreset() {
  PelletOptions o;
  o.diameter_m = 3.5e-3;
  o.height_m = 6.8e-3;
  o.particle_radius_m = 0.4e-3;
  o.solid_fraction = 0.60;
  return o;
}

PelletOptions PaperPelletPreset() {
  PelletOptions o = SamplePelletPreset();
  o.diameter_m = 6.0e-3;
  o.height_m = 6.5e-3;
  return o;
}

std::string RunStatusName(RunStatus status) {
  switch (status) {
    case RunStatus::kNotRun:
      return "not_run";
    case RunStatus::kCompleted:
      return "completed";
    case RunStatus::kInvalidConfig:
      return "invalid_config";
    case RunStatus::kUnstable:
      return "unstable";
    case RunStatus::kCancelled:
      return "cancelled";
  }
  return "unknown";
}

namespace {

// Collects the first violated rule as "<field> = <value> <rule>". Every comparison is
// written so that NaN fails it.
class Rules {
 public:
  explicit Rules(std::string* error) : error_(error) {}
  bool ok() const { return ok_; }

  void Check(bool pass, const char* field, double value, const char* rule) {
    if (!ok_ || pass) return;
    ok_ = false;
    if (error_ != nullptr) {
      std::ostringstream msg;
      msg.precision(10);
      msg << field << " = " << value << " " << rule;
      *error_ = msg.str();
    }
  }
  void Positive(const char* field, double v) { Check(std::isfinite(v) && v > 0.0, field, v, "must be > 0"); }
  void NonNegative(const char* field, double v) { Check(std::isfinite(v) && v >= 0.0, field, v, "must be >= 0"); }
  void Open(const char* field, double v, double lo, double hi, const char* rule) {
    Check(v > lo && v < hi, field, v, rule);
  }
  // lo <= v <= hi: the physically meaningful range of a quantity (docs/simulate.md).
  void Range(const char* field, double v, double lo, double hi, const char* rule) {
    Check(v >= lo && v <= hi, field, v, rule);
  }

 private:
  std::string* error_;
  bool ok_ = true;
};

void CheckMaterial(Rules& r, const Material& m, bool plate) {
  r.Positive(plate ? "plate.density_kg_m3" : "particle.density_kg_m3", m.density_kg_m3);
  r.Range(plate ? "plate.density_kg_m3" : "particle.density_kg_m3", m.density_kg_m3, 1.0, 1e5,
          "is outside the physical range [1, 1e5] kg/m^3");
  r.Positive(plate ? "plate.youngs_modulus_pa" : "particle.youngs_modulus_pa", m.youngs_modulus_pa);
  r.Range(plate ? "plate.youngs_modulus_pa" : "particle.youngs_modulus_pa", m.youngs_modulus_pa, 1e3, 1e13,
          "is outside the physical range [1e3, 1e13] Pa");
  r.Open(plate ? "plate.poisson_ratio" : "particle.poisson_ratio", m.poisson_ratio, -1.0, 0.5,
         "must be in (-1, 0.5)");
  r.Check(m.restitution > 0.0 && m.restitution <= 1.0,
          plate ? "plate.restitution" : "particle.restitution", m.restitution, "must be in (0, 1]");
  r.NonNegative(plate ? "plate.friction_sliding" : "particle.friction_sliding", m.friction_sliding);
  r.NonNegative(plate ? "plate.friction_rolling" : "particle.friction_rolling", m.friction_rolling);
  r.Range(plate ? "plate.friction_sliding" : "particle.friction_sliding", m.friction_sliding, 0.0, 10.0,
          "is outside the range [0, 10]");
  r.Range(plate ? "plate.friction_rolling" : "particle.friction_rolling", m.friction_rolling, 0.0, 10.0,
          "is outside the range [0, 10]");
}

}  // namespace

// The sphere count PelletParticleCount gives, in double (no int overflow for any input).
static double PelletParticleEstimate(const PelletOptions& o) {
  if (o.particle_count > 0) return o.particle_count;
  const double cylinder = std::numbers::pi * 0.25 * o.diameter_m * o.diameter_m * o.height_m;
  const double sphere = (4.0 / 3.0) * std::numbers::pi * o.particle_radius_m * o.particle_radius_m *
                        o.particle_radius_m * (1.0 + o.radius_spread * o.radius_spread);
  return std::max(1.0, std::round(o.solid_fraction * cylinder / sphere));
}

bool SimulationConfig::IsValid(std::string* error) const {
  Rules r(error);
  CheckMaterial(r, particle, false);
  CheckMaterial(r, plate, true);
  r.NonNegative("plate.liquid_bridge_tension_n_m", plate_bridge.surface_tension_n_m);
  // An effective tack up to 100 N/m (water 0.072; the wet pellets need 3-10, docs/model.md
  // §1.8) and pendular bridges of at most a tenth of a grain, where Willett's form was fitted;
  // within these the bridge's stiffness stays below the plate contact's.
  r.Range("plate.liquid_bridge_tension_n_m", plate_bridge.surface_tension_n_m, 0.0, 100.0,
          "is outside the range [0, 100] N/m");
  r.Positive("plate.liquid_bridge_volume_fraction", plate_bridge.volume_fraction);
  r.Range("plate.liquid_bridge_volume_fraction", plate_bridge.volume_fraction, 0.0, 0.1, "is outside the range (0, 0.1]");

  r.Positive("bond.normal_stiffness_n_m3", bond.normal_stiffness_n_m3);
  r.Positive("bond.shear_stiffness_n_m3", bond.shear_stiffness_n_m3);
  r.Positive("bond.critical_normal_stress_pa", bond.critical_normal_stress_pa);
  r.Positive("bond.critical_shear_stress_pa", bond.critical_shear_stress_pa);
  r.Positive("bond.disc_scale", bond.disc_scale);
  r.Check(std::isfinite(bond.creation_scale) && bond.creation_scale >= 1.0, "bond.creation_scale",
          bond.creation_scale, "must be >= 1");
  r.NonNegative("bond.damping_ratio", bond.damping_ratio);
  r.Range("bond.normal_stiffness_n_m3", bond.normal_stiffness_n_m3, 0.0, 1e18, "is outside the range (0, 1e18] N/m^3");
  r.Range("bond.shear_stiffness_n_m3", bond.shear_stiffness_n_m3, 0.0, 1e18, "is outside the range (0, 1e18] N/m^3");
  r.Range("bond.critical_normal_stress_pa", bond.critical_normal_stress_pa, 0.0, 1e12,
          "is outside the range (0, 1e12] Pa");
  r.Range("bond.critical_shear_stress_pa", bond.critical_shear_stress_pa, 0.0, 1e12,
          "is outside the range (0, 1e12] Pa");
  r.Range("bond.disc_scale", bond.disc_scale, 0.0, 10.0, "is outside the range (0, 10]");
  r.Range("bond.creation_scale", bond.creation_scale, 1.0, 3.0, "is outside the range [1, 3]");
  r.Range("bond.coordination", bond.coordination, 0.0, 12.0, "is outside the range [0, 12] bonds per particle");
  r.Range("bond.damping_ratio", bond.damping_ratio, 0.0, 10.0, "is outside the range [0, 10]");
  r.Range("bond.yield_stress_pa", bond.yield_stress_pa, 0.0, 1e12,
          "is outside the range [0, 1e12] Pa (0: elastic bonds)");
  r.Range("bond.yield_ratio", bond.yield_ratio, 0.0, 10.0, "is outside the range [0, 10] (0: not used)");
  r.Check(!(bond.yield_stress_pa > 0.0 && bond.yield_ratio > 0.0), "bond.yield_ratio", bond.yield_ratio,
          "cannot be given with bond.yield_stress_pa (one yield stress)");
  r.Range("bond.hardening_ratio", bond.hardening_ratio, -1e3, 1e3,
          "is outside the range [-1000, 1000] (0: perfectly plastic, < 0: softening)");
  r.Check(!(bond.hardening_ratio != 0.0 && bond.YieldStress() <= 0.0), "bond.hardening_ratio", bond.hardening_ratio,
          "needs a yield stress (bond.yield_stress_pa or bond.yield_ratio): only a yielding bond hardens or softens");
  r.Range("bond.residual_ratio", bond.residual_ratio, 0.0, 1.0 - 1e-12, "is outside the range [0, 1)");
  r.Check(!(bond.residual_ratio > 0.0 && !(bond.hardening_ratio < 0.0)), "bond.residual_ratio", bond.residual_ratio,
          "needs bond.hardening_ratio < 0: only a softening bond has a residual strength");
  r.Range("bond.plateau_ratio", bond.plateau_ratio, 0.0, 1e3, "is outside the range [0, 1000]");
  r.Check(!(bond.plateau_ratio > 0.0 && bond.hardening_ratio == 0.0), "bond.plateau_ratio", bond.plateau_ratio,
          "needs bond.hardening_ratio != 0: a perfectly plastic bond has no plateau to end");
  r.Range("bond.damage_ratio", bond.damage_ratio, 0.0, 1.0, "is outside the range [0, 1] (0: no damage)");
  r.Check(!(bond.damage_ratio > 0.0 && !(bond.hardening_ratio < 0.0)), "bond.damage_ratio", bond.damage_ratio,
          "needs bond.hardening_ratio < 0: only a softening bond loses stiffness with its strength");
  r.Check(!(bond.damage_ratio > 0.0 && bond.creep_ratio > 0.0), "bond.damage_ratio", bond.damage_ratio,
          "cannot be combined with bond.creep_ratio > 0 (the Kelvin element assumes the intact stiffness)");
  r.Range("bond.creep_ratio", bond.creep_ratio, 0.0, 1e3, "is outside the range [0, 1000] (0: no creep)");
  r.Range("bond.creep_time_s", bond.creep_time_s, 0.0, 1e6, "is outside the range [0, 1e6] s");
  r.Check(!(bond.creep_ratio > 0.0 && !(bond.creep_time_s > 0.0)), "bond.creep_time_s", bond.creep_time_s,
          "must be > 0 with bond.creep_ratio > 0: the Kelvin element needs a retardation time");

  r.Positive("pellet.diameter_m", pellet.diameter_m);
  r.Positive("pellet.height_m", pellet.height_m);
  r.Positive("pellet.particle_radius_m", pellet.particle_radius_m);
  r.Range("pellet.diameter_m", pellet.diameter_m, 0.0, 1.0, "is outside the range (0, 1] m");
  r.Range("pellet.height_m", pellet.height_m, 0.0, 1.0, "is outside the range (0, 1] m");
  r.Range("pellet.particle_radius_m", pellet.particle_radius_m, 1e-6, 0.1, "is outside the range [1e-6, 0.1] m");
  r.Check(pellet.radius_spread >= 0.0 && pellet.radius_spread < 0.5, "pellet.radius_spread",
          pellet.radius_spread, "must be in [0, 0.5)");
  r.Check(pellet.particle_count >= 0, "pellet.particle_count", pellet.particle_count, "must be >= 0");
  r.Open("pellet.solid_fraction", pellet.solid_fraction, 0.0, 0.74, "must be in (0, 0.74)");
  r.Check(pellet.loading == Loading::kAxial || pellet.loading == Loading::kRadial, "pellet.loading",
          static_cast<double>(pellet.loading), "must be axial (0) or radial (1)");
  if (r.ok()) {
    const double r_max = pellet.particle_radius_m * (1.0 + pellet.radius_spread);
    r.Check(pellet.diameter_m >= 2.0 * r_max, "pellet.diameter_m", pellet.diameter_m,
            "must be >= the largest particle diameter 2 particle_radius_m (1 + radius_spread)");
    r.Check(pellet.height_m >= 2.0 * r_max, "pellet.height_m", pellet.height_m,
            "must be >= the largest particle diameter 2 particle_radius_m (1 + radius_spread)");
  }
  if (r.ok() && pellet.particle_count == 0) {
    // In double: the int count of PelletParticleCount would overflow first.
    const double n = PelletParticleEstimate(pellet);
    r.Check(n <= 20000000.0, "pellet.solid_fraction", pellet.solid_fraction,
            "gives more than 2e7 spheres for this geometry and particle_radius_m");
  }
  r.Check(pellet.particle_count <= 20000000, "pellet.particle_count", pellet.particle_count,
          "must be <= 2e7");

  r.Open("tpa.strain", tpa.strain, 0.0, 1.0, "must be in (0, 1)");
  r.Positive("tpa.plate_speed_m_s", tpa.plate_speed_m_s);
  r.NonNegative("tpa.wait_s", tpa.wait_s);
  r.NonNegative("tpa.sampling_interval_s", tpa.sampling_interval_s);
  r.NonNegative("tpa.trigger_force_n", tpa.trigger_force_n);
  r.Range("tpa.plate_speed_m_s", tpa.plate_speed_m_s, 0.0, 10.0, "is outside the range (0, 10] m/s");
  r.Range("tpa.wait_s", tpa.wait_s, 0.0, 3600.0, "is outside the range [0, 3600] s");
  r.Range("tpa.sampling_interval_s", tpa.sampling_interval_s, 0.0, 10.0, "is outside the range [0, 10] s");
  r.Range("tpa.trigger_force_n", tpa.trigger_force_n, 0.0, 1e4, "is outside the range [0, 1e4] N");
  r.Range("tpa.clear_speed_factor", tpa.clear_speed_factor, 1.0, 100.0, "is outside the range [1, 100]");
  r.Positive("tpa.instrument_speed_m_s", tpa.instrument_speed_m_s);
  r.Range("tpa.instrument_speed_m_s", tpa.instrument_speed_m_s, 0.0, 10.0, "is outside the range (0, 10] m/s");

  r.NonNegative("numerics.time_step_s", numerics.time_step_s);
  r.Check(numerics.safety_factor > 0.0 && numerics.safety_factor <= 1.0, "numerics.safety_factor",
          numerics.safety_factor, "must be in (0, 1]");
  r.Check(std::isfinite(numerics.mass_scaling) && numerics.mass_scaling >= 1.0,
          "numerics.mass_scaling", numerics.mass_scaling, "must be >= 1");
  r.Range("numerics.rotational_inertia_scaling", numerics.rotational_inertia_scaling, 1.0, 1e6,
          "is outside the range [1, 1e6]");
  r.NonNegative("numerics.gravity_m_s2", numerics.gravity_m_s2);
  r.Positive("numerics.skin_fraction", numerics.skin_fraction);
  r.Check(numerics.local_damping >= 0.0 && numerics.local_damping < 1.0, "numerics.local_damping",
          numerics.local_damping, "must be in [0, 1)");
  r.Check(numerics.threads >= 1, "numerics.threads", numerics.threads, "must be >= 1");
  r.Check(numerics.snapshot_every_steps >= 0, "numerics.snapshot_every_steps",
          numerics.snapshot_every_steps, "must be >= 0");
  r.Range("numerics.time_step_s", numerics.time_step_s, 0.0, 1e-2, "is outside the range [0, 1e-2] s");
  r.Range("numerics.mass_scaling", numerics.mass_scaling, 1.0, 1e12, "is outside the range [1, 1e12]");
  r.Range("numerics.gravity_m_s2", numerics.gravity_m_s2, 0.0, 1e4, "is outside the range [0, 1e4] m/s^2");
  r.Range("numerics.skin_fraction", numerics.skin_fraction, 0.0, 10.0, "is outside the range (0, 10]");
  r.Check(numerics.max_steps >= 1, "numerics.max_steps", static_cast<double>(numerics.max_steps), "must be >= 1");
  r.Positive("numerics.max_particle_steps", numerics.max_particle_steps);
  if (r.ok()) {
    std::string analysis_error;
    if (!AnalysisOptionsOf(*this).IsValid(&analysis_error)) {
      if (error) *error = "analysis." + analysis_error;
      return false;
    }
    if (!quasi_static.IsValid(error)) return false;
  }
  return r.ok();
}

namespace {

// Bonds per sphere assumed by the estimate (the reference pellet has 5.6).
constexpr double kEstimateBondsPerParticle = 6.0;
// Peak bytes per sphere (particle arrays, contacts, bonds, neighbour lists, grid) and the fixed
// cost of the program, set high on purpose: a run of 2 000 spheres peaked at 15 MB resident.
constexpr double kBytesPerParticle = 4000.0;
constexpr double kFixedBytes = 64e6;
constexpr double kSecondsPerParticleStep = 1e-7;

// The automatic time step for two bonded spheres of the smallest nominal radius: the same
// limits as the run computes from its packing, with the bond limit scaled to six bonds.
double EstimatedAutomaticTimeStep(const SimulationConfig& config) {
  using namespace dem;
  const double r = config.pellet.particle_radius_m * (1.0 - config.pellet.radius_spread);
  ParticleArrays particles;
  particles.Resize(2);
  const double beta = config.numerics.rotational_inertia_scaling;
  particles.SetSphere(0, Vec3{0.0, 0.0, 0.0}, r, config.particle.density_kg_m3, config.numerics.mass_scaling, beta);
  particles.SetSphere(1, Vec3{2.0 * r, 0.0, 0.0}, r, config.particle.density_kg_m3, config.numerics.mass_scaling, beta);
  const Material& mp = config.particle;
  const Material& mw = config.plate;
  const HertzMindlinParams pair = MakeHertzMindlinParams(mp, mp, mp.restitution, mp.friction_sliding, mp.friction_rolling);
  const HertzMindlinParams plate = MakeHertzMindlinParams(mp, mw, mw.restitution, mw.friction_sliding, mw.friction_rolling);
  BondLaw law;
  law.kn = config.bond.normal_stiffness_n_m3;
  law.kt = config.bond.shear_stiffness_n_m3;
  law.sigma_c = config.bond.critical_normal_stress_pa;
  law.tau_c = config.bond.critical_shear_stress_pa;
  law.disc_scale = config.bond.disc_scale;
  BondArrays bonds;
  bonds.Add(0, 1, 2.0 * r);
  TimeStepLimits limits = EstimateTimeStepLimits(particles, config.particle, pair, plate, bonds, law, beta);
  limits.bond_s /= std::sqrt(kEstimateBondsPerParticle);
  limits.bond_rotation_s /= std::sqrt(kEstimateBondsPerParticle);
  return config.numerics.safety_factor * limits.Smallest();
}

}  // namespace

RunCostEstimate EstimateRunCost(const SimulationConfig& config) {
  RunCostEstimate e;
  e.particles = PelletParticleEstimate(config.pellet);
  e.time_step_s = config.numerics.time_step_s > 0.0 ? config.numerics.time_step_s : EstimatedAutomaticTimeStep(config);
  const double h0 = config.pellet.loading == Loading::kAxial ? config.pellet.height_m : config.pellet.diameter_m;
  const double stroke_time = config.tpa.strain * h0 / config.tpa.plate_speed_m_s;
  const double total_time = 4.0 * stroke_time + config.tpa.wait_s;
  e.steps = std::ceil(total_time / e.time_step_s);
  e.particle_steps = e.particles * e.steps;
  const double sample = config.tpa.sampling_interval_s > 0.0 ? config.tpa.sampling_interval_s : stroke_time / 200.0;
  e.curve_samples = std::ceil(total_time / sample) + 1.0;
  e.snapshots = config.numerics.snapshot_every_steps > 0 ? std::floor(e.steps / config.numerics.snapshot_every_steps) : 0.0;
  // A curve sample holds 7 doubles and an int; a snapshot 10 floats (position, velocity, force,
  // radius) and ~6 bond ints per sphere.
  e.memory_bytes = kFixedBytes + kBytesPerParticle * e.particles + 64.0 * e.curve_samples +
                   e.snapshots * e.particles * (40.0 + 4.0 * kEstimateBondsPerParticle);
  e.wall_s = e.particle_steps * kSecondsPerParticleStep;
  return e;
}

std::string CheckRunCost(const SimulationConfig& config, const RunCostEstimate& e) {
  std::ostringstream msg;
  msg.precision(3);
  if (!(e.steps <= static_cast<double>(config.numerics.max_steps))) {
    msg << "numerics.max_steps = " << config.numerics.max_steps << " is exceeded: the run needs about " << e.steps
        << " steps (time step " << e.time_step_s << " s over the protocol); raise numerics.max_steps to run it";
    return msg.str();
  }
  if (!(e.particle_steps <= config.numerics.max_particle_steps)) {
    msg << "numerics.max_particle_steps = " << config.numerics.max_particle_steps << " is exceeded: the run needs about "
        << e.particle_steps << " particle-steps (" << e.particles << " spheres x " << e.steps << " steps, about "
        << e.wall_s / 3600.0 << " h on one core); raise numerics.max_particle_steps to run it";
    return msg.str();
  }
  return "";
}

TpaAnalysisOptions AnalysisOptionsOf(const SimulationConfig& config) {
  TpaAnalysisOptions options = config.analysis;
  options.trigger_force_n = config.tpa.trigger_force_n;
  return options;
}

}  // namespace pelletcal::core
