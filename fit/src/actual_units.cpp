// Re-expressing a coded-unit polynomial in actual units.
//
// With X_i = (x_i - c_i) / d_i every monomial expands binomially,
//   prod_i X_i^p_i = prod_i sum_{r_i=0}^{p_i} C(p_i, r_i) x_i^r_i (-c_i)^(p_i - r_i) / d_i^p_i,
// and each piece is added to the coefficient of the term with powers r. For a quadratic this
// is exactly docs/model.md §7.8 (a_ii = b_ii/d_i^2, a_ij = b_ij/(d_i d_j), ...); it works for
// any degree as long as the term set holds every monomial that receives a non-zero piece,
// which a hierarchical model (as left by backward elimination) always does.
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "pelletcal/fit/response_surface.h"

namespace pelletcal::fit {
namespace {

double Binomial(int n, int r) {
  double value = 1.0;
  for (int i = 1; i <= r; ++i) value = value * (n - r + i) / i;
  return value;
}

double IntPower(double base, int exponent) {
  double value = 1.0;
  for (int i = 0; i < exponent; ++i) value *= base;
  return value;
}

}  // namespace

Eigen::VectorXd ToActualCoefficients(const ResponseSurface& model,
                                     const std::vector<double>& centre,
                                     const std::vector<double>& step) {
  const auto p = static_cast<Eigen::Index>(model.terms.size());
  const Eigen::VectorXd invalid = Eigen::VectorXd::Constant(p, kNaN);
  if (model.coefficients.size() != p || p == 0) return invalid;
  const std::size_t k = model.terms.front().powers.size();
  if (centre.size() != k || step.size() != k) return invalid;
  for (std::size_t i = 0; i < k; ++i)
    if (!std::isfinite(centre[i]) || !std::isfinite(step[i]) || step[i] == 0.0) return invalid;
  for (const Term& term : model.terms)
    if (term.powers.size() != k) return invalid;

  Eigen::VectorXd actual = Eigen::VectorXd::Zero(p);
  for (Eigen::Index t = 0; t < p; ++t) {
    const std::vector<int>& powers = model.terms[static_cast<std::size_t>(t)].powers;
    std::vector<int> r(k, 0);  // odometer over 0 <= r_i <= p_i
    while (true) {
      double piece = model.coefficients[t];
      for (std::size_t i = 0; i < k; ++i)
        piece *= Binomial(powers[i], r[i]) * IntPower(-centre[i], powers[i] - r[i]) /
                 IntPower(step[i], powers[i]);
      if (piece != 0.0) {
        Eigen::Index target = -1;
        for (Eigen::Index u = 0; u < p && target < 0; ++u)
          if (model.terms[static_cast<std::size_t>(u)].powers == r) target = u;
        if (target < 0) return invalid;  // the term set is not closed under this expansion
        actual[target] += piece;
      }
      std::size_t i = 0;
      while (i < k && r[i] == powers[i]) r[i++] = 0;
      if (i == k) break;
      ++r[i];
    }
  }
  return actual;
}

std::string ActualEquation(const ResponseSurface& model, const std::vector<double>& centre,
                           const std::vector<double>& step,
                           const std::vector<std::string>& actual_names,
                           const std::string& response_name, int digits) {
  ResponseSurface actual;
  actual.terms = model.terms;
  actual.coefficients = ToActualCoefficients(model, centre, step);
  actual.factor_names = actual_names;
  if (actual.factor_names.empty())
    for (std::size_t i = 0; i < centre.size(); ++i)
      actual.factor_names.push_back("x" + std::to_string(i + 1));
  return actual.Equation(response_name, digits);
}

}  // namespace pelletcal::fit
