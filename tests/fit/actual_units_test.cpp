// Coded -> actual conversion: the converted polynomial must be the same function, and for a
// quadratic its coefficients must equal the closed forms of docs/model.md §7.8.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "pelletcal/fit/response_surface.h"

namespace pelletcal::fit {
namespace {

// Sum of |term contributions| at x: the scale round-off is relative to.
double Magnitude(const ResponseSurface& s, const Eigen::VectorXd& x) {
  double m = 0.0;
  for (std::size_t t = 0; t < s.terms.size(); ++t) {
    ResponseSurface one{{}, {s.terms[t]}, Eigen::VectorXd::Constant(1, s.coefficients[static_cast<Eigen::Index>(t)])};
    m += std::abs(one.Predict(x));
  }
  return m;
}

// Adds every divisor of every term (hierarchical closure), keeping Design-Expert-like order
// by degree.
std::vector<Term> Close(const std::vector<Term>& terms) {
  std::set<std::vector<int>> all;
  for (const Term& t : terms) {
    std::vector<int> r(t.powers.size(), 0);
    while (true) {
      all.insert(r);
      std::size_t i = 0;
      while (i < r.size() && r[i] == t.powers[i]) r[i++] = 0;
      if (i == r.size()) break;
      ++r[i];
    }
  }
  std::vector<Term> out;
  for (int degree = 0; degree <= 4; ++degree)
    for (const auto& p : all)
      if (Term{p}.Degree() == degree) out.push_back(Term{p});
  return out;
}

void ExpectSameFunction(const ResponseSurface& coded, const std::vector<double>& centre,
                        const std::vector<double>& step, std::mt19937& rng) {
  const ResponseSurface actual{{}, coded.terms, ToActualCoefficients(coded, centre, step)};
  ASSERT_TRUE(actual.coefficients.allFinite());
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  const auto k = static_cast<Eigen::Index>(centre.size());
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd xc(k), xa(k);
    for (Eigen::Index i = 0; i < k; ++i) {
      xc[i] = u(rng);
      xa[i] = centre[static_cast<std::size_t>(i)] + step[static_cast<std::size_t>(i)] * xc[i];
    }
    const double yc = coded.Predict(xc);
    const double ya = actual.Predict(xa);
    EXPECT_LE(std::abs(ya - yc), 1e-12 * Magnitude(coded, xc)) << "coded " << yc << " actual " << ya;
  }
}

TEST(ToActualCoefficients, PredictionsAgreeAtRandomPoints) {
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> coef(-3.0, 3.0), centre_d(-20.0, 20.0), step_d(0.1, 10.0);
  std::bernoulli_distribution keep(0.5), negative(0.3);
  for (int k = 1; k <= 5; ++k) {
    for (ModelOrder order : {ModelOrder::kLinear, ModelOrder::kTwoFactorInteraction, ModelOrder::kQuadratic}) {
      for (int rep = 0; rep < 4; ++rep) {
        std::vector<Term> terms = ModelTerms(k, order);
        if (rep > 0) {  // a hierarchical subset, as left by backward elimination
          std::vector<Term> subset;
          for (const Term& t : terms)
            if (keep(rng)) subset.push_back(t);
          terms = Close(subset.empty() ? std::vector<Term>{terms.front()} : subset);
        }
        ResponseSurface coded{{}, terms, Eigen::VectorXd(static_cast<Eigen::Index>(terms.size()))};
        for (Eigen::Index j = 0; j < coded.coefficients.size(); ++j) coded.coefficients[j] = coef(rng);
        std::vector<double> centre, step;
        for (int i = 0; i < k; ++i) {
          centre.push_back(centre_d(rng));
          // Keep |centre/step| <= 10 so the actual-unit polynomial is not ill-conditioned.
          step.push_back(std::max(step_d(rng), std::abs(centre.back()) / 10.0) * (negative(rng) ? -1.0 : 1.0));
        }
        SCOPED_TRACE("k " + std::to_string(k) + " terms " + std::to_string(terms.size()));
        ExpectSameFunction(coded, centre, step, rng);
      }
    }
  }
}

TEST(ToActualCoefficients, WorksBeyondDegreeTwoForHierarchicalSets) {
  std::mt19937 rng(9);
  ResponseSurface coded{{}, Close({Term{{3, 0}}, Term{{2, 1}}}), {}};
  coded.coefficients = Eigen::VectorXd::LinSpaced(static_cast<Eigen::Index>(coded.terms.size()), -1.0, 2.0);
  ExpectSameFunction(coded, {3.0, -4.0}, {0.5, 2.0}, rng);
}

TEST(ToActualCoefficients, MatchesReferenceClosedFormsOnEquation10) {
  // Eq. (10), hardness in coded units, with the Table 3 coding x = c + d X (docs/model.md §6.3).
  const std::vector<Term> terms = ModelTerms(3, ModelOrder::kQuadratic);
  Eigen::VectorXd b(10);
  b << 13.697, 3.834, 2.855, 3.222, 1.578, 0.538, -0.040, 0.271, -0.394, -0.829;
  const ResponseSurface coded{{"X1", "X2", "X3"}, terms, b};
  const std::vector<double> c = {1.0, 40.0, 4.4}, d = {0.4, 10.0, 0.2};
  const Eigen::VectorXd a = ToActualCoefficients(coded, c, d);

  // docs/model.md §7.8. Coefficient index of each term in Design-Expert order.
  auto lin = [](int i) { return 1 + i; };
  auto inter = [](int i, int j) { return i == 0 ? 3 + j : 6; };  // (0,1)->4, (0,2)->5, (1,2)->6
  auto sq = [](int i) { return 7 + i; };
  auto bij = [&](int i, int j) { return b[inter(std::min(i, j), std::max(i, j))]; };
  Eigen::VectorXd expected(10);
  expected[0] = b[0];
  for (int i = 0; i < 3; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    expected[sq(i)] = b[sq(i)] / (d[ui] * d[ui]);
    double ai = b[lin(i)] / d[ui] - 2.0 * b[sq(i)] * c[ui] / (d[ui] * d[ui]);
    for (int j = 0; j < 3; ++j) {
      const auto uj = static_cast<std::size_t>(j);
      if (j != i) ai -= bij(i, j) * c[uj] / (d[ui] * d[uj]);
    }
    expected[lin(i)] = ai;
    expected[0] += -b[lin(i)] * c[ui] / d[ui] + b[sq(i)] * c[ui] * c[ui] / (d[ui] * d[ui]);
    for (int j = i + 1; j < 3; ++j) {
      const auto uj = static_cast<std::size_t>(j);
      expected[inter(i, j)] = b[inter(i, j)] / (d[ui] * d[uj]);
      expected[0] += b[inter(i, j)] * c[ui] * c[uj] / (d[ui] * d[uj]);
    }
  }
  for (Eigen::Index j = 0; j < 10; ++j)
    EXPECT_NEAR(a[j], expected[j], 1e-12 * std::abs(expected[j])) << terms[static_cast<std::size_t>(j)].Name({});
}

TEST(ToActualCoefficients, RejectsWhatItCannotRepresent) {
  // X1^2 alone, off-centre: the expansion needs an x1 term the set does not have.
  ResponseSurface coded{{}, {Term{{0}}, Term{{2}}}, Eigen::Vector2d(1.0, 2.0)};
  EXPECT_FALSE(ToActualCoefficients(coded, {1.0}, {2.0}).allFinite());
  // Centred at zero it is representable: a = (1, 2/4).
  const Eigen::VectorXd a = ToActualCoefficients(coded, {0.0}, {2.0});
  EXPECT_DOUBLE_EQ(a[0], 1.0);
  EXPECT_DOUBLE_EQ(a[1], 0.5);
  // Sizes and zero steps.
  EXPECT_FALSE(ToActualCoefficients(coded, {0.0, 1.0}, {1.0}).allFinite());
  EXPECT_FALSE(ToActualCoefficients(coded, {0.0}, {0.0}).allFinite());
}

TEST(ActualEquation, UsesActualNamesAndCoefficients) {
  // Y = 1 + 2 X with x = 10 + 2 X: Y = -9 + 1 x.
  const ResponseSurface coded{{"X1"}, ModelTerms(1, ModelOrder::kLinear), Eigen::Vector2d(1.0, 2.0)};
  EXPECT_EQ(ActualEquation(coded, {10.0}, {2.0}, {"stiffness"}, "Y1"), "Y1 = -9 + 1 * stiffness");
  EXPECT_EQ(ActualEquation(coded, {10.0}, {2.0}, {}, "Y1"), "Y1 = -9 + 1 * x1");
}

}  // namespace
}  // namespace pelletcal::fit
