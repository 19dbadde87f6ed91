#include "campaign.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "campaign_archive.h"
#include "common.h"
#include "fit_report.h"
#include "mpi_runs.h"

namespace pelletcal::cli {
namespace {

using calibration::MoistureResult;
using calibration::PlannedRun;
using calibration::RoundOutcome;
using calibration::RoundResult;
using Clock = std::chrono::steady_clock;

// Runs the campaign's batches `jobs` at a time on threads, or on the ranks of an MPI job;
// finished runs go to the journal (so a rerun resumes them) and into the archive, which is
// rebuilt atomically after every round and at most every ~10 % of the wall time otherwise.
class JournalExecutor : public calibration::RunExecutor {
 public:
  JournalExecutor(const CampaignConfig& config, const CampaignOptions& options)
      : config_(config),
        options_(options),
        progress_(options.verbosity, options.stderr_is_terminal) {
    if (!options_.archive_path.empty()) {
      // The journal directory is made by the first batch (EnsureJournal), so a campaign refused
      // before it runs anything leaves nothing behind.
      const std::string journal = JournalDirFor(options_.archive_path);
      // A run or archive killed while being written leaves only its temporary file: discard it.
      if (std::filesystem::is_directory(journal))
        for (const auto& e : std::filesystem::directory_iterator(journal))
          if (e.path().filename().string().rfind(".", 0) == 0 && e.path().filename().string().find(".tmp-") != std::string::npos)
            std::filesystem::remove(e.path());
      const auto dir = std::filesystem::path(options_.archive_path).parent_path();
      for (const auto& e : std::filesystem::directory_iterator(dir.empty() ? std::filesystem::path(".") : dir)) {
        const std::string name = e.path().filename().string();
        if (name.rfind("." + std::filesystem::path(options_.archive_path).filename().string() + ".tmp-", 0) == 0)
          std::filesystem::remove(e.path());
      }
    }
    if (!options_.measurements_path.empty()) {
      std::ifstream in(options_.measurements_path);
      std::ostringstream s;
      s << in.rdbuf();
      archive_.measurements_csv = s.str();
    }
    std::ifstream in(config_.plan.source);
    std::ostringstream s;
    s << in.rdbuf();
    archive_.campaign_toml = s.str();
    archive_.command_line = options_.command_line;
    // Decisions of earlier invocations on the same archive (other moisture contents) are kept;
    // WriteArchive keeps their runs too.
    archive_.decisions = options_.archive_path.empty() ? nlohmann::json::object()
                                                       : ReadArchiveDecisions(options_.archive_path);
  }

  // Runs (or reads back) every planned run, `jobs` at a time (or on the MPI workers).
  // Records come back in plan order.
  std::vector<RunRecord> Run(const std::vector<PlannedRun>& plan) override {
    EnsureJournal();
    if (CurrentMpiSession().Distributed() && !options_.archive_path.empty()) return RunDistributed(plan);
    std::vector<RunRecord> records(plan.size());
    std::atomic<std::size_t> next{0};
    std::mutex mutex;
    std::string failure;
    auto worker = [&] {
      for (;;) {
        const std::size_t i = next++;
        if (i >= plan.size() || InterruptRequested()) return;
        try {
          RunRecord r = RunOne(plan[i]);
          std::lock_guard<std::mutex> lock(mutex);
          if (InterruptRequested() && !r.resumed && r.file.empty()) return;
          records[i] = std::move(r);
          Finished(records[i]);
        } catch (const UserError& e) {
          std::lock_guard<std::mutex> lock(mutex);
          if (failure.empty()) {
            failure = plan[i].key + ": " + e.what();
            failure_is_user_error_ = true;
          }
          RequestInterrupt();
        } catch (const std::exception& e) {
          std::lock_guard<std::mutex> lock(mutex);
          if (failure.empty()) failure = plan[i].key + ": " + e.what();
          RequestInterrupt();
        }
      }
    };
    const int jobs = std::max(1, std::min<int>(options_.jobs, static_cast<int>(plan.size())));
    std::vector<std::thread> threads;
    for (int t = 1; t < jobs; ++t) threads.emplace_back(worker);
    worker();
    for (auto& t : threads) t.join();
    EndBatch(failure);
    return records;
  }

