#include "pelletcal/calibration/resolution.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "pelletcal/base/format.h"
#include "pelletcal/calibration/joint_loading.h"

namespace pelletcal::calibration {
namespace {

constexpr int kResolutionKind = 3;  // RunSeed kind of resolution-check pellets

double Mean(const std::vector<RunRecord>& runs, const char* metric) {
  double sum = 0.0;
  int n = 0;
  for (const RunRecord& run : runs) {
    const auto it = run.metrics_si.find(metric);
    if (it == run.metrics_si.end() || !std::isfinite(it->second)) continue;
    sum += it->second;
    ++n;
  }
  return n > 0 ? sum / n : fit::kNaN;
}

// A run that did not complete has no response (ResolutionLevel::Failed).
std::vector<double> Values(const std::vector<RunRecord>& runs, const ResponseMapping& response) {
  std::vector<double> v;
  for (const RunRecord& run : runs)
    if (run.ok) v.push_back(MetricValue(run, response));
  return v;
}

// Shift of mean(b) against mean(a) in percent of mean(a), with a delta-method interval of the
// ratio and Welch-Satterthwaite degrees of freedom.
void Shift(const fit::MeanInterval& a, const fit::MeanInterval& b, double confidence, double* shift, double* low,
           double* high) {
  *shift = *low = *high = fit::kNaN;
  if (!(std::isfinite(a.mean) && std::isfinite(b.mean) && a.mean != 0.0)) return;
  const double ratio = b.mean / a.mean;
  *shift = 100.0 * (ratio - 1.0);
  if (!(a.n >= 2 && b.n >= 2 && std::isfinite(a.sd) && std::isfinite(b.sd))) return;
  const double va = ratio * ratio * a.sd * a.sd / a.n, vb = b.sd * b.sd / b.n;  // in units of a.mean^2
  const double var = va + vb;
  double half = 0.0;
  if (var > 0.0) {
    const double df = var * var / (va * va / (a.n - 1) + vb * vb / (b.n - 1));
    half = fit::StudentTQuantile(0.5 * (1.0 + confidence), df) * std::sqrt(var) / std::abs(a.mean);
  }
  *low = *shift - 100.0 * half;
  *high = *shift + 100.0 * half;
}

}  // namespace

std::string_view StiffnessTransferName(StiffnessTransfer transfer) {
  return transfer == StiffnessTransfer::kModulus ? "modulus" : "fixed";
}

StiffnessTransfer ParseStiffnessTransfer(std::string_view name) {
  if (name == "fixed") return StiffnessTransfer::kFixed;
  if (name == "modulus") return StiffnessTransfer::kModulus;
  throw PlanError("resolution stiffness transfer '" + std::string(name) + "' is not one of fixed, modulus");
}

std::string SofteningExponentError(double exponent) {
  if (exponent >= 0.0 && exponent <= 2.0) return "";
  const std::string value = std::isnan(exponent)   ? std::string("NaN")
                            : std::isinf(exponent) ? std::string(exponent > 0 ? "Inf" : "-Inf")
                                                   : base::SignificantNumber(exponent);
  return "--resolution-softening-exponent " + value + " must be in [0, 2] (0: the softening ratio as calibrated)";
}

PackingSummary SummarizePackings(const std::vector<RunRecord>& runs) {
  return {Mean(runs, "solid_fraction"), Mean(runs, "bonds_per_particle")};
}

ResolutionCheck RunResolutionCheck(const CampaignPlan& plan, const MoistureResult& result,
                                   const ResolutionOptions& options, RunExecutor& executor_given) {
  const auto start = std::chrono::steady_clock::now();
  PlanExecutor plan_executor(plan, executor_given);  // several loading directions: as the campaign ran
  RunExecutor& executor = plan_executor.get();
  if (result.rounds.empty() || result.chosen_round < 0) throw PlanError("resolution check: the moisture content has no round");
  const int pellets = options.pellets > 0 ? options.pellets : plan.replicates;
  for (double r : options.particle_radii_m)
    if (!(r > 0.0) || !std::isfinite(r))
      throw PlanError("--resolution-check: particle radius " + base::SignificantNumber(r * 1e3) + " mm must be > 0");
  const RoundResult& chosen = result.Chosen();
  const std::vector<RunRecord>& base_runs = chosen.confirmation_runs.empty() ? chosen.verification_runs : chosen.confirmation_runs;

  ResolutionCheck check;
  check.moisture_pct = result.moisture_pct;
  check.base_particle_radius_m = plan.SimulationFor(result.moisture_pct).pellet.particle_radius_m;
  check.stiffness_transfer = options.stiffness;
  check.softening_exponent = options.softening_exponent;
  if (const std::string error = SofteningExponentError(options.softening_exponent); !error.empty())
    throw PlanError(error);
  check.base = SummarizePackings(base_runs);
  // The measured values, as the round's statistics carry them.
  MeasuredRow measured;
  measured.moisture_pct = result.moisture_pct;
  for (std::size_t k = 0; k < plan.responses.size() && k < chosen.responses.size(); ++k) {
    measured.mean[plan.responses[k].column] = chosen.responses[k].measured;
    if (std::isfinite(chosen.responses[k].measured_sd)) measured.sd[plan.responses[k].column] = chosen.responses[k].measured_sd;
  }
  std::vector<fit::MeanInterval> base_stats;
  for (const ResponseMapping& resp : plan.responses)
    base_stats.push_back(fit::ComputeMeanInterval(Values(base_runs, resp), plan.confidence));

  for (std::size_t level = 0; level < options.particle_radii_m.size(); ++level) {
    ResolutionLevel out;
    out.particle_radius_m = options.particle_radii_m[level];
    out.requested = check.base;
    // The factor values the finer pellets are built from: the calibrated ones, with the bond
    // stiffness carried by the transfer rule. They are the run's recorded inputs, so a run of
    // either rule is journaled, distributed and stored as what it simulated.
    FactorValues actual = chosen.chosen_actual;
    if (options.stiffness == StiffnessTransfer::kModulus)
      out.stiffness_scale = check.base_particle_radius_m / out.particle_radius_m;
    out.softening_scale = std::pow(out.particle_radius_m / check.base_particle_radius_m, options.softening_exponent);
    bool softening_is_factor = false;
    for (std::size_t f = 0; f < plan.factors.size() && f < actual.size(); ++f) {
      if (plan.factors[f]->key == "bond_stiffness") actual[f] *= out.stiffness_scale;  // k_n = k_t
      if (plan.factors[f]->key == "bond_hardening_ratio") {
        actual[f] *= out.softening_scale;
        softening_is_factor = true;
      }
    }
    core::SimulationConfig config = WithFactors(plan.factors, plan.SimulationFor(result.moisture_pct), actual);
    if (!softening_is_factor) config.bond.hardening_ratio *= out.softening_scale;  // a fixed setting
    config.pellet.particle_radius_m = out.particle_radius_m;
    config.pellet.particle_count = 0;  // from the solid fraction
    if (std::isfinite(check.base.solid_fraction)) config.pellet.solid_fraction = check.base.solid_fraction;
    if (std::isfinite(check.base.bonds_per_particle)) {
      config.bond.coordination = check.base.bonds_per_particle;
      // Room to find that many bonds in a looser packing; the closest pairs are taken.
      config.bond.creation_scale = std::max(config.bond.creation_scale, 1.5);
    }
    std::vector<PlannedRun> batch;
    for (int i = 0; i < pellets; ++i) {
      char key[80];
      std::snprintf(key, sizeof key, "m%02d-resolution-%.4gmm-%d", result.moisture_pct, out.particle_radius_m * 1e3,
                    i + 1);
      PlannedRun run{key, actual, config};
      run.config.pellet.seed = RunSeed(plan.seed, result.moisture_pct, static_cast<int>(level) + 1, kResolutionKind, i);
      batch.push_back(std::move(run));
    }
    executor.ExpectRuns(pellets);
    // The same quasi-static rules as the campaign's runs: a finer pellet is not exempt.
    out.runs = RunQuasiStatic(plan, executor, std::move(batch), &out.quasi_static_reruns);
    out.quasi_static_failures = plan.require_quasi_static ? CountQuasiStaticFailures(out.runs) : 0;
    out.achieved = SummarizePackings(out.runs);
    out.responses = SummarizeVerification(out.runs, plan.responses, measured, {}, Eigen::VectorXd(), plan.confidence,
                                          plan.tolerance_percent);
    for (std::size_t k = 0; k < plan.responses.size(); ++k) {
      const fit::MeanInterval finer = fit::ComputeMeanInterval(Values(out.runs, plan.responses[k]), plan.confidence);
      double shift = 0, low = 0, high = 0;
      Shift(base_stats[k], finer, plan.confidence, &shift, &low, &high);
      out.shift_percent.push_back(shift);
      out.shift_low_percent.push_back(low);
      out.shift_high_percent.push_back(high);
      out.shift_verdict.push_back(JudgeInterval(low, high, plan.responses[k].Tolerance(plan.tolerance_percent)));
    }
    check.levels.push_back(std::move(out));
  }
  check.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return check;
}

}  // namespace pelletcal::calibration
