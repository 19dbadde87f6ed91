#include "pelletcal/calibration/campaign.h"

#include <Eigen/Dense>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "pelletcal/base/format.h"
#include "pelletcal/base/random.h"
#include "pelletcal/calibration/joint_loading.h"

namespace pelletcal::calibration {
namespace {

using Clock = std::chrono::steady_clock;

const MeasuredRow& Measured(const std::vector<MeasuredRow>& rows, int moisture) {
  for (const auto& r : rows)
    if (r.moisture_pct == moisture) return r;
  throw PlanError("no measurements for moisture " + std::to_string(moisture) + " %");
}

// "> 0", ">= 0 and <= 10": the range a factor's design points must lie in.
std::string RangeText(const CalibrationFactor& factor) {
  std::string text = std::string(factor.minimum_allowed ? ">= " : "> ") + base::SignificantNumber(factor.minimum);
  if (std::isfinite(factor.maximum)) text += " and <= " + base::SignificantNumber(factor.maximum);
  return text;
}

// Every design point physical before anything runs: each factor inside its range
// (CalibrationFactor::Physical), the run's whole configuration valid with them (a sub-model
// factor may be bound by other settings), and the run within the step limits at the slowest
// plate speed its quasi-static repeats may use (a stiffer bond or grain shortens the step).
void CheckPhysical(const CampaignPlan& plan, const doe::Design& design, int moisture) {
  const Eigen::MatrixXd actual = design.Actual();
  for (Eigen::Index r = 0; r < actual.rows(); ++r) {
    FactorValues values(static_cast<std::size_t>(actual.cols()));
    std::string point;
    for (Eigen::Index f = 0; f < actual.cols(); ++f) {
      const CalibrationFactor& factor = *plan.factors.at(static_cast<std::size_t>(f));
      values[static_cast<std::size_t>(f)] = actual(r, f);
      point += (point.empty() ? "" : ", ") + std::string(factor.report_name) + " = " + base::SignificantNumber(actual(r, f));
      if (!factor.Physical(actual(r, f)))
        throw PlanError(plan.source + ": moisture " + std::to_string(moisture) + " %: factor " +
                        std::string(factor.report_name) + " = " + base::SignificantNumber(actual(r, f)) +
                        " at design point " + std::to_string(r + 1) + " (" + CodedName(static_cast<std::size_t>(f)) +
                        " = " + base::SignificantNumber(design.coded(r, f), 4) + ") must be " + RangeText(factor) +
                        "; reduce the step or move the centre");
    }
    const std::string where =
        plan.source + ": moisture " + std::to_string(moisture) + " %: design point " + std::to_string(r + 1) + " (" + point + ")";
    // Every direction of a joint calibration: a radial stroke is a diameter's, an axial one a height's.
    std::vector<core::Loading> directions = plan.loadings;
    if (directions.empty()) directions.push_back(plan.SimulationFor(moisture).pellet.loading);
    for (core::Loading loading : directions) {
      core::SimulationConfig config = WithFactors(plan.factors, plan.SimulationFor(moisture), values);
      config.pellet.loading = loading;
      const std::string at = where + (plan.loadings.size() > 1 ? ", " + std::string(LoadingName(loading)) : std::string());
      std::string error;
      if (!config.IsValid(&error))
        throw PlanError(at + ": " + error + "; change the setting it names, or the factor's centre or step");
      if (plan.require_quasi_static)
        for (int k = 0; k < plan.quasi_static_reruns; ++k) config.tpa.plate_speed_m_s *= 0.5;
      error = core::CheckRunCost(config, core::EstimateRunCost(config));
      if (!error.empty())
        throw PlanError(at + (plan.require_quasi_static && plan.quasi_static_reruns > 0
                                  ? " at the slowest quasi-static repeat's plate speed: "
                                  : ": ") +
                        error);
    }
  }
}

PlannedRun MakeRun(const CampaignPlan& plan, int moisture, std::string key, const FactorValues& actual, std::uint64_t seed) {
  PlannedRun run{std::move(key), actual, WithFactors(plan.factors, plan.SimulationFor(moisture), actual)};
  run.config.pellet.seed = seed;
  return run;
}

// Run keys name the run's place: "m10-r1-design-07", "m10-r1-verify-3".
std::string DesignRunKey(int moisture, int round, int index) {
  char key[64];
  std::snprintf(key, sizeof key, "m%02d-r%d-design-%02d", moisture, round, index);
  return key;
}
// With common packings: point NN on packing S (1-based), "m10-r1-design-07-p2".
std::string CommonPackingRunKey(int moisture, int round, int point, int packing) {
  return DesignRunKey(moisture, round, point) + "-p" + std::to_string(packing);
}
// kind 1: verification pellets ("verify"), kind 2: confirmation pellets ("confirm").
std::string VerificationRunKey(int moisture, int round, int kind, int index) {
  char key[64];
  std::snprintf(key, sizeof key, "m%02d-r%d-%s-%d", moisture, round, kind == 1 ? "verify" : "confirm", index);
  return key;
}

// Level pellets at a round's centre (plan.level_pellets): "m10-r1-level-4".
std::string LevelRunKey(int moisture, int round, int index) {
  char key[64];
  std::snprintf(key, sizeof key, "m%02d-r%d-level-%d", moisture, round, index);
  return key;
}

void RequireOk(const std::vector<RunRecord>& runs, int moisture) {
  for (const auto& run : runs)
    if (!run.ok)
      throw std::runtime_error("moisture " + std::to_string(moisture) + " %: run " + run.key + " failed: " + run.message);
}

// Adds `shift` to the fitted surface's intercept (the surface the search and the predictions
// use, and its coefficient row); the ANOVA, fitted values and residuals stay those of the fit.
void ShiftIntercept(fit::FitReport& report, double shift) {
  for (std::size_t t = 0; t < report.model.terms.size(); ++t) {
    if (!report.model.terms[t].IsIntercept()) continue;
    report.model.coefficients[static_cast<Eigen::Index>(t)] += shift;
    if (t < report.coefficients.size()) {
      report.coefficients[t].estimate += shift;
      report.coefficients[t].ci_low += shift;
      report.coefficients[t].ci_high += shift;
    }
  }
}

// With common packings, the surface of one response with the packing as a block,
// y_ps = f(x_p) + b_s + e_ps. The design is a complete block design (every distinct point on
// every packing), so the block columns are orthogonal to the centred quadratic: fitting the
// quadratic to the runs with each packing's effect taken out (y_ps - mean of packing s + grand
// mean), with those k - 1 degrees of freedom absorbed, is the block model's fit: its slopes
// and curvatures (the same as the quadratic through the points' means), its residual and its
// pure error (the point x packing interaction). The shape is free of the packing effects; the
// level (intercept) carries their mean. The residual keeps the interaction: the packings
// differ in shape as well as in level (docs/calibrate.md), and a fit to the 15 means alone
// would hide that from its own residual. A point where the response is undefined on some
// packing is left out of this response's fit (the blocks stay complete).
fit::FitReport FitOnCommonPackings(const RoundResult& rr, const ResponseMapping& resp,
                                   const std::vector<std::string>& coded_names, PackingBlocks* blocks) {
  const int k = rr.common_packings;
  std::vector<Eigen::Index> complete;
  for (Eigen::Index p = 0; p < rr.design_points.rows(); ++p) {
    bool finite = true;
    for (int s = 0; s < k; ++s)
      finite = finite && std::isfinite(MetricValue(rr.design_runs[static_cast<std::size_t>(p * k + s)], resp));
    if (finite) complete.push_back(p);
  }
  const auto n = static_cast<Eigen::Index>(complete.size());
  Eigen::MatrixXd y(n, k), x(n * k, rr.design_points.cols());
  for (Eigen::Index i = 0; i < n; ++i)
    for (int s = 0; s < k; ++s) {
      x.row(i * k + s) = rr.design_points.row(complete[static_cast<std::size_t>(i)]);
      y(i, s) = MetricValue(rr.design_runs[static_cast<std::size_t>(complete[static_cast<std::size_t>(i)] * k + s)], resp);
    }
  *blocks = BlockScatter(y);
  Eigen::VectorXd adjusted(n * k);
  if (n > 0) {
    const Eigen::RowVectorXd packing_effect = y.colwise().mean().array() - y.mean();
    for (Eigen::Index i = 0; i < n; ++i)
      for (int s = 0; s < k; ++s) adjusted[i * k + s] = y(i, s) - packing_effect[s];
  }
  fit::FitOptions options;
  options.absorbed_df = k - 1;
  fit::FitReport report = fit::FitResponseSurface(x, adjusted, coded_names, resp.column, options);
  if (report.ok()) blocks->fitted_centre = report.model.Predict(Eigen::VectorXd::Zero(rr.design_points.cols()));
  return report;
}

// Today's fit (no common packings): the round's design runs and the pooled earlier runs for
// which the response is defined, every run one observation.
fit::FitReport FitOnOwnPackings(const RoundResult& rr, const ResponseMapping& resp,
                                const std::vector<std::string>& coded_names) {
  std::vector<Eigen::Index> pooled_rows;
  for (std::size_t r = 0; r < rr.pooled_runs.size(); ++r)
    if (std::isfinite(MetricValue(rr.pooled_runs[r], resp))) pooled_rows.push_back(static_cast<Eigen::Index>(r));
  const Eigen::Index n_design = rr.coded.rows();
  const Eigen::Index n_fit = n_design + static_cast<Eigen::Index>(pooled_rows.size());
  Eigen::MatrixXd fit_coded(n_fit, rr.coded.cols());
  Eigen::VectorXd y(n_fit);
  fit_coded.topRows(n_design) = rr.coded;
  for (Eigen::Index r = 0; r < n_design; ++r) y[r] = MetricValue(rr.design_runs[static_cast<std::size_t>(r)], resp);
  for (std::size_t i = 0; i < pooled_rows.size(); ++i) {
    const Eigen::Index row = n_design + static_cast<Eigen::Index>(i);
    fit_coded.row(row) = rr.pooled_coded.row(pooled_rows[i]);
    y[row] = MetricValue(rr.pooled_runs[static_cast<std::size_t>(pooled_rows[i])], resp);
  }
  return fit::FitResponseSurface(fit_coded, y, coded_names, resp.column, fit::FitOptions{});
}

// Second-order models of every response (FitOnOwnPackings, or with common packings
// FitOnCommonPackings, whose level at the centre is corrected with `centre_runs`, the earlier
// pellets at this round's centre, when there are any: CorrectedCentreLevel). Fills the
// surfaces and targets of the matched responses, and rr.blocks with common packings.
std::vector<fit::FitReport> FitRoundModels(RoundResult& rr, const CampaignPlan& plan, const MeasuredRow& target,
                                           int moisture, const std::vector<RunRecord>& centre_runs,
                                           std::vector<optimize::NamedResponse>* surfaces,
                                           std::vector<optimize::Target>* targets) {
  std::vector<std::string> coded_names;
  for (std::size_t f = 0; f < plan.factors.size(); ++f) coded_names.push_back(CodedName(f));
  std::vector<fit::FitReport> models;
  rr.blocks.clear();
  for (const auto& resp : plan.responses) {
    fit::FitReport report;
    if (rr.common_packings > 0) {
      PackingBlocks blocks;
      report = FitOnCommonPackings(rr, resp, coded_names, &blocks);
      std::vector<double> pellets;
      for (const RunRecord& run : centre_runs)
        if (const double v = MetricValue(run, resp); run.ok && std::isfinite(v)) pellets.push_back(v);
      if (report.ok() && !pellets.empty()) {
        double sum = 0.0;
        for (double v : pellets) sum += v;
        blocks.level_pellets = static_cast<int>(pellets.size());
        blocks.level_mean = sum / static_cast<double>(pellets.size());
        blocks.level_shift = CorrectedCentreLevel(blocks.fitted_centre, rr.common_packings, pellets) - blocks.fitted_centre;
        ShiftIntercept(report, blocks.level_shift);
      }
      rr.blocks.push_back(blocks);
    } else {
      report = FitOnOwnPackings(rr, resp, coded_names);
    }
    if (!report.ok() && !resp.matched()) {
      // A reported-only response (e.g. fracturability when nothing fractures) may be
      // undefined on some runs: it is reported as not fitted, the campaign goes on.
      models.push_back(std::move(report));
      continue;
    }
    if (!report.ok())
      throw std::runtime_error("moisture " + std::to_string(moisture) + " %: cannot fit " + resp.column + ": " + report.message);
    if (resp.matched()) {
      surfaces->push_back({resp.column, report.model});
      optimize::Target t;
      t.response = resp.column;
      t.value = target.mean.at(resp.column);
      t.weight = resp.weight;
      if (plan.search_in_band_units) {
        const double band = resp.Tolerance(plan.tolerance_percent) / plan.tolerance_percent;
        t.weight /= band * band;
      }
      targets->push_back(t);
    }
    models.push_back(std::move(report));
  }
  return models;
}

std::vector<ResponseStats> Matched(const std::vector<ResponseStats>& stats, const CampaignPlan& plan) {
  std::vector<ResponseStats> matched;
  for (std::size_t k = 0; k < plan.responses.size(); ++k)
    if (plan.responses[k].matched()) matched.push_back(stats[k]);
  return matched;
}

// Pellets at the chosen point, `replicates` at a time (seeds of `kind`, never used before),
// until every matched interval is decided or the cap is reached.
void VerifySequentially(const CampaignPlan& plan, const MeasuredRow& target, RoundResult& rr, int kind,
                        RunExecutor& executor, std::vector<RunRecord>* runs, std::vector<ResponseStats>* stats) {
  const int moisture = target.moisture_pct;
  const int cap = plan.PelletCap();
  for (;;) {
    std::vector<PlannedRun> batch;
    const int first = static_cast<int>(runs->size());
    for (int rep = first; rep < std::min(cap, first + plan.replicates); ++rep)
      batch.push_back(MakeRun(plan, moisture, VerificationRunKey(moisture, rr.round, kind, rep + 1), rr.chosen_actual,
                              RunSeed(plan.seed, moisture, rr.round, kind, rep)));
    if (batch.empty()) return;
    if (kind != 1 || !runs->empty()) executor.ExpectRuns(static_cast<int>(batch.size()));
    std::vector<RunRecord> done = RunQuasiStatic(plan, executor, std::move(batch), &rr.quasi_static_reruns);
    runs->insert(runs->end(), done.begin(), done.end());
    const double confidence = plan.LookConfidence(kind == 2);
    *stats = SummarizeVerification(*runs, plan.responses, target, rr.models, rr.search.best.x, confidence,
                                   plan.tolerance_percent);
    bool decided = true, outside = false;
    for (const ResponseStats& r : Matched(*stats, plan)) {
      decided = decided && r.verdict != Verdict::kUndecided;
      outside = outside || r.verdict == Verdict::kOutside;
    }
    // One interval wholly outside its band, or one pellet that did not complete, and the point
    // cannot pass whatever more pellets show: the round moves on with what it has.
    if (decided || outside || SummarizeFailedRuns(*runs).count > 0 || static_cast<int>(runs->size()) >= cap) return;
    if (plan.futility_stop) {
      for (std::size_t k = 0; k < plan.responses.size(); ++k)
        if (plan.responses[k].matched() && CannotBeCertified((*stats)[k], cap, confidence)) {
          (kind == 2 ? rr.confirmation_futile : rr.verification_futile) = plan.responses[k].column;
          return;
        }
      // Stochastic curtailment: stop when the cap is unlikely to certify the point even if the
      // current deltas are the truth. Stopping can only withhold a pass, never grant one, so it
      // costs no error; the round's pellets still give the next secant step its deltas.
      if (plan.futility_power > 0.0) {
        double power = 1.0, lowest = 1.0;
        std::string weakest;
        for (std::size_t k = 0; k < plan.responses.size(); ++k) {
          if (!plan.responses[k].matched()) continue;
          const double p = ConditionalPower((*stats)[k], cap, confidence);
          if (!std::isfinite(p)) continue;
          power *= p;
          if (p < lowest) lowest = p, weakest = plan.responses[k].column;
        }
        if (power < plan.futility_power && !weakest.empty()) {
          (kind == 2 ? rr.confirmation_futile : rr.verification_futile) = weakest;
          rr.futile_power = power;
          return;
        }
      }
    }
  }
}

// Relative deltas (mean - measured) / measured of the matched responses over the pellets at
// one point, and their standard errors (SD / sqrt(n) / measured; +inf with fewer than 2).
struct PointDeltas {
  Eigen::VectorXd e, se;
};
PointDeltas DeltasAt(const RoundResult& r, const CampaignPlan& plan, const MeasuredRow& target) {
  std::vector<double> e, se;
  for (const ResponseMapping& resp : plan.responses) {
    if (!resp.matched()) continue;
    std::vector<double> values;
    for (const auto* runs : {&r.verification_runs, &r.confirmation_runs})
      for (const RunRecord& run : *runs)
        if (const double v = MetricValue(run, resp); run.ok && std::isfinite(v)) values.push_back(v);
    const double measured = target.mean.at(resp.column);
    const fit::MeanInterval m = fit::ComputeMeanInterval(values, 0.95);
    e.push_back((m.mean - measured) / measured);
    se.push_back(m.n > 1 && std::isfinite(m.sd) ? m.sd / std::sqrt(m.n) / std::abs(measured)
                                                : std::numeric_limits<double>::infinity());
  }
  return {Eigen::Map<Eigen::VectorXd>(e.data(), static_cast<Eigen::Index>(e.size())),
          Eigen::Map<Eigen::VectorXd>(se.data(), static_cast<Eigen::Index>(se.size()))};
}

// Slopes of the matched responses' surfaces at coded `x`, relative to the targets (central
// differences of the quadratic, exact up to round-off).
Eigen::MatrixXd SurfaceJacobian(const std::vector<fit::FitReport>& models, const CampaignPlan& plan,
                                const MeasuredRow& target, const Eigen::VectorXd& x) {
  constexpr double h = 1e-3;
  std::vector<Eigen::RowVectorXd> rows;
  for (std::size_t k = 0; k < plan.responses.size(); ++k) {
    if (!plan.responses[k].matched()) continue;
    Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(x.size());
    const double measured = target.mean.at(plan.responses[k].column);
    for (Eigen::Index j = 0; j < x.size(); ++j) {
      Eigen::VectorXd up = x, down = x;
      up[j] += h;
      down[j] -= h;
      row[j] = (models[k].model.Predict(up) - models[k].model.Predict(down)) / (2.0 * h) / measured;
    }
    rows.push_back(row);
  }
  Eigen::MatrixXd b(static_cast<Eigen::Index>(rows.size()), x.size());
  for (std::size_t i = 0; i < rows.size(); ++i) b.row(static_cast<Eigen::Index>(i)) = rows[i];
  return b;
}

// A round of the secant refinement: the step from the last point, in the first round's coding.
void PlanSecantRound(const CampaignPlan& plan, const MeasuredRow& target, const RoundResult& first,
                     const RoundResult& previous, const Eigen::MatrixXd& jacobian, const PointDeltas& at_previous,
                     double alpha, RoundResult& rr) {
  rr.secant = true;
  rr.levels = first.levels;
  rr.coded.resize(0, static_cast<Eigen::Index>(plan.factors.size()));
  rr.pooled_coded.resize(0, static_cast<Eigen::Index>(plan.factors.size()));
  rr.models = first.models;
  const Eigen::VectorXd& from = previous.search.best.x;
  // Each matched delta in units of its own band: with more targets than factors the step is a
  // least-squares compromise, and a response judged within 30 % must not outweigh one within 5 %.
  Eigen::VectorXd band_weight(at_previous.e.size());
  {
    Eigen::Index r = 0;
    for (const ResponseMapping& resp : plan.responses)
      if (resp.matched()) band_weight[r++] = 1.0 / resp.Tolerance(plan.tolerance_percent);
  }
  const SecantStep step = SecantStepFrom(jacobian, from, at_previous.e, alpha, band_weight);
  const Eigen::VectorXd linear = at_previous.e + jacobian * (step.x - from);
  optimize::SearchResult& search = rr.search;
  search.status = step.fraction >= 1.0 - 1e-12 ? optimize::SearchStatus::kMatched : optimize::SearchStatus::kUnreachable;
  search.best.x = step.x;
  search.best.norm = step.x.norm();
  search.selection_rule =
      "secant: the minimum-norm step B s = -e from round " + std::to_string(previous.round) +
      "'s point on the relative deltas e of its pellets, B the first round's surface slopes there corrected by "
      "Broyden's update from each observed change of the means";
  std::string text = "secant step from round " + std::to_string(previous.round) + "'s point (X =";
  for (Eigen::Index j = 0; j < from.size(); ++j) text += " " + base::SignificantNumber(from[j], 4);
  text += ") to X =";
  for (Eigen::Index j = 0; j < step.x.size(); ++j) text += " " + base::SignificantNumber(step.x[j], 4);
  text += step.fraction < 1.0 ? " (" + base::SignificantNumber(100.0 * step.fraction, 3) +
                                    " % of the step: the region's edge; the linearised targets lie outside)"
                              : "";
  text += "; linearised deltas there:";
  Eigen::Index i = 0;
  for (const ResponseMapping& resp : plan.responses) {
    if (!resp.matched()) continue;
    const double measured = target.mean.at(resp.column);
    search.best.predicted.push_back(measured * (1.0 + linear[i]));
    search.best.relative_error.push_back(std::abs(linear[i]));
    text += " " + resp.column + " " + base::SignificantNumber(100.0 * linear[i], 3) + " % (from " +
            base::SignificantNumber(100.0 * at_previous.e[i], 3) + " %)";
    ++i;
  }
  search.message = text;
  search.best.matches = search.status == optimize::SearchStatus::kMatched;
}

MoistureResult CalibrateMoisture(const CampaignPlan& plan, const MeasuredRow& target, RunExecutor& executor,
                                 int runs_per_round) {
  const int moisture = target.moisture_pct;
  const auto start = Clock::now();
  MoistureResult mr;
  mr.moisture_pct = moisture;
  DesignLevels levels = plan.LevelsFor(moisture);
  double best_score = std::numeric_limits<double>::infinity();
  std::vector<EarlierRun> earlier;  // every finished run of this moisture content
  Eigen::MatrixXd jacobian;         // secant refinement: d(relative delta) / d(coded factor)
  PointDeltas last_deltas;          // at the last round's point
  for (int round = 1; round <= plan.max_rounds; ++round) {
    const bool secant = round > 1 && plan.refine == RefineMethod::kSecant;
    if (round > 1) executor.ExpectRuns(secant ? plan.replicates : runs_per_round);
    RoundResult rr;
    rr.round = round;
    rr.levels = levels;
    const doe::Design design = MakeRoundDesign(plan, secant ? mr.rounds.front().levels : levels);
    if (secant) {
      PlanSecantRound(plan, target, mr.rounds.front(), mr.rounds.back(), jacobian, last_deltas, design.alpha, rr);
      rr.chosen_actual = ClampToRanges(plan.factors, ToActual(design.factors, rr.search.best.x));
    } else {
      CheckPhysical(plan, design, moisture);
      rr.coded = design.coded;

      // 1-2. The design runs: each with its own packing seed, or (common packings) every
      // distinct design point on the same k packings of this round, seeds of their own kind so
      // they never coincide with a verification or confirmation pellet.
      std::vector<PlannedRun> batch;
      std::vector<FactorValues> design_actual;
      rr.common_packings = plan.common_packings;
      if (rr.common_packings > 0) {
        rr.design_points = DistinctDesignPoints(design.coded);
        rr.coded.resize(rr.design_points.rows() * rr.common_packings, design.coded.cols());
        for (Eigen::Index p = 0; p < rr.design_points.rows(); ++p)
          for (int s = 0; s < rr.common_packings; ++s) {
            rr.coded.row(p * rr.common_packings + s) = rr.design_points.row(p);
            design_actual.push_back(ToActual(design.factors, rr.design_points.row(p).transpose()));
            batch.push_back(MakeRun(plan, moisture, CommonPackingRunKey(moisture, round, static_cast<int>(p + 1), s + 1),
                                    design_actual.back(), RunSeed(plan.seed, moisture, round, kCommonPackingSeedKind, s)));
          }
      } else {
        for (Eigen::Index r = 0; r < design.coded.rows(); ++r) {
          design_actual.push_back(ToActual(design.factors, design.coded.row(r).transpose()));
          batch.push_back(MakeRun(plan, moisture, DesignRunKey(moisture, round, static_cast<int>(r + 1)),
                                  design_actual.back(), RunSeed(plan.seed, moisture, round, 0, static_cast<int>(r))));
        }
      }
      rr.design_runs = RunQuasiStatic(plan, executor, std::move(batch), &rr.quasi_static_reruns);
      RequireOk(rr.design_runs, moisture);

      // Earlier runs inside this round's design sphere are more observations of the same
      // response there: the previous verification pellets sit exactly at the new centre, so
      // pooling them pins the surface down where the search will look (the packing scatter of
      // a coarse pellet makes single runs noisy). With common packings, raw earlier runs
      // would bring packings of their own into a fit whose shape rests on sharing them: only
      // the earlier pellets at the centre enter, and only the surface's level.
      std::vector<RunRecord> centre_runs;
      if (plan.pool_earlier_runs) {
        PooledRuns pooled = PoolEarlierRuns(earlier, design, plan.responses);
        if (rr.common_packings > 0) {
          for (Eigen::Index i = 0; i < pooled.coded.rows(); ++i)
            if (pooled.coded.row(i).norm() <= 1e-9) centre_runs.push_back(pooled.runs[static_cast<std::size_t>(i)]);
          rr.pooled_coded.resize(0, design.coded.cols());
        } else {
          rr.pooled_runs = std::move(pooled.runs);
          rr.pooled_coded = std::move(pooled.coded);
        }
      } else {
        rr.pooled_coded.resize(0, design.coded.cols());
      }
      // A round without earlier pellets at its centre (round 1; every round without pooling)
      // would rest its surfaces' level on the k common packings alone, so fresh pellets there
      // set it (plan.level_pellets).
      if (rr.common_packings > 0 && centre_runs.empty() && plan.level_pellets > 0) {
        const FactorValues centre = ToActual(design.factors, Eigen::VectorXd::Zero(design.coded.cols()));
        std::vector<PlannedRun> level_batch;
        for (int i = 0; i < plan.level_pellets; ++i)
          level_batch.push_back(MakeRun(plan, moisture, LevelRunKey(moisture, round, i + 1), centre,
                                        RunSeed(plan.seed, moisture, round, kLevelPelletSeedKind, i)));
        if (round > 1) executor.ExpectRuns(plan.level_pellets);
        rr.level_runs = RunQuasiStatic(plan, executor, std::move(level_batch), &rr.quasi_static_reruns);
        centre_runs = rr.level_runs;
        for (const RunRecord& run : rr.level_runs) earlier.push_back({centre, run});
      }
      for (std::size_t r = 0; r < design_actual.size(); ++r) earlier.push_back({design_actual[r], rr.design_runs[r]});

      // 3. Response surfaces; 4. target search inside the design region.
      std::vector<optimize::NamedResponse> surfaces;
      std::vector<optimize::Target> targets;
      rr.models = FitRoundModels(rr, plan, target, moisture, centre_runs, &surfaces, &targets);
      optimize::SearchOptions search;
      search.alpha = design.alpha;
      search.region = plan.region;
      search.seed = plan.seed;
      rr.search = optimize::FindTargetSettings(surfaces, targets, search);
      if (rr.search.status == optimize::SearchStatus::kInvalidInput || rr.search.status == optimize::SearchStatus::kFailure)
        throw std::runtime_error("moisture " + std::to_string(moisture) + " %: target search failed: " + rr.search.message);
      rr.chosen_actual = ClampToRanges(plan.factors, ToActual(design.factors, rr.search.best.x));
    }  // design round

    // 5. Verification with replicate pellets, added until the intervals decide.
    VerifySequentially(plan, target, rr, 1, executor, &rr.verification_runs, &rr.verification);
    for (const auto& run : rr.verification_runs) earlier.push_back({rr.chosen_actual, run});
    rr.responses = rr.verification;

    // 6. Decide.
    RoundState state;
    state.round = round;
    state.max_rounds = plan.max_rounds;
    state.tolerance_percent = plan.tolerance_percent;
    state.shrink = plan.shrink;
    state.alpha = design.alpha;
    state.levels = levels;
    state.search_status = rr.search.status;
    state.chosen = rr.chosen_actual;
    for (const CalibrationFactor* f : plan.factors) {
      state.minimum.push_back(f->minimum);
      state.maximum.push_back(f->maximum);
    }
    state.matched = Matched(rr.responses, plan);
    state.quasi_static_failures = plan.require_quasi_static ? CountQuasiStaticFailures(rr.verification_runs) : 0;
    state.failed_pellets = SummarizeFailedRuns(rr.verification_runs).count;
    rr.decision = NextRound(state);
    // 7. A pass is confirmed on fresh pellets, which decide alone: the verification pellets
    // helped choose this round among several tries, so their interval is optimistic.
    // (With VerificationRule::kSpend the verification pellets decide: their looks carry the
    // round's share of the error instead.)
    if (rr.verified() && plan.confirm_on_fresh_seeds && plan.verification == VerificationRule::kConfirm) {
      VerifySequentially(plan, target, rr, 2, executor, &rr.confirmation_runs, &rr.confirmation);
      for (const auto& run : rr.confirmation_runs) earlier.push_back({rr.chosen_actual, run});
      rr.responses = rr.confirmation;
      state.matched = Matched(rr.responses, plan);
      state.quasi_static_failures = plan.require_quasi_static ? CountQuasiStaticFailures(rr.confirmation_runs) : 0;
      state.failed_pellets = SummarizeFailedRuns(rr.confirmation_runs).count;
      rr.decision = NextRound(state);
    }
    if (rr.decision.largest_band_fraction < best_score) {
      best_score = rr.decision.largest_band_fraction;
      mr.chosen_round = static_cast<int>(mr.rounds.size());
    }
    if (rr.verified()) mr.chosen_round = static_cast<int>(mr.rounds.size());
    if (rr.decision.continues()) levels = rr.decision.next_levels;
    // The secant refinement's state: the deltas at this round's point and the slopes, from the
    // first round's surfaces, corrected from the second round on by the change the means show.
    if (plan.refine == RefineMethod::kSecant) {
      const PointDeltas here = DeltasAt(rr, plan, target);
      if (!here.e.allFinite()) {
        // No pellet of the round completed (or a matched response is undefined on all of them):
        // there is no delta to step on, so the moisture content ends here, not verified.
        if (rr.decision.continues()) rr.decision.outcome = RoundOutcome::kStop;
      } else {
        if (round == 1) {
          jacobian = SurfaceJacobian(rr.models, plan, target, rr.search.best.x);
        } else {
          const Eigen::VectorXd se = (here.se.array().square() + last_deltas.se.array().square()).sqrt();
          jacobian = BroydenUpdate(jacobian, rr.search.best.x - mr.rounds.back().search.best.x, here.e - last_deltas.e, se);
        }
        last_deltas = here;
      }
    }
    mr.runs += static_cast<int>(rr.design_runs.size() + rr.level_runs.size() + rr.verification_runs.size() +
                                rr.confirmation_runs.size());
    mr.rounds.push_back(std::move(rr));
    if (mr.chosen_round < 0) mr.chosen_round = static_cast<int>(mr.rounds.size()) - 1;  // every delta undefined
    const RoundResult& chosen = mr.Chosen();
    // A round whose pellets put every interval inside but failed the quasi-static check is not
    // called unreachable because its search read the targets outside: the pellets reached them.
    mr.status = chosen.verified() ? MoistureStatus::kVerified
                : chosen.decision.inside && (chosen.decision.quasi_static_failed || chosen.decision.pellets_failed)
                    ? MoistureStatus::kNotVerified
                : chosen.search.status == optimize::SearchStatus::kUnreachable ? MoistureStatus::kUnreachable
                : chosen.decision.undecided                                     ? MoistureStatus::kUndecided
                                                                               : MoistureStatus::kNotVerified;
    mr.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
    if (!mr.rounds.back().decision.continues()) break;
    executor.MoistureUpdated(mr);
  }
  return mr;
}

}  // namespace

bool PassedQuasiStatic(const RunRecord& run) {
  const auto it = run.metrics_si.find("qs_pass");
  return it != run.metrics_si.end() && it->second == 1.0;
}

std::vector<RunRecord> RunQuasiStatic(const CampaignPlan& plan, RunExecutor& executor, std::vector<PlannedRun> batch,
                                      int* reruns) {
  std::vector<RunRecord> records = executor.Run(batch);
  if (!plan.require_quasi_static) return records;
  std::vector<std::string> base_keys;
  for (const PlannedRun& run : batch) base_keys.push_back(run.key);
  for (int pass = 1; pass <= plan.quasi_static_reruns; ++pass) {
    std::vector<PlannedRun> slower;
    std::vector<std::size_t> where;
    for (std::size_t i = 0; i < records.size(); ++i) {
      if (!records[i].ok || PassedQuasiStatic(records[i])) continue;
      PlannedRun& run = batch[i];
      run.key = base_keys[i] + "-slow" + std::to_string(pass);
      run.config.tpa.plate_speed_m_s *= 0.5;
      run.config.analysis.averaging_window_s *= 2.0;
      slower.push_back(run);
      where.push_back(i);
    }
    if (slower.empty()) break;
    executor.ExpectRuns(static_cast<int>(slower.size()));
    std::vector<RunRecord> again = executor.Run(slower);
    for (std::size_t k = 0; k < where.size(); ++k) records[where[k]] = std::move(again[k]);
    *reruns += static_cast<int>(slower.size());
  }
  return records;
}

std::vector<RunRecord> RoundResult::PelletsAtPoint() const {
  std::vector<RunRecord> pellets = verification_runs;
  pellets.insert(pellets.end(), confirmation_runs.begin(), confirmation_runs.end());
  return pellets;
}

namespace {
void AddFailedRuns(const std::vector<RunRecord>& runs, FailedRuns& failed) {
  for (const RunRecord& run : runs) {
    if (run.ok) continue;
    if (failed.count++ == 0) failed.first = run.key + ": " + run.message;
  }
}
}  // namespace

FailedRuns SummarizeFailedRuns(const std::vector<RunRecord>& runs) {
  FailedRuns failed;
  AddFailedRuns(runs, failed);
  return failed;
}

FailedRuns RoundResult::FailedPellets() const {
  FailedRuns failed;  // in the order they ran: level pellets first
  AddFailedRuns(level_runs, failed);
  AddFailedRuns(verification_runs, failed);
  AddFailedRuns(confirmation_runs, failed);
  return failed;
}

int CountQuasiStaticFailures(const std::vector<RunRecord>& runs) {
  int failures = 0;
  for (const RunRecord& run : runs) failures += run.ok && !PassedQuasiStatic(run);  // failed runs: FailedRuns
  return failures;
}

double MetricValue(const RunRecord& run, const ResponseMapping& response) {
  const auto it = run.metrics_si.find(response.MetricKey());
  return it == run.metrics_si.end() ? fit::kNaN : it->second * response.metric->report_scale;
}

std::uint64_t RunSeed(std::uint64_t campaign_seed, int moisture, int round, int kind, int index) {
  std::uint64_t h = base::SplitMixHash(campaign_seed);
  h = base::SplitMixHash(h ^ static_cast<std::uint64_t>(moisture));
  h = base::SplitMixHash(h ^ static_cast<std::uint64_t>(round));
  h = base::SplitMixHash(h ^ static_cast<std::uint64_t>(kind));
  h = base::SplitMixHash(h ^ static_cast<std::uint64_t>(index));
  return h & 0x7fffffffffffffffULL;  // configurations store seeds as signed 64-bit
}

doe::Design MakeRoundDesign(const CampaignPlan& plan, const DesignLevels& levels) {
  doe::CcdOptions ccd = plan.design;
  ccd.num_factors = static_cast<int>(plan.factors.size());
  std::string error;
  if (!ccd.IsValid(&error)) throw PlanError(plan.source + ": " + error);
  return doe::MakeCentralComposite(ccd, DesignFactors(levels));
}

int DesignRunCount(const CampaignPlan& plan, const doe::Design& design) {
  if (plan.common_packings <= 0) return design.NumRuns();
  return static_cast<int>(DistinctDesignPoints(design.coded).rows()) * plan.common_packings;
}

Eigen::MatrixXd DistinctDesignPoints(const Eigen::MatrixXd& coded, double tolerance) {
  std::vector<Eigen::Index> keep;
  for (Eigen::Index r = 0; r < coded.rows(); ++r) {
    bool seen = false;
    for (Eigen::Index k : keep) seen = seen || (coded.row(r) - coded.row(k)).cwiseAbs().maxCoeff() < tolerance;
    if (!seen) keep.push_back(r);
  }
  Eigen::MatrixXd points(static_cast<Eigen::Index>(keep.size()), coded.cols());
  for (std::size_t i = 0; i < keep.size(); ++i) points.row(static_cast<Eigen::Index>(i)) = coded.row(keep[i]);
  return points;
}

PackingBlocks BlockScatter(const Eigen::MatrixXd& y) {
  PackingBlocks b;
  b.points = static_cast<int>(y.rows());
  b.packings = static_cast<int>(y.cols());
  if (y.rows() < 2 || y.cols() < 2) return b;
  const double grand = y.mean();
  const Eigen::VectorXd point_mean = y.rowwise().mean();
  const Eigen::RowVectorXd packing_mean = y.colwise().mean();
  double ss_packing = 0.0, ss_residual = 0.0;
  for (Eigen::Index s = 0; s < y.cols(); ++s) ss_packing += (packing_mean[s] - grand) * (packing_mean[s] - grand);
  ss_packing *= static_cast<double>(y.rows());
  for (Eigen::Index p = 0; p < y.rows(); ++p)
    for (Eigen::Index s = 0; s < y.cols(); ++s) {
      const double e = y(p, s) - point_mean[p] - packing_mean[s] + grand;
      ss_residual += e * e;
    }
  const double ms_packing = ss_packing / static_cast<double>(y.cols() - 1);
  const double ms_residual = ss_residual / static_cast<double>((y.rows() - 1) * (y.cols() - 1));
  b.block_sd = std::sqrt(std::max(0.0, (ms_packing - ms_residual) / static_cast<double>(y.rows())));
  b.residual_sd = std::sqrt(ms_residual);
  return b;
}

Eigen::MatrixXd BroydenUpdate(const Eigen::MatrixXd& b, const Eigen::VectorXd& dx, const Eigen::VectorXd& de,
                              const Eigen::VectorXd& de_se, std::vector<bool>* updated) {
  Eigen::MatrixXd out = b;
  if (updated) updated->assign(static_cast<std::size_t>(b.rows()), false);
  const double step2 = dx.squaredNorm();
  if (!(step2 > 0.0)) return out;
  for (Eigen::Index i = 0; i < b.rows(); ++i) {
    if (!(std::abs(de[i]) > 2.0 * de_se[i])) continue;  // lost in the noise (or undefined)
    out.row(i) += (de[i] - b.row(i).dot(dx)) / step2 * dx.transpose();
    if (updated) (*updated)[static_cast<std::size_t>(i)] = true;
  }
  return out;
}

SecantStep SecantStepFrom(const Eigen::MatrixXd& b_unweighted, const Eigen::VectorXd& x, const Eigen::VectorXd& e_unweighted,
                          double alpha, const Eigen::VectorXd& weights) {
  const bool weighted = weights.size() > 0;
  if (weighted && weights.size() != e_unweighted.size())
    throw std::invalid_argument("SecantStepFrom: one weight per target");
  const Eigen::MatrixXd b = weighted ? Eigen::MatrixXd(weights.asDiagonal() * b_unweighted) : b_unweighted;
  const Eigen::VectorXd e = weighted ? Eigen::VectorXd(weights.asDiagonal() * e_unweighted) : e_unweighted;
  // Minimum-norm solution of b s = -e (2 targets, 3 factors: a line of solutions; the shortest
  // step stays where the slopes were measured). A factor already on the box's face whose step
  // would push it further out is held there and the step solved in the others: otherwise the
  // cut below shortens the whole step to nothing and the next round re-verifies the same point.
  const Eigen::Index k = x.size();
  std::vector<bool> held(static_cast<std::size_t>(k), false);
  Eigen::VectorXd full = Eigen::VectorXd::Zero(k);
  for (Eigen::Index pass = 0; pass <= k; ++pass) {
    std::vector<Eigen::Index> free;
    for (Eigen::Index j = 0; j < k; ++j)
      if (!held[static_cast<std::size_t>(j)]) free.push_back(j);
    full.setZero();
    if (free.empty()) break;
    Eigen::MatrixXd sub(b.rows(), static_cast<Eigen::Index>(free.size()));
    for (std::size_t c = 0; c < free.size(); ++c) sub.col(static_cast<Eigen::Index>(c)) = b.col(free[c]);
    const Eigen::VectorXd part = sub.completeOrthogonalDecomposition().solve(-e);
    for (std::size_t c = 0; c < free.size(); ++c) full[free[c]] = part[static_cast<Eigen::Index>(c)];
    bool newly_held = false;
    for (const Eigen::Index j : free) {
      const bool on_upper = x[j] >= alpha * (1.0 - 1e-9) && full[j] > 0.0;
      const bool on_lower = x[j] <= -alpha * (1.0 - 1e-9) && full[j] < 0.0;
      if (on_upper || on_lower) held[static_cast<std::size_t>(j)] = newly_held = true;
    }
    if (!newly_held) break;
  }
  SecantStep step;
  step.x = x;
  double t = 1.0;
  for (Eigen::Index j = 0; j < x.size(); ++j) {
    if (full[j] > 0.0 && x[j] + full[j] > alpha) t = std::min(t, (alpha - x[j]) / full[j]);
    if (full[j] < 0.0 && x[j] + full[j] < -alpha) t = std::min(t, (-alpha - x[j]) / full[j]);
  }
  step.fraction = std::max(0.0, t);
  step.x = x + step.fraction * full;
  return step;
}

bool CannotBeCertified(const ResponseStats& stats, int cap, double confidence) {
  if (stats.verdict != Verdict::kUndecided || cap < 2) return false;
  const double sd_percent = 100.0 * stats.sd / std::abs(stats.measured);
  if (!std::isfinite(sd_percent) || !std::isfinite(stats.delta_low_percent) || !std::isfinite(stats.delta_high_percent))
    return false;
  const double half = fit::StudentTQuantile(0.5 * (1.0 + confidence), cap - 1.0) * sd_percent / std::sqrt(cap);
  const double band = stats.tolerance_percent - half;
  if (band <= 0.0) return true;
  return stats.delta_low_percent > band || stats.delta_high_percent < -band;
}

double ConditionalPower(const ResponseStats& stats, int cap, double confidence) {
  if (stats.verdict == Verdict::kInside) return 1.0;
  if (stats.verdict == Verdict::kOutside) return 0.0;
  const double sd_percent = 100.0 * stats.sd / std::abs(stats.measured);
  if (!std::isfinite(sd_percent) || !std::isfinite(stats.delta_signed_percent) || stats.n < 2) return fit::kNaN;
  if (cap <= stats.n) return 0.0;  // undecided with no pellets left
  const double half = fit::StudentTQuantile(0.5 * (1.0 + confidence), cap - 1.0) * sd_percent / std::sqrt(cap);
  const double band = stats.tolerance_percent - half;
  if (band <= 0.0) return 0.0;
  const double spread = sd_percent * std::sqrt(static_cast<double>(cap - stats.n)) / cap;
  if (spread <= 0.0) return std::abs(stats.delta_signed_percent) <= band ? 1.0 : 0.0;
  auto phi = [](double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); };
  return phi((band - stats.delta_signed_percent) / spread) - phi((-band - stats.delta_signed_percent) / spread);
}

