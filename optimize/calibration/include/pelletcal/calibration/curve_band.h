// The replicate band of a set of simulated TPA curves: every run's first downstroke resampled
// on one displacement grid, with the mean force and its Student-t interval at each point, so
// that a report can show the curve a calibration stands for (not one packing's) next to the
// measurements.
#pragma once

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

}  // namespace pelletcal::calibration
