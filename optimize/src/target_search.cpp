// Multistart target search on response surfaces (docs/model.md §8.1-8.4).
//
// Flow: validate -> resolve targets (limits, match intervals) -> local search from the
// centre and from scrambled Sobol starts -> global DIRECT-L pass, polished locally -> keep
// the distinct optima -> if several distinct matches exist, apply the selection rule
// (nearest the centre: a minimum-norm polish along the exact solutions from every match)
// -> status.
//
// NLopt is used through its C++ wrapper, which reports failures as exceptions. Every call
// into NLopt is wrapped so that no exception leaves this file: each becomes one line in
// SearchResult::nlopt_outcomes, and only a search in which every start failed is a failure.
#include "pelletcal/optimize/target_search.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include <nlopt.hpp>

#include "nlopt_outcome.h"
#include "pelletcal/base/format.h"
#include "problem.h"
#include "sobol.h"

namespace pelletcal::optimize {

namespace {

using internal::Guarded;
using internal::Problem;
using internal::ResolvedTarget;
using internal::RunOutcome;

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string Num(double value, int digits = 6) { return base::SignificantNumber(value, digits); }

std::string Percent(double fraction) { return Num(100.0 * fraction, 3) + " %"; }

std::string GoalName(Goal goal) {
  switch (goal) {
    case Goal::kTarget: return "target";
    case Goal::kMaximize: return "maximize";
    case Goal::kMinimize: return "minimize";
    case Goal::kInRange: return "in_range";
  }
  return "unknown";
}

bool KnownGoal(Goal goal) {
  return goal == Goal::kTarget || goal == Goal::kMaximize || goal == Goal::kMinimize ||
         goal == Goal::kInRange;
}

// ---------------------------------------------------------------------------------------
// NLopt callbacks. They never throw: the surrogate is a polynomial evaluated on finite
// numbers, so no callback can fail.

struct ObjectiveData {
  const Problem* problem = nullptr;
  bool project = false;  // evaluate at ProjectToRegion(x) (the global pass with the sphere)
  int* evaluations = nullptr;
};

double SearchObjectiveCallback(unsigned n, const double* x, double* grad, void* data) {
  auto* d = static_cast<ObjectiveData*>(data);
  const Eigen::Map<const Eigen::VectorXd> xm(x, static_cast<Eigen::Index>(n));
  ++*d->evaluations;
  if (grad != nullptr) std::fill(grad, grad + n, 0.0);  // only derivative-free methods call this
  return d->project ? d->problem->SearchObjective(d->problem->ProjectToRegion(xm))
                    : d->problem->SearchObjective(xm);
}

// ||X||^2 <= alpha^2, scaled by alpha^2 so the constraint value is O(1) for any alpha.
double SphereConstraint(unsigned n, const double* x, double* grad, void* data) {
  const double alpha = *static_cast<const double*>(data);
  const double inv = 1.0 / (alpha * alpha);
  double sum = 0.0;
  for (unsigned i = 0; i < n; ++i) {
    sum += x[i] * x[i];
    if (grad != nullptr) grad[i] = 2.0 * x[i] * inv;
  }
  return sum * inv - 1.0;
}

struct NormData {
  int* evaluations = nullptr;
};

double SquaredNorm(unsigned n, const double* x, double* grad, void* data) {
  ++*static_cast<NormData*>(data)->evaluations;
  double sum = 0.0;
  for (unsigned i = 0; i < n; ++i) {
    sum += x[i] * x[i];
    if (grad != nullptr) grad[i] = 2.0 * x[i];
  }
  return sum;
}

// One side of a match interval: sign * (Yhat_k - limit) / scale <= 0.
struct MatchBound {
  std::size_t target = 0;
  double sign = 1.0;
  double limit = 0.0;
};

struct MatchConstraintData {
  const Problem* problem = nullptr;
  std::vector<MatchBound> bounds;
};

void MatchConstraints(unsigned m, double* result, unsigned n, const double* x, double* grad,
                      void* data) {
  const auto* d = static_cast<const MatchConstraintData*>(data);
  const Eigen::VectorXd xv = Eigen::Map<const Eigen::VectorXd>(x, static_cast<Eigen::Index>(n));
  for (unsigned c = 0; c < m; ++c) {
    const MatchBound& b = d->bounds[c];
    const ResolvedTarget& t = d->problem->targets()[b.target];
    result[c] = b.sign * (t.model->Predict(xv) - b.limit) / t.scale;
    if (grad != nullptr) {
      const Eigen::VectorXd g = t.model->Gradient(xv);
      for (unsigned i = 0; i < n; ++i)
        grad[c * n + i] = b.sign * g[static_cast<Eigen::Index>(i)] / t.scale;
    }
  }
}

// ---------------------------------------------------------------------------------------
// NLopt set-up helpers (every call runs inside Guarded, see nlopt_outcome.h).

void SetBox(nlopt::opt& opt, int n, double alpha) {
  opt.set_lower_bounds(std::vector<double>(static_cast<std::size_t>(n), -alpha));
  opt.set_upper_bounds(std::vector<double>(static_cast<std::size_t>(n), alpha));
}

std::vector<double> ToStd(const Eigen::VectorXd& x) {
  return std::vector<double>(x.data(), x.data() + x.size());
}

Eigen::VectorXd ToEigen(const std::vector<double>& x) {
  return Eigen::Map<const Eigen::VectorXd>(x.data(), static_cast<Eigen::Index>(x.size()));
}

struct LocalResult {
  RunOutcome outcome;
  Eigen::VectorXd x;
  std::string algorithm;
};

// Local polish of the search objective. BOBYQA (Powell 2009) builds quadratic models and
// suits the smooth J in the box. COBYLA (Powell 1994) handles the sphere as a nonlinear
// inequality (for either objective). The desirability in the box has kinks at T and at its
// limits, which stall quadratic models (BOBYQA then ends roundoff-limited) and make COBYLA
// cycle near the bounds; Subplex (Rowan 1990, a Nelder-Mead variant on subspaces) only
// compares function values and copes with both.
LocalResult LocalSearch(const Problem& problem, const Eigen::VectorXd& start,
                        const SearchOptions& options, int* evaluations) {
  const int n = problem.dimension();
  nlopt::algorithm algorithm = nlopt::LN_BOBYQA;
  const char* name = "LN_BOBYQA";
  if (problem.sphere()) {
    algorithm = nlopt::LN_COBYLA;
    name = "LN_COBYLA";
  } else if (problem.objective() == Objective::kDesirability) {
    algorithm = nlopt::LN_SBPLX;
    name = "LN_SBPLX";
  }
  ObjectiveData data{&problem, false, evaluations};
  double alpha = problem.alpha();
  // J >= 0 and 1 - D >= 0: stop as soon as an exact match (to round-off) is reached, which
  // ends searches quickly on a manifold of exact solutions.
  const double stopval = problem.objective() == Objective::kRelativeSquaredError ? 1e-30 : 0.0;
  LocalResult result;
  result.algorithm = name;
  // Restarts: a model-based method can declare convergence early where J is degenerate
  // (at an isolated exact match J grows like |X - X*|^4, and BOBYQA's quadratic model then
  // shrinks its trust region too soon). Restarting from the returned point with a fresh
  // model continues until a restart no longer moves the point.
  constexpr int kMaxRounds = 4;
  Eigen::VectorXd current = start;
  bool have_point = false;
  for (int round = 0; round < kMaxRounds; ++round) {
    std::vector<double> x = ToStd(current);
    const RunOutcome outcome = Guarded(
        [&] {
          nlopt::opt opt(algorithm, static_cast<unsigned>(n));
          SetBox(opt, n, alpha);
          opt.set_min_objective(SearchObjectiveCallback, &data);
          if (problem.sphere()) opt.add_inequality_constraint(SphereConstraint, &alpha, 0.0);
          opt.set_xtol_rel(options.xtol_rel);
          // A relative tolerance alone never triggers near X = 0 (the design centre).
          opt.set_xtol_abs(options.xtol_rel * alpha);
          opt.set_ftol_rel(1e-15);  // smaller relative changes of f are round-off
          opt.set_maxeval(options.max_evaluations);
          opt.set_stopval(stopval);
          double f = 0.0;
          return opt.optimize(x, f);
        },
        options.max_evaluations);
    if (!outcome.usable) {
      // A failed restart leaves the point of the previous round, which is still valid.
      if (!have_point) result.outcome = outcome;
      else result.outcome.note = "restart " + std::to_string(round) + ": " + outcome.note;
      break;
    }
    // COBYLA may end a hair outside the sphere (its constraints are met only to
    // round-off); moving the point onto the region keeps ||X|| <= alpha exactly.
    const Eigen::VectorXd next = problem.ProjectToRegion(ToEigen(x));
    const double moved = (next - current).norm();
    current = next;
    have_point = true;
    result.outcome = outcome;
    if (problem.SearchObjective(current) <= stopval ||
        moved <= 1e-3 * options.distinct_distance || outcome.budget_spent)
      break;
  }
  result.x = current;
  return result;
}

// DIRECT-L (Gablonsky & Kelley 2001): deterministic global search of the box. It takes
// bound constraints only, so with the sphere the objective is evaluated at the radial
// projection of each point onto the ball: the minimum over the box of f(P(x)) is the
// minimum of f over the ball, and no penalty weight has to be chosen.
LocalResult GlobalSearch(const Problem& problem, const SearchOptions& options,
                         int* evaluations) {
  const int n = problem.dimension();
  ObjectiveData data{&problem, problem.sphere(), evaluations};
  std::vector<double> x(static_cast<std::size_t>(n), 0.0);
  LocalResult result;
  result.algorithm = "GN_DIRECT_L";
  result.outcome = Guarded(
      [&] {
        nlopt::opt opt(nlopt::GN_DIRECT_L, static_cast<unsigned>(n));
        SetBox(opt, n, problem.alpha());
        opt.set_min_objective(SearchObjectiveCallback, &data);
        opt.set_maxeval(options.max_evaluations);
        opt.set_stopval(problem.objective() == Objective::kRelativeSquaredError ? 1e-30 : 0.0);
        double f = 0.0;
        return opt.optimize(x, f);
      },
      options.max_evaluations);
  result.x = problem.ProjectToRegion(ToEigen(x));
  return result;
}

// Minimum ||X||^2 from a match, keeping every target matched (and the region), by SLSQP
// with the analytic gradients of the surrogates, in up to three stages:
//   1. kTarget goals as equalities Yhat_k = T_k (other goals keep their match intervals):
//      the nearest-centre point of the exact solution set, independent of the tolerance;
//   2. if that is infeasible (targets matched only approximately, e.g. more targets than
//      factors), every target within its match interval;
//   3. the same with COBYLA.
// Stage 1 is preferred because the match band |Yhat - T| <= tol |T| is a thin tube around
// the exact solutions: SLSQP's linearised step leaves it, the line search fails and the
// run ends where it started (XTOL_REACHED after about ten evaluations). The intervals of
// stages 2-3 are shrunk by 0.1 % of their half-width so that round-off in the final point
// cannot push a match out of them.
LocalResult NearestCentrePolish(const Problem& problem, const Eigen::VectorXd& start,
                                const SearchOptions& options, int* evaluations,
                                bool* matched) {
  const int n = problem.dimension();
  MatchConstraintData band{&problem, {}}, others{&problem, {}}, exact{&problem, {}};
  for (std::size_t k = 0; k < problem.targets().size(); ++k) {
    const ResolvedTarget& t = problem.targets()[k];
    double half = options.match_tolerance * t.scale;
    if (std::isfinite(t.match_low) && std::isfinite(t.match_high))
      half = std::min(half, 0.5 * (t.match_high - t.match_low));
    const double shrink = 1e-3 * half;
    MatchConstraintData& inequalities = t.goal == Goal::kTarget ? band : others;
    if (std::isfinite(t.match_high)) inequalities.bounds.push_back({k, 1.0, t.match_high - shrink});
    if (std::isfinite(t.match_low)) inequalities.bounds.push_back({k, -1.0, t.match_low + shrink});
    if (t.goal == Goal::kTarget) exact.bounds.push_back({k, 1.0, t.value});
  }
  band.bounds.insert(band.bounds.end(), others.bounds.begin(), others.bounds.end());

  struct Stage {
    nlopt::algorithm algorithm;
    const char* name;
    bool equalities;
  };
  std::vector<Stage> stages;
  if (!exact.bounds.empty()) stages.push_back({nlopt::LD_SLSQP, "LD_SLSQP, exact", true});
  stages.push_back({nlopt::LD_SLSQP, "LD_SLSQP, within tolerance", false});
  stages.push_back({nlopt::LN_COBYLA, "LN_COBYLA, within tolerance", false});

  NormData data{evaluations};
  double alpha = problem.alpha();
  LocalResult result;
  *matched = false;
  for (const Stage& stage : stages) {
    std::vector<double> x = ToStd(start);
    result.algorithm = stage.name;
    MatchConstraintData& inequalities = stage.equalities ? others : band;
    result.outcome = Guarded(
        [&] {
          nlopt::opt opt(stage.algorithm, static_cast<unsigned>(n));
          SetBox(opt, n, alpha);
          opt.set_min_objective(SquaredNorm, &data);
          if (stage.equalities)
            opt.add_equality_mconstraint(MatchConstraints, &exact,
                                         std::vector<double>(exact.bounds.size(), 0.0));
          if (!inequalities.bounds.empty())
            opt.add_inequality_mconstraint(MatchConstraints, &inequalities,
                                           std::vector<double>(inequalities.bounds.size(), 0.0));
          if (problem.sphere()) opt.add_inequality_constraint(SphereConstraint, &alpha, 0.0);
          opt.set_xtol_rel(options.xtol_rel);
          opt.set_xtol_abs(options.xtol_rel * alpha);
          opt.set_maxeval(options.max_evaluations);
          double f = 0.0;
          return opt.optimize(x, f);
        },
        options.max_evaluations);
    result.x = problem.ProjectToRegion(ToEigen(x));
    if (!result.outcome.usable) continue;
    const Candidate c = problem.Evaluate(result.x);
    bool accepted = c.matches;
    // With inconsistent targets SLSQP ends (roundoff-limited) at a compromise that may lie
    // inside the band without being an exact solution; that is stage 2's job.
    if (stage.equalities)
      for (const MatchBound& e : exact.bounds)
        if (c.relative_error[e.target] > 1e-3 * options.match_tolerance) accepted = false;
    if (accepted) {
      *matched = true;
      return result;
    }
  }
  return result;
}

// A kept optimum with the value it is ranked by: the search objective, which equals the
// reported objective (J, or 1 - D) except where D = 0, where the desirability tail still
// tells which point is closest to the limits.
struct Found {
  Candidate candidate;
  double rank = 0.0;
};

Found MakeFound(const Problem& problem, const Eigen::VectorXd& x) {
  return {problem.Evaluate(x), problem.SearchObjective(x)};
}

// Strict order for lists: lower rank first, then nearer the centre.
bool Before(const Found& a, const Found& b) {
  if (a.rank != b.rank) return a.rank < b.rank;
  return a.candidate.norm < b.candidate.norm;
}

// Keeps `list` free of near-duplicates: a point within `distance` of one already kept
// replaces it only if it is better.
void AddDistinct(std::vector<Found>* list, Found found, double distance) {
  for (Found& kept : *list) {
    if ((kept.candidate.x - found.candidate.x).norm() <= distance) {
      if (Before(found, kept)) kept = std::move(found);
      return;
    }
  }
  list->push_back(std::move(found));
}

std::string DescribeTargets(const Problem& problem, const Candidate& c, bool only_missed) {
  std::string text;
  for (std::size_t k = 0; k < problem.targets().size(); ++k) {
    const ResolvedTarget& t = problem.targets()[k];
    const double y = c.predicted[k];
    const bool ok = y >= t.match_low && y <= t.match_high;
    if (only_missed && ok) continue;
    if (!text.empty()) text += "; ";
    text += t.response + " ";
    if (t.goal == Goal::kTarget)
      text += "target " + Num(t.value);
    else
      text += GoalName(t.goal) + " in [" + Num(t.lower) + ", " + Num(t.upper) + "]";
    text += (only_missed ? ", closest prediction " : ", predicted ") + Num(y) + " (" +
            Percent(c.relative_error[k]) + " off)";
  }
  return text;
}

std::string VectorText(const Eigen::VectorXd& x) {
  std::string text = "(";
  for (Eigen::Index i = 0; i < x.size(); ++i) text += (i ? ", " : "") + Num(x[i], 4);
  return text + ")";
}

bool ValidateInputs(const std::vector<NamedResponse>& responses,
                    const std::vector<Target>& targets, const SearchOptions& options,
                    std::vector<ResolvedTarget>* resolved, int* dimension, std::string* error) {
  auto fail = [error](std::string message) {
    *error = std::move(message);
    return false;
  };
  if (!options.IsValid(error)) return false;
  if (responses.empty()) return fail("responses is empty: there is no model to search");
  int k = -1;
  for (std::size_t r = 0; r < responses.size(); ++r) {
    const std::string where = "responses[" + std::to_string(r) + "]";
    const NamedResponse& nr = responses[r];
    const fit::ResponseSurface& m = nr.model;
    if (nr.name.empty()) return fail(where + ".name is empty");
    for (std::size_t q = 0; q < r; ++q)
      if (responses[q].name == nr.name)
        return fail(where + ".name = \"" + nr.name + "\" repeats responses[" +
                    std::to_string(q) + "].name");
    if (m.terms.empty()) return fail(where + ".model has no terms");
    if (static_cast<std::size_t>(m.coefficients.size()) != m.terms.size())
      return fail(where + ".model has " + std::to_string(m.coefficients.size()) +
                  " coefficients for " + std::to_string(m.terms.size()) + " terms");
    const int factors = static_cast<int>(m.terms.front().powers.size());
    if (factors < 1) return fail(where + ".model has terms in 0 factors");
    if (k < 0) k = factors;
    if (factors != k)
      return fail(where + ".model has " + std::to_string(factors) + " factors, responses[0] " +
                  std::to_string(k) + ": every response must use the same factors");
    for (std::size_t t = 0; t < m.terms.size(); ++t) {
      if (static_cast<int>(m.terms[t].powers.size()) != k)
        return fail(where + ".model.terms[" + std::to_string(t) + "] has " +
                    std::to_string(m.terms[t].powers.size()) + " powers, expected " +
                    std::to_string(k));
      for (int p : m.terms[t].powers)
        if (p < 0)
          return fail(where + ".model.terms[" + std::to_string(t) + "] has a negative power");
      if (!std::isfinite(m.coefficients[static_cast<Eigen::Index>(t)]))
        return fail(where + ".model.coefficients[" + std::to_string(t) + "] = " +
                    Num(m.coefficients[static_cast<Eigen::Index>(t)]) + " must be finite");
    }
    if (!m.factor_names.empty() && static_cast<int>(m.factor_names.size()) != k)
      return fail(where + ".model.factor_names has " + std::to_string(m.factor_names.size()) +
                  " names for " + std::to_string(k) + " factors");
    if (!m.factor_names.empty() && !responses[0].model.factor_names.empty() &&
        m.factor_names != responses[0].model.factor_names)
      return fail(where + ".model.factor_names differ from responses[0]'s: every response "
                  "must use the same factors");
  }
  if (targets.empty()) return fail("targets is empty: there is nothing to match");
  const bool relative = options.objective == Objective::kRelativeSquaredError;
  resolved->clear();
  for (std::size_t i = 0; i < targets.size(); ++i) {
    const Target& t = targets[i];
    const std::string where = "targets[" + std::to_string(i) + "]";
    const NamedResponse* found = nullptr;
    std::string known;
    for (const NamedResponse& nr : responses) {
      if (nr.name == t.response) found = &nr;
      known += (known.empty() ? "" : ", ") + nr.name;
    }
    if (found == nullptr)
      return fail(where + ".response = \"" + t.response + "\" names no response (known: " +
                  known + ")");
    for (std::size_t q = 0; q < i; ++q)
      if (targets[q].response == t.response)
        return fail(where + ".response = \"" + t.response + "\" is already the response of " +
                    "targets[" + std::to_string(q) + "]");
    if (!KnownGoal(t.goal))
      return fail(where + ".goal = " + std::to_string(static_cast<int>(t.goal)) +
                  " is not a known Goal");
    if (!std::isfinite(t.value))
      return fail(where + ".value = " + Num(t.value) + " must be finite");
    if (!(std::isfinite(t.weight) && t.weight > 0.0))
      return fail(where + ".weight = " + Num(t.weight) + " must be finite and > 0");
    if (relative && t.value == 0.0)
      return fail(where + ".value = 0 must be non-zero for the relative-error objective "
                  "(J divides by the target)");
    if (relative && t.goal != Goal::kTarget)
      return fail(where + ".goal = " + GoalName(t.goal) +
                  " needs objective = desirability (the relative-error objective matches a value)");
    if (!(std::isfinite(t.shape_lower) && t.shape_lower > 0.0))
      return fail(where + ".shape_lower = " + Num(t.shape_lower) + " must be finite and > 0");
    if (!(std::isfinite(t.shape_upper) && t.shape_upper > 0.0))
      return fail(where + ".shape_upper = " + Num(t.shape_upper) + " must be finite and > 0");
    ResolvedTarget r;
    std::string limit_error;
    if (!internal::ResolveLimits(t, &r.lower, &r.upper, &limit_error))
      return fail(where + " (" + t.response + "): " + limit_error);
    r.response = t.response;
    r.model = &found->model;
    r.goal = t.goal;
    r.value = t.value;
    r.weight = t.weight;
    r.shape_lower = t.shape_lower;
    r.shape_upper = t.shape_upper;
    r.scale = t.value != 0.0 ? std::abs(t.value) : 0.5 * (r.upper - r.lower);
    const double tol = options.match_tolerance;
    const double span = r.upper - r.lower;
    switch (t.goal) {
      case Goal::kTarget:
        r.match_low = t.value - tol * r.scale;
        r.match_high = t.value + tol * r.scale;
        break;
      case Goal::kMaximize:  // d >= 1 - tol
        r.match_low = r.lower + span * std::pow(1.0 - tol, 1.0 / t.shape_lower);
        r.match_high = kInf;
        break;
      case Goal::kMinimize:
        r.match_low = -kInf;
        r.match_high = r.upper - span * std::pow(1.0 - tol, 1.0 / t.shape_upper);
        break;
      case Goal::kInRange:
        r.match_low = r.lower;
        r.match_high = r.upper;
        break;
    }
    resolved->push_back(r);
  }
  *dimension = k;
  return true;
}

}  // namespace

bool SearchOptions::IsValid(std::string* error) const {
  auto fail = [error](std::string message) {
    if (error != nullptr) *error = std::move(message);
    return false;
  };
  if (objective != Objective::kRelativeSquaredError && objective != Objective::kDesirability)
    return fail("objective = " + std::to_string(static_cast<int>(objective)) +
                " is not a known Objective");
  if (region != Region::kBox && region != Region::kBoxAndSphere)
    return fail("region = " + std::to_string(static_cast<int>(region)) + " is not a known Region");
  if (selection != Selection::kNearestCentre && selection != Selection::kLowestObjective)
    return fail("selection = " + std::to_string(static_cast<int>(selection)) +
                " is not a known Selection");
  if (!(std::isfinite(alpha) && alpha > 0.0))
    return fail("alpha = " + Num(alpha) + " must be finite and > 0");
  if (num_starts < 1 || num_starts > 1000000)
    return fail("num_starts = " + std::to_string(num_starts) + " must be in [1, 1000000]");
  if (max_evaluations < 10)
    return fail("max_evaluations = " + std::to_string(max_evaluations) + " must be >= 10");
  if (!(xtol_rel > 0.0 && xtol_rel < 1.0))
    return fail("xtol_rel = " + Num(xtol_rel) + " must be in (0, 1)");
  if (!(match_tolerance > 0.0 && match_tolerance < 1.0))
    return fail("match_tolerance = " + Num(match_tolerance) + " must be in (0, 1)");
  if (!(std::isfinite(distinct_distance) && distinct_distance > 0.0))
    return fail("distinct_distance = " + Num(distinct_distance) + " must be finite and > 0");
  return true;
}

double Desirability(double y, const Target& target) {
  double lower = 0.0, upper = 0.0;
  if (!KnownGoal(target.goal) || !internal::ResolveLimits(target, &lower, &upper, nullptr) ||
      !(target.shape_lower > 0.0) || !(target.shape_upper > 0.0))
    return fit::kNaN;
  return internal::IndividualDesirability(y, target.goal, target.value, lower, upper,
                                          target.shape_lower, target.shape_upper);
}

std::string SearchStatusName(SearchStatus status) {
  switch (status) {
    case SearchStatus::kNotRun: return "not_run";
    case SearchStatus::kMatched: return "matched";
    case SearchStatus::kUnreachable: return "unreachable";
    case SearchStatus::kInvalidInput: return "invalid_input";
    case SearchStatus::kFailure: return "failure";
  }
  return "unknown";
}

SearchResult FindTargetSettings(const std::vector<NamedResponse>& responses,
                                const std::vector<Target>& targets,
                                const SearchOptions& options) {
  SearchResult result;
  std::vector<ResolvedTarget> resolved;
  int n = 0;
  std::string error;
  if (!ValidateInputs(responses, targets, options, &resolved, &n, &error)) {
    result.status = SearchStatus::kInvalidInput;
    result.message = error;
    return result;
  }
  const Problem problem(std::move(resolved), n, options);
  const bool sphere = problem.sphere();
  const double alpha = options.alpha;

  // Starts: the centre, then num_starts scrambled Sobol points mapped onto the region. For
  // the sphere the cube is mapped onto the ball radially, x -> x ||x||_inf / ||x||_2, a
  // bijection that keeps the even coverage of the sequence along each ray.
  std::vector<Eigen::VectorXd> starts;
  starts.push_back(Eigen::VectorXd::Zero(n));
  const internal::ScrambledSobol sobol(n, options.seed);
  for (int s = 0; s < options.num_starts; ++s) {
    const std::vector<double> u = sobol.Point(static_cast<std::uint32_t>(s));
    Eigen::VectorXd x(n);
    for (int i = 0; i < n; ++i) x[i] = alpha * (2.0 * u[static_cast<std::size_t>(i)] - 1.0);
    if (sphere) {
      const double norm2 = x.norm();
      if (norm2 > 0.0) x *= x.cwiseAbs().maxCoeff() / norm2;
    }
    starts.push_back(x);
  }

  std::vector<Found> distinct;
  int usable_runs = 0;
  auto record = [&](const LocalResult& run, const std::string& label) {
    if (!run.outcome.note.empty())
      result.nlopt_outcomes.push_back(label + " (" + run.algorithm + "): " + run.outcome.note);
    if (!run.outcome.usable) return;
    ++usable_runs;
    AddDistinct(&distinct, MakeFound(problem, run.x), options.distinct_distance);
  };
  for (std::size_t s = 0; s < starts.size(); ++s) {
    const LocalResult run = LocalSearch(problem, starts[s], options, &result.evaluations);
    record(run, s == 0 ? std::string("start 0 (centre)") : "start " + std::to_string(s));
  }
  // Safety net for objectives whose basins the starts missed; its point is polished too.
  // DIRECT-L normally runs until its evaluation budget is spent, so that is not reported.
  const LocalResult global = GlobalSearch(problem, options, &result.evaluations);
  if (!global.outcome.note.empty() && !global.outcome.budget_spent)
    result.nlopt_outcomes.push_back("global pass (" + global.algorithm + "): " +
                                    global.outcome.note);
  if (global.outcome.usable) {
    const LocalResult polished = LocalSearch(problem, global.x, options, &result.evaluations);
    record(polished, "global pass, polished");
    if (!polished.outcome.usable) {
      ++usable_runs;
      AddDistinct(&distinct, MakeFound(problem, global.x), options.distinct_distance);
    }
  }

  if (usable_runs == 0 || distinct.empty()) {
    result.status = SearchStatus::kFailure;
    result.message = "NLopt failed on every start";
    if (!result.nlopt_outcomes.empty()) result.message += "; first: " + result.nlopt_outcomes[0];
    return result;
  }
  std::sort(distinct.begin(), distinct.end(), Before);

  std::vector<std::size_t> matches;
  for (std::size_t i = 0; i < distinct.size(); ++i)
    if (distinct[i].candidate.matches) matches.push_back(i);
  result.solutions_not_unique = matches.size() >= 2;

  const std::string tol_text = "match_tolerance = " + Num(options.match_tolerance);
  if (matches.empty()) {
    result.best = distinct.front().candidate;
    result.selection_rule =
        "no setting matches every target within " + tol_text +
        "; the point with the lowest objective is reported";
  } else if (matches.size() == 1) {
    result.best = distinct[matches.front()].candidate;
    result.selection_rule =
        "unique: one distinct setting matching every target within " + tol_text + " was found";
  } else if (options.selection == Selection::kLowestObjective) {
    // Exact matches all have J near round-off; differences below 1e-12 are ties.
    std::size_t pick = matches.front();
    const double lowest = distinct[pick].rank;
    for (std::size_t i : matches)
      if (distinct[i].rank <= lowest + 1e-12 &&
          distinct[i].candidate.norm < distinct[pick].candidate.norm)
        pick = i;
    result.best = distinct[pick].candidate;
    result.selection_rule = "lowest objective among the " + std::to_string(matches.size()) +
                            " distinct matching settings (objectives within 1e-12 count as "
                            "ties, broken by the smallest ||X||)";
  } else {
    // Nearest the centre: where the surrogates are best supported (the design is rotatable
    // about it) and the smallest change from the central parameter set.
    result.best = distinct[matches.front()].candidate;
    for (std::size_t i : matches)
      if (distinct[i].candidate.norm < result.best.norm) result.best = distinct[i].candidate;
    int polished_ok = 0;
    for (std::size_t m = 0; m < matches.size(); ++m) {
      bool matched = false;
      const LocalResult run = NearestCentrePolish(problem, distinct[matches[m]].candidate.x,
                                                  options, &result.evaluations, &matched);
      if (!run.outcome.note.empty() || !matched)
        result.nlopt_outcomes.push_back(
            "nearest-centre polish from match " + std::to_string(m) + " (" + run.algorithm +
            "): " + (run.outcome.note.empty() ? "ended outside the match intervals; skipped"
                                              : run.outcome.note));
      if (!matched) continue;
      ++polished_ok;
      const Candidate c = problem.Evaluate(run.x);
      if (c.norm < result.best.norm) result.best = c;
    }
    result.selection_rule =
        "nearest the design centre: each of the " + std::to_string(matches.size()) +
        " distinct settings matching every target within " + tol_text +
        " was moved to the smallest ||X|| at which the predictions still equal the targets "
        "(LD_SLSQP; where exact equality is infeasible, still within the tolerance), and the "
        "smallest ||X|| found (" + std::to_string(polished_ok) + " polishes succeeded) is reported";
  }

  for (const Found& f : distinct)
    if ((f.candidate.x - result.best.x).norm() > options.distinct_distance)
      result.alternatives.push_back(f.candidate);

  if (result.best.matches) {
    result.status = SearchStatus::kMatched;
    result.message = "matched every target within " + Percent(options.match_tolerance) +
                     " at X = " + VectorText(result.best.x) + ", ||X|| = " +
                     Num(result.best.norm, 4) + ": " + DescribeTargets(problem, result.best, false);
    if (result.solutions_not_unique)
      result.message += ". " + std::to_string(matches.size()) +
                        " distinct matching settings were found, so the solution is not unique "
                        "(see alternatives); best was chosen " +
                        (options.selection == Selection::kNearestCentre
                             ? "nearest the design centre"
                             : "by the lowest objective");
  } else {
    result.status = SearchStatus::kUnreachable;
    result.message = "no setting in the region matches every target within " +
                     Percent(options.match_tolerance) + "; out of reach: " +
                     DescribeTargets(problem, result.best, true) + " (closest point X = " +
                     VectorText(result.best.x) + ")";
  }
  return result;
}

}  // namespace pelletcal::optimize