  // Rank 0 of an MPI job: finished runs are read back here, the rest go to the workers, which
  // write their run files into the journal; each is then read back like a resumed run.
  std::vector<RunRecord> RunDistributed(const std::vector<PlannedRun>& plan) {
    std::vector<RunRecord> records(plan.size());
    std::vector<RemoteRun> remote;
    std::vector<std::size_t> remote_index;
    for (std::size_t i = 0; i < plan.size(); ++i) {
      const std::string path = JournalPath(plan[i]);
      if (std::filesystem::exists(path) && LoadRun(path, plan[i].key, plan[i].config.quasi_static, &records[i])) {
        Finished(records[i]);
        continue;
      }
      remote.push_back({plan[i].key, path, SimulateInputsToToml(Inputs(plan[i]))});
      remote_index.push_back(i);
    }
    std::string failure;
    RunOnWorkers(
        remote,
        [&](std::size_t k, const std::string& error) {
          const std::size_t i = remote_index[k];
          // A worker interrupted by Ctrl-C / SIGTERM: the job is being stopped; the run is
          // simply not finished (the rerun simulates it).
          if (error == kRunCancelled) {
            RequestInterrupt();
            return;
          }
          if (!error.empty() || !LoadRun(remote[k].journal_path, plan[i].key, plan[i].config.quasi_static, &records[i])) {
            if (failure.empty()) failure = plan[i].key + ": " + (error.empty() ? "run file unreadable" : error);
            RequestInterrupt();
            return;
          }
          records[i].resumed = false;
          Finished(records[i]);
        },
        [] { return InterruptRequested(); });
    EndBatch(failure);
    return records;
  }

  void ExpectRuns(int count) override { planned_total_ += count; }
  void MoistureUpdated(const MoistureResult& partial) override {
    ReportRounds(partial);
    {
      std::lock_guard<std::mutex> lock(archive_mutex_);
      archive_.decisions["moisture_" + std::to_string(partial.moisture_pct)] =
          MoistureResultToJson(partial, config_.plan, true);
    }
    SaveArchive(true);
  }
  int runs_simulated() const { return runs_simulated_; }
  int runs_resumed() const { return runs_resumed_; }

  void SaveArchive(bool force) {
    if (options_.archive_path.empty()) return;
    std::lock_guard<std::mutex> lock(archive_mutex_);
    const auto now = Clock::now();
    // The archive is rebuilt whole (atomic rename), so its cost grows with the campaign: a
    // throttled save waits at least 5 s and at least 10x the last rebuild, which keeps the
    // rebuilds below ~10 % of the wall time however long the campaign gets.
    const double interval = std::max(5.0, 10.0 * last_save_s_);
    if (!force && std::chrono::duration<double>(now - last_save_).count() < interval) return;
    WriteArchive(options_.archive_path, archive_);
    last_save_ = Clock::now();
    last_save_s_ = std::chrono::duration<double>(last_save_ - now).count();
  }
 private:
  void EnsureJournal() {
    if (!options_.archive_path.empty()) std::filesystem::create_directories(JournalDirFor(options_.archive_path));
  }

  void EndBatch(const std::string& failure) {
    ClearProgress();
    if (!failure.empty()) {
      if (failure_is_user_error_) throw UserError(failure);
      throw std::runtime_error(failure);
    }
    if (InterruptRequested()) {
      SaveArchive(true);
      throw Interrupted("interrupted: " + std::to_string(done_) +
                      " finished runs are kept in the journal; run the same command again to resume");
    }
  }

  // The run as a `simulate` configuration: the campaign's [simulation] record with the run's
  // configuration and factors (written into the run file and sent to MPI workers).
  SimulateInputs Inputs(const PlannedRun& run) const {
    SimulateInputs inputs = config_.simulation;
    inputs.simulation = run.config;
    inputs.calibration_given = true;
    inputs.calibration = calibration::ToCalibrationFactors(config_.plan.factors, run.factors);
    return inputs;
  }

  // Journal file of a run: the key plus a hash of every resolved input and the version.
  std::string JournalPath(const PlannedRun& run) const {
    const std::string hash = HashText(SimulateInputsToToml(Inputs(run)) + "\nprogram_version = " + kProgramVersion +
                                      "\nengine = " + PELLETCAL_ENGINE_HASH);
    return JournalDirFor(options_.archive_path) + "/" + run.key + "-" + hash + ".h5";
  }

