// The replicate band of simulated curves against hand-made ones: straight lines F = a_i d whose
// mean and Student-t interval are known at every displacement, strokes of different length, a
// second cycle that must not enter, and runs that cannot contribute.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "pelletcal/calibration/curve_band.h"
#include "pelletcal/base/random.h"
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

// sqrt(mean of s^2) over s = p / (P - 1), p = 0 .. P - 1: the RMS of a straight line F = c s
// is c times this.
double RmsOfUnitRamp(int points) { return std::sqrt((2.0 * points - 1.0) / (6.0 * (points - 1.0))); }

TEST(CurveDistance, StraightLinesOnTheNormalisedStrokeGiveTheAnalyticDistance) {
  // Pellets F = a_i d to a 2 mm stroke; a measured pellet slightly taller (2.1 mm stroke) with
  // slope b. On s = d / stroke the mean simulated line is mean(a) 2 mm s, the measured one
  // b 2.1 mm s, so the RMS is |mean(a) 2 - b 2.1| mm x RmsOfUnitRamp and the peak b 2.1 mm.
  const std::vector<double> slopes = {9000.0, 10000.0, 11500.0, 12000.0};
  std::vector<RunRecord> runs;
  for (const double a : slopes) runs.push_back(TwoCycles(a, 2e-3));
  const RunRecord measured = TwoCycles(8000.0, 2.1e-3, 80);
  CurveDistanceOptions options;
  options.trigger_force_n = 0.0;
  options.points = 51;
  const CurveDistance d = FirstDownstrokeDistance(runs, measured.displacement_m, measured.force_n, options);
  EXPECT_EQ(d.runs, 4);
  const double mean_a = (9000.0 + 10000.0 + 11500.0 + 12000.0) / 4.0;
  const double peak = 8000.0 * 2.1e-3;
  EXPECT_NEAR(d.measured_peak_n, peak, 1e-12);
  // The sample mean's own distance, and the distance with the slopes' scatter taken off:
  // var(a) (2 mm)^2 s^2 / 4 at every s.
  EXPECT_NEAR(d.raw_rms_n, std::abs(mean_a * 2e-3 - peak) * RmsOfUnitRamp(51), 1e-12);
  const double var_a = fit::ComputeMeanInterval(slopes).sd * fit::ComputeMeanInterval(slopes).sd;
  EXPECT_NEAR(d.rms_n,
              std::sqrt(std::pow(mean_a * 2e-3 - peak, 2) - var_a * 4e-6 / 4.0) * RmsOfUnitRamp(51), 1e-9);
  EXPECT_LT(d.rms_n, d.raw_rms_n);
  EXPECT_NEAR(d.relative_percent, 100.0 * d.rms_n / peak, 1e-12);
  EXPECT_LE(d.low_percent, d.relative_percent);
  EXPECT_GE(d.high_percent, d.relative_percent);
  ASSERT_EQ(d.stroke.size(), 51u);
  EXPECT_NEAR(d.mean_n.back(), mean_a * 2e-3, 1e-12);
  EXPECT_NEAR(d.measured_n[25], 0.5 * peak, 1e-12);
  // The same runs and seed give the same interval; the second cycle (10x the force) never enters.
  const CurveDistance again = FirstDownstrokeDistance(runs, measured.displacement_m, measured.force_n, options);
  EXPECT_EQ(again.low_percent, d.low_percent);
  EXPECT_EQ(again.high_percent, d.high_percent);
  // A measured curve equal to every pellet's is at distance 0.
  const CurveDistance same = FirstDownstrokeDistance({runs[1], runs[1]}, runs[1].displacement_m, runs[1].force_n, options);
  EXPECT_EQ(same.rms_n, 0.0);
  EXPECT_EQ(same.high_percent, 0.0);
}

TEST(CurveDistance, TheBootstrapIntervalHasTheWidthOfTheMeansStandardError) {
  // 40 pellets whose slopes scatter by SD s: far from a zero distance the distance is linear in
  // mean(a), so its interval is about +- 1.96 s / sqrt(40) in slope, i.e. that x stroke x
  // RmsOfUnitRamp relative to the measured peak.
  std::vector<double> slopes;
  for (int i = 0; i < 40; ++i) slopes.push_back(10000.0 + 1500.0 * std::sin(1.7 * i + 0.3));
  std::vector<RunRecord> runs;
  for (const double a : slopes) runs.push_back(TwoCycles(a, 2e-3));
  const RunRecord measured = TwoCycles(7000.0, 2e-3);
  CurveDistanceOptions options;
  options.trigger_force_n = 0.0;
  options.resamples = 20000;
  const CurveDistance d = FirstDownstrokeDistance(runs, measured.displacement_m, measured.force_n, options);
  const fit::MeanInterval m = fit::ComputeMeanInterval(slopes);
  const double se_percent = m.sd / std::sqrt(40.0) * 2e-3 * RmsOfUnitRamp(options.points) / (7000.0 * 2e-3) * 100.0;
  EXPECT_NEAR((d.high_percent - d.low_percent) / 2.0, 1.96 * se_percent, 0.12 * 1.96 * se_percent);
  EXPECT_NEAR((d.high_percent + d.low_percent) / 2.0, d.relative_percent, 0.2 * se_percent);
}

