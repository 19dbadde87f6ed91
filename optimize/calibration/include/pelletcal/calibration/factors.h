// The calibration factors: one catalogue says what each factor can be (its configuration key,
// unit, report name, physical range) and where it goes in the simulation configuration. The
// loader, the designs, the reports and the parameter trends all read it; nothing else spells
// a factor out.
//
// Every campaign varies the paper's three Table 3 bond parameters as docs/model.md §2.11-2.12
// reads them: bond stiffness k_n = k_t (N/m^3), critical stress sigma_c = tau_c (Pa) and the
// bond-disc radius scale lambda_B (-). A campaign may add sub-model settings as further
// factors (grain friction, grain modulus, the bond's yield ratio, ...: k = 4..6), which the
// design then varies with the bond parameters. A campaign's factors are a FactorSet: the three
// bond factors first, then its extra ones in catalogue order, coded X1..Xk in that order.
#pragma once

#include <limits>
#include <optional>
#include <string>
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
  // The three bond factors: where the value goes in core::CalibrationFactors (core::ToBondParameters
  // maps it onto the bond); nullptr for a sub-model factor.
  double core::CalibrationFactors::*bond_field = nullptr;
  // A sub-model factor: the `simulate` key it replaces ("particle.friction_sliding", without
  // the unit suffix) and the field it sets; a campaign may not also give that key a value.
  std::string_view simulation_key;
  double& (*setting)(core::SimulationConfig&) = nullptr;
  // Physical range of a design point: value > minimum (>= with minimum_allowed) and
  // value <= maximum (the bounds the simulation's configuration check applies).
  double minimum = 0.0;
  bool minimum_allowed = false;
  double maximum = std::numeric_limits<double>::infinity();
  bool required() const { return bond_field != nullptr; }
  bool Physical(double value) const {
    return (minimum_allowed ? value >= minimum : value > minimum) && value <= maximum;
  }
};

// Every factor a campaign may have, the three required bond factors first.
const std::vector<CalibrationFactor>& FactorCatalogue();
// Catalogue entry by [factors] key; nullptr when there is none.
const CalibrationFactor* FindFactor(std::string_view key);

// The factors of one campaign, in design order (X1..Xk).
using FactorSet = std::vector<const CalibrationFactor*>;
// The three bond factors: the paper's campaign.
FactorSet BondFactors();
// The bond factors and the catalogue entries among `extra_keys`, in catalogue order. Throws
// std::invalid_argument naming an unknown key.
FactorSet MakeFactorSet(const std::vector<std::string>& extra_keys);
// "X1", "X2", ...: the coded name of design column `index` (0-based).
std::string CodedName(std::size_t index);

// Actual (SI) factor values in the set's order.
using FactorValues = std::vector<double>;

// Coded mapping of one factor: x = centre + step * X (the paper's Table 3 convention).
struct FactorLevels {
  double centre = 0.0;
  double step = 0.0;
};
// One per factor of the set, in its order.
using DesignLevels = std::vector<FactorLevels>;

// The design factors X1..Xk of a round (doe::Factor carries the coded <-> actual mapping).
std::vector<doe::Factor> DesignFactors(const DesignLevels& levels);
// Actual values of a coded point through the design's factors.
FactorValues ToActual(const std::vector<doe::Factor>& factors, const Eigen::VectorXd& coded);

// `actual` with each value moved into its factor's range (a search point on the region's face
// may round a hair past a range edge the design itself respects).
FactorValues ClampToRanges(const FactorSet& set, FactorValues actual);

// The bond factors among `actual` (a set without all three keeps core's defaults for the others).
core::CalibrationFactors ToCalibrationFactors(const FactorSet& set, const FactorValues& actual);
// `base` with the factors applied: the bond factors to its bond parameters (the other bond
// fields are kept), every sub-model factor to its setting.
core::SimulationConfig WithFactors(const FactorSet& set, core::SimulationConfig base, const FactorValues& actual);
// The design centre's factor values (one level per factor); nullopt when a centre lies outside
// its factor's range, which the level checks report by name. A campaign's base run is complete
// only with the factors applied (a residual strength needs a softening bond whose ratio may be
// a factor), so it is checked at this point.
std::optional<FactorValues> DesignCentre(const FactorSet& set, const DesignLevels& levels);

}  // namespace pelletcal::calibration
