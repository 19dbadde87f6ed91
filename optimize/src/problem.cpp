#include "problem.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "pelletcal/base/format.h"

namespace pelletcal::optimize::internal {

namespace {
std::string Format(double value) { return base::SignificantNumber(value, 6); }
}  // namespace

bool ResolveLimits(const Target& target, double* lower, double* upper, std::string* error) {
  const double t = target.value;
  *lower = std::isnan(target.lower) ? t - 0.5 * std::abs(t) : target.lower;
  *upper = std::isnan(target.upper) ? t + 0.5 * std::abs(t) : target.upper;
  auto fail = [&](const std::string& text) {
    if (error) *error = text;
    return false;
  };
  if (!std::isfinite(*lower) || !std::isfinite(*upper))
    return fail("limits lower = " + Format(*lower) + ", upper = " + Format(*upper) +
                " must be finite");
  if (target.goal == Goal::kTarget) {
    if (!(*lower < t && t < *upper))
      return fail("limits lower = " + Format(*lower) + ", upper = " + Format(*upper) +
                  " must satisfy lower < value = " + Format(t) +
                  " < upper (a zero target needs explicit limits)");
  } else if (!(*lower < *upper)) {
    return fail("limits lower = " + Format(*lower) + ", upper = " + Format(*upper) +
                " must satisfy lower < upper");
  }
  return true;
}

double IndividualDesirability(double y, Goal goal, double value, double lower, double upper,
                              double shape_lower, double shape_upper) {
  if (std::isnan(y)) return 0.0;
  switch (goal) {
    case Goal::kTarget:
      if (y < lower || y > upper) return 0.0;
      if (y <= value) return std::pow((y - lower) / (value - lower), shape_lower);
      return std::pow((upper - y) / (upper - value), shape_upper);
    case Goal::kMaximize:
      if (y <= lower) return 0.0;
      if (y >= upper) return 1.0;
      return std::pow((y - lower) / (upper - lower), shape_lower);
    case Goal::kMinimize:
      if (y >= upper) return 0.0;
      if (y <= lower) return 1.0;
      return std::pow((upper - y) / (upper - lower), shape_upper);
    case Goal::kInRange:
      return (y >= lower && y <= upper) ? 1.0 : 0.0;
  }
  return 0.0;
}

Problem::Problem(std::vector<ResolvedTarget> targets, int dimension, const SearchOptions& options)
    : targets_(std::move(targets)),
      dimension_(dimension),
      alpha_(options.alpha),
      sphere_(options.region == Region::kBoxAndSphere),
      objective_(options.objective) {}

void Problem::Predict(const Eigen::VectorXd& x, std::vector<double>* y) const {
  y->resize(targets_.size());
  for (std::size_t k = 0; k < targets_.size(); ++k) (*y)[k] = targets_[k].model->Predict(x);
}

double Problem::RelativeSquaredError(const std::vector<double>& y) const {
  double j = 0.0;
  for (std::size_t k = 0; k < targets_.size(); ++k) {
    const double e = (y[k] - targets_[k].value) / targets_[k].value;
    j += targets_[k].weight * e * e;
  }
  return j;
}

double Problem::Desirability(const std::vector<double>& y) const {
  // D = (prod d_k^r_k)^(1 / sum r_k); "in range" goals multiply in their 0 or 1 but do not
  // count in the exponent (Design-Expert). Logarithms keep many small d from underflowing.
  double log_sum = 0.0, importance = 0.0;
  for (std::size_t k = 0; k < targets_.size(); ++k) {
    const ResolvedTarget& t = targets_[k];
    const double d = IndividualDesirability(y[k], t.goal, t.value, t.lower, t.upper,
                                            t.shape_lower, t.shape_upper);
    if (d <= 0.0) return 0.0;
    if (t.goal == Goal::kInRange) continue;
    log_sum += t.weight * std::log(d);
    importance += t.weight;
  }
  return importance > 0.0 ? std::exp(log_sum / importance) : 1.0;
}

double Problem::SearchObjective(const Eigen::VectorXd& x) const {
  std::vector<double> y;
  Predict(x, &y);
  if (objective_ == Objective::kRelativeSquaredError) return RelativeSquaredError(y);
  double tail = 0.0;
  for (std::size_t k = 0; k < targets_.size(); ++k) {
    const ResolvedTarget& t = targets_[k];
    double below = t.lower - y[k], above = y[k] - t.upper;
    if (t.goal == Goal::kMaximize) above = 0.0;
    if (t.goal == Goal::kMinimize) below = 0.0;
    const double outside = std::max({0.0, below, above}) / (t.upper - t.lower);
    tail += outside * outside;
  }
  return 1.0 - Desirability(y) + tail;
}

Eigen::VectorXd Problem::ProjectToRegion(const Eigen::VectorXd& x) const {
  Eigen::VectorXd p = x.cwiseMax(-alpha_).cwiseMin(alpha_);
  if (sphere_) {
    const double norm = p.norm();
    if (norm > alpha_) p *= alpha_ / norm;
  }
  return p;
}

bool Problem::InRegion(const Eigen::VectorXd& x) const {
  if (x.cwiseAbs().maxCoeff() > alpha_) return false;
  return !sphere_ || x.norm() <= alpha_ * (1.0 + 1e-14);
}

Candidate Problem::Evaluate(const Eigen::VectorXd& x) const {
  Candidate c;
  c.x = x;
  Predict(x, &c.predicted);
  c.relative_error.resize(targets_.size());
  c.matches = true;
  for (std::size_t k = 0; k < targets_.size(); ++k) {
    const ResolvedTarget& t = targets_[k];
    c.relative_error[k] = std::abs(c.predicted[k] - t.value) / t.scale;
    if (!(c.predicted[k] >= t.match_low && c.predicted[k] <= t.match_high)) c.matches = false;
  }
  c.desirability = Desirability(c.predicted);
  c.objective = objective_ == Objective::kRelativeSquaredError
                    ? RelativeSquaredError(c.predicted)
                    : 1.0 - c.desirability;
  c.norm = x.norm();
  return c;
}

}  // namespace pelletcal::optimize::internal
