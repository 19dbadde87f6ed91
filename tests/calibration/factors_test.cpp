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
  std::set<std::string> keys, reports, coded;
  for (const auto& f : FactorTable()) {
    keys.insert(std::string(f.key));
    reports.insert(std::string(f.report_name));
    coded.insert(std::string(f.coded_name));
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
  EXPECT_EQ(keys.size(), static_cast<std::size_t>(kNumFactors));
  EXPECT_EQ(reports.size(), static_cast<std::size_t>(kNumFactors));
  EXPECT_EQ(coded, (std::set<std::string>{"X1", "X2", "X3"}));
}

TEST(FactorTable, CriticalStressAcceptsEveryStressUnit) {
  // The campaign's factor keys take the same units as the simulation's [bond] keys.
  const CalibrationFactor& stress = FactorTable()[1];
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
  const core::SimulationConfig c = WithFactors(base, {2.5e9, 0.8e6, 1.15});
  EXPECT_EQ(c.bond.normal_stiffness_n_m3, 2.5e9);
  EXPECT_EQ(c.bond.shear_stiffness_n_m3, 2.5e9);
  EXPECT_EQ(c.bond.critical_normal_stress_pa, 0.8e6);
  EXPECT_EQ(c.bond.critical_shear_stress_pa, 0.8e6);
  EXPECT_EQ(c.bond.disc_scale, 1.15);
  EXPECT_EQ(c.bond.creation_scale, 1.07);  // not a factor: kept
  EXPECT_EQ(c.bond.damping_ratio, 0.3);
}

TEST(FactorTable, CodedAndActualRoundTripThroughTheDesignFactors) {
  const DesignLevels levels{{{2e9, 0.5e9}, {0.75e6, 0.15e6}, {1.1, 0.05}}};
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
