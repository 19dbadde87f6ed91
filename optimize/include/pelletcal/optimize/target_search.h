// Target search on fitted response surfaces: find coded factor settings inside the design
// region whose predicted responses match measured targets.
//
// Objective (docs/model.md §8.1): J(X) = sum_k w_k ((Yhat_k(X) - T_k) / T_k)^2, or the
// Derringer-Suich desirability D(X) (§8.3), maximised. Region: the box |X_i| <= alpha,
// optionally intersected with the sphere ||X|| <= alpha.
//
// Search: a seeded multistart (low-discrepancy Sobol starts inside the region plus the
// centre), each start polished by a local NLopt method (BOBYQA in the box, COBYLA when the
// sphere constraint is on), followed by a global DIRECT-L pass as a safety net. All distinct
// local optima are kept. With fewer targets than factors the exact solutions form a manifold
// (a curve for 2 targets and 3 factors): when several distinct exact matches are found the
// result says so and picks one by the stated rule (default: nearest the design centre,
// i.e. minimum ||X||, found by a constrained polish), listing the others as alternatives.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "pelletcal/fit/response_surface.h"

namespace pelletcal::optimize {

enum class Objective { kRelativeSquaredError, kDesirability };
enum class Region { kBox, kBoxAndSphere };
enum class Selection {
  kNearestCentre,    // minimum ||X|| among the exact matches
  kLowestObjective,  // the best objective value (ties: nearest the centre)
};

// Desirability goal for one response (Derringer & Suich 1980, Design-Expert form).
enum class Goal { kTarget, kMaximize, kMinimize, kInRange };

struct Target {
  std::string response;   // must name one of the responses passed in
  double value = 0.0;     // target T (non-zero for the relative-error objective)
  double weight = 1.0;    // w_k in J; importance r_k in D; > 0
  // Desirability only: limits L < T < U and shape exponents s (below T) and t (above T).
  // When lower/upper are NaN they default to T -/+ 50 % of |T|.
  Goal goal = Goal::kTarget;
  double lower = fit::kNaN, upper = fit::kNaN;
  double shape_lower = 1.0, shape_upper = 1.0;
};

// Local methods: LN_BOBYQA for J in the box, LN_SBPLX for the desirability in the box (it
// has kinks), LN_COBYLA whenever the sphere constraint is on; each is restarted from its
// result until a restart no longer moves it. The nearest-centre polish minimises ||X||
// with LD_SLSQP and the surrogates' gradients subject to Yhat_k = T_k (the exact
// solutions), or, where that is infeasible, to every target staying within
// match_tolerance (LN_COBYLA as the last fallback). Every local
// search stops on xtol_rel (and an absolute xtol_rel * alpha, for points near the centre),
// on max_evaluations, or on an exact match to round-off; the global DIRECT-L pass gets
// max_evaluations too. xtol_rel must be in (0, 1). See docs/optimize.md.
struct SearchOptions {
  Objective objective = Objective::kRelativeSquaredError;
  Region region = Region::kBox;
  double alpha = 1.682;              // half-width of the box / radius of the sphere, > 0
  Selection selection = Selection::kNearestCentre;
  int num_starts = 64;               // multistart points, >= 1
  // (num_starts scrambled Sobol points, at most 1000000; the centre is always tried too.)
  std::uint64_t seed = 1;            // scrambles the low-discrepancy starts
  int max_evaluations = 20000;       // per local search, >= 10
  double xtol_rel = 1e-10;
  // A point "matches" when every |Yhat_k - T_k| / |T_k| <= match_tolerance.
  // (Desirability goals other than kTarget: kMaximize / kMinimize match when d_k >=
  // 1 - match_tolerance, kInRange when L <= Yhat <= U. A zero target, allowed only for the
  // desirability with explicit limits, uses (U - L) / 2 in place of |T|.) In (0, 1).
  double match_tolerance = 1e-3;
  // Two optima are distinct when their coded distance exceeds this.
  double distinct_distance = 1e-2;
  bool IsValid(std::string* error) const;
};

struct Candidate {
  Eigen::VectorXd x;                   // coded settings
  std::vector<double> predicted;       // per target, in target order
  std::vector<double> relative_error;  // |Yhat - T| / |T| per target
  double objective = fit::kNaN;        // J (or 1 - D for desirability)
  double desirability = fit::kNaN;     // D (computed for both objectives)
  double norm = fit::kNaN;             // ||x||
  bool matches = false;                // all relative errors within match_tolerance
};

enum class SearchStatus {
  kNotRun,
  kMatched,           // a point inside the region reproduces every target within tolerance
  kUnreachable,       // no point matches; `best` is the closest point found
  kInvalidInput,      // bad options, unknown response, zero target, ...
  kFailure,           // NLopt failed on every start (message says why)
};

struct SearchResult {
  SearchStatus status = SearchStatus::kNotRun;
  std::string message = "FindTargetSettings was not called.";
  Candidate best;
  std::vector<Candidate> alternatives;   // other distinct optima, best objective first
  bool solutions_not_unique = false;     // several distinct exact matches exist
  std::string selection_rule;            // how `best` was chosen, in words
  int evaluations = 0;                   // objective evaluations in total
  std::vector<std::string> nlopt_outcomes;  // one line per local search that did not succeed
};

struct NamedResponse {
  std::string name;
  fit::ResponseSurface model;
};

SearchResult FindTargetSettings(const std::vector<NamedResponse>& responses,
                                const std::vector<Target>& targets,
                                const SearchOptions& options);

// Derringer-Suich individual desirability of y for `target` (limits resolved as above).
// kMaximize uses shape_lower, kMinimize shape_upper. NaN when the limits or shapes are
// invalid (see FindTargetSettings' checks).
double Desirability(double y, const Target& target);

// "not_run", "matched", "unreachable", "invalid_input", "failure".
std::string SearchStatusName(SearchStatus status);

}  // namespace pelletcal::optimize
