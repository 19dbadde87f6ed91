#include "pelletcal/calibration/curve_band.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>

#include "pelletcal/base/format.h"
#include "pelletcal/base/random.h"
#include "pelletcal/fit/mean_interval.h"

namespace pelletcal::calibration {
namespace {

// Force at displacement x on a curve whose displacement is non-decreasing over [0, n).
double ForceAt(const std::vector<double>& d, const std::vector<double>& f, std::size_t n, double x) {
  const auto end = d.begin() + static_cast<std::ptrdiff_t>(n);
  const auto above = std::upper_bound(d.begin(), end, x);
  if (above == d.begin()) return f.front();
  if (above == end) return f[n - 1];
  const auto i = static_cast<std::size_t>(above - d.begin());
  const double x0 = d[i - 1], x1 = d[i];
  return x1 > x0 ? f[i - 1] + (f[i] - f[i - 1]) * (x - x0) / (x1 - x0) : f[i];
}

// The first turn of a measured or simulated curve by hysteresis, as the TPA analysis finds its
// strokes (core/src/tpa_analysis.cpp): the first sample of the running maximum once the
// displacement has fallen back by 1 % of its range, so a few micrometres of sensor noise or
// backlash after mid-stroke are not read as the turn, and a dwell at the turn ends at its
// first sample. When the curve never turns back: the sample of its largest displacement.
std::size_t FirstTurn(const std::vector<double>& d) {
  if (d.empty()) return 0;
  const auto [lo, hi] = std::minmax_element(d.begin(), d.end());
  const double reversal = 0.01 * (*hi - *lo);
  std::size_t top = 0;
  for (std::size_t i = 1; i < d.size(); ++i) {
    if (d[i] > d[top]) top = i;
    else if (d[i] < d[top] - reversal && d[top] > 0.5 * *hi) return top;
  }
  return top;
}

// The first downstroke from its trigger, on the normalised stroke: force at s = 0 .. 1 on
// `points` values, s = (d - d_trigger) / (d_turn - d_trigger). Empty, with the reason in
// *why, when the curve has a non-finite sample before its turn, never reaches the trigger, or
// has fewer than two samples or no travel from the trigger to the turn.
std::vector<double> NormalisedDownstroke(const std::vector<double>& d, const std::vector<double>& f, double trigger_n,
                                         int points, std::string* why) {
  if (d.size() != f.size() || d.size() < 2) {
    *why = "fewer than two samples";
    return {};
  }
  const std::size_t turn = FirstTurn(d);
  for (std::size_t i = 0; i <= turn; ++i)
    if (!std::isfinite(d[i]) || !std::isfinite(f[i])) {
      *why = "a sample that is not a number at index " + std::to_string(i);
      return {};
    }
  std::size_t first = 0;
  while (first <= turn && !(f[first] >= trigger_n)) ++first;
  if (first > turn) {
    *why = "no force at or above the trigger " + base::SignificantNumber(trigger_n, 4) + " N before the first turn";
    return {};
  }
  if (first == turn || !(d[turn] > d[first])) {
    *why = "no travel from the trigger to the first turn (is the displacement positive into the specimen?)";
    return {};
  }
  const double d0 = d[first], travel = d[turn] - d[first];
  std::vector<double> s, force;
  for (std::size_t i = first; i <= turn; ++i) {
    // The running maximum: jitter below it is not travel (ForceAt needs a non-decreasing stroke).
    s.push_back(std::max((d[i] - d0) / travel, s.empty() ? 0.0 : s.back()));
    force.push_back(f[i]);
  }
  std::vector<double> out(static_cast<std::size_t>(points));
  for (int p = 0; p < points; ++p) out[static_cast<std::size_t>(p)] = ForceAt(s, force, s.size(), double(p) / (points - 1));
  return out;
}

// The squared distance of the pellets' mean curve from the measured one, corrected for the
// pellets' own scatter: mean_s (xbar - m)^2 overestimates the distance of the true mean curve
// by mean_s var(s) / n, so that is subtracted (an unbiased estimate of D^2, which may come out
// below 0 when the measured curve lies within the scatter of the mean).
double CorrectedSquaredDistance(const std::vector<std::vector<double>>& curves, const std::vector<std::size_t>& chosen,
                                const std::vector<double>& measured, double* raw_squared) {
  const double n = static_cast<double>(chosen.size());
  double sum = 0.0, noise = 0.0;
  for (std::size_t p = 0; p < measured.size(); ++p) {
    double mean = 0.0;
    for (std::size_t c : chosen) mean += curves[c][p];
    mean /= n;
    sum += (mean - measured[p]) * (mean - measured[p]);
    if (chosen.size() > 1) {
      double var = 0.0;
      for (std::size_t c : chosen) var += (curves[c][p] - mean) * (curves[c][p] - mean);
      noise += var / (n - 1.0) / n;
    }
  }
  const double points = static_cast<double>(measured.size());
  if (raw_squared != nullptr) *raw_squared = sum / points;
  return (sum - noise) / points;
}

}  // namespace

CurveDistance FirstDownstrokeDistance(const std::vector<RunRecord>& runs, const std::vector<double>& measured_displacement_m,
                                      const std::vector<double>& measured_force_n, const CurveDistanceOptions& options) {
  if (options.points < 2) throw std::invalid_argument("FirstDownstrokeDistance: points must be >= 2");
  if (!(options.confidence > 0.0 && options.confidence < 1.0))
    throw std::invalid_argument("FirstDownstrokeDistance: confidence must be in (0, 1)");
  if (options.resamples < 100) throw std::invalid_argument("FirstDownstrokeDistance: resamples must be >= 100");
  if (!(options.trigger_force_n >= 0.0) || !std::isfinite(options.trigger_force_n))
    throw std::invalid_argument("FirstDownstrokeDistance: trigger_force_n = " + base::SignificantNumber(options.trigger_force_n) +
                                " must be >= 0");
  CurveDistance out;
  out.confidence = options.confidence;
  std::string why;
  out.measured_n =
      NormalisedDownstroke(measured_displacement_m, measured_force_n, options.trigger_force_n, options.points, &why);
  if (out.measured_n.empty()) throw std::invalid_argument("the measured curve has no usable first downstroke: " + why);
  out.measured_peak_n = *std::max_element(out.measured_n.begin(), out.measured_n.end());
  for (int p = 0; p < options.points; ++p) out.stroke.push_back(double(p) / (options.points - 1));
  std::vector<std::vector<double>> curves;
  for (const RunRecord& run : runs) {
    if (!run.ok) continue;
    std::vector<double> c = NormalisedDownstroke(run.displacement_m, run.force_n, options.trigger_force_n, options.points, &why);
    if (!c.empty()) curves.push_back(std::move(c));
  }
  out.runs = static_cast<int>(curves.size());
  if (curves.empty()) return out;
  std::vector<std::size_t> all(curves.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  out.mean_n.assign(out.stroke.size(), 0.0);
  for (const auto& c : curves)
    for (std::size_t p = 0; p < c.size(); ++p) out.mean_n[p] += c[p] / static_cast<double>(curves.size());
  double raw_squared = 0.0;
  const double corrected = CorrectedSquaredDistance(curves, all, out.measured_n, &raw_squared);
  out.raw_rms_n = std::sqrt(raw_squared);
  out.rms_n = std::sqrt(std::max(0.0, corrected));
  const double scale = out.measured_peak_n > 0.0 ? 100.0 / out.measured_peak_n : fit::kNaN;
  out.relative_percent = out.rms_n * scale;
  out.raw_relative_percent = out.raw_rms_n * scale;
  if (curves.size() < 2) return out;
  // Percentile bootstrap over the pellets of the corrected estimate (the distance of a mean
  // curve is not a mean of per-pellet distances, hence resampling which pellets make the
  // mean); each resample is corrected for its own scatter, so the interval is not pushed
  // away from 0, and its bounds are clipped at 0 as the distance is.
  base::Xoshiro256StarStar rng(options.seed);
  std::vector<double> squared(static_cast<std::size_t>(options.resamples));
  std::vector<std::size_t> chosen(curves.size());
  for (double& value : squared) {
    for (std::size_t& c : chosen) c = static_cast<std::size_t>(rng.UniformBelow(curves.size()));
    value = CorrectedSquaredDistance(curves, chosen, out.measured_n, nullptr);
  }
  std::sort(squared.begin(), squared.end());
  const auto at = [&](double q) {
    const double x = q * static_cast<double>(squared.size() - 1);
    const auto i = static_cast<std::size_t>(x);
    const double v = i + 1 < squared.size() ? squared[i] + (x - static_cast<double>(i)) * (squared[i + 1] - squared[i])
                                            : squared.back();
    return std::sqrt(std::max(0.0, v)) * scale;
  };
  out.low_percent = at(0.5 * (1.0 - options.confidence));
  out.high_percent = at(1.0 - 0.5 * (1.0 - options.confidence));
  return out;
}

CurveBand FirstDownstrokeBand(const std::vector<RunRecord>& runs, int points, double confidence) {
  if (points < 2) throw std::invalid_argument("FirstDownstrokeBand: points must be >= 2");
  struct Stroke {
    const RunRecord* run;
    std::size_t length;
  };
  std::vector<Stroke> strokes;
  double stroke_m = std::numeric_limits<double>::infinity();
  for (const RunRecord& run : runs) {
    if (!run.ok || run.displacement_m.size() != run.force_n.size()) continue;
    // The samples up to the first turn, by the same rule as the measured curve's distance.
    const std::size_t n = run.displacement_m.empty() ? 0 : FirstTurn(run.displacement_m) + 1;
    if (n < 2 || !(run.displacement_m[n - 1] > 0.0)) continue;
    if (!std::is_sorted(run.displacement_m.begin(), run.displacement_m.begin() + static_cast<std::ptrdiff_t>(n)))
      continue;  // ForceAt needs a non-decreasing stroke (a simulated plate's always is)
    strokes.push_back({&run, n});
    stroke_m = std::min(stroke_m, run.displacement_m[n - 1]);
  }
  CurveBand band;
  band.runs = static_cast<int>(strokes.size());
  if (strokes.empty()) return band;
  std::vector<double> at(strokes.size());
  for (int p = 0; p < points; ++p) {
    const double x = stroke_m * p / (points - 1);
    for (std::size_t r = 0; r < strokes.size(); ++r)
      at[r] = ForceAt(strokes[r].run->displacement_m, strokes[r].run->force_n, strokes[r].length, x);
    const fit::MeanInterval m = fit::ComputeMeanInterval(at, confidence);
    band.displacement_m.push_back(x);
    band.mean_n.push_back(m.mean);
    band.low_n.push_back(m.low());
    band.high_n.push_back(m.high());
  }
  return band;
}

}  // namespace pelletcal::calibration