  RunRecord RunOne(const PlannedRun& run) {
    std::string path;
    if (!options_.archive_path.empty()) {
      path = JournalPath(run);
      RunRecord resumed;
      if (std::filesystem::exists(path) && LoadRun(path, run.key, run.config.quasi_static, &resumed)) return resumed;
    }
    core::RunCallbacks callbacks;
    callbacks.should_cancel = [] { return InterruptRequested(); };
    const SimulateInputs inputs = Inputs(run);
    core::SimulationResult result = core::RunTpaSimulation(inputs.simulation, callbacks);
    if (result.status == core::RunStatus::kCancelled) return RunRecord{};
    if (result.status == core::RunStatus::kInvalidConfig) throw UserError(result.message);
    if (path.empty()) {
      return RecordFromResult(run.key, "(memory)", result);  // no archive: kept in memory only
    }
    return StoreRun(path, run.key, inputs, result);
  }

  void Finished(const RunRecord& r) {
    ++done_;
    if (r.resumed) ++runs_resumed_;
    else ++runs_simulated_;
    if (!options_.archive_path.empty() && r.file != "(memory)") {
      {
        std::lock_guard<std::mutex> lock(archive_mutex_);
        archive_.runs.push_back(r);
      }
      SaveArchive(false);
    }
    ShowProgress();
  }

  void ShowProgress() {
    const double elapsed = progress_.elapsed_s();
    const int simulated = runs_simulated_;
    std::string eta = "--";
    if (simulated > 0) {
      // Wall time per simulated run: the jobs' parallelism is already in it.
      const double per_run = elapsed / simulated;
      eta = FormatDuration(per_run * std::max(0, planned_total_ - done_));
    }
    char text[160];
    std::snprintf(text, sizeof text, "calibrate: runs %d/%d (%d resumed)  elapsed %s  ETA %s", done_, planned_total_,
                  runs_resumed_, FormatDuration(elapsed).c_str(), eta.c_str());
    progress_.Update(text);
  }
  void ClearProgress() { progress_.Clear(); }

  // --verbose: one line per round decided since the last call, and the moisture content's
  // outcome when it is final (its last round does not continue, or no round was added: the
  // campaign's closing call after the last allowed round).
  void ReportRounds(const MoistureResult& m) {
    if (!progress_.verbose()) return;
    int& reported = rounds_reported_[m.moisture_pct];
    const bool no_new_round = static_cast<int>(m.rounds.size()) == reported;
    for (; reported < static_cast<int>(m.rounds.size()); ++reported) {
      const RoundResult& round = m.rounds[static_cast<std::size_t>(reported)];
      progress_.Event("calibrate: " + std::to_string(m.moisture_pct) + " % moisture, round " +
                      std::to_string(round.round) + ": " + DecisionText(round, config_.plan));
    }
    if (m.rounds.empty()) return;
    if (no_new_round || !m.rounds.back().decision.continues())
      progress_.Event("calibrate: " + std::to_string(m.moisture_pct) + " % moisture done (" +
                      std::string(calibration::MoistureStatusName(m.status)) + "): " + MoistureMessage(m, config_.plan));
  }

