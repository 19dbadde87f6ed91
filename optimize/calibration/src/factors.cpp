#include "pelletcal/calibration/factors.h"

namespace pelletcal::calibration {

const std::array<CalibrationFactor, kNumFactors>& FactorTable() {
  static const std::array<CalibrationFactor, kNumFactors> table{{
      {"bond_stiffness", base::Dimension::kStiffnessPerArea, "bond_stiffness_N_m3", "k_n N/m^3", "X1",
       &core::CalibrationFactors::bond_stiffness_n_m3},
      {"critical_stress", base::Dimension::kStress, "critical_stress_Pa", "sigma_c Pa", "X2",
       &core::CalibrationFactors::critical_stress_pa},
      {"bond_radius_scale", base::Dimension::kNone, "bond_radius_scale", "lambda_B", "X3",
       &core::CalibrationFactors::bond_radius_scale},
  }};
  return table;
}

std::vector<doe::Factor> DesignFactors(const DesignLevels& levels) {
  std::vector<doe::Factor> factors;
  for (std::size_t f = 0; f < levels.size(); ++f)
    factors.push_back(doe::FactorFromCentreStep(std::string(FactorTable()[f].coded_name), "", levels[f].centre,
                                                levels[f].step));
  return factors;
}

FactorValues ToActual(const std::vector<doe::Factor>& factors, const Eigen::VectorXd& coded) {
  FactorValues actual{};
  for (std::size_t f = 0; f < actual.size(); ++f) actual[f] = factors.at(f).ToActual(coded[static_cast<Eigen::Index>(f)]);
  return actual;
}

core::CalibrationFactors ToCalibrationFactors(const FactorValues& actual) {
  core::CalibrationFactors factors;
  for (std::size_t f = 0; f < actual.size(); ++f) factors.*(FactorTable()[f].field) = actual[f];
  return factors;
}

core::SimulationConfig WithFactors(core::SimulationConfig base, const FactorValues& actual) {
  base.bond = core::ToBondParameters(ToCalibrationFactors(actual), base.bond);
  return base;
}

}  // namespace pelletcal::calibration
