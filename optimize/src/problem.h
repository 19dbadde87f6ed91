// The target-search problem after validation: targets with their limits resolved, the
// objective the local methods minimise, and the region.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "pelletcal/optimize/target_search.h"

namespace pelletcal::optimize::internal {

struct ResolvedTarget {
  std::string response;
  const fit::ResponseSurface* model = nullptr;
  Goal goal = Goal::kTarget;
  double value = 0.0;
  double weight = 1.0;
  double lower = 0.0, upper = 0.0;            // desirability limits L < U
  double shape_lower = 1.0, shape_upper = 1.0;
  // Divides |Yhat - T| in the relative error: |T|, or (U - L) / 2 for a zero target
  // (allowed only with the desirability objective and explicit limits).
  double scale = 1.0;
  // The target counts as matched when match_low <= Yhat <= match_high (either may be
  // infinite): |Yhat - T| <= tol * scale for kTarget, d >= 1 - tol for kMaximize and
  // kMinimize, L <= Yhat <= U for kInRange.
  double match_low = 0.0, match_high = 0.0;
};

// Resolves NaN limits to T -/+ 50 % |T|. Returns false (and says why) when the limits do
// not satisfy L < T < U (kTarget) or L < U (other goals), or are not finite.
bool ResolveLimits(const Target& target, double* lower, double* upper, std::string* error);

// Derringer-Suich individual desirability with resolved limits.
double IndividualDesirability(double y, Goal goal, double value, double lower, double upper,
                              double shape_lower, double shape_upper);

class Problem {
 public:
  Problem(std::vector<ResolvedTarget> targets, int dimension, const SearchOptions& options);

  int dimension() const { return dimension_; }
  double alpha() const { return alpha_; }
  bool sphere() const { return sphere_; }
  Objective objective() const { return objective_; }
  const std::vector<ResolvedTarget>& targets() const { return targets_; }

  // Predictions per target, in target order.
  void Predict(const Eigen::VectorXd& x, std::vector<double>* y) const;
  double RelativeSquaredError(const std::vector<double>& y) const;  // J
  double Desirability(const std::vector<double>& y) const;          // D in [0, 1]
  // What the local and global methods minimise: J, or 1 - D plus a tail that is zero
  // wherever every prediction is inside its limits (so it never moves a maximiser of D)
  // and outside grows with the squared distance to the limits, so that starts in the
  // flat D = 0 region are led back towards the limits instead of stalling.
  double SearchObjective(const Eigen::VectorXd& x) const;

  // The point moved into the region: clamped to the box, then pulled radially onto the
  // sphere if it lies outside it (the identity for points already inside).
  Eigen::VectorXd ProjectToRegion(const Eigen::VectorXd& x) const;
  bool InRegion(const Eigen::VectorXd& x) const;

  Candidate Evaluate(const Eigen::VectorXd& x) const;

 private:
  std::vector<ResolvedTarget> targets_;
  int dimension_;
  double alpha_;
  bool sphere_;
  Objective objective_;
};

}  // namespace pelletcal::optimize::internal
