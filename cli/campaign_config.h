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
};

// Throws UserError naming the file, key and value for every problem.
CampaignConfig LoadCampaignConfig(const std::string& path);

// Sets the loading direction of the plan and of its base simulation record.
void SetLoading(CampaignConfig& config, core::Loading loading);

// Reads `path`: columns moisture_pct, optional loading (rows of the other direction than the
// plan's are skipped), and every response column of the plan, with optional SD columns
// (column + "_sd" or "<stem>_sd"). Rejects missing columns, non-positive targets, negative
// SDs and duplicate moisture contents with one-line errors.
std::vector<calibration::MeasuredRow> LoadMeasurements(const std::string& path, const calibration::CampaignPlan& plan);

}  // namespace pelletcal::cli
