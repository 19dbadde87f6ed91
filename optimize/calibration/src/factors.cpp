#include "pelletcal/calibration/factors.h"

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace pelletcal::calibration {

const std::vector<CalibrationFactor>& FactorCatalogue() {
  using base::Dimension;
  using core::CalibrationFactors;
  using core::SimulationConfig;
  constexpr double kNoBound = std::numeric_limits<double>::infinity();
  static const std::vector<CalibrationFactor> catalogue{
      // The bond factors: positive, no upper bound.
      {"bond_stiffness", Dimension::kStiffnessPerArea, "bond_stiffness_N_m3", "k_n N/m^3",
       &CalibrationFactors::bond_stiffness_n_m3, "", nullptr, 0.0, false, kNoBound},
      {"critical_stress", Dimension::kStress, "critical_stress_Pa", "sigma_c Pa", &CalibrationFactors::critical_stress_pa,
       "", nullptr, 0.0, false, kNoBound},
      {"bond_radius_scale", Dimension::kNone, "bond_radius_scale", "lambda_B", &CalibrationFactors::bond_radius_scale, "",
       nullptr, 0.0, false, kNoBound},
      // Sub-model factors (the bond parameters alone couple the first bite's shape to the second
      // bite's strength; docs/calibrate.md "Further factors"). Ranges: core's configuration check.
      {"grain_friction", Dimension::kNone, "grain_friction", "mu", nullptr, "particle.friction_sliding",
       [](SimulationConfig& c) -> double& { return c.particle.friction_sliding; }, 0.0, true, 10.0},
      {"grain_rolling_friction", Dimension::kNone, "grain_rolling_friction", "mu_r", nullptr,
       "particle.friction_rolling", [](SimulationConfig& c) -> double& { return c.particle.friction_rolling; }, 0.0,
       true, 10.0},
      {"grain_youngs_modulus", Dimension::kStress, "grain_youngs_modulus_Pa", "E Pa", nullptr, "particle.youngs_modulus",
       [](SimulationConfig& c) -> double& { return c.particle.youngs_modulus_pa; }, 1e3, true, 1e13},
      {"bond_yield_ratio", Dimension::kNone, "bond_yield_ratio", "sigma_y/sigma_c", nullptr, "bond.yield_ratio",
       [](SimulationConfig& c) -> double& { return c.bond.yield_ratio; }, 0.0, false, 10.0},
      {"bond_hardening_ratio", Dimension::kNone, "bond_hardening_ratio", "h", nullptr, "bond.hardening_ratio",
       [](SimulationConfig& c) -> double& { return c.bond.hardening_ratio; }, -1e3, true, 1e3},
      {"bond_residual_ratio", Dimension::kNone, "bond_residual_ratio", "r", nullptr, "bond.residual_ratio",
       [](SimulationConfig& c) -> double& { return c.bond.residual_ratio; }, 0.0, true, 1.0 - 1e-12},
      {"bond_plateau_ratio", Dimension::kNone, "bond_plateau_ratio", "s", nullptr, "bond.plateau_ratio",
       [](SimulationConfig& c) -> double& { return c.bond.plateau_ratio; }, 0.0, true, 1e3},
      {"bond_damage_ratio", Dimension::kNone, "bond_damage_ratio", "beta", nullptr, "bond.damage_ratio",
       [](SimulationConfig& c) -> double& { return c.bond.damage_ratio; }, 0.0, true, 1.0},
      {"bond_creep_ratio", Dimension::kNone, "bond_creep_ratio", "q", nullptr, "bond.creep_ratio",
       [](SimulationConfig& c) -> double& { return c.bond.creep_ratio; }, 0.0, true, 1e3},
      {"bond_creep_time", Dimension::kTime, "bond_creep_time_s", "tau s", nullptr, "bond.creep_time",
       [](SimulationConfig& c) -> double& { return c.bond.creep_time_s; }, 0.0, false, 1e6},
      {"plate_liquid_bridge_tension", Dimension::kSurfaceTension, "plate_liquid_bridge_tension_N_m", "gamma N/m",
       nullptr, "plate.liquid_bridge_tension",
       [](SimulationConfig& c) -> double& { return c.plate_bridge.surface_tension_n_m; }, 0.0, true, 100.0},
  };
  return catalogue;
}

const CalibrationFactor* FindFactor(std::string_view key) {
  for (const CalibrationFactor& f : FactorCatalogue())
    if (f.key == key) return &f;
  return nullptr;
}

FactorSet BondFactors() {
  FactorSet set;
  for (const CalibrationFactor& f : FactorCatalogue())
    if (f.required()) set.push_back(&f);
  return set;
}

FactorSet MakeFactorSet(const std::vector<std::string>& extra_keys) {
  for (const std::string& key : extra_keys)
    if (FindFactor(key) == nullptr) throw std::invalid_argument("unknown factor '" + key + "'");
  FactorSet set;
  for (const CalibrationFactor& f : FactorCatalogue())
    if (f.required() || std::find(extra_keys.begin(), extra_keys.end(), f.key) != extra_keys.end()) set.push_back(&f);
  return set;
}

std::string CodedName(std::size_t index) { return "X" + std::to_string(index + 1); }

std::vector<doe::Factor> DesignFactors(const DesignLevels& levels) {
  std::vector<doe::Factor> factors;
  for (std::size_t f = 0; f < levels.size(); ++f)
    factors.push_back(doe::FactorFromCentreStep(CodedName(f), "", levels[f].centre, levels[f].step));
  return factors;
}

FactorValues ToActual(const std::vector<doe::Factor>& factors, const Eigen::VectorXd& coded) {
  FactorValues actual(factors.size());
  for (std::size_t f = 0; f < actual.size(); ++f) actual[f] = factors[f].ToActual(coded[static_cast<Eigen::Index>(f)]);
  return actual;
}

FactorValues ClampToRanges(const FactorSet& set, FactorValues actual) {
  for (std::size_t f = 0; f < set.size() && f < actual.size(); ++f) {
    const CalibrationFactor& factor = *set[f];
    if (actual[f] > factor.maximum) actual[f] = factor.maximum;
    // An excluded minimum (a stiffness of 0) is never reached by a design that passed its
    // check; an allowed one (a friction of 0) is the edge itself.
    if (factor.minimum_allowed && actual[f] < factor.minimum) actual[f] = factor.minimum;
  }
  return actual;
}

core::CalibrationFactors ToCalibrationFactors(const FactorSet& set, const FactorValues& actual) {
  core::CalibrationFactors factors;
  for (std::size_t f = 0; f < set.size() && f < actual.size(); ++f)
    if (set[f]->bond_field != nullptr) factors.*(set[f]->bond_field) = actual[f];
  return factors;
}

core::SimulationConfig WithFactors(const FactorSet& set, core::SimulationConfig base, const FactorValues& actual) {
  base.bond = core::ToBondParameters(ToCalibrationFactors(set, actual), base.bond);
  for (std::size_t f = 0; f < set.size() && f < actual.size(); ++f)
    if (set[f]->setting != nullptr) set[f]->setting(base) = actual[f];
  return base;
}

std::optional<FactorValues> DesignCentre(const FactorSet& set, const DesignLevels& levels) {
  FactorValues centre;
  for (std::size_t f = 0; f < set.size() && f < levels.size(); ++f) {
    if (!set[f]->Physical(levels[f].centre)) return std::nullopt;
    centre.push_back(levels[f].centre);
  }
  return centre;
}

}  // namespace pelletcal::calibration
