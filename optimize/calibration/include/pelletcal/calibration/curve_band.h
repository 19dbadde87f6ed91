// The replicate band of a set of simulated TPA curves: every run's first downstroke resampled
// on one displacement grid, with the mean force and its Student-t interval at each point, so
// that a report can show the curve a calibration stands for (not one packing's) next to the
// measurements.
#pragma once

#include <cstdint>
#include <vector>

#include "pelletcal/calibration/campaign.h"

namespace pelletcal::calibration {

struct CurveBand {
  int runs = 0;                        // runs with a usable first downstroke
  std::vector<double> displacement_m;  // grid, 0 .. the shortest run's stroke
  std::vector<double> mean_n;          // mean force at each grid point
  std::vector<double> low_n, high_n;   // its interval at `confidence` (NaN with fewer than 2 runs)
};

// The first downstroke of a curve is its samples from the start up to the first sample at the
// largest displacement of the first cycle (the curve turns there). Runs that failed, or have no
// curve, or fewer than 2 samples before the turn, are left out. `points` >= 2 grid points;
// force linear between samples.
CurveBand FirstDownstrokeBand(const std::vector<RunRecord>& runs, int points = 60, double confidence = 0.95);

// A measured force-displacement curve against the simulated pellets at one point: the first
// downstroke of each curve from its trigger (the first sample at or above trigger_force_n, its
// displacement taken as 0) to its turn, on the normalised stroke s = d / d_turn in [0, 1], so
// the comparison is of the curve's shape and level, not of the specimen's height (a pellet of
// 6.9 mm and one of 6.8 mm both travel 30 %). The turn is found with the TPA analysis's 1 %
// hysteresis, so instrument noise is not a turn. The distance is the RMS over s of the true
// mean simulated force minus the measured one, relative to the measured peak, estimated without
// the bias the pellets' scatter gives the mean curve's distance (mean_s var / n is taken off the
// squared distance); its interval is a percentile bootstrap over the pellets of that estimate
// (seeded: the same runs give the same interval), clipped at 0.
struct CurveDistance {
  int runs = 0;                          // simulated pellets with a usable first downstroke
  double measured_peak_n = fit::kNaN;    // largest measured force of the first downstroke
  double rms_n = fit::kNaN;              // RMS over s of mean simulated - measured, scatter-corrected
  double relative_percent = fit::kNaN;   // rms_n / measured_peak_n * 100
  double low_percent = fit::kNaN, high_percent = fit::kNaN;  // its interval (NaN below 2 pellets)
  double raw_rms_n = fit::kNaN;          // the sample mean curve's own RMS distance (biased upwards)
  double raw_relative_percent = fit::kNaN;
  double confidence = 0.95;
  std::vector<double> stroke;            // s, `points` values from 0 to 1
  std::vector<double> measured_n;        // measured force at each s
  std::vector<double> mean_n;            // mean simulated force at each s
};
struct CurveDistanceOptions {
  int points = 101;                      // >= 2
  double trigger_force_n = 0.2;          // >= 0: where each curve starts
  double confidence = 0.95;              // in (0, 1)
  int resamples = 2000;                  // bootstrap resamples, >= 100
  std::uint64_t seed = 1;
};
// Throws std::invalid_argument when the measured curve has no usable first downstroke (the
// message says why: no force at the trigger, no travel, a sample that is not a number); runs
// that have none are left out.
CurveDistance FirstDownstrokeDistance(const std::vector<RunRecord>& runs, const std::vector<double>& measured_displacement_m,
                                      const std::vector<double>& measured_force_n, const CurveDistanceOptions& options = {});

}  // namespace pelletcal::calibration
