// A calibration campaign as typed values: what to simulate, which measured responses to
// match, the design and the rules of the refinement rounds. The command-line loader turns
// the campaign file into a CampaignPlan once; the campaign logic never reads a string
// setting.
#pragma once

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "pelletcal/calibration/factors.h"
#include "pelletcal/core/simulate.h"
#include "pelletcal/core/tpa_analysis.h"
#include "pelletcal/doe/design.h"
#include "pelletcal/optimize/target_search.h"

namespace pelletcal::calibration {

// Bad campaign input the library finds (a design point outside the physical range, a
// moisture content without measurements): one line naming the file, the value and the rule.
class PlanError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// One measured column of the texture analyser and the simulated TPA metric standing for it.
struct ResponseMapping {
  std::string column;                        // e.g. "chewiness_mJ" (report unit in the name)
  const core::MetricInfo* metric = nullptr;  // from core::TpaMetricTable()
  double weight = 0.0;                       // > 0: matched by the search; 0: fitted and reported only
  // The band this response's delta interval must lie in, percent; 0: the campaign's
  // tolerance_percent. A metric the model reproduces less closely (springiness of a 0.04 mm
  // recovery) can be matched within a wider band without loosening the others.
  double tolerance_percent = 0.0;
  // A plan calibrated against several loading directions at once (WithJointLoadings): the
  // direction this response was measured in. Its column is then "<direction>_<measured column>"
  // ("radial_hardness_N") and its run metric "<direction>_<metric>" ("radial_hardness").
  bool joint = false;
  core::Loading loading = core::Loading::kAxial;
  bool matched() const { return weight > 0.0; }
  // The measurements file's column: `column` without the direction.
  std::string MeasuredColumn() const;
  // Key of the run metric in RunRecord::metrics_si.
  std::string MetricKey() const;
  double Tolerance(double campaign_tolerance_percent) const {
    return tolerance_percent > 0.0 ? tolerance_percent : campaign_tolerance_percent;
  }
};

// How a round after the first picks its point.
enum class RefineMethod {
  // A new design around the previous chosen point (step x shrink), new surfaces, a new search.
  kDesign,
  // No new design: a quasi-Newton step on the verification means. The relative deltas e at the
  // last point and a Jacobian B (round 1's surfaces' slopes there, then corrected by Broyden's
  // update from each observed change of the means) give the minimum-norm step B s = -e. The
  // means of 30+ pellets are far more precise than slopes fitted on k common packings.
  kSecant,
};

// How a round's verdict is certified against the several rounds a moisture content may take
// (docs/calibrate.md, "Several rounds").
enum class VerificationRule {
  // A round whose verification pellets pass is re-verified on fresh pellets, which decide alone
  // (confirm_on_fresh_seeds, correct_confirmation_looks).
  kConfirm,
  // Each round's own verification pellets decide (they are new seeds at a point chosen before
  // they were drawn), and the error 1 - confidence is spent over every round and look: each look
  // of each round is judged at 1 - (1 - confidence) / (max_rounds x looks), so the chance that any
  // round of the moisture content certifies a point outside its band stays within the stated
  // confidence. No confirmation batch.
  kSpend,
};

struct CampaignPlan {
  std::string source;                        // the campaign file, for messages
  core::SimulationConfig simulation;         // base run; factors and packing seed vary per run
  std::vector<ResponseMapping> responses;    // at least one matched
  // Loading directions calibrated together ("loading = [\"axial\", \"radial\"]", `--loading
  // axial,radial`): every run is simulated in each, on the same packing, and every response is
  // matched per direction (WithJointLoadings). Empty: the one direction of `simulation`.
  std::vector<core::Loading> loadings;
  // The design's factors: the three bond factors and any sub-model ones ([factors.*]).
  FactorSet factors = BondFactors();
  DesignLevels default_levels;               // one per factor, in `factors`' order
  std::map<int, DesignLevels> levels_by_moisture;  // overrides per moisture content (%)
  // The base run of a moisture content whose material differs from `simulation` (moisture
  // softens the grains and plasticises the binder): [moisture.N.simulation] of the campaign file.
  std::map<int, core::SimulationConfig> simulation_by_moisture;
  // The design of every round: k = factors.size(); alpha rule, alpha and centre points from the file.
  doe::CcdOptions design;
  optimize::Region region = optimize::Region::kBox;
  // Verification pellets are added `replicates` at a time until every matched delta's
  // interval is decided (inside or outside +-tolerance) or `max_replicates` is reached.
  int replicates = 3;                        // first batch and batch size, >= 1
  int max_replicates = 0;                    // cap; 0 or < replicates: one batch only
  double confidence = 0.95;                  // of the delta intervals, in (0, 1)
  double tolerance_percent = 5.0;            // verified: every matched delta's interval inside +-tolerance, > 0
  // A round that passes is confirmed on pellets never used before (fresh seeds, the same
  // sequential rule), and the verdict is theirs: the pellets that picked the round among
  // several tries do not also certify it.
  bool confirm_on_fresh_seeds = true;
  VerificationRule verification = VerificationRule::kConfirm;
  // The confirmation adds pellets until its interval decides, so it looks at the data up to
  // SequentialLooks() times; with this set each look's interval is at 1 - (1 - confidence) /
  // looks (Bonferroni), so the certifying verdict keeps its stated confidence over all looks.
  bool correct_confirmation_looks = true;
  // Stop adding pellets once an undecided interval shows that even the cap could not bring
  // it inside the band: its bound nearest zero lies beyond tolerance - the half width the
  // cap's pellets would give (at the current SD). The round then refines at once.
  bool futility_stop = true;
  // With futility_stop, also stop when the conditional power falls below this: the chance,
  // were the current deltas the truth, that the cap's pellets would put every matched interval
  // inside its band (the product over the matched responses, ConditionalPower). In [0, 1);
  // 0: off (the interval rule above only).
  double futility_power = 0.0;
  // A round is verified only when every pellet its verdict rests on passed the quasi-static
  // criteria (core::CheckQuasiStatic, run metric "qs_pass"); failures are counted per round
  // either way.
  bool require_quasi_static = true;
  // With require_quasi_static, a run that fails the check is run again on the same packing at
  // half the plate speed (the analysis window, a displacement window on the instrument,
  // doubled in time), up to this many times; the slower run replaces it. 0..4.
  int quasi_static_reruns = 1;
  int max_rounds = 3;                        // design rounds per moisture content, >= 1
  double shrink = 0.5;                       // step multiplier of a refinement round, in (0, 1]
  RefineMethod refine = RefineMethod::kDesign;
  // The surfaces' target search weighs each matched response's relative error in units of its
  // own band: weight x (tolerance_percent / its band)^2, so that -9 % in a 5 % band costs more
  // than +12 % in a 30 % band (the secant steps weigh the same way). False: the weights alone
  // (how the campaigns of experiments/paper searched; with every band equal both are the same).
  bool search_in_band_units = true;
  bool pool_earlier_runs = true;             // later rounds also fit earlier runs inside their region
  // Common random numbers for the design runs: 0 gives every design run a packing of its own
  // (the packing scatter of a pellet is in every design point). k >= 1 simulates each distinct
  // design point (the centre replicates collapse to one) on the same k packings of the round,
  // and the surfaces are fitted with the packing as a block, so they see the parameters and
  // not the packings. Earlier runs are then not pooled raw (they would mix packings); with
  // pool_earlier_runs the surface's level at the centre is corrected with the earlier pellets
  // there instead (docs/calibrate.md). 0..50.
  int common_packings = 0;
  // With common packings, the level of round 1's surfaces carries the error of the mean of
  // only k packings (the 146-sphere pellet: ~8 % of hardness with k = 2), so its search lands
  // off target by about that much. level_pellets >= 1 simulates, after the design runs, that
  // many pellets on fresh packings at the design centre of every round without earlier pellets
  // there (round 1; every round without pool_earlier_runs) and corrects the level with them,
  // as later rounds are corrected with the previous round's verification pellets. 0..500.
  int level_pellets = 0;
  std::uint64_t seed = 1;                    // root of every packing seed

