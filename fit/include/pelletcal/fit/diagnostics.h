// What a Design-Expert user looks at after the ANOVA: per-run influence diagnostics, the
// Box-Cox plot for a power transform of the response, and short notes when the fit is poor
// (docs/statistics.md "Diagnostics").
#pragma once

#include <string>
#include <vector>

#include "pelletcal/fit/response_surface.h"

namespace pelletcal::fit {

// One run of a fitted report. With e = y - yhat, h the leverage (diagonal of the hat matrix),
// p the model terms, N the runs and MSE = SSE / (N - p):
//   r  = e / sqrt(MSE (1 - h))                      internally studentised residual
//   t  = r sqrt((N - p - 1) / (N - p - r^2))        externally studentised (deleted) residual
//   D  = r^2 h / (p (1 - h))                        Cook's distance
//   DFFITS = t sqrt(h / (1 - h))
// NaN where h = 1 (the run determines its own fitted value) or N - p <= 1 for t.
struct RunDiagnostic {
  int run = 0;                       // 1-based, in data order (the run order of the file)
  double actual = kNaN, predicted = kNaN, residual = kNaN, leverage = kNaN;
  double studentized_internal = kNaN, studentized_external = kNaN;
  double cooks_distance = kNaN, dffits = kNaN;
};
// Empty unless report.ok().
std::vector<RunDiagnostic> RunDiagnostics(const FitReport& report);

// Normal scores for a normal probability plot of n sorted values: the standard normal
// quantiles of (i - 0.5) / n, i = 1..n.
std::vector<double> NormalScores(std::size_t n);

// Box-Cox analysis of the response for the report's model terms (Box & Cox 1964, as
// Design-Expert plots it): the residual SS of the fit of the geometric-mean-scaled transform
//   y(lambda) = (y^lambda - 1) / (lambda gm^(lambda - 1)),  gm ln y at lambda = 0,
// over lambda in [-3, 3]; the best lambda minimises it, and the confidence interval is where
// SS(lambda) <= SS_min (1 + t^2_{(1+c)/2, N-p} / (N - p)). A bound beyond [-3, 3] is NaN.
struct BoxCoxResult {
  bool ok = false;
  std::string message;              // why not available (response not positive, fit failed)
  double lambda = kNaN;             // best
  double ci_low = kNaN, ci_high = kNaN;
  double confidence = 0.95;
  double ss_min = kNaN, ss_threshold = kNaN, ss_at_current = kNaN;  // current: lambda = 1
  double geometric_mean = kNaN;
  double recommended_lambda = 1.0;  // 1 when the interval holds 1 (no transform)
  std::string recommended;          // "none", "ln", "square root", "inverse", ...
  std::vector<double> grid_lambda, grid_ln_ss;  // the curve for the plot
};
BoxCoxResult BoxCox(const FitReport& report, double confidence = 0.95);

// Short warnings about the fit, each one sentence: significant lack of fit, negative predicted
// R^2, predicted and adjusted R^2 more than 0.2 apart, adequate precision below 4, a model
// that is not significant, runs whose externally studentised residual exceeds 3.5 or whose
// Cook's distance exceeds 1, and a Box-Cox interval that excludes lambda = 1.
std::vector<std::string> FitNotes(const FitReport& report, const std::vector<RunDiagnostic>& runs,
                                  const BoxCoxResult& box_cox);

}  // namespace pelletcal::fit
