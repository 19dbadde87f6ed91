// The calibration factors: one table says what each factor is (its configuration key, unit,
// report name) and where it goes in the simulation configuration. The loader, the designs,
// the reports and the parameter trends all read this table; nothing else spells a factor
// out.
//
// The three factors are the paper's Table 3 bond parameters as docs/model.md §2.11-2.12
// reads them: bond stiffness k_n = k_t (N/m^3), critical stress sigma_c = tau_c (Pa) and the
// bond-disc radius scale lambda_B (-).
#pragma once

#include <array>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "pelletcal/base/units.h"
#include "pelletcal/core/simulate.h"
#include "pelletcal/doe/design.h"

namespace pelletcal::calibration {

struct CalibrationFactor {
  std::string_view key;            // configuration key: [factors.<key>] with centre_<unit>, step_<unit>
  base::Dimension dimension;       // unit family of centre and step (base/units.h)
  std::string_view report_name;    // JSON keys, CSV and HTML columns: "bond_stiffness_N_m3"
  std::string_view table_header;   // terminal table: "k_n N/m^3"
  std::string_view coded_name;     // design and model column: "X1"
  double core::CalibrationFactors::*field;  // where the value goes (core::ToBondParameters maps it)
};

inline constexpr int kNumFactors = 3;
const std::array<CalibrationFactor, kNumFactors>& FactorTable();

// Actual (SI) factor values in table order.
using FactorValues = std::array<double, kNumFactors>;

// Coded mapping of one factor: x = centre + step * X (the paper's Table 3 convention).
struct FactorLevels {
  double centre = 0.0;
  double step = 0.0;
};
using DesignLevels = std::array<FactorLevels, kNumFactors>;

// The design factors X1..Xk of a round (doe::Factor carries the coded <-> actual mapping).
std::vector<doe::Factor> DesignFactors(const DesignLevels& levels);
// Actual values of a coded point through the design's factors.
FactorValues ToActual(const std::vector<doe::Factor>& factors, const Eigen::VectorXd& coded);

core::CalibrationFactors ToCalibrationFactors(const FactorValues& actual);
// `base` with the factors applied to its bond parameters (the other bond fields are kept).
core::SimulationConfig WithFactors(core::SimulationConfig base, const FactorValues& actual);

}  // namespace pelletcal::calibration
