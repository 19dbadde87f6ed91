// Resolution check of a calibration: the calibrated parameters re-simulated with finer spheres
// on packings matched to the calibration's in solid fraction and bonds per particle, so the
// comparison sees the sphere size alone (docs/calibrate.md "Resolution check").
//
// A bonded-particle model is calibrated at one resolution; its parameters mean something
// beyond that resolution only if the responses stay put when the spheres get smaller. The
// check states by how much they move, with an interval, for every response.
#pragma once

#include <string>
#include <vector>

#include "pelletcal/calibration/campaign.h"

namespace pelletcal::calibration {

struct ResolutionOptions {
  std::vector<double> particle_radii_m;  // finer sphere radii to try (m), each > 0
  int pellets = 0;                       // per radius; 0: the plan's replicates
};

// The packings a set of runs rests on (mean over the runs that report them; NaN if none).
struct PackingSummary {
  double solid_fraction = fit::kNaN;
  double bonds_per_particle = fit::kNaN;
};
PackingSummary SummarizePackings(const std::vector<RunRecord>& runs);

struct ResolutionLevel {
  double particle_radius_m = 0.0;
  PackingSummary requested;              // what the packings were asked for (the base's)
  PackingSummary achieved;               // what they reached
  std::vector<RunRecord> runs;           // after the plan's quasi-static repeats
  int quasi_static_reruns = 0;           // runs repeated at a lower plate speed
  int quasi_static_failures = 0;         // completed runs that still fail (or lack) the check
  // Runs that did not complete (finer grains crushed past the Hertz law's range, a step limit)
  // are left out of the statistics and shifts.
  FailedRuns Failed() const { return SummarizeFailedRuns(runs); }
  // Per response (plan order): the statistics against the measured value, and the shift of the
  // mean against the calibration resolution's, (mean - base) / base * 100, with its Welch
  // interval at the plan's confidence.
  std::vector<ResponseStats> responses;
  std::vector<double> shift_percent, shift_low_percent, shift_high_percent;
};

struct ResolutionCheck {
  int moisture_pct = 0;
  double base_particle_radius_m = 0.0;   // the calibration's
  PackingSummary base;                   // of the pellets the calibration's verdict rests on
  std::vector<ResolutionLevel> levels;
};

// Runs the check for one moisture content's reported point (its chosen round's parameters,
// compared with the pellets that round's verdict rests on). Seeds are new (kind 3).
// Throws PlanError on bad options.
ResolutionCheck RunResolutionCheck(const CampaignPlan& plan, const MoistureResult& result,
                                   const ResolutionOptions& options, RunExecutor& executor);

}  // namespace pelletcal::calibration
