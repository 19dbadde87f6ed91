// Running a calibration campaign from the command line. The campaign logic is
// pelletcal_calibration; this is its executor for the program (the planned simulations on
// threads or MPI ranks, every finished run kept in the journal and the archive, progress on
// the terminal, a clean stop on Ctrl-C) and the words and JSON of its results.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "campaign_config.h"
#include "progress.h"
#include "pelletcal/calibration/campaign.h"
#include "pelletcal/calibration/resolution.h"

namespace pelletcal::cli {

struct CampaignOptions {
  std::vector<int> moistures;      // empty: every moisture content of the measurements
  int jobs = 1;                    // simulations run at once
  std::string archive_path;        // campaign archive (and its journal beside it)
  std::string command_line;        // recorded in the archive
  std::string measurements_path;
  Verbosity verbosity = Verbosity::kNormal;  // progress and (--verbose) round decisions on stderr
  bool stderr_is_terminal = false;          // progress redrawn in place, else logged as lines
  calibration::ResolutionOptions resolution;  // radii empty: no resolution check
};

struct CampaignRun {
  calibration::CampaignResult result;
  std::vector<calibration::ResolutionCheck> resolution;  // one per moisture content, when asked
  int runs_simulated = 0, runs_resumed = 0;
};

// Runs the campaign with the journal, archive and progress of `options`. Bad input
// (including the library's PlanError) is thrown as UserError.
CampaignRun RunCampaignFromCli(const CampaignConfig& config, const std::vector<calibration::MeasuredRow>& measured,
                               const CampaignOptions& options);

// JSON of a resolution check (docs/calibrate.md "Resolution check") and its terminal lines.
nlohmann::json ResolutionCheckToJson(const calibration::ResolutionCheck& check, const calibration::CampaignPlan& plan);
std::string ResolutionCheckText(const calibration::ResolutionCheck& check, const calibration::CampaignPlan& plan);
// How the check carried the parameters, in words: "bond stiffness as calibrated", or "bond
// stiffness times R0/R, the bond modulus held", then ", softening ratio times (R/R0)^G" when G > 0.
std::string ResolutionRuleText(const calibration::ResolutionCheck& check);

// The sentence reports give for a round's decision and for a moisture content's outcome.
std::string DecisionText(const calibration::RoundResult& round, const calibration::CampaignPlan& plan);
// With common packings, the round's between-packing and residual SD per response (and its
// level correction) in words; "" for a round without.
std::string PackingBlocksText(const calibration::RoundResult& round, const calibration::CampaignPlan& plan);
std::string MoistureMessage(const calibration::MoistureResult& m, const calibration::CampaignPlan& plan);
// The verification band in words: "5 %", or "5 % (elasticity_mm 30 %, tackiness_N 30 %)" when
// matched responses carry their own tolerance_percent.
std::string ToleranceText(const calibration::CampaignPlan& plan);
// The confidence of the delta intervals in words, for a table header: "95 % interval";
// "95 % interval; confirmed at 98.75 %" when confirmations are Bonferroni-corrected; with the
// spending rule "99.69 % interval; 95 % over all rounds and looks".
std::string VerdictIntervalText(const calibration::CampaignPlan& plan);

// JSON document of one moisture content's decisions (stored in the archive and printed).
nlohmann::json MoistureResultToJson(const calibration::MoistureResult& m, const calibration::CampaignPlan& plan,
                                    bool full);

}  // namespace pelletcal::cli
