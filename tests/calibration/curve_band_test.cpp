// The replicate band of simulated curves against hand-made ones: straight lines F = a_i d whose
// mean and Student-t interval are known at every displacement, strokes of different length, a
// second cycle that must not enter, and runs that cannot contribute.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "pelletcal/calibration/curve_band.h"
#include "pelletcal/fit/mean_interval.h"

namespace pelletcal::calibration {
namespace {

// Two cycles: down to `stroke` (F = slope d), back up, then a second downstroke with ten times
// the force, so a band that reads past the first turn is visibly wrong.
RunRecord TwoCycles(double slope, double stroke, int samples_per_stroke = 50) {
  RunRecord run;
  run.ok = true;
  const auto add = [&](double d, double f) {
    run.displacement_m.push_back(d);
    run.force_n.push_back(f);
  };
  for (int i = 0; i <= samples_per_stroke; ++i) add(stroke * i / samples_per_stroke, slope * stroke * i / samples_per_stroke);
  for (int i = samples_per_stroke - 1; i >= 0; --i) add(stroke * i / samples_per_stroke, 0.0);
  for (int i = 1; i <= samples_per_stroke; ++i) add(stroke * i / samples_per_stroke, 10.0 * slope * stroke * i / samples_per_stroke);
  return run;
}

TEST(CurveBand, MeanAndIntervalOfStraightLinesAtEveryPoint) {
  const std::vector<double> slopes = {9000.0, 10000.0, 11500.0, 12000.0};  // N/m
  std::vector<RunRecord> runs;
  for (const double a : slopes) runs.push_back(TwoCycles(a, 2e-3));
  const CurveBand band = FirstDownstrokeBand(runs, 21);
  ASSERT_EQ(band.runs, 4);
  ASSERT_EQ(band.displacement_m.size(), 21u);
  EXPECT_DOUBLE_EQ(band.displacement_m.back(), 2e-3);
  const fit::MeanInterval slope = fit::ComputeMeanInterval(slopes);
  for (std::size_t p = 0; p < band.displacement_m.size(); ++p) {
    const double d = band.displacement_m[p];
    EXPECT_NEAR(band.mean_n[p], slope.mean * d, 1e-9) << p;
    EXPECT_NEAR(band.high_n[p] - band.mean_n[p], slope.half_width * d, 1e-9) << p;
    EXPECT_NEAR(band.mean_n[p] - band.low_n[p], slope.half_width * d, 1e-9) << p;
  }
  // t(0.975, 3) = 3.182: the half width is 3.182 s / 2 at the end of the stroke.
  EXPECT_NEAR((band.high_n.back() - band.mean_n.back()) / (slope.sd * 2e-3 / 2.0), 3.182, 1e-3);
}

TEST(CurveBand, GridEndsAtTheShortestStrokeAndSkipsRunsWithoutACurve) {
  std::vector<RunRecord> runs = {TwoCycles(10000.0, 2e-3), TwoCycles(10000.0, 1.5e-3, 7)};
  RunRecord failed = TwoCycles(1e9, 2e-3);
  failed.ok = false;
  RunRecord empty;
  empty.ok = true;
  runs.push_back(failed);
  runs.push_back(empty);
  const CurveBand band = FirstDownstrokeBand(runs, 4);
  EXPECT_EQ(band.runs, 2);
  EXPECT_DOUBLE_EQ(band.displacement_m.back(), 1.5e-3);
  for (std::size_t p = 0; p < band.displacement_m.size(); ++p)
    EXPECT_NEAR(band.mean_n[p], 10000.0 * band.displacement_m[p], 1e-9) << "linear between 7 samples too";
  EXPECT_EQ(FirstDownstrokeBand({empty}).runs, 0);
  EXPECT_TRUE(FirstDownstrokeBand({empty}).mean_n.empty());
  EXPECT_TRUE(std::isnan(FirstDownstrokeBand({runs[0]}, 3).high_n[1])) << "one run: no interval";
  EXPECT_THROW(FirstDownstrokeBand(runs, 1), std::invalid_argument);
}

}  // namespace
}  // namespace pelletcal::calibration
