// One parameter set against several loading directions: an executor that simulates every
// planned run once per direction, on the same packing, and hands the campaign one record with
// each direction's metrics under its name ("axial_hardness", "radial_hardness"), so the
// campaign's designs, fits, verdicts and rounds are those of a single-direction campaign with
// more responses (CampaignPlan::loadings, WithJointLoadings).
#pragma once

#include <optional>
#include <vector>

#include "pelletcal/calibration/campaign.h"

namespace pelletcal::calibration {

class JointLoadingExecutor : public RunExecutor {
 public:
  // `loadings`: two or more directions; the first one's curve is the record's own, and the only
  // unprefixed metrics are the packing's (solid fraction, bonds per particle) and "qs_pass".
  // Pass the campaign's own executor: a JointLoadingExecutor inside another doubles the prefixes.
  JointLoadingExecutor(RunExecutor& inner, std::vector<core::Loading> loadings);
  // Each run becomes "<key>-axial", "<key>-radial", ... with pellet.loading set; the merged
  // record is ok only when every direction is, and quasi-static ("qs_pass") only when every
  // direction is, so a slower repeat repeats them all at the same speed.
  std::vector<RunRecord> Run(const std::vector<PlannedRun>& runs) override;
  void ExpectRuns(int count) override;
  void MoistureUpdated(const MoistureResult& partial) override;

 private:
  RunExecutor& inner_;
  std::vector<core::Loading> loadings_;
};

// The executor a plan's runs go through: `executor` itself, or for a plan calibrated against
// several loading directions a JointLoadingExecutor around it (RunCampaign and the resolution
// check both run through this).
class PlanExecutor {
 public:
  PlanExecutor(const CampaignPlan& plan, RunExecutor& executor);
  RunExecutor& get() { return joint_ ? static_cast<RunExecutor&>(*joint_) : executor_; }

 private:
  RunExecutor& executor_;
  std::optional<JointLoadingExecutor> joint_;
};

// The records of the directions of one run merged as JointLoadingExecutor does (`records` in
// the order of `loadings`; `key` is the campaign's run key).
RunRecord MergeLoadings(const std::string& key, const std::vector<core::Loading>& loadings,
                        const std::vector<RunRecord>& records);

}  // namespace pelletcal::calibration
