// Configuration rules: the defaults are valid, every rule rejects what it should with a
// one-line message naming the field and the value, and the calibration-factor mapping.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>

#include "pelletcal/core/simulate.h"

namespace pelletcal::core::testing {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

TEST(SimulationConfig, DefaultsAndPresetsAreValid) {
  SimulationConfig config;
  std::string error = "untouched";
  EXPECT_TRUE(config.IsValid(&error)) << error;
  config.pellet = SamplePelletPreset();
  EXPECT_TRUE(config.IsValid(&error)) << error;
  config.pellet = PaperPelletPreset();
  EXPECT_TRUE(config.IsValid(&error)) << error;
  EXPECT_TRUE(config.IsValid(nullptr));
}

struct Rule {
  const char* field;
  std::function<void(SimulationConfig&)> breaks;
};

class InvalidConfig : public ::testing::TestWithParam<Rule> {};

TEST_P(InvalidConfig, IsRejectedWithTheFieldNamed) {
  SimulationConfig config;
  GetParam().breaks(config);
  std::string error;
  EXPECT_FALSE(config.IsValid(&error));
  EXPECT_NE(error.find(GetParam().field), std::string::npos) << error;
  EXPECT_EQ(error.find('\n'), std::string::npos) << error;
  // The driver reports the same message without running anything.
  const SimulationResult r = RunTpaSimulation(config);
  EXPECT_EQ(r.status, RunStatus::kInvalidConfig);
  EXPECT_EQ(r.message, error);
  EXPECT_TRUE(r.curve.empty());
}

INSTANTIATE_TEST_SUITE_P(
    SimulationConfig, InvalidConfig,
    ::testing::Values(
        Rule{"pellet.particle_radius_m = 0", [](SimulationConfig& c) { c.pellet.particle_radius_m = 0.0; }},
        Rule{"pellet.particle_radius_m = -0.0004", [](SimulationConfig& c) { c.pellet.particle_radius_m = -4e-4; }},
        Rule{"pellet.particle_radius_m = nan", [](SimulationConfig& c) { c.pellet.particle_radius_m = kNaN; }},
        Rule{"particle.density_kg_m3 = 0", [](SimulationConfig& c) { c.particle.density_kg_m3 = 0.0; }},
        Rule{"particle.density_kg_m3 = -860", [](SimulationConfig& c) { c.particle.density_kg_m3 = -860.0; }},
        Rule{"plate.density_kg_m3 = nan", [](SimulationConfig& c) { c.plate.density_kg_m3 = kNaN; }},
        Rule{"particle.youngs_modulus_pa = nan", [](SimulationConfig& c) { c.particle.youngs_modulus_pa = kNaN; }},
        Rule{"particle.poisson_ratio = 0.5", [](SimulationConfig& c) { c.particle.poisson_ratio = 0.5; }},
        Rule{"particle.restitution = 0", [](SimulationConfig& c) { c.particle.restitution = 0.0; }},
        Rule{"plate.restitution = 1.2", [](SimulationConfig& c) { c.plate.restitution = 1.2; }},
        Rule{"particle.friction_sliding = -0.1", [](SimulationConfig& c) { c.particle.friction_sliding = -0.1; }},
        Rule{"tpa.strain = 0", [](SimulationConfig& c) { c.tpa.strain = 0.0; }},
        Rule{"tpa.strain = 1", [](SimulationConfig& c) { c.tpa.strain = 1.0; }},
        Rule{"tpa.strain = 1.5", [](SimulationConfig& c) { c.tpa.strain = 1.5; }},
        Rule{"tpa.strain = nan", [](SimulationConfig& c) { c.tpa.strain = kNaN; }},
        Rule{"tpa.plate_speed_m_s = 0", [](SimulationConfig& c) { c.tpa.plate_speed_m_s = 0.0; }},
        Rule{"tpa.wait_s = -1", [](SimulationConfig& c) { c.tpa.wait_s = -1.0; }},
        Rule{"bond.disc_scale = 0", [](SimulationConfig& c) { c.bond.disc_scale = 0.0; }},
        Rule{"bond.disc_scale = -1.1", [](SimulationConfig& c) { c.bond.disc_scale = -1.1; }},
        Rule{"bond.disc_scale = nan", [](SimulationConfig& c) { c.bond.disc_scale = kNaN; }},
        Rule{"bond.creation_scale = 0.9", [](SimulationConfig& c) { c.bond.creation_scale = 0.9; }},
        Rule{"bond.normal_stiffness_n_m3 = 0", [](SimulationConfig& c) { c.bond.normal_stiffness_n_m3 = 0.0; }},
        Rule{"bond.critical_shear_stress_pa = nan", [](SimulationConfig& c) { c.bond.critical_shear_stress_pa = kNaN; }},
        Rule{"bond.damping_ratio = -0.5", [](SimulationConfig& c) { c.bond.damping_ratio = -0.5; }},
        Rule{"bond.yield_stress_pa = -1", [](SimulationConfig& c) { c.bond.yield_stress_pa = -1.0; }},
        Rule{"bond.yield_ratio = nan", [](SimulationConfig& c) { c.bond.yield_ratio = kNaN; }},
        Rule{"bond.yield_ratio = 0.2", [](SimulationConfig& c) {
          c.bond.yield_ratio = 0.2;  // together with a yield stress: ambiguous
          c.bond.yield_stress_pa = 1e5;
        }},
        Rule{"bond.hardening_ratio = 0.1", [](SimulationConfig& c) { c.bond.hardening_ratio = 0.1; }},  // no yield stress
        Rule{"bond.hardening_ratio = -1001", [](SimulationConfig& c) {
          c.bond.yield_ratio = 0.2;
          c.bond.hardening_ratio = -1001.0;
        }},
        Rule{"bond.hardening_ratio = -2", [](SimulationConfig& c) { c.bond.hardening_ratio = -2.0; }},  // no yield stress
        Rule{"bond.residual_ratio = 0.3", [](SimulationConfig& c) {  // a hardening bond has no residual
          c.bond.yield_ratio = 0.2;
          c.bond.hardening_ratio = 1.0;
          c.bond.residual_ratio = 0.3;
        }},
        Rule{"bond.residual_ratio = 1", [](SimulationConfig& c) {
          c.bond.yield_ratio = 0.2;
          c.bond.hardening_ratio = -1.0;
          c.bond.residual_ratio = 1.0;
        }},
        Rule{"bond.plateau_ratio = 0.5", [](SimulationConfig& c) {  // a perfectly plastic bond has no plateau
          c.bond.yield_ratio = 0.2;
          c.bond.plateau_ratio = 0.5;
        }},
        Rule{"bond.plateau_ratio = -0.5", [](SimulationConfig& c) {
          c.bond.yield_ratio = 0.2;
          c.bond.hardening_ratio = -1.0;
          c.bond.plateau_ratio = -0.5;
        }},
        Rule{"bond.damage_ratio = 0.5", [](SimulationConfig& c) {  // a hardening bond loses no stiffness
          c.bond.yield_ratio = 0.2;
          c.bond.hardening_ratio = 1.0;
          c.bond.damage_ratio = 0.5;
        }},
        Rule{"bond.damage_ratio = 1.5", [](SimulationConfig& c) {
          c.bond.yield_ratio = 0.2;
          c.bond.hardening_ratio = -1.0;
          c.bond.damage_ratio = 1.5;
        }},
        Rule{"bond.damage_ratio = 0.4", [](SimulationConfig& c) {  // not with a Kelvin element
          c.bond.yield_ratio = 0.2;
          c.bond.hardening_ratio = -1.0;
          c.bond.damage_ratio = 0.4;
          c.bond.creep_ratio = 2.0;
          c.bond.creep_time_s = 0.5;
        }},
        Rule{"bond.creep_time_s = 0", [](SimulationConfig& c) { c.bond.creep_ratio = 2.0; }},  // no retardation time
        Rule{"bond.creep_ratio = -1", [](SimulationConfig& c) {
          c.bond.creep_ratio = -1.0;
          c.bond.creep_time_s = 0.5;
        }},
        Rule{"bond.creep_time_s = -0.5", [](SimulationConfig& c) {
          c.bond.creep_ratio = 2.0;
          c.bond.creep_time_s = -0.5;
        }},
        Rule{"tpa.instrument_speed_m_s = 0", [](SimulationConfig& c) { c.tpa.instrument_speed_m_s = 0.0; }},
        Rule{"pellet.solid_fraction = 0.8", [](SimulationConfig& c) { c.pellet.solid_fraction = 0.8; }},
        Rule{"pellet.radius_spread = 0.5", [](SimulationConfig& c) { c.pellet.radius_spread = 0.5; }},
        Rule{"pellet.particle_count = -3", [](SimulationConfig& c) { c.pellet.particle_count = -3; }},
        Rule{"pellet.diameter_m = 0.0005", [](SimulationConfig& c) { c.pellet.diameter_m = 0.5e-3; }},
        Rule{"numerics.safety_factor = 0", [](SimulationConfig& c) { c.numerics.safety_factor = 0.0; }},
        Rule{"numerics.mass_scaling = 0.5", [](SimulationConfig& c) { c.numerics.mass_scaling = 0.5; }},
        Rule{"numerics.rotational_inertia_scaling = 0.5", [](SimulationConfig& c) { c.numerics.rotational_inertia_scaling = 0.5; }},
        Rule{"numerics.threads = 0", [](SimulationConfig& c) { c.numerics.threads = 0; }},
        Rule{"numerics.skin_fraction = 0", [](SimulationConfig& c) { c.numerics.skin_fraction = 0.0; }},
        Rule{"numerics.local_damping = 1", [](SimulationConfig& c) { c.numerics.local_damping = 1.0; }},
        Rule{"numerics.time_step_s = -1e-07", [](SimulationConfig& c) { c.numerics.time_step_s = -1e-7; }}));

TEST(BondParameters, APlateauIsAcceptedBeforeHardeningOrSoftening) {
  for (const double h : {-0.5, 0.5}) {
    SimulationConfig c;
    c.bond.yield_ratio = 0.3;
    c.bond.hardening_ratio = h;
    c.bond.plateau_ratio = 2.0;
    if (h < 0.0) c.bond.residual_ratio = 0.05;
    std::string error;
    EXPECT_TRUE(c.IsValid(&error)) << "h = " << h << ": " << error;
  }
}

// Creep (docs/model.md §2.17) is independent of yield: an elastic or a softening bond may creep,
// and a retardation time without a creep ratio is harmless (a design may reach q = 0).
TEST(BondParameters, CreepIsAcceptedWithOrWithoutYield) {
  for (const double yield_ratio : {0.0, 0.3}) {
    SimulationConfig c;
    c.bond.yield_ratio = yield_ratio;
    c.bond.creep_ratio = 3.0;
    c.bond.creep_time_s = 0.5;
    std::string error;
    EXPECT_TRUE(c.IsValid(&error)) << "yield ratio " << yield_ratio << ": " << error;
  }
  SimulationConfig c;
  c.bond.creep_time_s = 0.5;
  std::string error;
  EXPECT_TRUE(c.IsValid(&error)) << error;
}

TEST(BondParameters, YieldStressIsGivenDirectlyOrAsARatioToTheCriticalStress) {
  BondParameters b;
  EXPECT_EQ(b.YieldStress(), 0.0) << "elastic by default";
  b.critical_normal_stress_pa = 0.85e6;
  b.yield_ratio = 0.2;
  EXPECT_DOUBLE_EQ(b.YieldStress(), 0.17e6);
  // A calibration's critical-stress factor moves the yield stress with it.
  const BondParameters c = ToBondParameters({1.7e11, 1.0e6, 1.07}, b);
  EXPECT_DOUBLE_EQ(c.YieldStress(), 0.2e6);
  b.yield_ratio = 0.0;
  b.yield_stress_pa = 1.5e5;
  EXPECT_EQ(b.YieldStress(), 1.5e5);
}

TEST(CalibrationFactors, MapToOneStiffnessOneStressAndTheDiscScale) {
  BondParameters base;
  base.creation_scale = 1.07;
  base.damping_ratio = 0.3;
  const BondParameters b = ToBondParameters({1.66e9, 31.1e3, 1.0825}, base);
  EXPECT_EQ(b.normal_stiffness_n_m3, 1.66e9);
  EXPECT_EQ(b.shear_stiffness_n_m3, 1.66e9);
  EXPECT_EQ(b.critical_normal_stress_pa, 31.1e3);
  EXPECT_EQ(b.critical_shear_stress_pa, 31.1e3);
  EXPECT_EQ(b.disc_scale, 1.0825);
  EXPECT_EQ(b.creation_scale, 1.07);  // not a calibration factor: kept from the base
  EXPECT_EQ(b.damping_ratio, 0.3);
}

TEST(RunStatus, HasStableNames) {
  EXPECT_EQ(RunStatusName(RunStatus::kCompleted), "completed");
  EXPECT_EQ(RunStatusName(RunStatus::kInvalidConfig), "invalid_config");
  EXPECT_EQ(RunStatusName(RunStatus::kUnstable), "unstable");
  EXPECT_EQ(RunStatusName(RunStatus::kCancelled), "cancelled");
  EXPECT_EQ(RunStatusName(RunStatus::kNotRun), "not_run");
}

}  // namespace
}  // namespace pelletcal::core::testing
