#include "campaign.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "common.h"
#include "fit_report.h"
#include "mpi_runs.h"
#include "pelletcal/doe/design.h"

namespace pelletcal::cli {
namespace {

using Clock = std::chrono::steady_clock;

std::uint64_t SplitMix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// Packing seed of one run: a hash of the campaign seed and the run's place in the campaign,
// so every run (and every replicate) has its own pellet and a rerun reproduces it.
std::uint64_t RunSeed(std::uint64_t campaign_seed, int moisture, int round, int kind, int index) {
  std::uint64_t h = SplitMix(campaign_seed);
  h = SplitMix(h ^ static_cast<std::uint64_t>(moisture));
  h = SplitMix(h ^ static_cast<std::uint64_t>(round));
  h = SplitMix(h ^ static_cast<std::uint64_t>(kind));
  h = SplitMix(h ^ static_cast<std::uint64_t>(index));
  return h & 0x7fffffffffffffffULL;  // the configuration stores seeds as signed 64-bit
}

doe::Design MakeDesign(const CampaignConfig& config, const std::array<FactorLevels, kNumCalibrationFactors>& levels) {
  doe::CcdOptions ccd;
  ccd.num_factors = kNumCalibrationFactors;
  ccd.centre_points = config.centre_points;
  if (config.alpha == "rotatable") {
    ccd.alpha_rule = doe::AlphaRule::kRotatable;
  } else if (config.alpha == "face") {
    ccd.alpha_rule = doe::AlphaRule::kFaceCentred;
  } else {
    ccd.alpha_rule = doe::AlphaRule::kCustom;
    char* end = nullptr;
    ccd.alpha = std::strtod(config.alpha.c_str(), &end);
    if (end == config.alpha.c_str() || *end != '\0')
      throw UserError(config.source + ": campaign.alpha = '" + config.alpha + "' must be rotatable, face or a number");
  }
  std::string error;
  if (!ccd.IsValid(&error)) throw UserError(config.source + ": " + error);
  std::vector<doe::Factor> factors;
  for (int f = 0; f < kNumCalibrationFactors; ++f)
    factors.push_back(doe::FactorFromCentreStep("X" + std::to_string(f + 1), "", levels[static_cast<std::size_t>(f)].centre,
                                                levels[static_cast<std::size_t>(f)].step));
  return doe::MakeCentralComposite(ccd, factors);
}

void CheckPositive(const doe::Design& design, int moisture, const std::string& source) {
  const Eigen::MatrixXd actual = design.Actual();
  for (Eigen::Index r = 0; r < actual.rows(); ++r)
    for (Eigen::Index f = 0; f < actual.cols(); ++f)
      if (!(actual(r, f) > 0.0))
        throw UserError(source + ": moisture " + std::to_string(moisture) + " %: factor " +
                        CalibrationFactorNames()[static_cast<std::size_t>(f)] + " = " + FormatNumber(actual(r, f)) +
                        " at design point " + std::to_string(r + 1) + " (X" + std::to_string(f + 1) + " = " +
                        FormatNumber(design.coded(r, f), 4) + ") must be > 0; reduce the step or raise the centre");
}

SimulateInputs RunInputs(const CampaignConfig& config, const std::array<double, kNumCalibrationFactors>& actual,
                         std::uint64_t seed) {
  SimulateInputs inputs = config.simulation;
  const double values[kNumCalibrationFactors] = {actual[0], actual[1], actual[2]};
  inputs.calibration_given = true;
  inputs.calibration = ToCalibrationFactors(values);
  inputs.simulation.bond = core::ToBondParameters(inputs.calibration, inputs.simulation.bond);
  inputs.simulation.pellet.seed = seed;
  inputs.simulation.pellet.loading = config.loading;
  return inputs;
}

struct PlannedRun {
  std::string key;
  SimulateInputs inputs;
};

std::string FormatDuration(double s) {
  char buffer[32];
  const long t = std::lround(s);
  if (t >= 3600) std::snprintf(buffer, sizeof buffer, "%ldh%02ldm", t / 3600, (t / 60) % 60);
  else if (t >= 60) std::snprintf(buffer, sizeof buffer, "%ldm%02lds", t / 60, t % 60);
  else std::snprintf(buffer, sizeof buffer, "%lds", t);
  return buffer;
}

class Runner {
 public:
  Runner(const CampaignConfig& config, const CampaignOptions& options, CampaignResult& result, int planned_total)
      : config_(config), options_(options), result_(result), planned_total_(planned_total), start_(Clock::now()) {
    if (!options_.archive_path.empty()) {
      const std::string journal = JournalDirFor(options_.archive_path);
      std::filesystem::create_directories(journal);
      // A run or archive killed while being written leaves only its temporary file: discard it.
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
    std::ifstream in(config_.source);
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
  std::vector<RunRecord> Run(const std::vector<PlannedRun>& plan) {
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
      if (std::filesystem::exists(path) && LoadRun(path, plan[i].key, &records[i])) {
        Finished(records[i]);
        continue;
      }
      remote.push_back({plan[i].key, path, SimulateInputsToToml(plan[i].inputs)});
      remote_index.push_back(i);
    }
    std::string failure;
    RunOnWorkers(
        remote,
        [&](std::size_t k, const std::string& error) {
          const std::size_t i = remote_index[k];
          if (!error.empty() || !LoadRun(remote[k].journal_path, plan[i].key, &records[i])) {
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

  void RecordDecisions(int moisture, const nlohmann::json& document) {
    std::lock_guard<std::mutex> lock(archive_mutex_);
    archive_.decisions["moisture_" + std::to_string(moisture)] = document;
  }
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
  void AddPlanned(int n) { planned_total_ += n; }

 private:
  void EndBatch(const std::string& failure) {
    ClearProgress();
    if (!failure.empty()) {
      if (failure_is_user_error_) throw UserError(failure);
      throw std::runtime_error(failure);
    }
    if (InterruptRequested()) {
      SaveArchive(true);
      throw UserError("interrupted: " + std::to_string(done_) +
                      " finished runs are kept in the journal; run the same command again to resume");
    }
  }

  // Journal file of a run: the key plus a hash of every resolved input and the version.
  std::string JournalPath(const PlannedRun& run) const {
    const std::string hash = HashText(SimulateInputsToToml(run.inputs) + "\nprogram_version = " + kProgramVersion +
                                      "\nengine = " + PELLETCAL_ENGINE_HASH);
    return JournalDirFor(options_.archive_path) + "/" + run.key + "-" + hash + ".h5";
  }

  RunRecord RunOne(const PlannedRun& run) {
    std::string path;
    if (!options_.archive_path.empty()) {
      path = JournalPath(run);
      RunRecord resumed;
      if (std::filesystem::exists(path) && LoadRun(path, run.key, &resumed)) return resumed;
    }
    core::RunCallbacks callbacks;
    callbacks.should_cancel = [] { return InterruptRequested(); };
    core::SimulationResult result = core::RunTpaSimulation(run.inputs.simulation, callbacks);
    // The metrics follow the configuration's [analysis] options (averaging window, areas).
    if (result.status == core::RunStatus::kCompleted) result.tpa = AnalyzeSimulatedCurve(run.inputs, result);
    if (result.status == core::RunStatus::kCancelled) return RunRecord{};
    if (result.status == core::RunStatus::kInvalidConfig) throw UserError(result.message);
    if (path.empty()) {
      return RecordFromResult(run.key, "(memory)", result);  // no archive: kept in memory only
    }
    return StoreRun(path, run.key, run.inputs, result);
  }

  void Finished(const RunRecord& r) {
    ++done_;
    if (r.resumed) ++result_.runs_resumed;
    else ++result_.runs_simulated;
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
    if (!options_.show_progress) return;
    const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
    const int simulated = result_.runs_simulated;
    std::string eta = "--";
    if (simulated > 0) {
      const double per_run = elapsed / simulated;
      eta = FormatDuration(per_run * std::max(0, planned_total_ - done_) / std::max(1, options_.jobs));
    }
    std::fprintf(stderr, "\rcalibrate: runs %d/%d (%d resumed)  elapsed %s  ETA %s   ", done_, planned_total_,
                 result_.runs_resumed, FormatDuration(elapsed).c_str(), eta.c_str());
    std::fflush(stderr);
    drawn_ = true;
  }
  void ClearProgress() {
    if (drawn_) std::fprintf(stderr, "\r%78s\r", "");
    drawn_ = false;
  }

  const CampaignConfig& config_;
  const CampaignOptions& options_;
  CampaignResult& result_;
  int planned_total_ = 0;
  int done_ = 0;
  bool failure_is_user_error_ = false;
  bool drawn_ = false;
  Clock::time_point start_;
  Clock::time_point last_save_{};
  double last_save_s_ = 0.0;  // duration of the last archive rebuild
  std::mutex archive_mutex_;
  ArchiveContents archive_;
};

double MetricValue(const RunRecord& r, const ResponseMapping& m) {
  const auto it = r.metrics_si.find(std::string(m.metric->name));
  return it == r.metrics_si.end() ? fit::kNaN : it->second * m.metric->report_scale;
}

const MeasuredRow& Measured(const std::vector<MeasuredRow>& rows, int moisture) {
  for (const auto& r : rows)
    if (r.moisture_pct == moisture) return r;
  throw UserError("no measurements for moisture " + std::to_string(moisture) + " %");
}

}  // namespace

void ValidateCampaign(const CampaignConfig& config, const std::vector<MeasuredRow>& measured,
                      const std::vector<int>& moistures) {
  for (int m : moistures) {
    Measured(measured, m);
    CheckPositive(MakeDesign(config, config.LevelsFor(m)), m, config.source);
  }
  for (const auto& r : config.responses) {
    const auto underscore = r.column.rfind('_');
    const std::string unit = underscore == std::string::npos ? "" : r.column.substr(underscore + 1);
    if (r.metric->report_unit != "-" && unit != r.metric->report_unit)
      throw UserError(config.source + ": responses." + r.column + " is matched to metric '" +
                      std::string(r.metric->name) + "' reported in " + std::string(r.metric->report_unit) +
                      "; name the measured column with that unit (e.g. " + r.column.substr(0, underscore) + "_" +
                      std::string(r.metric->report_unit) + ")");
  }
}

CampaignResult RunCampaign(const CampaignConfig& config, const std::vector<MeasuredRow>& measured,
                           const CampaignOptions& options) {
  const auto start = Clock::now();
  std::vector<int> moistures = options.moistures;
  if (moistures.empty())
    for (const auto& r : measured) moistures.push_back(r.moisture_pct);
  ValidateCampaign(config, measured, moistures);

  InterruptGuard guard;
  CampaignResult result;
  const int design_runs = MakeDesign(config, config.default_levels).NumRuns();
  Runner runner(config, options, result, static_cast<int>(moistures.size()) * (design_runs + config.replicates));

  for (int moisture : moistures) {
    const MeasuredRow& target = Measured(measured, moisture);
    const auto moisture_start = Clock::now();
    MoistureResult mr;
    mr.moisture_pct = moisture;
    auto levels = config.LevelsFor(moisture);
    double best_score = 1e300;
    // Every finished run of this moisture content with its factor settings (actual units).
    struct EarlierRun {
      std::array<double, kNumCalibrationFactors> actual;
      RunRecord run;
    };
    std::vector<EarlierRun> earlier;
    for (int round = 1; round <= config.max_rounds; ++round) {
      if (round > 1) runner.AddPlanned(design_runs + config.replicates);
      RoundResult rr;
      rr.round = round;
      rr.levels = levels;
      const doe::Design design = MakeDesign(config, levels);
      CheckPositive(design, moisture, config.source);
      rr.coded = design.coded;
      const Eigen::MatrixXd actual = design.Actual();

      // 1-2. The design runs, each with its own packing seed.
      std::vector<PlannedRun> plan;
      for (Eigen::Index r = 0; r < actual.rows(); ++r) {
        char key[64];
        std::snprintf(key, sizeof key, "m%02d-r%d-design-%02d", moisture, round, static_cast<int>(r + 1));
        plan.push_back({key, RunInputs(config, {actual(r, 0), actual(r, 1), actual(r, 2)},
                                       RunSeed(config.seed, moisture, round, 0, static_cast<int>(r)))});
      }
      rr.design_runs = runner.Run(plan);
      for (const auto& run : rr.design_runs)
        if (!run.ok)
          throw std::runtime_error("moisture " + std::to_string(moisture) + " %: run " + run.key + " failed: " + run.message);

      // Earlier runs inside this round's design sphere are more observations of the same
      // response there: the previous verification pellets sit exactly at the new centre, so
      // pooling them pins the surface down where the search will look (the packing scatter of
      // a coarse pellet makes single runs noisy).
      std::vector<std::array<double, kNumCalibrationFactors>> pooled_points;
      if (config.pool_earlier_runs) {
        for (const auto& e : earlier) {
          // A run with an undefined matched response would make the search's fits fail; it
          // stays out of the pool. (Undefined reported-only responses are skipped per fit below.)
          bool finite = true;
          for (const auto& resp : config.responses)
            if (resp.weight > 0) finite = finite && std::isfinite(MetricValue(e.run, resp));
          if (!finite) continue;
          std::array<double, kNumCalibrationFactors> x{};
          double norm2 = 0.0;
          for (std::size_t f = 0; f < x.size(); ++f) {
            x[f] = design.factors[f].ToCoded(e.actual[f]);
            norm2 += x[f] * x[f];
          }
          if (std::sqrt(norm2) <= design.alpha * (1.0 + 1e-9)) {
            pooled_points.push_back(x);
            rr.pooled_runs.push_back(e.run);
          }
        }
      }
      rr.pooled_coded.resize(static_cast<Eigen::Index>(pooled_points.size()), kNumCalibrationFactors);
      for (std::size_t i = 0; i < pooled_points.size(); ++i)
        for (int f = 0; f < kNumCalibrationFactors; ++f)
          rr.pooled_coded(static_cast<Eigen::Index>(i), f) = pooled_points[i][static_cast<std::size_t>(f)];
      for (Eigen::Index r = 0; r < actual.rows(); ++r)
        earlier.push_back({{actual(r, 0), actual(r, 1), actual(r, 2)}, rr.design_runs[static_cast<std::size_t>(r)]});

      // 3. Second-order models of every response: this round's design runs, then the pooled
      // runs for which the response is defined.
      fit::FitOptions fit_options;
      std::vector<optimize::NamedResponse> surfaces;
      std::vector<optimize::Target> targets;
      for (const auto& resp : config.responses) {
        std::vector<Eigen::Index> pooled_rows;
        for (std::size_t r = 0; r < rr.pooled_runs.size(); ++r)
          if (std::isfinite(MetricValue(rr.pooled_runs[r], resp))) pooled_rows.push_back(static_cast<Eigen::Index>(r));
        const Eigen::Index n_design = rr.coded.rows();
        const Eigen::Index n_fit = n_design + static_cast<Eigen::Index>(pooled_rows.size());
        Eigen::MatrixXd fit_coded(n_fit, kNumCalibrationFactors);
        Eigen::VectorXd y(n_fit);
        fit_coded.topRows(n_design) = rr.coded;
        for (Eigen::Index r = 0; r < n_design; ++r)
          y[r] = MetricValue(rr.design_runs[static_cast<std::size_t>(r)], resp);
        for (std::size_t i = 0; i < pooled_rows.size(); ++i) {
          const Eigen::Index row = n_design + static_cast<Eigen::Index>(i);
          fit_coded.row(row) = rr.pooled_coded.row(pooled_rows[i]);
          y[row] = MetricValue(rr.pooled_runs[static_cast<std::size_t>(pooled_rows[i])], resp);
        }
        fit::FitReport report = fit::FitResponseSurface(fit_coded, y, {"X1", "X2", "X3"}, resp.column, fit_options);
        if (!report.ok() && resp.weight == 0.0) {
          // A reported-only response (e.g. fracturability when nothing fractures) may be
          // undefined on some runs: it is reported as not fitted, the campaign goes on.
          rr.models.push_back(std::move(report));
          continue;
        }
        if (!report.ok())
          throw std::runtime_error("moisture " + std::to_string(moisture) + " %: cannot fit " + resp.column + ": " +
                                   report.message);
        if (resp.weight > 0) {
          surfaces.push_back({resp.column, report.model});
          optimize::Target t;
          t.response = resp.column;
          t.value = target.mean.at(resp.column);
          t.weight = resp.weight;
          targets.push_back(t);
        }
        rr.models.push_back(std::move(report));
      }

      // 4. Target search inside the design region.
      optimize::SearchOptions search;
      search.alpha = design.alpha;
      search.region = config.region == "sphere" ? optimize::Region::kBoxAndSphere : optimize::Region::kBox;
      search.seed = config.seed;
      rr.search = optimize::FindTargetSettings(surfaces, targets, search);
      if (rr.search.status == optimize::SearchStatus::kInvalidInput ||
          rr.search.status == optimize::SearchStatus::kFailure)
        throw std::runtime_error("moisture " + std::to_string(moisture) + " %: target search failed: " +
                                 rr.search.message);
      for (int f = 0; f < kNumCalibrationFactors; ++f)
        rr.chosen_actual[static_cast<std::size_t>(f)] =
            levels[static_cast<std::size_t>(f)].centre + levels[static_cast<std::size_t>(f)].step * rr.search.best.x[f];

      // 5. Verification with replicate pellets.
      std::vector<PlannedRun> verify;
      for (int rep = 0; rep < config.replicates; ++rep) {
        char key[64];
        std::snprintf(key, sizeof key, "m%02d-r%d-verify-%d", moisture, round, rep + 1);
        verify.push_back({key, RunInputs(config, rr.chosen_actual, RunSeed(config.seed, moisture, round, 1, rep))});
      }
      rr.verification_runs = runner.Run(verify);
      for (const auto& run : rr.verification_runs)
        if (!run.ok)
          throw std::runtime_error("moisture " + std::to_string(moisture) + " %: run " + run.key + " failed: " + run.message);
      for (const auto& run : rr.verification_runs) earlier.push_back({rr.chosen_actual, run});
      rr.verified = rr.search.status == optimize::SearchStatus::kMatched;
      double score = 0.0;
      for (std::size_t k = 0; k < config.responses.size(); ++k) {
        const auto& resp = config.responses[k];
        ResponseStats s;
        s.measured = target.mean.at(resp.column);
        if (target.sd.count(resp.column)) s.measured_sd = target.sd.at(resp.column);
        Eigen::VectorXd x = rr.search.best.x;
        s.predicted = rr.models[k].ok() ? rr.models[k].model.Predict(x) : fit::kNaN;
        const double n = static_cast<double>(rr.verification_runs.size());
        double sum = 0.0;
        for (const auto& run : rr.verification_runs) sum += MetricValue(run, resp);
        s.mean = sum / n;
        double squares = 0.0;  // two passes: no cancellation
        for (const auto& run : rr.verification_runs) squares += std::pow(MetricValue(run, resp) - s.mean, 2);
        s.sd = n > 1 ? std::sqrt(squares / (n - 1)) : fit::kNaN;
        s.delta_percent = 100.0 * std::abs(s.mean - s.measured) / s.measured;
        if (resp.weight > 0) {
          score = std::isfinite(s.delta_percent) ? std::max(score, s.delta_percent) : 1e300;
          if (!(s.delta_percent <= config.tolerance_percent)) rr.verified = false;
        }
        rr.responses.push_back(s);
      }

      // 6. Decide: accept, or re-centre (and shrink) around the best point.
      const bool unreachable = rr.search.status == optimize::SearchStatus::kUnreachable;
      if (score < best_score) {
        best_score = score;
        mr.chosen_round = static_cast<int>(mr.rounds.size());
      }
      if (rr.verified) {
        rr.decision = "verified: every matched response within " + FormatNumber(config.tolerance_percent) + " %";
        mr.chosen_round = static_cast<int>(mr.rounds.size());
      } else if (round < config.max_rounds) {
        auto next = levels;
        for (int f = 0; f < kNumCalibrationFactors; ++f) {
          auto& l = next[static_cast<std::size_t>(f)];
          l.centre = rr.chosen_actual[static_cast<std::size_t>(f)];
          if (!unreachable) l.step *= config.shrink;
          // Keep every design point positive: alpha * |step| < centre.
          const double limit = 0.9 * l.centre / design.alpha;
          if (std::abs(l.step) > limit) l.step = std::copysign(limit, l.step);
        }
        rr.decision = std::string(unreachable ? "target outside what the design reached" : "verification missed the tolerance") +
                      " (largest delta " + FormatNumber(score, 3) + " %): next round re-centred on the chosen point" +
                      (unreachable ? " with the same step" : ", step x " + FormatNumber(config.shrink));
        levels = next;
      } else {
        rr.decision = "verification missed the tolerance and no rounds are left";
      }
      mr.runs += static_cast<int>(rr.design_runs.size() + rr.verification_runs.size());
      mr.wall_s = std::chrono::duration<double>(Clock::now() - moisture_start).count();
      mr.rounds.push_back(std::move(rr));
      runner.RecordDecisions(moisture, MoistureResultToJson(mr, config, true));
      runner.SaveArchive(true);
      if (mr.rounds.back().verified) break;
    }
    mr.verified = mr.rounds[static_cast<std::size_t>(mr.chosen_round)].verified;
    const auto& chosen = mr.rounds[static_cast<std::size_t>(mr.chosen_round)];
    if (mr.verified) {
      mr.status = "verified";
      mr.message = "verified in round " + std::to_string(chosen.round);
    } else if (chosen.search.status == optimize::SearchStatus::kUnreachable) {
      mr.status = "unreachable";
      mr.message = "the targets lie outside what the designs reached; the closest point is reported, not confirmed";
    } else {
      mr.status = "not verified";
      mr.message = "no round met the " + FormatNumber(config.tolerance_percent) +
                   " % tolerance; the round with the smallest delta is reported, not confirmed";
    }
    mr.wall_s = std::chrono::duration<double>(Clock::now() - moisture_start).count();
    runner.RecordDecisions(moisture, MoistureResultToJson(mr, config, true));
    runner.SaveArchive(true);
    result.results.push_back(std::move(mr));
  }
  result.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

namespace {
// The runs of a round with their responses and, given `coded` (one row per run), coded points.
nlohmann::json RunsToJson(const std::vector<RunRecord>& runs, const Eigen::MatrixXd* coded, const CampaignConfig& config) {
  nlohmann::json list = nlohmann::json::array();
  for (std::size_t i = 0; i < runs.size(); ++i) {
    nlohmann::json run;
    run["key"] = runs[i].key;
    if (coded) {
      const auto row = static_cast<Eigen::Index>(i);
      run["coded"] = {(*coded)(row, 0), (*coded)(row, 1), (*coded)(row, 2)};
    }
    for (const auto& resp : config.responses) run[resp.column] = FiniteOrNull(MetricValue(runs[i], resp));
    list.push_back(run);
  }
  return list;
}
}  // namespace

nlohmann::json MoistureResultToJson(const MoistureResult& m, const CampaignConfig& config, bool full) {
  nlohmann::json j;
  j["moisture_pct"] = m.moisture_pct;
  j["status"] = m.status;
  j["message"] = m.message;
  if (m.chosen_round >= 0) {
    const RoundResult& r = m.rounds[static_cast<std::size_t>(m.chosen_round)];
    nlohmann::json params, coded, predicted, verified, delta, measured;
    for (int f = 0; f < kNumCalibrationFactors; ++f) {
      params[CalibrationFactorNames()[static_cast<std::size_t>(f)]] = r.chosen_actual[static_cast<std::size_t>(f)];
      coded["X" + std::to_string(f + 1)] = r.search.best.x[f];
    }
    for (std::size_t k = 0; k < config.responses.size(); ++k) {
      const auto& name = config.responses[k].column;
      const ResponseStats& s = r.responses[k];
      predicted[name] = FiniteOrNull(s.predicted);
      verified[name] = {{"mean", FiniteOrNull(s.mean)}, {"sd", FiniteOrNull(s.sd)}};
      delta[name] = FiniteOrNull(s.delta_percent);
      measured[name] = {{"mean", FiniteOrNull(s.measured)}, {"sd", FiniteOrNull(s.measured_sd)}};
    }
    j["round"] = r.round;
    j["parameters"] = params;
    j["coded"] = coded;
    j["predicted"] = predicted;
    j["verified"] = verified;
    j["measured"] = measured;
    j["delta_percent"] = delta;
    j["solutions_not_unique"] = r.search.solutions_not_unique;
    j["selection_rule"] = r.search.selection_rule;
    j["search_status"] = optimize::SearchStatusName(r.search.status);
  }
  j["rounds_run"] = m.rounds.size();
  j["runs"] = m.runs;
  j["wall_s"] = m.wall_s;
  nlohmann::json decisions = nlohmann::json::array();
  for (const auto& r : m.rounds)
    decisions.push_back({{"round", r.round}, {"verified", r.verified},
                         {"search_status", optimize::SearchStatusName(r.search.status)},
                         {"design_run_count", r.design_runs.size()}, {"pooled_run_count", r.pooled_runs.size()},
                         {"decision", r.decision}});
  j["round_decisions"] = decisions;
  if (full) {
    nlohmann::json rounds = nlohmann::json::array();
    for (const auto& r : m.rounds) {
      nlohmann::json rj;
      rj["round"] = r.round;
      nlohmann::json levels = nlohmann::json::object();
      for (int f = 0; f < kNumCalibrationFactors; ++f)
        levels[CalibrationFactorNames()[static_cast<std::size_t>(f)]] = {
            {"centre", r.levels[static_cast<std::size_t>(f)].centre}, {"step", r.levels[static_cast<std::size_t>(f)].step}};
      rj["levels"] = levels;
      rj["design_runs"] = RunsToJson(r.design_runs, &r.coded, config);
      rj["pooled_runs"] = RunsToJson(r.pooled_runs, &r.pooled_coded, config);
      nlohmann::json models = nlohmann::json::array();
      for (const auto& model : r.models) models.push_back(FitReportToJson(model, ActualCoding{}));
      rj["models"] = models;
      rj["search"] = {{"status", optimize::SearchStatusName(r.search.status)},
                      {"message", r.search.message},
                      {"solutions_not_unique", r.search.solutions_not_unique},
                      {"selection_rule", r.search.selection_rule},
                      {"x", {r.search.best.x[0], r.search.best.x[1], r.search.best.x[2]}},
                      {"alternatives", r.search.alternatives.size()}};
      rj["verification_runs"] = RunsToJson(r.verification_runs, nullptr, config);
      rj["verified"] = r.verified;
      rj["decision"] = r.decision;
      rounds.push_back(rj);
    }
    j["rounds"] = rounds;
  }
  return j;
}

std::vector<ParameterTrend> FitParameterTrends(const CampaignResult& result) {
  std::vector<ParameterTrend> trends;
  std::vector<double> m;
  std::vector<std::array<double, kNumCalibrationFactors>> p;
  for (const auto& r : result.results) {
    if (r.chosen_round < 0 || !r.verified) continue;  // only confirmed calibrations make a trend
    m.push_back(r.moisture_pct);
    p.push_back(r.rounds[static_cast<std::size_t>(r.chosen_round)].chosen_actual);
  }
  for (int f = 0; f < kNumCalibrationFactors; ++f) {
    ParameterTrend t;
    t.parameter = CalibrationFactorNames()[static_cast<std::size_t>(f)];
    for (double mm : m) t.based_on_moisture_pct.push_back(static_cast<int>(mm));
    const std::size_t n = m.size();
    if (n >= 2) {
      double mx = 0, my = 0;
      for (std::size_t i = 0; i < n; ++i) {
        mx += m[i];
        my += p[i][static_cast<std::size_t>(f)];
      }
      mx /= static_cast<double>(n);
      my /= static_cast<double>(n);
      double sxx = 0, sxy = 0, syy = 0;
      for (std::size_t i = 0; i < n; ++i) {
        const double dx = m[i] - mx, dy = p[i][static_cast<std::size_t>(f)] - my;
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
      }
      if (sxx > 0) {
        t.slope_per_pct = sxy / sxx;
        t.intercept = my - t.slope_per_pct * mx;
        t.r2 = syy > 0 ? sxy * sxy / (sxx * syy) : 1.0;
      }
    }
    trends.push_back(t);
  }
  return trends;
}

}  // namespace pelletcal::cli
