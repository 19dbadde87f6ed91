#include "pelletcal/calibration/joint_loading.h"

#include <stdexcept>
#include <utility>

namespace pelletcal::calibration {

JointLoadingExecutor::JointLoadingExecutor(RunExecutor& inner, std::vector<core::Loading> loadings)
    : inner_(inner), loadings_(std::move(loadings)) {
  if (loadings_.empty()) throw std::invalid_argument("JointLoadingExecutor: no loading direction");
}

RunRecord MergeLoadings(const std::string& key, const std::vector<core::Loading>& loadings,
                        const std::vector<RunRecord>& records) {
  if (records.size() != loadings.size() || records.empty())
    throw std::invalid_argument("MergeLoadings: one record per loading direction expected");
  RunRecord merged = records.front();
  merged.key = key;
  merged.ok = true;
  merged.resumed = true;
  merged.wall_s = 0.0;
  merged.message.clear();
  // Unprefixed, only what both directions share (the packing) and the joint verdict: any other
  // unprefixed figure would be one direction's passed off as the run's.
  merged.metrics_si.clear();
  for (const char* shared : {"solid_fraction", "bonds_per_particle"})
    if (const auto it = records.front().metrics_si.find(shared); it != records.front().metrics_si.end())
      merged.metrics_si[shared] = it->second;
  bool quasi_static = true;
  for (std::size_t d = 0; d < records.size(); ++d) {
    const RunRecord& r = records[d];
    const std::string name(LoadingName(loadings[d]));
    merged.ok = merged.ok && r.ok;
    merged.resumed = merged.resumed && r.resumed;
    merged.wall_s += r.wall_s;
    if (!r.ok) merged.message += (merged.message.empty() ? "" : "; ") + name + ": " + r.message;
    for (const auto& [metric, value] : r.metrics_si) merged.metrics_si[name + "_" + metric] = value;
    merged.curves_by_loading[name] = {r.displacement_m, r.force_n};
    quasi_static = quasi_static && PassedQuasiStatic(r);
  }
  merged.metrics_si["qs_pass"] = quasi_static ? 1.0 : 0.0;
  return merged;
}

std::vector<RunRecord> JointLoadingExecutor::Run(const std::vector<PlannedRun>& runs) {
  std::vector<PlannedRun> expanded;
  expanded.reserve(runs.size() * loadings_.size());
  for (const PlannedRun& run : runs)
    for (core::Loading loading : loadings_) {
      PlannedRun one = run;
      one.key = run.key + "-" + std::string(LoadingName(loading));
      one.config.pellet.loading = loading;
      expanded.push_back(std::move(one));
    }
  const std::vector<RunRecord> done = inner_.Run(expanded);
  if (done.size() != expanded.size()) throw std::runtime_error("JointLoadingExecutor: the executor lost runs");
  std::vector<RunRecord> merged;
  merged.reserve(runs.size());
  const std::size_t n = loadings_.size();
  for (std::size_t i = 0; i < runs.size(); ++i)
    merged.push_back(MergeLoadings(runs[i].key, loadings_,
                                   std::vector<RunRecord>(done.begin() + static_cast<std::ptrdiff_t>(i * n),
                                                          done.begin() + static_cast<std::ptrdiff_t>((i + 1) * n))));
  return merged;
}

PlanExecutor::PlanExecutor(const CampaignPlan& plan, RunExecutor& executor) : executor_(executor) {
  if (plan.loadings.size() > 1) joint_.emplace(executor, plan.loadings);
}

void JointLoadingExecutor::ExpectRuns(int count) { inner_.ExpectRuns(count * static_cast<int>(loadings_.size())); }

void JointLoadingExecutor::MoistureUpdated(const MoistureResult& partial) { inner_.MoistureUpdated(partial); }

}  // namespace pelletcal::calibration
