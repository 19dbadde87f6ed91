#include "pelletcal/calibration/curve_band.h"

#include <algorithm>
#include <cstddef>
#include <limits>
#include <stdexcept>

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

}  // namespace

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
