// The calibration campaign per moisture content: design -> DEM runs -> second-order response
// surfaces with ANOVA -> target search -> verification with replicate pellets -> the round
// decision (verified, or a new round re-centred on the chosen point).
//
// The campaign is independent of where the simulations run: it hands batches of planned
// runs to a RunExecutor (threads, MPI ranks, a journal that resumes finished runs: all in the
// executor) and gets records back. Every random choice is a packing seed derived from the
// plan's seed and the run's place in the campaign, so the same plan gives the same numbers
// whatever the executor.
#pragma once

#include <map>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "pelletcal/calibration/factors.h"
#include "pelletcal/calibration/plan.h"
#include "pelletcal/fit/line_fit.h"
#include "pelletcal/fit/mean_interval.h"
#include "pelletcal/fit/response_surface.h"
#include "pelletcal/optimize/target_search.h"

namespace pelletcal::calibration {

// What the campaign needs back from one simulation.
struct RunRecord {
  std::string key;                           // e.g. "m10-r1-design-07"
  std::string file;                          // where the executor stored it ("" or "(memory)": nowhere)
  bool ok = false;
  std::string message;
  std::map<std::string, double> metrics_si;  // by canonical metric name
  std::vector<double> displacement_m, force_n;
  // A run of a joint calibration (CampaignPlan::loadings): every direction's curve by its name
  // ("axial", "radial"); displacement_m and force_n are the first direction's. Empty otherwise.
  struct Curve {
    std::vector<double> displacement_m, force_n;
  };
  std::map<std::string, Curve> curves_by_loading;
  double wall_s = 0.0;
  bool resumed = false;                      // read back instead of simulated
};

// Runs that did not complete (an overlap past the contact law's range, a step limit, a curve
// without a TPA): how many, and the first one's "key: message" ("" when none).
struct FailedRuns {
  int count = 0;
  std::string first;
};
FailedRuns SummarizeFailedRuns(const std::vector<RunRecord>& runs);

// A simulation the campaign asks for.
struct PlannedRun {
  std::string key;                 // unique in the campaign and stable across reruns
  FactorValues factors;            // the actual factor values it was built from
  core::SimulationConfig config;   // complete: factors and packing seed applied
};

struct MoistureResult;

class RunExecutor {
 public:
  virtual ~RunExecutor() = default;
  // Records of every run, in the order of `runs`. Throws to stop the campaign (interrupt,
  // a run that cannot be done); a simulation that failed comes back with ok == false.
  virtual std::vector<RunRecord> Run(const std::vector<PlannedRun>& runs) = 0;
  // Progress hooks.
  virtual void ExpectRuns(int /*count*/) {}                      // more runs are planned
  virtual void MoistureUpdated(const MoistureResult& /*partial*/) {}  // after every round
};

// Metric of a run in the response's report units; NaN when the run does not define it.
double MetricValue(const RunRecord& run, const ResponseMapping& response);
// Runs that failed the quasi-static check, or carry no verdict of it ("qs_pass" missing).
int CountQuasiStaticFailures(const std::vector<RunRecord>& runs);
bool PassedQuasiStatic(const RunRecord& run);
// Runs `batch`. With plan.require_quasi_static, a run that failed the check is run again on
// the same packing at half the plate speed (and twice the averaging window), up to
// plan.quasi_static_reruns times, and the slower record replaces it ("<key>-slow1", "-slow2",
// ...); *reruns counts the repeats. A failed simulation is not repeated.
std::vector<RunRecord> RunQuasiStatic(const CampaignPlan& plan, RunExecutor& executor, std::vector<PlannedRun> batch,
                                      int* reruns);

// Where a delta's confidence interval lies against the tolerance band [-tol, +tol].
enum class Verdict {
  kInside,     // the whole interval inside: matched, with the stated confidence
  kOutside,    // the whole interval outside: missed
  kUndecided,  // the interval straddles a band edge (or is undefined): more pellets needed
  kNotMeasured,  // a reported-only response without a measured value: no delta to judge
};
std::string_view VerdictName(Verdict verdict);  // "inside", "outside", "undecided", "not measured"

struct ResponseStats {
  double measured = fit::kNaN, measured_sd = fit::kNaN;
  double predicted = fit::kNaN;              // surrogate at the chosen point
  int n = 0;                                 // verification pellets
  double mean = fit::kNaN, sd = fit::kNaN;   // over the verification pellets
  double delta_percent = fit::kNaN;          // |mean - measured| / measured * 100
  // Signed delta (mean - measured) / measured * 100 and its confidence interval from the
  // pellets' Student-t interval of the mean (the measured mean is taken as the target).
  double delta_signed_percent = fit::kNaN;
  double delta_low_percent = fit::kNaN, delta_high_percent = fit::kNaN;
  Verdict verdict = Verdict::kUndecided;     // of the interval against tolerance_percent
  double tolerance_percent = fit::kNaN;      // the response's band (ResponseMapping::Tolerance)
};
// Verdict of [low, high] against [-tolerance, +tolerance]; NaN bounds are undecided.
Verdict JudgeInterval(double low_percent, double high_percent, double tolerance_percent);

// True when an undecided interval cannot become inside with `cap` pellets: the half width h
// that cap pellets of the same SD would give (Student t at `confidence`) leaves a certifiable
// band |delta| <= tolerance - h, and the interval's bound nearest zero lies beyond it (or the
// band is empty). Decided or undefined statistics are never futile.
bool CannotBeCertified(const ResponseStats& stats, int cap, double confidence);

// Conditional power of an undecided interval: the chance that `cap` pellets would bring it
// inside its band if the true delta were the current one and the SD stays. The cap's mean is
// then normal around the current mean with SD sd sqrt(cap - n) / cap (the pellets still to come),
// and it passes where |delta| <= tolerance - h with h the cap's half width at `confidence`.
// 1 for an interval already inside, 0 for one outside or an empty band; NaN when undefined.
double ConditionalPower(const ResponseStats& stats, int cap, double confidence);

// ---- The round decision -------------------------------------------------------------------

enum class RoundOutcome {
  kVerified,     // every matched response's interval is inside its band (whatever the search read)
  kRefine,       // verification missed: re-centre on the chosen point, step x shrink
  kRecentre,     // the targets lay outside the design's reach: re-centre, same step
  kUnreachable,  // outside the reach and no rounds left
  kStop,         // verification missed and no rounds left
};
std::string_view RoundOutcomeName(RoundOutcome outcome);  // "verified", "refine", ...

struct RoundState {
  int round = 1;                              // 1-based
  int max_rounds = 1;
  double tolerance_percent = 5.0;
  double shrink = 0.5;
  double alpha = 1.0;                         // axial distance of this round's design
  DesignLevels levels{};                      // this round's centre and step
  optimize::SearchStatus search_status = optimize::SearchStatus::kMatched;
  FactorValues chosen{};                      // the verified point, actual units
  // Each factor's range (CalibrationFactor::minimum, maximum; empty: 0 and +inf): the next
  // design stays inside it.
  std::vector<double> minimum, maximum;
  // Every matched response's statistics at the chosen point (delta and its interval).
  std::vector<ResponseStats> matched;
  // Pellets of that verdict that failed (or lack) the quasi-static check, when required.
  int quasi_static_failures = 0;
  // Pellets of that verdict whose run did not complete (unstable, a step limit, no TPA): the
  // model could not be simulated there, so the point cannot be verified, whatever the others say.
  int failed_pellets = 0;
};

struct RoundDecision {
  RoundOutcome outcome = RoundOutcome::kStop;
  // Largest matched |delta| (+inf when one is undefined), as reported.
  double largest_delta_percent = 0.0;
  // Largest matched |delta| / its own tolerance (+inf when one is undefined): the score rounds
  // are ranked by, so that -6 % in a 5 % band counts as worse than +25 % in a 30 % band.
  double largest_band_fraction = 0.0;
  // No matched interval lies wholly outside the band, but one straddles it: the round was
  // neither verified nor shown to miss (the verification pellets ran out first).
  bool undecided = false;
  // Every matched interval lies inside its band (whatever the quasi-static check said).
  bool inside = false;
  // The intervals may pass, but a pellet they rest on was not quasi-static.
  bool quasi_static_failed = false;
  // A pellet of the verdict did not complete (RoundState::failed_pellets).
  bool pellets_failed = false;
  // Levels of the next round (kRefine, kRecentre): centred on `chosen`, every step kept below
  // 0.9 of the room to the factor's range edges over alpha (at least half the wanted step; the
  // centre moves inwards where that is not enough) so the next design stays inside the ranges.
  DesignLevels next_levels{};
  bool continues() const { return outcome == RoundOutcome::kRefine || outcome == RoundOutcome::kRecentre; }
};

// Pure: what to do after a round. Verified means every matched response's interval is inside
// its band and every pellet of the verdict was quasi-static, whether or not the search matched
// (the pellets measure the point; the surfaces only predicted it); anything else starts the
// next round (or ends the moisture content when none is left).
RoundDecision NextRound(const RoundState& state);

// ---- Secant refinement (CampaignPlan::refine = kSecant) ---------------------------------------

// Broyden's rank-one update of the Jacobian `b` (responses x factors) after a step `dx` changed
// the relative deltas by `de`: row i becomes b_i + (de_i - b_i dx) dx^T / (dx^T dx). A row is
// updated only where |de_i| exceeds twice its standard error `de_se_i` (a change lost in the
// pellets' noise says nothing about the slope); `updated` (optional) says which rows were.
Eigen::MatrixXd BroydenUpdate(const Eigen::MatrixXd& b, const Eigen::VectorXd& dx, const Eigen::VectorXd& de,
                              const Eigen::VectorXd& de_se, std::vector<bool>* updated = nullptr);

struct SecantStep {
  Eigen::VectorXd x;      // the new point, coded
  double fraction = 1.0;  // of the full step taken: < 1 where the region's box |x_i| <= alpha cut it
};
// The minimum-norm step s with b s = -e from `x` (pseudo-inverse), shortened to stay in the
// box |x_i| <= alpha. A factor on the box's face that the step would push further out is held
// on the face and the step solved in the other factors (the shortest least-squares step there).
// `weights` (one per target, optional) scale the rows of b s = -e: with more targets than
// factors the least-squares compromise then weighs each delta in those units (the campaign
// passes 1 / each response's tolerance).
SecantStep SecantStepFrom(const Eigen::MatrixXd& b, const Eigen::VectorXd& x, const Eigen::VectorXd& e, double alpha,
                          const Eigen::VectorXd& weights = {});

// ---- Results --------------------------------------------------------------------------------

// The packing as a block in one response's surface, for a round whose distinct design points
// were each simulated on the same k packings (CampaignPlan::common_packings): the two-way
// layout design point x packing, y_ps = f(x_p) + b_s + e_ps, report units.
struct PackingBlocks {
  int points = 0;                   // distinct design points with the response defined on every packing
  int packings = 0;                 // k
  // SD of the packing effects b_s: the scatter the shared packings took out of the surface's
  // shape (it is left in its level). NaN with one packing or one point.
  double block_sd = fit::kNaN;
  // SD of a run about its point's mean plus its packing's effect (e_ps, including any
  // point x packing interaction): the scatter the shape still sees, per run. NaN for k = 1.
  double residual_sd = fit::kNaN;
  double fitted_centre = fit::kNaN;  // the fitted surface at X = 0, before the level correction
  int level_pellets = 0;             // earlier pellets at this round's centre that set the level
  double level_mean = fit::kNaN;     // their mean
  double level_shift = 0.0;          // added to the surface's intercept
};

// Block and residual SD of a complete two-way layout `y` (points x packings, every cell
// defined): the packings' variance component max(0, (MS_packings - MS_residual) / points) and
// the residual mean square on (points - 1)(packings - 1) degrees of freedom.
PackingBlocks BlockScatter(const Eigen::MatrixXd& y);

// The surface's level at the centre from its value fitted on k packings and n earlier pellets
// there (fresh packings at the same parameters): the fitted value carries the error of the mean
// of k packings, each pellet that of one, so each counts as one pellet of the same scatter:
// (k * fitted + sum pellets) / (k + n). Pellets that are not finite are skipped.
double CorrectedCentreLevel(double fitted_centre, int packings, const std::vector<double>& pellets);

// The distinct rows of a design (first appearance order), e.g. the 9 centre replicates of a
// CCD collapse to one: on the same packing they would be the same deterministic run.
Eigen::MatrixXd DistinctDesignPoints(const Eigen::MatrixXd& coded, double tolerance = 1e-9);

struct RoundResult {
  int round = 1;
  DesignLevels levels{};                   // design centre and step
  Eigen::MatrixXd coded;                   // coded point of every design run, N x k
  std::vector<RunRecord> design_runs;
  // With common packings (k = CampaignPlan::common_packings >= 1): the distinct design points
  // (P x k factors); design run p * k + s is point p on packing s. Empty otherwise.
  int common_packings = 0;
  Eigen::MatrixXd design_points;
  // One per response (plan order) with common packings; empty otherwise.
  std::vector<PackingBlocks> blocks;
  // Round 1 with common packings and CampaignPlan::level_pellets: pellets on fresh packings at
  // the design centre that set the surfaces' level (PackingBlocks::level_pellets).
  std::vector<RunRecord> level_runs;
  // Earlier runs of this moisture content (design and verification) inside this round's
  // design sphere ||X|| <= alpha; they enter its fits (CampaignPlan::pool_earlier_runs).
  std::vector<RunRecord> pooled_runs;
  Eigen::MatrixXd pooled_coded;            // their coded points, M x k
  std::vector<fit::FitReport> models;      // one per response, in plan order
  optimize::SearchResult search;
  FactorValues chosen_actual{};
  std::vector<RunRecord> verification_runs;
  std::vector<ResponseStats> verification; // one per response, from verification_runs
  // Fresh pellets at the same point after a passing verification (plan.confirm_on_fresh_seeds).
  std::vector<RunRecord> confirmation_runs;
  std::vector<ResponseStats> confirmation;
  // The matched response whose interval stopped the verification (or confirmation) early
  // because even the cap's pellets could not certify it (CampaignPlan::futility_stop); "" when
  // the batch ran until it decided or reached the cap.
  std::string verification_futile, confirmation_futile;
  // When that stop was the conditional-power one (plan.futility_power): the power at the stop
  // (the product over the matched responses); NaN when it was the interval rule or none.
  double futile_power = fit::kNaN;
  // A round of CampaignPlan::refine = kSecant: no design runs; `models` are the first round's
  // (for the report), `search.best.x` is the secant step's point in the first round's coding.
  bool secant = false;
  // The statistics the decision rests on: the confirmation when there is one.
  std::vector<ResponseStats> responses;
  // Runs of this round repeated at a lower plate speed because they failed the quasi-static
  // check (CampaignPlan::quasi_static_reruns); their records replace the faster ones.
  int quasi_static_reruns = 0;
  RoundDecision decision;
  bool verified() const { return decision.outcome == RoundOutcome::kVerified; }
  // Every pellet simulated at the chosen point: the verification pellets, then the confirmation's.
  std::vector<RunRecord> PelletsAtPoint() const;
  // Level, verification and confirmation pellets whose run did not complete. They are left out
  // of every mean and interval, and a round with one among the pellets of its verdict is not
  // verified. (A design run that fails still stops the campaign: the surfaces need every
  // design point.)
  FailedRuns FailedPellets() const;
};

enum class MoistureStatus { kVerified, kNotVerified, kUndecided, kUnreachable };
// "verified", "not verified", "undecided", "unreachable"
std::string_view MoistureStatusName(MoistureStatus status);

struct MoistureResult {
  int moisture_pct = 0;
  std::vector<RoundResult> rounds;
  // The reported round: the verified one, else the one whose largest |delta| is the smallest
  // fraction of its band (RoundDecision::largest_band_fraction).
  int chosen_round = -1;
  MoistureStatus status = MoistureStatus::kNotVerified;
  int runs = 0;                  // design, level, verification and confirmation runs of every round
  double wall_s = 0.0;           // wall time of this moisture content (resumed runs cost ~0)
  bool verified() const { return status == MoistureStatus::kVerified; }
  const RoundResult& Chosen() const { return rounds.at(static_cast<std::size_t>(chosen_round)); }
};

struct CampaignResult {
  std::vector<MoistureResult> results;
  double wall_s = 0.0;
};

// Checks before anything runs: measurements exist for every moisture content, and every
// round-1 design point is physical (factors > 0). Throws PlanError.
void ValidateCampaign(const CampaignPlan& plan, const std::vector<MeasuredRow>& measured,
                      const std::vector<int>& moistures);

// Runs the campaign for `moistures` (empty: every measured one) in that order.
CampaignResult RunCampaign(const CampaignPlan& plan, const std::vector<MeasuredRow>& measured,
                           const std::vector<int>& moistures, RunExecutor& executor);

// ---- Pieces of a round, exposed for tests and reports ----------------------------------------

// The design of one round (plan.design over DesignFactors(levels)).
doe::Design MakeRoundDesign(const CampaignPlan& plan, const DesignLevels& levels);
// Design runs of one round: every design row, or with common packings every distinct point
// on each of the k packings.
int DesignRunCount(const CampaignPlan& plan, const doe::Design& design);

// Packing seed of one run: a hash of the campaign seed and the run's place in the campaign
// (kind 0 = design run, 1 = verification pellet, 2 = confirmation pellet, 3 = resolution-check
// pellet, 4 = common packing of a round's design runs, index = packing, 5 = level pellet at
// round 1's centre), so every run has its own pellet and a rerun reproduces it. Fits in a
// signed 64-bit integer.
inline constexpr int kCommonPackingSeedKind = 4;
inline constexpr int kLevelPelletSeedKind = 5;
std::uint64_t RunSeed(std::uint64_t campaign_seed, int moisture, int round, int kind, int index);

struct EarlierRun {
  FactorValues actual;
  RunRecord run;
};
struct PooledRuns {
  std::vector<RunRecord> runs;
  Eigen::MatrixXd coded;  // M x k in the design's coding
};
// Earlier runs inside the design sphere ||X|| <= alpha whose matched responses are all
// defined, in the order given.
PooledRuns PoolEarlierRuns(const std::vector<EarlierRun>& earlier, const doe::Design& design,
                           const std::vector<ResponseMapping>& responses);

// Measured vs verification statistics of every response at the chosen point, intervals at
// `confidence` and verdicts against `tolerance_percent`.
std::vector<ResponseStats> SummarizeVerification(const std::vector<RunRecord>& runs,
                                                 const std::vector<ResponseMapping>& responses,
                                                 const MeasuredRow& measured,
                                                 const std::vector<fit::FitReport>& models,
                                                 const Eigen::VectorXd& chosen_coded, double confidence,
                                                 double tolerance_percent);

// ---- Trends against moisture ----------------------------------------------------------------

// Least-squares line of one calibrated factor against moisture content, over the verified
// moisture contents that share the plan's [simulation] material (a
// moisture content with its own, plan.simulation_by_moisture, calibrates other bonds).
struct ParameterTrend {
  std::string_view parameter;            // plan.factors[f]->report_name
  fit::LineFit line;                     // x = moisture in %, y = factor value (SI)
  std::vector<int> based_on_moisture_pct;
};
std::vector<ParameterTrend> FitParameterTrends(const CampaignResult& result, const CampaignPlan& plan);

}  // namespace pelletcal::calibration
