// The calibration campaign configuration (TOML) and the measured TPA table it is matched to.
// Layout and keys are documented in docs/calibrate.md.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "pelletcal/calibration/plan.h"
#include "pelletcal/core/tpa_analysis.h"
#include "sim_config.h"

namespace pelletcal::cli {

struct CampaignConfig {
  calibration::CampaignPlan plan;  // plan.simulation is simulation.simulation
  SimulateInputs simulation;       // the resolved [simulation] table: the record every run starts from
  // [responses] as the file gives them, before a joint calibration repeats them per direction.
  std::vector<calibration::ResponseMapping> responses;
};

// Throws UserError naming the file, key and value for every problem.
CampaignConfig LoadCampaignConfig(const std::string& path);

// Sets the loading direction of the plan and of its base simulation record; with two
// directions the plan is calibrated against both at once (calibration::WithJointLoadings).
void SetLoadings(CampaignConfig& config, const std::vector<core::Loading>& loadings);
// "axial", "radial" or "axial,radial" (`what` names the flag or key in the message).
std::vector<core::Loading> ParseLoadings(const std::string& text, const std::string& what);

// Reads `path`: columns moisture_pct, optional loading (rows of the other direction than the
// plan's are skipped; a joint plan takes a row of each of its directions per moisture content,
// its responses' columns prefixed with the direction), and every response column of the plan, with optional SD columns
// (column + "_sd" or "<stem>_sd"). Rejects missing columns, non-positive targets, negative
// SDs and duplicate moisture contents with one-line errors.
// `skipped` (optional) gets one line per moisture content a joint plan cannot calibrate (one
// direction's row only).
std::vector<calibration::MeasuredRow> LoadMeasurements(const std::string& path, const calibration::CampaignPlan& plan,
                                                       std::vector<std::string>* skipped = nullptr);

}  // namespace pelletcal::cli