  const CampaignConfig& config_;
  const CampaignOptions& options_;
  int planned_total_ = 0;
  int runs_simulated_ = 0, runs_resumed_ = 0;
  int done_ = 0;
  bool failure_is_user_error_ = false;
  ProgressLine progress_;
  std::map<int, int> rounds_reported_;  // moisture content -> rounds reported (--verbose)
  Clock::time_point last_save_{};
  double last_save_s_ = 0.0;  // duration of the last archive rebuild
  std::mutex archive_mutex_;
  ArchiveContents archive_;
};

}  // namespace

CampaignRun RunCampaignFromCli(const CampaignConfig& config, const std::vector<calibration::MeasuredRow>& measured,
                               const CampaignOptions& options) {
  InterruptGuard guard;
  JournalExecutor executor(config, options);
  CampaignRun run;
  try {
    run.result = calibration::RunCampaign(config.plan, measured, options.moistures, executor);
    if (!options.resolution.particle_radii_m.empty())
      for (const MoistureResult& m : run.result.results)
        run.resolution.push_back(calibration::RunResolutionCheck(config.plan, m, options.resolution, executor));
  } catch (const calibration::PlanError& e) {
    throw UserError(e.what());
  }
  run.runs_simulated = executor.runs_simulated();
  run.runs_resumed = executor.runs_resumed();
  return run;
}

namespace {
// The first pellet of a round's verdict (its confirmation when it has one) that did not complete.
std::string VerdictFailure(const RoundResult& round) {
  return calibration::SummarizeFailedRuns(round.confirmation_runs.empty() ? round.verification_runs
                                                                          : round.confirmation_runs)
      .first;
}

// Why a round did not verify, in the order the rule checks it.
std::string WhyNotVerified(const RoundResult& round) {
  const bool confirmed = !round.confirmation_runs.empty();
  if (round.decision.pellets_failed)
    return std::string(confirmed ? "verification passed, " : "") + "pellets of the verdict did not complete (" +
           VerdictFailure(round) + ")";
  if (round.decision.quasi_static_failed)
    return confirmed ? "verification passed, pellets of the confirmation failed the quasi-static check"
                     : "pellets of the verdict failed the quasi-static check";
  if (round.decision.undecided)
    return confirmed ? "verification passed, confirmation on fresh pellets undecided (an interval straddles the tolerance)"
                     : "verification undecided (an interval straddles the tolerance)";
  return confirmed ? "verification passed, confirmation on fresh pellets missed the tolerance"
                   : "verification missed the tolerance";
}

std::string OutcomeText(const RoundResult& round, const calibration::CampaignPlan& plan) {
  const std::string delta = " (largest delta " + FormatNumber(round.decision.largest_delta_percent, 3) +
                            " %; the worst miss " + FormatNumber(round.decision.largest_band_fraction, 3) +
                            " x its own band)";
  const bool secant = plan.refine == calibration::RefineMethod::kSecant;
  switch (round.decision.outcome) {
    case RoundOutcome::kVerified:
      return "verified: every matched response's " +
             FormatNumber(100 * plan.LookConfidence(!round.confirmation_runs.empty()), 4) + " % interval within +-" +
             ToleranceText(plan) +
             (round.confirmation_runs.empty() ? "" : " on " + std::to_string(round.confirmation_runs.size()) + " fresh pellets") +
             (round.search.status == optimize::SearchStatus::kUnreachable
                  ? " (the search had read the targets outside what the design reached)"
                  : "");
    case RoundOutcome::kRefine:
      return WhyNotVerified(round) + delta +
             (secant ? std::string(": next round a secant step from this point on its pellets' means")
                     : ": next round re-centred on the chosen point, step x " + FormatNumber(plan.shrink));
    case RoundOutcome::kRecentre:
      return WhyNotVerified(round) + delta + "; the target lies outside what the design reached" +
             (secant ? ": next round a secant step from this point"
                     : ": next round re-centred on the chosen point with the same step");
    case RoundOutcome::kUnreachable:
      return WhyNotVerified(round) + delta + "; the target lies outside what the design reached and no rounds are left";
    case RoundOutcome::kStop:
      if (round.round < plan.max_rounds)  // the secant had no delta to step on
        return WhyNotVerified(round) + delta + "; no matched response is defined on its pellets, so there is no step to take";
      return WhyNotVerified(round) + delta + " and no rounds are left";
  }
  return "";
}
}  // namespace

namespace {
nlohmann::json PackingSummaryJson(const calibration::PackingSummary& p) {
  auto finite = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  return {{"solid_fraction", finite(p.solid_fraction)}, {"bonds_per_particle", finite(p.bonds_per_particle)}};
}
nlohmann::json FiniteOrNullJson(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }
}  // namespace

nlohmann::json ResolutionCheckToJson(const calibration::ResolutionCheck& check, const calibration::CampaignPlan& plan) {
  nlohmann::json j = {{"moisture_pct", check.moisture_pct},
                      {"base_particle_radius_m", check.base_particle_radius_m},
                      {"base_packing", PackingSummaryJson(check.base)},
                      {"stiffness_transfer", calibration::StiffnessTransferName(check.stiffness_transfer)},
                      {"softening_exponent", check.softening_exponent},
                      {"wall_s", check.wall_s},
                      {"confidence", plan.confidence}};
  j["levels"] = nlohmann::json::array();
  for (const calibration::ResolutionLevel& level : check.levels) {
    nlohmann::json l = {{"particle_radius_m", level.particle_radius_m},
                        {"bond_stiffness_scale", level.stiffness_scale},
                        {"softening_ratio_scale", level.softening_scale},
                        {"pellets", level.runs.size()},
                        {"requested_packing", PackingSummaryJson(level.requested)},
                        {"achieved_packing", PackingSummaryJson(level.achieved)},
                        {"quasi_static_reruns", level.quasi_static_reruns},
                        {"quasi_static_failures", level.quasi_static_failures},
                        {"failed_runs", level.Failed().count}};
    nlohmann::json responses = nlohmann::json::object();
    for (std::size_t k = 0; k < plan.responses.size() && k < level.responses.size(); ++k) {
      const calibration::ResponseStats& s = level.responses[k];
      responses[plan.responses[k].column] = {
          {"mean", FiniteOrNullJson(s.mean)},
          {"sd", FiniteOrNullJson(s.sd)},
          {"measured", FiniteOrNullJson(s.measured)},
          {"delta_percent", FiniteOrNullJson(s.delta_signed_percent)},
          {"shift_vs_calibration_percent", FiniteOrNullJson(level.shift_percent[k])},
          {"shift_interval_percent", {FiniteOrNullJson(level.shift_low_percent[k]), FiniteOrNullJson(level.shift_high_percent[k])}},
          {"shift_tolerance_percent", plan.responses[k].Tolerance(plan.tolerance_percent)},
          {"shift_verdict", calibration::VerdictName(level.shift_verdict[k])}};
    }
    l["responses"] = responses;
    j["levels"].push_back(l);
  }
  return j;
}

std::string ResolutionRuleText(const calibration::ResolutionCheck& check) {
  return std::string(check.stiffness_transfer == calibration::StiffnessTransfer::kModulus
                         ? "bond stiffness times R0/R, the bond modulus held"
                         : "bond stiffness as calibrated") +
         (check.softening_exponent != 0.0 ? ", softening ratio times (R/R0)^" + FormatNumber(check.softening_exponent)
                                          : std::string());
}

std::string ResolutionCheckText(const calibration::ResolutionCheck& check, const calibration::CampaignPlan& plan) {
  std::string text = "resolution check, moisture " + std::to_string(check.moisture_pct) + " % (calibrated with " +
                     FormatNumber(check.base_particle_radius_m * 1e3, 3) + " mm spheres, solid fraction " +
                     FormatNumber(check.base.solid_fraction, 3) + ", " + FormatNumber(check.base.bonds_per_particle, 3) +
                     " bonds per sphere; " + ResolutionRuleText(check) + "):\n";
  for (const calibration::ResolutionLevel& level : check.levels) {
    text += "  " + FormatNumber(level.particle_radius_m * 1e3, 3) + " mm (" + std::to_string(level.runs.size()) +
            " pellets, " +
            (level.stiffness_scale != 1.0 ? "k_n x " + FormatNumber(level.stiffness_scale, 4) + ", " : std::string()) +
            (level.softening_scale != 1.0 ? "h x " + FormatNumber(level.softening_scale, 4) + ", " : std::string()) +
            "solid fraction " + FormatNumber(level.achieved.solid_fraction, 3) + ", " +
            FormatNumber(level.achieved.bonds_per_particle, 3) + " bonds per sphere, " +
            std::to_string(level.quasi_static_reruns) + " repeated slower, " +
            std::to_string(level.quasi_static_failures) + " not quasi-static):";
    for (std::size_t k = 0; k < plan.responses.size(); ++k)
      text += (k ? "," : "") + std::string(" ") + plan.responses[k].column + " " +
              FormatNumber(level.shift_percent[k], 3) + " % [" + FormatNumber(level.shift_low_percent[k], 3) + ", " +
              FormatNumber(level.shift_high_percent[k], 3) + "] " + std::string(calibration::VerdictName(level.shift_verdict[k])) +
              " +-" + FormatNumber(plan.responses[k].Tolerance(plan.tolerance_percent)) + " %";
    text += "\n";
  }
  return text;
}

// Mean and range of the packings' solid fraction and bonds per particle over a round's runs:
// the pellets a round rests on, stated with every result.
static nlohmann::json PackingJson(const RoundResult& r) {
  nlohmann::json j = nlohmann::json::object();
  for (const char* metric : {"solid_fraction", "bonds_per_particle"}) {
    constexpr double kInf = std::numeric_limits<double>::infinity();
    double sum = 0.0, lo = kInf, hi = -kInf;
    int n = 0;
    for (const auto* runs : {&r.design_runs, &r.level_runs, &r.verification_runs, &r.confirmation_runs})
      for (const RunRecord& run : *runs) {
        const auto it = run.metrics_si.find(metric);
        if (it == run.metrics_si.end() || !std::isfinite(it->second)) continue;
        sum += it->second;
        lo = std::min(lo, it->second);
        hi = std::max(hi, it->second);
        ++n;
      }
    j[metric] = n == 0 ? nlohmann::json(nullptr)
                       : nlohmann::json{{"mean", sum / n}, {"min", lo}, {"max", hi}, {"runs", n}};
  }
  return j;
}

// With common packings, per response: the between-packing (block) SD and the residual SD of
// the design runs, in the response's report unit, and the level correction at the centre.
static nlohmann::json PackingBlocksJson(const RoundResult& r, const calibration::CampaignPlan& plan) {
  nlohmann::json j = nlohmann::json::object();
  for (std::size_t k = 0; k < r.blocks.size() && k < plan.responses.size(); ++k) {
    const calibration::PackingBlocks& b = r.blocks[k];
    j[plan.responses[k].column] = {{"points", b.points},
                                   {"packings", b.packings},
                                   {"block_sd", FiniteOrNullJson(b.block_sd)},
                                   {"residual_sd", FiniteOrNullJson(b.residual_sd)},
                                   {"fitted_centre", FiniteOrNullJson(b.fitted_centre)},
                                   {"level_pellets", b.level_pellets},
                                   {"level_mean", FiniteOrNullJson(b.level_mean)},
                                   {"level_shift", b.level_shift},
                                   {"unit", std::string(plan.responses[k].metric->report_unit)}};
  }
  return j;
}

// "hardness_N: between packings SD 0.42, residual SD 0.05, level +0.1 from 30 pellets" per
// response of a round with common packings; "" otherwise.
std::string PackingBlocksText(const RoundResult& r, const calibration::CampaignPlan& plan) {
  if (r.common_packings <= 0) return "";
  std::string text = "design points on " + std::to_string(r.common_packings) + " common packings;";
  for (std::size_t k = 0; k < r.blocks.size() && k < plan.responses.size(); ++k) {
    const calibration::PackingBlocks& b = r.blocks[k];
    auto num = [](double v) { return std::isfinite(v) ? FormatNumber(v, 3) : std::string("-"); };
    text += std::string(k ? "," : "") + " " + plan.responses[k].column + " between-packing SD " + num(b.block_sd) +
            ", residual SD " + num(b.residual_sd);
    if (b.level_pellets > 0)
      text += ", level " + std::string(b.level_shift >= 0 ? "+" : "") + num(b.level_shift) + " from " +
              std::to_string(b.level_pellets) + " pellets at the centre";
  }
  return text;
}

std::string DecisionText(const RoundResult& round, const calibration::CampaignPlan& plan) {
  std::string text = OutcomeText(round, plan);
  auto futile = [&](const std::string& column, const char* what, std::size_t pellets) {
    if (column.empty()) return;
    if (std::isfinite(round.futile_power)) {
      text += "; " + std::string(what) + " stopped after " + std::to_string(pellets) + " pellets: were its deltas the truth, " +
              std::to_string(plan.PelletCap()) + " pellets would certify it with a chance of " +
              FormatNumber(100 * round.futile_power, 2) + " % (futility_power " + FormatNumber(plan.futility_power) +
              "; " + column + " the least likely)";
      return;
    }
    text += "; " + std::string(what) + " stopped after " + std::to_string(pellets) + " pellets: even " +
            std::to_string(plan.PelletCap()) + " could not bring " + column +
            " inside the tolerance (futility_stop)";
  };
  futile(round.verification_futile, "verification", round.verification_runs.size());
  futile(round.confirmation_futile, "confirmation", round.confirmation_runs.size());
  if (const calibration::FailedRuns failed = round.FailedPellets(); failed.count > 0)
    text += "; " + std::to_string(failed.count) + " pellet" + (failed.count == 1 ? "" : "s") +
            " did not complete and " + (failed.count == 1 ? "is" : "are") + " left out of the means (first: " +
            failed.first + ")";
  if (round.quasi_static_reruns > 0)
    text += "; " + std::to_string(round.quasi_static_reruns) +
            " runs failed the quasi-static check and were repeated on the same packing at a lower plate speed";
  if (round.common_packings > 0) text += "; " + PackingBlocksText(round, plan);
  return text;
}

std::string MoistureMessage(const MoistureResult& m, const calibration::CampaignPlan& plan) {
  switch (m.status) {
    case calibration::MoistureStatus::kVerified:
      return "verified in round " + std::to_string(m.Chosen().round);
    case calibration::MoistureStatus::kUnreachable:
      return "the targets lie outside what the designs reached; the closest point is reported, not confirmed";
    case calibration::MoistureStatus::kUndecided:
    {
      const RoundResult& r = m.Chosen();
      const std::string& futile = r.confirmation_futile.empty() ? r.verification_futile : r.confirmation_futile;
      return "undecided: the best round's intervals straddle the " + ToleranceText(plan) + " tolerance (" +
             (futile.empty()                   ? std::string("more pellets needed: raise max_replicates")
              : std::isfinite(r.futile_power) ? "stopped early: " + std::to_string(plan.PelletCap()) +
                                                    " pellets were unlikely to bring " + futile + " inside"
                                              : "stopped early: even " + std::to_string(plan.PelletCap()) +
                                                    " pellets could not bring " + futile + " inside") +
             "); reported, not confirmed";
    }
    case calibration::MoistureStatus::kNotVerified:
      if (m.Chosen().decision.pellets_failed)
        return "pellets of the best round did not complete (" + VerdictFailure(m.Chosen()) +
               "): the model leaves its range there; reported, not confirmed";
      if (m.Chosen().decision.quasi_static_failed)
        return "the best round's pellets failed the quasi-static check (docs/dem.md): slow the plate or lower "
               "the mass scaling; reported, not confirmed";
      break;
  }
  return "no round met the " + ToleranceText(plan) +
         " tolerance; the round whose worst delta is the smallest fraction of its band is reported, not confirmed";
}

std::string ToleranceText(const calibration::CampaignPlan& plan) {
  std::string own;
  for (const auto& r : plan.responses)
    if (r.matched() && r.Tolerance(plan.tolerance_percent) != plan.tolerance_percent)
      own += (own.empty() ? "" : ", ") + r.column + " " + FormatNumber(r.Tolerance(plan.tolerance_percent)) + " %";
  return FormatNumber(plan.tolerance_percent) + " %" + (own.empty() ? "" : " (" + own + ")");
}

std::string VerdictIntervalText(const calibration::CampaignPlan& plan) {
  const double verdict = plan.VerdictConfidence();
  if (plan.verification == calibration::VerificationRule::kSpend)
    return FormatNumber(100 * verdict, 4) + " % interval; " + FormatNumber(100 * plan.confidence) +
           " % over all rounds and looks";
  return FormatNumber(100 * plan.confidence) + " % interval" +
         (verdict != plan.confidence ? "; confirmed at " + FormatNumber(100 * verdict, 4) + " %" : std::string());
}

namespace {
// The runs of a round with their responses and, given `coded` (one row per run), coded points.
nlohmann::json RunsToJson(const std::vector<RunRecord>& runs, const Eigen::MatrixXd* coded,
                          const calibration::CampaignPlan& plan) {
  nlohmann::json list = nlohmann::json::array();
  for (std::size_t i = 0; i < runs.size(); ++i) {
    nlohmann::json run;
    run["key"] = runs[i].key;
    if (coded) {
      const auto row = static_cast<Eigen::Index>(i);
      run["coded"] = nlohmann::json::array();
      for (Eigen::Index f = 0; f < coded->cols(); ++f) run["coded"].push_back((*coded)(row, f));
    }
    for (const auto& resp : plan.responses) run[resp.column] = FiniteOrNull(calibration::MetricValue(runs[i], resp));
    list.push_back(run);
  }
  return list;
}
}  // namespace

nlohmann::json MoistureResultToJson(const MoistureResult& m, const calibration::CampaignPlan& plan, bool full) {
  nlohmann::json j;
  j["moisture_pct"] = m.moisture_pct;
  j["status"] = std::string(calibration::MoistureStatusName(m.status));
  j["message"] = MoistureMessage(m, plan);
  if (m.chosen_round >= 0) {
    const RoundResult& r = m.Chosen();
    nlohmann::json params, coded, predicted, verified, delta, delta_interval, measured;
    for (std::size_t f = 0; f < plan.factors.size(); ++f) {
      params[std::string(plan.factors[f]->report_name)] = r.chosen_actual[f];
      coded[calibration::CodedName(f)] = r.search.best.x[static_cast<Eigen::Index>(f)];
    }
    for (std::size_t k = 0; k < plan.responses.size(); ++k) {
      const auto& name = plan.responses[k].column;
      const calibration::ResponseStats& s = r.responses[k];
      predicted[name] = FiniteOrNull(s.predicted);
      verified[name] = {{"mean", FiniteOrNull(s.mean)}, {"sd", FiniteOrNull(s.sd)}, {"n", s.n}};
      delta[name] = FiniteOrNull(s.delta_percent);
      delta_interval[name] = {{"signed", FiniteOrNull(s.delta_signed_percent)},
                              {"low", FiniteOrNull(s.delta_low_percent)},
                              {"high", FiniteOrNull(s.delta_high_percent)},
                              {"verdict", std::string(calibration::VerdictName(s.verdict))},
                              {"tolerance_percent", plan.responses[k].Tolerance(plan.tolerance_percent)},
                              {"matched", plan.responses[k].matched()}};
      measured[name] = {{"mean", FiniteOrNull(s.measured)}, {"sd", FiniteOrNull(s.measured_sd)}};
    }
    j["round"] = r.round;
    j["parameters"] = params;
    j["coded"] = coded;
    j["predicted"] = predicted;
    j["verified"] = verified;
    j["measured"] = measured;
    j["delta_percent"] = delta;
    // The interval at `confidence` of the signed delta from the pellets the verdict rests on
    // (the confirmation pellets when the round was confirmed).
    j["delta_interval_percent"] = delta_interval;
    // The confirmation's looks are Bonferroni-corrected (CampaignPlan::LookConfidence).
    j["confidence"] = plan.LookConfidence(!r.confirmation_runs.empty());
    j["tolerance_percent"] = plan.tolerance_percent;
    j["confirmed_on_fresh_seeds"] = !r.confirmation_runs.empty();
    j["verification_rule"] = plan.verification == calibration::VerificationRule::kSpend ? "spend" : "confirm";
    j["solutions_not_unique"] = r.search.solutions_not_unique;
    j["selection_rule"] = r.search.selection_rule;
    j["search_status"] = optimize::SearchStatusName(r.search.status);
  }
  j["rounds_run"] = m.rounds.size();
  j["runs"] = m.runs;
  j["wall_s"] = m.wall_s;
  nlohmann::json decisions = nlohmann::json::array();
  for (const auto& r : m.rounds)
    decisions.push_back({{"round", r.round}, {"verified", r.verified()},
                         {"outcome", std::string(calibration::RoundOutcomeName(r.decision.outcome))},
                         {"search_status", optimize::SearchStatusName(r.search.status)},
                         {"design_run_count", r.design_runs.size()}, {"pooled_run_count", r.pooled_runs.size()},
                         {"level_run_count", r.level_runs.size()},
                         {"secant", r.secant},
                         {"verification_run_count", r.verification_runs.size()},
                         {"confirmation_run_count", r.confirmation_runs.size()},
                         {"quasi_static_failures", {{"design", calibration::CountQuasiStaticFailures(r.design_runs)},
                                                    {"level", calibration::CountQuasiStaticFailures(r.level_runs)},
                                                    {"verification", calibration::CountQuasiStaticFailures(r.verification_runs)},
                                                    {"confirmation", calibration::CountQuasiStaticFailures(r.confirmation_runs)}}},
                         {"quasi_static_reruns", r.quasi_static_reruns},
                         {"failed_pellets", r.FailedPellets().count},
                         {"common_packings", r.common_packings},
                         {"packing_blocks", PackingBlocksJson(r, plan)},
                         {"packing", PackingJson(r)},
                         {"decision", DecisionText(r, plan)}});
  j["round_decisions"] = decisions;
  if (full) {
    nlohmann::json rounds = nlohmann::json::array();
    for (const auto& r : m.rounds) {
      nlohmann::json rj;
      rj["round"] = r.round;
      nlohmann::json levels = nlohmann::json::object();
      for (std::size_t f = 0; f < plan.factors.size(); ++f)
        levels[std::string(plan.factors[f]->report_name)] = {{"centre", r.levels[f].centre}, {"step", r.levels[f].step}};
      rj["levels"] = levels;
      rj["design_runs"] = RunsToJson(r.design_runs, &r.coded, plan);
      rj["pooled_runs"] = RunsToJson(r.pooled_runs, &r.pooled_coded, plan);
      rj["level_runs"] = RunsToJson(r.level_runs, nullptr, plan);
      nlohmann::json models = nlohmann::json::array();
      for (const auto& model : r.models) models.push_back(FitReportToJson(model, ActualCoding{}));
      rj["models"] = models;
      rj["search"] = {{"status", optimize::SearchStatusName(r.search.status)},
                      {"message", r.search.message},
                      {"solutions_not_unique", r.search.solutions_not_unique},
                      {"selection_rule", r.search.selection_rule},
                      {"x", std::vector<double>(r.search.best.x.data(), r.search.best.x.data() + r.search.best.x.size())},
                      {"alternatives", r.search.alternatives.size()}};
      rj["verification_runs"] = RunsToJson(r.verification_runs, nullptr, plan);
      rj["confirmation_runs"] = RunsToJson(r.confirmation_runs, nullptr, plan);
      rj["verified"] = r.verified();
      rj["outcome"] = std::string(calibration::RoundOutcomeName(r.decision.outcome));
      rj["decision"] = DecisionText(r, plan);
      rounds.push_back(rj);
    }
    j["rounds"] = rounds;
  }
  return j;
}

}  // namespace pelletcal::cli
