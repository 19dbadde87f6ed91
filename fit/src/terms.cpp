// Model terms and evaluation of a fitted polynomial (shared by the fitter and the optimizer).
#include <cmath>
#include <numeric>
#include <sstream>

#include "pelletcal/base/format.h"
#include "pelletcal/fit/response_surface.h"

namespace pelletcal::fit {

int Term::Degree() const { return std::accumulate(powers.begin(), powers.end(), 0); }

std::string Term::Name(const std::vector<std::string>& factor_names) const {
  if (IsIntercept()) return "Intercept";
  std::string name;
  for (std::size_t i = 0; i < powers.size(); ++i) {
    if (powers[i] == 0) continue;
    if (!name.empty()) name += "*";
    name += i < factor_names.size() ? factor_names[i] : "X" + std::to_string(i + 1);
    if (powers[i] > 1) name += "^" + std::to_string(powers[i]);
  }
  return name;
}

bool Term::Contains(const Term& other) const {
  if (other.powers.size() != powers.size()) return false;
  for (std::size_t i = 0; i < powers.size(); ++i)
    if (other.powers[i] > powers[i]) return false;
  return true;
}

std::vector<Term> ModelTerms(int num_factors, ModelOrder order) {
  const auto k = static_cast<std::size_t>(num_factors);
  std::vector<Term> terms;
  terms.push_back(Term{std::vector<int>(k, 0)});
  for (std::size_t i = 0; i < k; ++i) {
    Term t{std::vector<int>(k, 0)};
    t.powers[i] = 1;
    terms.push_back(t);
  }
  if (order == ModelOrder::kLinear) return terms;
  for (std::size_t i = 0; i < k; ++i)
    for (std::size_t j = i + 1; j < k; ++j) {
      Term t{std::vector<int>(k, 0)};
      t.powers[i] = 1;
      t.powers[j] = 1;
      terms.push_back(t);
    }
  if (order == ModelOrder::kTwoFactorInteraction) return terms;
  for (std::size_t i = 0; i < k; ++i) {
    Term t{std::vector<int>(k, 0)};
    t.powers[i] = 2;
    terms.push_back(t);
  }
  return terms;
}

namespace {
double Monomial(const Term& term, const Eigen::VectorXd& x) {
  double value = 1.0;
  for (std::size_t i = 0; i < term.powers.size(); ++i)
    for (int p = 0; p < term.powers[i]; ++p) value *= x[static_cast<Eigen::Index>(i)];
  return value;
}
}  // namespace

double ResponseSurface::Predict(const Eigen::VectorXd& x_coded) const {
  double y = 0.0;
  for (std::size_t t = 0; t < terms.size(); ++t)
    y += coefficients[static_cast<Eigen::Index>(t)] * Monomial(terms[t], x_coded);
  return y;
}

Eigen::VectorXd ResponseSurface::Gradient(const Eigen::VectorXd& x_coded) const {
  Eigen::VectorXd g = Eigen::VectorXd::Zero(x_coded.size());
  for (std::size_t t = 0; t < terms.size(); ++t) {
    const Term& term = terms[t];
    for (std::size_t i = 0; i < term.powers.size(); ++i) {
      if (term.powers[i] == 0) continue;
      // d/dx_i of prod x_j^p_j = p_i x_i^(p_i - 1) prod_{j != i} x_j^p_j
      Term reduced = term;
      reduced.powers[i] -= 1;
      g[static_cast<Eigen::Index>(i)] += coefficients[static_cast<Eigen::Index>(t)] * term.powers[i] *
                                         Monomial(reduced, x_coded);
    }
  }
  return g;
}

std::string ResponseSurface::Equation(const std::string& response_name, int digits) const {
  std::ostringstream out;
  out << response_name << " =";
  for (std::size_t t = 0; t < terms.size(); ++t) {
    const double c = coefficients[static_cast<Eigen::Index>(t)];
    const std::string magnitude = base::SignificantNumber(std::abs(c), digits);
    if (t == 0)
      out << ' ' << (c < 0 ? "-" : "") << magnitude;
    else
      out << (c < 0 ? " - " : " + ") << magnitude;
    if (!terms[t].IsIntercept()) out << " * " << terms[t].Name(factor_names);
  }
  return out.str();
}

}  // namespace pelletcal::fit
