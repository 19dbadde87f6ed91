// Resolution check of a calibration: the calibrated parameters re-simulated with finer spheres
// on packings matched to the calibration's in solid fraction and bonds per particle, so the
// comparison sees the sphere size alone (docs/calibrate.md "Resolution check").
//
// A bonded-particle model is calibrated at one resolution; its parameters mean something
// beyond that resolution only if the responses stay put when the spheres get smaller. The
// check states by how much they move, with an interval, for every response.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "pelletcal/calibration/campaign.h"

namespace pelletcal::calibration {

// How the bond stiffness is carried from the calibration's sphere radius R0 to a finer R.
// A parallel bond's k_n and k_t are stiffnesses per unit area (N/m^3); a chain of bonds across
// a pellet of height H has about H / 2R of them in series, so at fixed k_n the pellet's elastic
// modulus falls in proportion to R (docs/model.md §2.3).
enum class StiffnessTransfer {
  kFixed,    // k_n and k_t as calibrated
  kModulus,  // the bond_stiffness factor (k_n = k_t) times R0 / R: the bond modulus k_n (R_i + R_j) is held
};
// "fixed", "modulus"; ParseStiffnessTransfer throws PlanError naming the value otherwise.
std::string_view StiffnessTransferName(StiffnessTransfer transfer);
StiffnessTransfer ParseStiffnessTransfer(std::string_view name);

struct ResolutionOptions {
  std::vector<double> particle_radii_m;  // finer sphere radii to try (m), each > 0
  int pellets = 0;                       // per radius; 0: the plan's replicates
  StiffnessTransfer stiffness = StiffnessTransfer::kFixed;
  // g: the hardening or softening ratio h (a factor or a fixed setting) is carried as
  // h x (R/R0)^g, so the plastic displacement over which a softening bond gives way, R_B/|h|,
  // scales as R^(1-g): g = 0 keeps h as calibrated (a length proportional to the sphere size),
  // g = 1 holds it as a length. In [0, 2].
  double softening_exponent = 0.0;
};
// "" when the exponent is allowed, else the one-line rule naming its value.
std::string SofteningExponentError(double exponent);

// The packings a set of runs rests on (mean over the runs that report them; NaN if none).
struct PackingSummary {
  double solid_fraction = fit::kNaN;
  double bonds_per_particle = fit::kNaN;
};
PackingSummary SummarizePackings(const std::vector<RunRecord>& runs);

struct ResolutionLevel {
  double particle_radius_m = 0.0;
  double stiffness_scale = 1.0;          // what k_n and k_t were multiplied by (StiffnessTransfer)
  double softening_scale = 1.0;          // what h was multiplied by, (R/R0)^g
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
  // Per response: whether the finer spheres move it by less than its tolerance, judged on the
  // shift's interval as a verdict is on delta's (JudgeInterval): inside when the whole interval
  // lies within +-tolerance, outside when it lies wholly beyond, undecided otherwise.
  std::vector<Verdict> shift_verdict;
};

struct ResolutionCheck {
  int moisture_pct = 0;
  double base_particle_radius_m = 0.0;   // the calibration's
  StiffnessTransfer stiffness_transfer = StiffnessTransfer::kFixed;
  double softening_exponent = 0.0;
  PackingSummary base;                   // of the pellets the calibration's verdict rests on
  std::vector<ResolutionLevel> levels;
  double wall_s = 0.0;                   // wall time of the check (resumed runs cost ~0)
};

// Runs the check for one moisture content's reported point (its chosen round's parameters,
// compared with the pellets that round's verdict rests on). Seeds are new (kind 3).
// Throws PlanError on bad options.
ResolutionCheck RunResolutionCheck(const CampaignPlan& plan, const MoistureResult& result,
                                   const ResolutionOptions& options, RunExecutor& executor);

}  // namespace pelletcal::calibration
