#include "design_args.h"

#include <algorithm>
#include <cmath>

#include "common.h"

namespace pelletcal::cli {
namespace {
std::vector<double> Numbers(const std::string& text, const std::string& what) {
  std::vector<double> values;
  if (text.empty()) return values;
  for (const auto& item : SplitList(text, what)) {
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size() || !std::isfinite(v)) throw UserError(what + ": '" + item + "' is not a finite number");
    values.push_back(v);
  }
  return values;
}
}  // namespace

std::vector<std::string> DesignArgs::FactorNames() const { return SplitList(factors, "--factors"); }

CodingOptions DesignArgs::Coding() const {
  CodingOptions c;
  c.centre = Numbers(centre, "--centre");
  c.step = Numbers(step, "--step");
  const std::size_t k = FactorNames().size();
  if (!c.centre.empty() || !c.step.empty()) {
    if (c.centre.size() != k || c.step.size() != k)
      throw UserError("--centre and --step need one value each per factor (" + std::to_string(k) + " factors: " +
                      factors + ")");
    for (std::size_t i = 0; i < k; ++i)
      if (c.step[i] == 0.0) throw UserError("--step for factor " + std::to_string(i + 1) + " is 0; it must be non-zero");
  }
  if (!recode_axial.empty()) {
    const auto eq = recode_axial.find('=');
    if (eq == std::string::npos) throw UserError("--recode-axial '" + recode_axial + "' must look like FROM=TO, e.g. 2=1.682");
    const auto from = Numbers(recode_axial.substr(0, eq), "--recode-axial FROM");
    const auto to = Numbers(recode_axial.substr(eq + 1), "--recode-axial TO");
    if (from.size() != 1 || to.size() != 1 || !(from[0] > 0) || !(to[0] > 0))
      throw UserError("--recode-axial '" + recode_axial + "' needs two positive numbers FROM=TO");
    c.recode_from = from[0];
    c.recode_to = to[0];
  }
  return c;
}

fit::FitOptions DesignArgs::FitOptions() const {
  fit::FitOptions o;
  if (model == "linear") o.order = fit::ModelOrder::kLinear;
  else if (model == "2fi") o.order = fit::ModelOrder::kTwoFactorInteraction;
  else if (model == "quadratic") o.order = fit::ModelOrder::kQuadratic;
  else throw UserError("--model '" + model + "' must be linear, 2fi or quadratic");
  // The flags' own names in the messages (the fitter's would name its option fields).
  if (backward_p != 0.0 && !(backward_p > 0.0 && backward_p < 1.0))
    throw UserError("--backward = " + FormatNumber(backward_p) + " must be a p-value in (0, 1), e.g. 0.1");
  if (!(replicate_tolerance >= 0.0 && std::isfinite(replicate_tolerance)))
    throw UserError("--replicate-tolerance = " + FormatNumber(replicate_tolerance) + " must be a finite number >= 0");
  if (backward_p != 0.0) {
    o.backward_elimination = true;
    o.elimination_p = backward_p;
  }
  o.replicate_tolerance = replicate_tolerance;
  std::string error;
  if (!o.IsValid(&error)) throw UserError(error);
  return o;
}

ActualCoding DesignArgs::Actual() const {
  ActualCoding a;
  const CodingOptions c = Coding();
  if (c.centre.empty()) return a;
  a.centre = c.centre;
  a.step = c.step;
  for (const auto& n : FactorNames()) a.names.push_back(n);
  return a;
}

void AddDesignArgs(CLI::App* cmd, DesignArgs* args) {
  cmd->add_option("DATA", args->data_path, "CSV file: a header row, one row per run, factor and response columns (- reads standard input)");
  cmd->add_option("--factors", args->factors, "Factor columns, comma separated (default X1,X2,X3)");
  cmd->add_option("--centre", args->centre,
                  "Factor columns hold actual values; coded X = (x - centre)/step. One centre per factor");
  cmd->add_option("--step", args->step, "Actual change per coded unit, one per factor (with --centre)");
  cmd->add_option("--recode-axial", args->recode_axial,
                  "Replace coded levels +-FROM by +-TO before fitting, e.g. 2=1.682 for a table that prints the axial level as 2");
  cmd->add_option("--model", args->model, "Model: linear, 2fi or quadratic (default quadratic)");
  cmd->add_option("--backward", args->backward_p,
                  "Backward elimination keeping hierarchy: drop terms with p above this value (e.g. 0.1)");
  cmd->add_option("--replicate-tolerance", args->replicate_tolerance,
                  "Design points closer than this (coded) count as replicates for pure error");
}

std::vector<fit::FitReport> FitAll(const DesignData& data, const fit::FitOptions& options) {
  std::vector<fit::FitReport> reports;
  for (std::size_t r = 0; r < data.responses.size(); ++r) {
    // A constant response has nothing to explain: its F and p would be computed on round-off.
    const Eigen::VectorXd& y = data.responses[r];
    if (y.size() > 0) {
      const double spread = y.maxCoeff() - y.minCoeff();
      const double scale = std::max(1e-300, y.cwiseAbs().maxCoeff());
      if (!(spread > 1e-12 * scale))
        throw UserError(data.path + ": response '" + data.response_names[r] + "' is constant (every run " +
                        FormatNumber(y(0)) + "): it has no variance to analyse");
    }
    fit::FitReport report =
        fit::FitResponseSurface(data.coded, data.responses[r], data.factor_names, data.response_names[r], options);
    if (!report.ok())
      throw UserError(data.path + ": cannot fit response '" + data.response_names[r] + "': " + report.message);
    reports.push_back(std::move(report));
  }
  return reports;
}

}  // namespace pelletcal::cli