double CorrectedCentreLevel(double fitted_centre, int packings, const std::vector<double>& pellets) {
  double sum = packings * fitted_centre;
  int n = packings;
  for (double v : pellets)
    if (std::isfinite(v)) sum += v, ++n;
  return sum / n;
}

PooledRuns PoolEarlierRuns(const std::vector<EarlierRun>& earlier, const doe::Design& design,
                           const std::vector<ResponseMapping>& responses) {
  std::vector<Eigen::VectorXd> points;
  PooledRuns pooled;
  for (const auto& e : earlier) {
    // A run with an undefined matched response would make the search's fits fail; it
    // stays out of the pool. (Undefined reported-only responses are skipped per fit.)
    bool finite = e.run.ok;  // a run that did not complete has no response
    for (const auto& resp : responses)
      if (resp.matched()) finite = finite && std::isfinite(MetricValue(e.run, resp));
    if (!finite) continue;
    const auto k = static_cast<Eigen::Index>(design.factors.size());
    Eigen::VectorXd x(k);
    double norm2 = 0.0;
    for (std::size_t f = 0; f < design.factors.size(); ++f) {
      x[static_cast<Eigen::Index>(f)] = design.factors[f].ToCoded(e.actual[f]);
      norm2 += x[static_cast<Eigen::Index>(f)] * x[static_cast<Eigen::Index>(f)];
    }
    if (std::sqrt(norm2) <= design.alpha * (1.0 + 1e-9)) {
      points.push_back(x);
      pooled.runs.push_back(e.run);
    }
  }
  pooled.coded.resize(static_cast<Eigen::Index>(points.size()), static_cast<Eigen::Index>(design.factors.size()));
  for (std::size_t i = 0; i < points.size(); ++i) pooled.coded.row(static_cast<Eigen::Index>(i)) = points[i].transpose();
  return pooled;
}