  DesignLevels LevelsFor(int moisture_pct) const;
  // simulation_by_moisture's entry for the moisture content, else `simulation`.
  const core::SimulationConfig& SimulationFor(int moisture_pct) const;
  // The most pellets one verdict may rest on: max(replicates, max_replicates).
  int PelletCap() const;
  // Looks of a sequential batch: ceil(PelletCap() / replicates).
  int SequentialLooks() const;
  // Confidence of each look: `confidence`, or for the confirmation with
  // correct_confirmation_looks the Bonferroni share 1 - (1 - confidence) / SequentialLooks();
  // with VerificationRule::kSpend every verification look's share of every round,
  // 1 - (1 - confidence) / (max_rounds x SequentialLooks()).
  double LookConfidence(bool confirmation) const;
  // The confidence of the intervals a verdict rests on: the spent share (kSpend), the
  // confirmation's looks (kConfirm with confirm_on_fresh_seeds), else `confidence`.
  double VerdictConfidence() const;
  // False (with a one-line message naming the field) when a rule above is broken.
  bool IsValid(std::string* error) const;
};

// "axial" or "radial", and back (false for any other name).
std::string_view LoadingName(core::Loading loading);
bool LoadingFromName(std::string_view name, core::Loading* loading);

// `plan` calibrated against every direction of `loadings` (two or more, each once) at once:
// each response once per direction, in direction order, column and metric prefixed with the
// direction's name (ResponseMapping::joint). Throws PlanError on a repeated direction or a plan
// that is joint already.
CampaignPlan WithJointLoadings(CampaignPlan plan, const std::vector<core::Loading>& loadings);

// Measured TPA means (and SDs when present) of one moisture content, in report units.
struct MeasuredRow {
  int moisture_pct = 0;
  std::map<std::string, double> mean;  // by column name
  std::map<std::string, double> sd;    // by column name
};

}  // namespace pelletcal::calibration