TEST(CurveDistance, EachCurveStartsAtItsTrigger) {
  // A measured curve that records 0.5 mm of approach before contact: cut at its trigger it is
  // the pellets' line again, to within the sample where the trigger falls.
  RunRecord measured;
  for (int i = 0; i <= 400; ++i) {
    const double d = 2.5e-3 * i / 400.0;
    measured.displacement_m.push_back(d);
    measured.force_n.push_back(d <= 0.5e-3 ? 0.0 : 10000.0 * (d - 0.5e-3));
  }
  const std::vector<RunRecord> runs = {TwoCycles(10000.0, 2e-3, 400), TwoCycles(10000.0, 2e-3, 400)};
  CurveDistanceOptions options;
  options.trigger_force_n = 0.2;
  const CurveDistance d = FirstDownstrokeDistance(runs, measured.displacement_m, measured.force_n, options);
  EXPECT_LT(d.relative_percent, 0.5);
  // Without the trigger the approach counts and the curves differ by a fifth of the stroke.
  options.trigger_force_n = 0.0;
  EXPECT_GT(FirstDownstrokeDistance(runs, measured.displacement_m, measured.force_n, options).relative_percent, 5.0);
  // A measured curve that never reaches its trigger cannot be compared.
  options.trigger_force_n = 1e3;
  EXPECT_THROW(FirstDownstrokeDistance(runs, measured.displacement_m, measured.force_n, options), std::invalid_argument);
  options.trigger_force_n = 0.2;
  EXPECT_EQ(FirstDownstrokeDistance({}, measured.displacement_m, measured.force_n, options).runs, 0);
}

// Coverage of the interval, by simulation: pellets whose slopes scatter uniformly about a true
// mean curve, a measured curve 5 % above it (true distance known) or on it (true distance 0).
// A 95 % interval must contain the truth in about 95 % of the draws; the uncorrected distance
// of the mean curve would miss the 0 every time.
TEST(CurveDistance, TheIntervalCoversTheTrueDistance) {
  base::Xoshiro256StarStar rng(20261224);
  CurveDistanceOptions options;
  options.trigger_force_n = 0.0;
  options.points = 21;
  options.resamples = 400;
  for (const double offset : {0.05, 0.0}) {
    const RunRecord measured = TwoCycles(10000.0 * (1.0 + offset), 2e-3, 20);
    const double truth = 100.0 * offset / (1.0 + offset) * RmsOfUnitRamp(options.points);
    int covered = 0, raw_above = 0;
    const int trials = 200;
    for (int t = 0; t < trials; ++t) {
      std::vector<RunRecord> runs;
      for (int i = 0; i < 15; ++i) runs.push_back(TwoCycles(10000.0 * (1.0 + 0.25 * (2.0 * rng.Uniform() - 1.0)), 2e-3, 20));
      options.seed = static_cast<std::uint64_t>(t + 1);
      const CurveDistance d = FirstDownstrokeDistance(runs, measured.displacement_m, measured.force_n, options);
      covered += d.low_percent <= truth + 1e-12 && truth <= d.high_percent + 1e-12;
      raw_above += d.raw_relative_percent > truth + 1e-12;
    }
    EXPECT_GE(covered, 0.88 * trials) << "offset " << offset;
    EXPECT_LE(covered, 0.995 * trials) << "offset " << offset;
    if (offset == 0.0) {
      EXPECT_EQ(raw_above, trials);  // why the correction is there
    }
  }
}

TEST(CurveDistance, InstrumentNoiseIsNotTheTurnAndBadCurvesSayWhy) {
  // A measured downstroke with 2 um of jitter after mid-stroke on a 2 mm stroke, then a dwell at
  // the turn where the force relaxes: the turn is the first sample at full travel.
  RunRecord measured;
  for (int i = 0; i <= 200; ++i) {
    const double d = 2e-3 * i / 200.0 + (i > 120 && i % 2 ? -2e-6 : 0.0);
    measured.displacement_m.push_back(d);
    measured.force_n.push_back(1e4 * 2e-3 * i / 200.0);
  }
  for (int i = 0; i < 20; ++i) {  // dwell: force relaxes by 30 %
    measured.displacement_m.push_back(2e-3);
    measured.force_n.push_back(20.0 * (1.0 - 0.015 * (i + 1)));
  }
  for (int i = 1; i <= 50; ++i) {
    measured.displacement_m.push_back(2e-3 * (1.0 - i / 50.0));
    measured.force_n.push_back(0.0);
  }
  const std::vector<RunRecord> runs = {TwoCycles(1e4, 2e-3, 200), TwoCycles(1e4, 2e-3, 200)};
  CurveDistanceOptions options;
  options.trigger_force_n = 0.0;
  const CurveDistance d = FirstDownstrokeDistance(runs, measured.displacement_m, measured.force_n, options);
  EXPECT_NEAR(d.measured_peak_n, 20.0, 1e-9);   // at the turn, not after the dwell
  EXPECT_NEAR(d.measured_n.back(), 20.0, 1e-9);
  EXPECT_LT(d.relative_percent, 0.2);
  // A curve that moves the wrong way, and one with a number missing, are refused with the reason.
  RunRecord backwards = measured;
  for (double& x : backwards.displacement_m) x = -x;
  try {
    FirstDownstrokeDistance(runs, backwards.displacement_m, backwards.force_n, options);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no travel"), std::string::npos) << e.what();
  }
  RunRecord gap = measured;
  gap.force_n[50] = std::nan("");
  try {
    FirstDownstrokeDistance(runs, gap.displacement_m, gap.force_n, options);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("not a number at index 50"), std::string::npos) << e.what();
  }
  // A simulated pellet with a number missing is left out, not averaged in.
  RunRecord broken = runs[0];
  broken.force_n[10] = std::nan("");
  EXPECT_EQ(FirstDownstrokeDistance({runs[0], broken}, measured.displacement_m, measured.force_n, options).runs, 1);
  options.trigger_force_n = -1.0;
  EXPECT_THROW(FirstDownstrokeDistance(runs, measured.displacement_m, measured.force_n, options), std::invalid_argument);
}

}  // namespace
}  // namespace pelletcal::calibration