std::vector<ResponseStats> SummarizeVerification(const std::vector<RunRecord>& runs,
                                                 const std::vector<ResponseMapping>& responses,
                                                 const MeasuredRow& measured,
                                                 const std::vector<fit::FitReport>& models,
                                                 const Eigen::VectorXd& chosen_coded, double confidence,
                                                 double tolerance_percent) {
  std::vector<ResponseStats> stats;
  for (std::size_t k = 0; k < responses.size(); ++k) {
    const auto& resp = responses[k];
    ResponseStats s;
    // A reported-only response may have no measured column: its delta is undefined.
    const auto found = measured.mean.find(resp.column);
    s.measured = found == measured.mean.end() ? fit::kNaN : found->second;
    if (measured.sd.count(resp.column)) s.measured_sd = measured.sd.at(resp.column);
    s.predicted = k < models.size() && models[k].ok() ? models[k].model.Predict(chosen_coded) : fit::kNaN;
    std::vector<double> values;
    for (const auto& run : runs)
      if (run.ok) values.push_back(MetricValue(run, resp));  // a failed run has no response (FailedRuns)
    const fit::MeanInterval interval = fit::ComputeMeanInterval(values, confidence);
    s.n = interval.n;
    s.mean = interval.mean;
    s.sd = interval.sd;
    s.delta_signed_percent = 100.0 * (s.mean - s.measured) / s.measured;
    s.delta_percent = std::abs(s.delta_signed_percent);
    // Identical pellets (sd = 0) give a zero-width interval: decided by the mean alone.
    s.delta_low_percent = 100.0 * (interval.low() - s.measured) / s.measured;
    s.delta_high_percent = 100.0 * (interval.high() - s.measured) / s.measured;
    s.tolerance_percent = resp.Tolerance(tolerance_percent);
    s.verdict = std::isfinite(s.measured) ? JudgeInterval(s.delta_low_percent, s.delta_high_percent, s.tolerance_percent)
                                          : Verdict::kNotMeasured;
    stats.push_back(s);
  }
  return stats;
}

