// Presets, the calibration-factor mapping and configuration validation.
#include <cmath>
#include <numbers>
#include <sstream>
#include <string>

#include "pellet_generator.h"
#include "pelletcal/core/simulate.h"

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

 private:
  std::string* error_;
  bool ok_ = true;
};

void CheckMaterial(Rules& r, const Material& m, bool plate) {
  r.Positive(plate ? "plate.density_kg_m3" : "particle.density_kg_m3", m.density_kg_m3);
  r.Positive(plate ? "plate.youngs_modulus_pa" : "particle.youngs_modulus_pa", m.youngs_modulus_pa);
  r.Open(plate ? "plate.poisson_ratio" : "particle.poisson_ratio", m.poisson_ratio, -1.0, 0.5,
         "must be in (-1, 0.5)");
  r.Check(m.restitution > 0.0 && m.restitution <= 1.0,
          plate ? "plate.restitution" : "particle.restitution", m.restitution, "must be in (0, 1]");
  r.NonNegative(plate ? "plate.friction_sliding" : "particle.friction_sliding", m.friction_sliding);
  r.NonNegative(plate ? "plate.friction_rolling" : "particle.friction_rolling", m.friction_rolling);
}

}  // namespace

bool SimulationConfig::IsValid(std::string* error) const {
  Rules r(error);
  CheckMaterial(r, particle, false);
  CheckMaterial(r, plate, true);

  r.Positive("bond.normal_stiffness_n_m3", bond.normal_stiffness_n_m3);
  r.Positive("bond.shear_stiffness_n_m3", bond.shear_stiffness_n_m3);
  r.Positive("bond.critical_normal_stress_pa", bond.critical_normal_stress_pa);
  r.Positive("bond.critical_shear_stress_pa", bond.critical_shear_stress_pa);
  r.Positive("bond.disc_scale", bond.disc_scale);
  r.Check(std::isfinite(bond.creation_scale) && bond.creation_scale >= 1.0, "bond.creation_scale",
          bond.creation_scale, "must be >= 1");
  r.NonNegative("bond.damping_ratio", bond.damping_ratio);

  r.Positive("pellet.diameter_m", pellet.diameter_m);
  r.Positive("pellet.height_m", pellet.height_m);
  r.Positive("pellet.particle_radius_m", pellet.particle_radius_m);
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
    const int n = dem::PelletParticleCount(pellet);
    r.Check(n <= 20000000, "pellet.solid_fraction", pellet.solid_fraction,
            "gives more than 2e7 spheres for this geometry and particle_radius_m");
  }
  r.Check(pellet.particle_count <= 20000000, "pellet.particle_count", pellet.particle_count,
          "must be <= 2e7");

  r.Open("tpa.strain", tpa.strain, 0.0, 1.0, "must be in (0, 1)");
  r.Positive("tpa.plate_speed_m_s", tpa.plate_speed_m_s);
  r.NonNegative("tpa.wait_s", tpa.wait_s);
  r.NonNegative("tpa.sampling_interval_s", tpa.sampling_interval_s);
  r.NonNegative("tpa.trigger_force_n", tpa.trigger_force_n);

  r.NonNegative("numerics.time_step_s", numerics.time_step_s);
  r.Check(numerics.safety_factor > 0.0 && numerics.safety_factor <= 1.0, "numerics.safety_factor",
          numerics.safety_factor, "must be in (0, 1]");
  r.Check(std::isfinite(numerics.mass_scaling) && numerics.mass_scaling >= 1.0,
          "numerics.mass_scaling", numerics.mass_scaling, "must be >= 1");
  r.NonNegative("numerics.gravity_m_s2", numerics.gravity_m_s2);
  r.Positive("numerics.skin_fraction", numerics.skin_fraction);
  r.Check(numerics.local_damping >= 0.0 && numerics.local_damping < 1.0, "numerics.local_damping",
          numerics.local_damping, "must be in [0, 1)");
  r.Check(numerics.threads >= 1, "numerics.threads", numerics.threads, "must be >= 1");
  r.Check(numerics.snapshot_every_steps >= 0, "numerics.snapshot_every_steps",
          numerics.snapshot_every_steps, "must be >= 0");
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

TpaAnalysisOptions AnalysisOptionsOf(const SimulationConfig& config) {
  TpaAnalysisOptions options = config.analysis;
  options.trigger_force_n = config.tpa.trigger_force_n;
  return options;
}

}  // namespace pelletcal::core
