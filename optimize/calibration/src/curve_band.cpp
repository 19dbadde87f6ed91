#include "pelletcal/calibration/curve_band.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>

#include "pelletcal/base/random.h"
#include "pelletcal/fit/mean_interval.h"

namespace pelletcal::calibration {
namespace {

// Number of samples of the first downstroke: up to the sample where the displacement first
// stops growing after it has passed half its largest value (the plate turns there; the second
// cycle's return to the same travel comes after a decrease).
std::size_t FirstDownstrokeLength(const std::vector<double>& d) {
  if (d.empty()) return 0;
  const double largest = *std::max_element(d.begin(), d.end());
  if (!(largest > 0.0)) return 0;
  std::size_t k = 0;
  while (k < d.size() && !(d[k] > 0.5 * largest)) ++k;
  while (k + 1 < d.size() && d[k + 1] >= d[k]) ++k;
  return k < d.size() ? k + 1 : 0;
}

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

// The first downstroke from its trigger, on the normalised stroke: force at s = 0 .. 1 on
// `points` values, s = (d - d_trigger) / (d_turn - d_trigger). Empty when the curve has no
// turn, fewer than two samples from the trigger to it, or no travel between them.
std::vector<double> NormalisedDownstroke(const std::vector<double>& d, const std::vector<double>& f, double trigger_n,
                                         int points) {
  if (d.size() != f.size()) return {};
  const std::size_t n = FirstDownstrokeLength(d);
  std::size_t first = 0;
  while (first < n && !(f[first] >= trigger_n)) ++first;
  if (n < 2 || first + 1 >= n) return {};
  const double d0 = d[first], travel = d[n - 1] - d[first];
  if (!(travel > 0.0)) return {};
  std::vector<double> s(d.begin() + static_cast<std::ptrdiff_t>(first), d.begin() + static_cast<std::ptrdiff_t>(n));
  for (double& x : s) x = (x - d0) / travel;
  const std::vector<double> force(f.begin() + static_cast<std::ptrdiff_t>(first), f.begin() + static_cast<std::ptrdiff_t>(n));
  // The stroke may dwell (equal displacements): ForceAt needs it non-decreasing only.
  for (std::size_t i = 1; i < s.size(); ++i) s[i] = std::max(s[i], s[i - 1]);
  std::vector<double> out(static_cast<std::size_t>(points));
  for (int p = 0; p < points; ++p) out[static_cast<std::size_t>(p)] = ForceAt(s, force, s.size(), double(p) / (points - 1));
  return out;
}

// RMS of mean(curves[chosen]) - measured over the grid.
double RmsOfMean(const std::vector<std::vector<double>>& curves, const std::vector<std::size_t>& chosen,
                 const std::vector<double>& measured) {
  double sum = 0.0;
  for (std::size_t p = 0; p < measured.size(); ++p) {
    double mean = 0.0;
    for (std::size_t c : chosen) mean += curves[c][p];
    mean /= static_cast<double>(chosen.size());
    sum += (mean - measured[p]) * (mean - measured[p]);
  }
  return std::sqrt(sum / static_cast<double>(measured.size()));
}

}  // namespace

CurveDistance FirstDownstrokeDistance(const std::vector<RunRecord>& runs, const std::vector<double>& measured_displacement_m,
                                      const std::vector<double>& measured_force_n, const CurveDistanceOptions& options) {
  if (options.points < 2) throw std::invalid_argument("FirstDownstrokeDistance: points must be >= 2");
  if (!(options.confidence > 0.0 && options.confidence < 1.0))
    throw std::invalid_argument("FirstDownstrokeDistance: confidence must be in (0, 1)");
  if (options.resamples < 100) throw std::invalid_argument("FirstDownstrokeDistance: resamples must be >= 100");
  CurveDistance out;
  out.confidence = options.confidence;
  out.measured_n = NormalisedDownstroke(measured_displacement_m, measured_force_n, options.trigger_force_n, options.points);
  if (out.measured_n.empty())
    throw std::invalid_argument("the measured curve has no first downstroke of two or more samples at or above the trigger force " +
                                std::to_string(options.trigger_force_n) + " N");
  out.measured_peak_n = *std::max_element(out.measured_n.begin(), out.measured_n.end());
  for (int p = 0; p < options.points; ++p) out.stroke.push_back(double(p) / (options.points - 1));
  std::vector<std::vector<double>> curves;
  for (const RunRecord& run : runs) {
    if (!run.ok) continue;
    std::vector<double> c = NormalisedDownstroke(run.displacement_m, run.force_n, options.trigger_force_n, options.points);
    if (!c.empty()) curves.push_back(std::move(c));
  }
  out.runs = static_cast<int>(curves.size());
  if (curves.empty()) return out;
  std::vector<std::size_t> all(curves.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  out.mean_n.assign(out.stroke.size(), 0.0);
  for (const auto& c : curves)
    for (std::size_t p = 0; p < c.size(); ++p) out.mean_n[p] += c[p] / static_cast<double>(curves.size());
  out.rms_n = RmsOfMean(curves, all, out.measured_n);
  const double scale = out.measured_peak_n > 0.0 ? 100.0 / out.measured_peak_n : fit::kNaN;
  out.relative_percent = out.rms_n * scale;
  if (curves.size() < 2) return out;
  // Percentile bootstrap over the pellets: the distance of the mean curve is not a mean of
  // per-pellet distances, so its interval comes from resampling which pellets make the mean.
  base::Xoshiro256StarStar rng(options.seed);
  std::vector<double> distances(static_cast<std::size_t>(options.resamples));
  std::vector<std::size_t> chosen(curves.size());
  for (double& distance : distances) {
    for (std::size_t& c : chosen) c = static_cast<std::size_t>(rng.UniformBelow(curves.size()));
    distance = RmsOfMean(curves, chosen, out.measured_n) * scale;
  }
  std::sort(distances.begin(), distances.end());
  const auto at = [&](double q) {
    const double x = q * static_cast<double>(distances.size() - 1);
    const auto i = static_cast<std::size_t>(x);
    return i + 1 < distances.size() ? distances[i] + (x - static_cast<double>(i)) * (distances[i + 1] - distances[i])
                                    : distances.back();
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
    const std::size_t n = FirstDownstrokeLength(run.displacement_m);
    if (n < 2) continue;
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
