// The calibration campaign per moisture content: design -> parallel DEM runs -> response
// surfaces with ANOVA -> target search -> verification by replicate simulations ->
// refinement rounds when the verification misses (sequential response surfaces).
#pragma once

#include <array>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "campaign_archive.h"
#include "campaign_config.h"
#include "pelletcal/fit/response_surface.h"
#include "pelletcal/optimize/target_search.h"

namespace pelletcal::cli {

struct CampaignOptions {
  std::vector<int> moistures;      // empty: every moisture content of the measurements
  int jobs = 1;                    // simulations run at once
  std::string archive_path;        // campaign archive (and its journal beside it)
  std::string command_line;        // recorded in the archive
  std::string measurements_path;
  bool show_progress = false;
};

struct ResponseStats {
  double measured = 0.0, measured_sd = fit::kNaN;
  double predicted = fit::kNaN;     // surrogate at the chosen point
  double mean = fit::kNaN, sd = fit::kNaN;  // over the verification replicates
  double delta_percent = fit::kNaN; // |mean - measured| / measured * 100
};

struct RoundResult {
  int round = 1;
  std::array<FactorLevels, kNumCalibrationFactors> levels;  // design centre and step
  Eigen::MatrixXd coded;                                    // design, N x 3
  std::vector<RunRecord> design_runs;
  // Earlier runs of this moisture content (design and verification) that lie inside this
  // round's design sphere, ||X|| <= alpha, and enter its fits (campaign.pool_earlier_runs).
  std::vector<RunRecord> pooled_runs;
  Eigen::MatrixXd pooled_coded;                             // their coded points, M x 3
  std::vector<fit::FitReport> models;                       // one per response
  optimize::SearchResult search;
  std::array<double, kNumCalibrationFactors> chosen_actual{};
  std::vector<RunRecord> verification_runs;
  std::vector<ResponseStats> responses;                     // per config response
  bool verified = false;                                    // every matched delta within tolerance
  std::string decision;                                     // what happened next, in words
};

struct MoistureResult {
  int moisture_pct = 0;
  std::vector<RoundResult> rounds;
  bool verified = false;
  int chosen_round = -1;            // index into rounds of the reported answer (verified, or the best)
  std::string status;               // "verified", "not verified", "unreachable"
  std::string message;
  int runs = 0;                     // design and verification runs of every round
  double wall_s = 0.0;              // wall time of this moisture content (resumed runs cost ~0)
};

struct CampaignResult {
  std::vector<MoistureResult> results;
  double wall_s = 0.0;
  int runs_simulated = 0, runs_resumed = 0;
};

// Checks every design point of round 1 for every moisture content (stiffness, stress and
// radius scale > 0) before anything runs; throws UserError naming moisture, factor and point.
void ValidateCampaign(const CampaignConfig& config, const std::vector<MeasuredRow>& measured,
                      const std::vector<int>& moistures);

CampaignResult RunCampaign(const CampaignConfig& config, const std::vector<MeasuredRow>& measured,
                           const CampaignOptions& options);

// JSON document of one moisture content's decisions (stored in the archive and printed).
nlohmann::json MoistureResultToJson(const MoistureResult& m, const CampaignConfig& config, bool full);

// Linear trend of each calibrated parameter against moisture content (least squares over the
// verified moisture contents only), and
// the parameters it predicts at `moisture_pct`.
struct ParameterTrend {
  std::string parameter;
  double intercept = fit::kNaN, slope_per_pct = fit::kNaN, r2 = fit::kNaN;
  std::vector<int> based_on_moisture_pct;  // the verified moisture contents the line is fitted to
  double At(double moisture_pct) const { return intercept + slope_per_pct * moisture_pct; }
};
std::vector<ParameterTrend> FitParameterTrends(const CampaignResult& result);

}  // namespace pelletcal::cli
