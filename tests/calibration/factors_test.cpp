// The factor table is the one description of the calibration factors: these tests pin what
// the loader, the designs and the reports rely on.
#include "pelletcal/calibration/factors.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <string>

namespace pelletcal::calibration {
namespace {

TEST(FactorTable, NamesAreUniqueAndCarryTheirUnit) {
  std::set<std::string> keys, reports, simulation_keys;
  for (const auto& f : FactorCatalogue()) {
    keys.insert(std::string(f.key));
    reports.insert(std::string(f.report_name));
    // A factor sets either a bond parameter or one sub-model setting, never both.
    EXPECT_NE(f.bond_field == nullptr, f.setting == nullptr) << f.key;
    EXPECT_EQ(f.simulation_key.empty(), f.setting == nullptr) << f.key;
    if (!f.simulation_key.empty()) simulation_keys.insert(std::string(f.simulation_key));
    // The report name ends in the SI unit (JSON keys and columns name their unit).
    const std::string si(base::UnitsOf(f.dimension).front().display);
    if (f.dimension != base::Dimension::kNone) {
      std::string unit = si;
      for (char& c : unit)
        if (c == '/') c = '_';
      unit.erase(std::remove(unit.begin(), unit.end(), '^'), unit.end());
      EXPECT_NE(std::string(f.report_name).find(unit), std::string::npos) << f.report_name << " vs " << si;
    }
    EXPECT_EQ(base::UnitsOf(f.dimension).front().to_si, 1.0);
  }
  const std::size_t n = FactorCatalogue().size();
  EXPECT_EQ(keys.size(), n);
  EXPECT_EQ(reports.size(), n);
  EXPECT_EQ(simulation_keys.size(), n - 3);
  // The three bond factors come first: every campaign has them, as X1..X3.
  for (std::size_t f = 0; f < n; ++f) EXPECT_EQ(FactorCatalogue()[f].required(), f < 3) << FactorCatalogue()[f].key;
  EXPECT_EQ(CodedName(0), "X1");
  EXPECT_EQ(CodedName(4), "X5");
}

TEST(FactorTable, AFactorSetIsTheBondFactorsThenItsExtrasInCatalogueOrder) {
  const FactorSet bond = BondFactors();
  ASSERT_EQ(bond.size(), 3u);
  EXPECT_EQ(bond[0]->key, "bond_stiffness");
  EXPECT_EQ(bond[1]->key, "critical_stress");
  EXPECT_EQ(bond[2]->key, "bond_radius_scale");
  // Given in any order, the extras take the catalogue's order, so X4.. do not depend on the file.
  const FactorSet set = MakeFactorSet({"bond_yield_ratio", "grain_friction"});
  ASSERT_EQ(set.size(), 5u);
  EXPECT_EQ(set[3]->key, "grain_friction");
  EXPECT_EQ(set[4]->key, "bond_yield_ratio");
  EXPECT_EQ(MakeFactorSet({"grain_friction", "bond_yield_ratio"}), set);
  EXPECT_THROW(MakeFactorSet({"grain_friction", "friction"}), std::invalid_argument);
  EXPECT_EQ(FindFactor("friction"), nullptr);
}

TEST(FactorTable, EverySubModelFactorSetsItsOwnSettingAndNothingElse) {
  const core::SimulationConfig base;
  for (const CalibrationFactor& f : FactorCatalogue()) {
    if (f.required()) continue;
    const FactorSet set = MakeFactorSet({std::string(f.key)});
    const double value = 0.123456789;  // no default of any setting
    const core::SimulationConfig c = WithFactors(set, base, {2.5e9, 0.8e6, 1.15, value});
    core::SimulationConfig copy = c;
    EXPECT_EQ(f.setting(copy), value) << f.key;
    // Undo the factor's setting: every setting a factor can touch is then the base's again.
    core::SimulationConfig expected = base;
    f.setting(copy) = f.setting(expected);
    EXPECT_EQ(copy.particle.friction_sliding, expected.particle.friction_sliding) << f.key;
    EXPECT_EQ(copy.particle.friction_rolling, expected.particle.friction_rolling) << f.key;
    EXPECT_EQ(copy.particle.youngs_modulus_pa, expected.particle.youngs_modulus_pa) << f.key;
    EXPECT_EQ(copy.bond.yield_ratio, expected.bond.yield_ratio) << f.key;
    EXPECT_EQ(copy.bond.creation_scale, expected.bond.creation_scale) << f.key;
    EXPECT_EQ(copy.bond.hardening_ratio, expected.bond.hardening_ratio) << f.key;
    EXPECT_EQ(copy.bond.residual_ratio, expected.bond.residual_ratio) << f.key;
    EXPECT_EQ(copy.bond.plateau_ratio, expected.bond.plateau_ratio) << f.key;
    EXPECT_EQ(copy.plate_bridge.surface_tension_n_m, expected.plate_bridge.surface_tension_n_m) << f.key;
    EXPECT_EQ(copy.plate.friction_sliding, expected.plate.friction_sliding) << f.key;  // grains', not the plates'
  }
  // The named ones, by their configuration field.
  EXPECT_EQ(WithFactors(MakeFactorSet({"grain_friction"}), base, {1e9, 1e5, 1.0, 0.2}).particle.friction_sliding, 0.2);
  EXPECT_EQ(WithFactors(MakeFactorSet({"grain_youngs_modulus"}), base, {1e9, 1e5, 1.0, 15e9}).particle.youngs_modulus_pa,
            15e9);
  const core::SimulationConfig y = WithFactors(MakeFactorSet({"bond_yield_ratio"}), base, {1e9, 0.5e6, 1.0, 0.2});
  EXPECT_DOUBLE_EQ(y.bond.YieldStress(), 0.1e6);  // sigma_y = ratio x sigma_c: the design varies both together
}

TEST(FactorTable, RangesAreThePhysicalOnes) {
  // Friction and hardening may be 0; a modulus, a yield ratio and the bond factors may not.
  EXPECT_TRUE(FindFactor("grain_friction")->Physical(0.0));
  EXPECT_FALSE(FindFactor("grain_friction")->Physical(-1e-9));
  EXPECT_TRUE(FindFactor("bond_hardening_ratio")->Physical(0.0));
  EXPECT_TRUE(FindFactor("bond_hardening_ratio")->Physical(-3.0));  // softening (docs/model.md §2.15)
  EXPECT_FALSE(FindFactor("bond_hardening_ratio")->Physical(-1001.0));
  EXPECT_FALSE(FindFactor("grain_youngs_modulus")->Physical(0.0));
  EXPECT_FALSE(FindFactor("bond_yield_ratio")->Physical(0.0));
  EXPECT_FALSE(FindFactor("critical_stress")->Physical(0.0));
  EXPECT_TRUE(FindFactor("critical_stress")->Physical(1e-300));
}

TEST(FactorTable, CriticalStressAcceptsEveryStressUnit) {
  // The campaign's factor keys take the same units as the simulation's [bond] keys.
  const CalibrationFactor& stress = FactorCatalogue()[1];
  ASSERT_EQ(stress.key, "critical_stress");
  const base::Unit* kpa = base::FindUnit(stress.dimension, "kpa");
  const base::Unit* mpa = base::FindUnit(stress.dimension, "mpa");
  ASSERT_NE(kpa, nullptr);
  ASSERT_NE(mpa, nullptr);
  EXPECT_EQ(kpa->to_si, 1e3);
  EXPECT_EQ(mpa->to_si, 1e6);
}

TEST(FactorTable, ValuesReachTheBondParameters) {
  core::SimulationConfig base;
  base.bond.creation_scale = 1.07;
  base.bond.damping_ratio = 0.3;
  const core::SimulationConfig c = WithFactors(BondFactors(), base, {2.5e9, 0.8e6, 1.15});
  EXPECT_EQ(c.bond.normal_stiffness_n_m3, 2.5e9);
  EXPECT_EQ(c.bond.shear_stiffness_n_m3, 2.5e9);
  EXPECT_EQ(c.bond.critical_normal_stress_pa, 0.8e6);
  EXPECT_EQ(c.bond.critical_shear_stress_pa, 0.8e6);
  EXPECT_EQ(c.bond.disc_scale, 1.15);
  EXPECT_EQ(c.bond.creation_scale, 1.07);  // not a factor: kept
  EXPECT_EQ(c.bond.damping_ratio, 0.3);
}

TEST(FactorTable, CodedAndActualRoundTripThroughTheDesignFactors) {
  const DesignLevels levels{{2e9, 0.5e9}, {0.75e6, 0.15e6}, {1.1, 0.05}};
  const std::vector<doe::Factor> factors = DesignFactors(levels);
  ASSERT_EQ(factors.size(), 3u);
  Eigen::VectorXd x(3);
  x << 1.682, -0.5, 0.25;
  const FactorValues actual = ToActual(factors, x);
  EXPECT_DOUBLE_EQ(actual[0], 2e9 + 0.5e9 * 1.682);
  EXPECT_DOUBLE_EQ(actual[1], 0.75e6 - 0.5 * 0.15e6);
  EXPECT_DOUBLE_EQ(actual[2], 1.1 + 0.25 * 0.05);
  for (std::size_t f = 0; f < 3; ++f) EXPECT_NEAR(factors[f].ToCoded(actual[f]), x[static_cast<Eigen::Index>(f)], 1e-12);
}

}  // namespace
}  // namespace pelletcal::calibration