void ValidateCampaign(const CampaignPlan& plan, const std::vector<MeasuredRow>& measured,
                      const std::vector<int>& moistures) {
  std::string error;
  if (!plan.IsValid(&error)) throw PlanError(plan.source + ": " + error);
  for (int m : moistures) {
    Measured(measured, m);
    CheckPhysical(plan, MakeRoundDesign(plan, plan.LevelsFor(m)), m);
  }
}

CampaignResult RunCampaign(const CampaignPlan& plan, const std::vector<MeasuredRow>& measured,
                           const std::vector<int>& moistures_given, RunExecutor& executor_given) {
  PlanExecutor plan_executor(plan, executor_given);  // several loading directions: each run in each
  RunExecutor& executor = plan_executor.get();
  const auto start = Clock::now();
  std::vector<int> moistures = moistures_given;
  if (moistures.empty())
    for (const auto& r : measured) moistures.push_back(r.moisture_pct);
  ValidateCampaign(plan, measured, moistures);
  // The planned count grows as rounds, extra pellets and confirmations are added.
  const int runs_per_round = DesignRunCount(plan, MakeRoundDesign(plan, plan.default_levels)) + plan.replicates;
  const int level_runs = plan.common_packings > 0 ? plan.level_pellets : 0;
  executor.ExpectRuns(static_cast<int>(moistures.size()) * (runs_per_round + level_runs));
  CampaignResult result;
  for (int moisture : moistures) {
    result.results.push_back(CalibrateMoisture(plan, Measured(measured, moisture), executor, runs_per_round));
    executor.MoistureUpdated(result.results.back());
  }
  result.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

std::vector<ParameterTrend> FitParameterTrends(const CampaignResult& result, const CampaignPlan& plan) {
  std::vector<double> moisture;
  std::vector<FactorValues> values;
  for (const auto& r : result.results) {
    if (r.chosen_round < 0 || !r.verified()) continue;  // only confirmed calibrations make a trend
    if (plan.simulation_by_moisture.count(r.moisture_pct)) continue;  // another material
    moisture.push_back(r.moisture_pct);
    values.push_back(r.Chosen().chosen_actual);
  }
  std::vector<ParameterTrend> trends;
  for (std::size_t f = 0; f < plan.factors.size(); ++f) {
    ParameterTrend t;
    t.parameter = plan.factors[f]->report_name;
    std::vector<double> y;
    for (const auto& v : values) y.push_back(v[f]);
    for (double m : moisture) t.based_on_moisture_pct.push_back(static_cast<int>(m));
    t.line = fit::FitLine(moisture, y);
    trends.push_back(t);
  }
  return trends;
}

}  // namespace pelletcal::calibration
