// The calibration campaign configuration (TOML) and the measured TPA table it is matched to.
// Layout and keys are documented in docs/calibrate.md.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "pelletcal/core/tpa_analysis.h"
#include "sim_config.h"

namespace pelletcal::cli {

// The three calibration factors in SI with the coded mapping x = centre + step * X.
struct FactorLevels {
  double centre = 0.0;
  double step = 0.0;
};
inline constexpr int kNumCalibrationFactors = 3;
// Report names with units, in factor order: bond stiffness (N/m^3), critical stress (Pa),
// bond-disc radius scale (-).
const std::vector<std::string>& CalibrationFactorNames();
core::CalibrationFactors ToCalibrationFactors(const double (&actual)[kNumCalibrationFactors]);

// One measured column of the texture analyser and the simulated TPA metric standing for it.
struct ResponseMapping {
  std::string column;          // e.g. "chewiness_mJ" (unit in the name, report units)
  const core::MetricInfo* metric = nullptr;
  double weight = 0.0;         // > 0: matched by the optimizer; 0: fitted and reported only
};

struct CampaignConfig {
  std::string source;                  // file it came from
  std::string simulation_toml;         // the [simulation] table, as TOML text
  SimulateInputs simulation;           // resolved base simulation
  core::Loading loading = core::Loading::kAxial;
  std::vector<ResponseMapping> responses;
  std::map<int, std::array<FactorLevels, kNumCalibrationFactors>> levels_by_moisture;  // overrides
  std::array<FactorLevels, kNumCalibrationFactors> default_levels;
  std::string alpha = "rotatable";     // design alpha rule or number
  int centre_points = -1;              // -1: the orthogonal-rotatable count
  int replicates = 3;                  // verification pellets, >= 1
  double tolerance_percent = 5.0;      // verification tolerance on delta, > 0
  int max_rounds = 3;                  // design rounds per moisture (1 = no refinement)
  double shrink = 0.5;                 // step multiplier of a refinement round, in (0, 1]
  bool pool_earlier_runs = true;       // later rounds also fit the earlier runs inside their region
  std::uint64_t seed = 1;              // root of every packing seed
  std::string region = "box";          // optimizer region: box or sphere

  std::array<FactorLevels, kNumCalibrationFactors> LevelsFor(int moisture_pct) const;
};

// Throws UserError naming the file, key and value for every problem.
CampaignConfig LoadCampaignConfig(const std::string& path);

// Measured TPA means (and SDs when present) per moisture content for one loading direction.
struct MeasuredRow {
  int moisture_pct = 0;
  std::map<std::string, double> mean;  // by column name
  std::map<std::string, double> sd;    // by column name (column + "_sd" or a "<stem>_sd" column)
};
// Reads `path`: columns moisture_pct, optional loading (rows of the other direction are
// skipped), and every response column of `config`. Rejects missing columns, non-positive
// targets and duplicate moisture contents with one-line errors.
std::vector<MeasuredRow> LoadMeasurements(const std::string& path, const CampaignConfig& config);

}  // namespace pelletcal::cli
