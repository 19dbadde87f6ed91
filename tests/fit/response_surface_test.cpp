// Properties of the fitter that hold whatever the data: exact recovery, the ANOVA identity,
// projection facts, failure statuses, option validation and hierarchical backward elimination.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "fit_test_support.h"
#include "pelletcal/fit/response_surface.h"

namespace pelletcal::fit {
namespace {

// Rotatable CCD: 2^k factorial, 2k axial at +-alpha, `centres` centre runs.
Eigen::MatrixXd Ccd(int k, double alpha, int centres) {
  const int factorial = 1 << k;
  Eigen::MatrixXd x = Eigen::MatrixXd::Zero(factorial + 2 * k + centres, k);
  for (int r = 0; r < factorial; ++r)
    for (int i = 0; i < k; ++i) x(r, i) = (r >> i) & 1 ? 1.0 : -1.0;
  for (int i = 0; i < k; ++i) {
    x(factorial + 2 * i, i) = alpha;
    x(factorial + 2 * i + 1, i) = -alpha;
  }
  return x;
}

Eigen::VectorXd Evaluate(const std::vector<Term>& terms, const Eigen::VectorXd& b, const Eigen::MatrixXd& x) {
  ResponseSurface s{{}, terms, b};
  Eigen::VectorXd y(x.rows());
  for (Eigen::Index r = 0; r < x.rows(); ++r) y[r] = s.Predict(x.row(r).transpose());
  return y;
}

TEST(FitResponseSurface, NoiseFreeQuadraticRecoversCoefficients) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> coef(-5.0, 5.0), coord(-2.0, 2.0);
  for (int k = 2; k <= 4; ++k) {
    SCOPED_TRACE("k = " + std::to_string(k));
    const std::vector<Term> terms = ModelTerms(k, ModelOrder::kQuadratic);
    Eigen::VectorXd b(static_cast<Eigen::Index>(terms.size()));
    for (Eigen::Index j = 0; j < b.size(); ++j) b[j] = coef(rng);
    // A CCD and a scattered (non-orthogonal, unreplicated) design.
    Eigen::MatrixXd scattered(3 * static_cast<Eigen::Index>(terms.size()), k);
    for (Eigen::Index r = 0; r < scattered.rows(); ++r)
      for (Eigen::Index i = 0; i < k; ++i) scattered(r, i) = coord(rng);
    for (const Eigen::MatrixXd& x : {Ccd(k, std::pow(1 << k, 0.25), 5), scattered}) {
      const FitReport r = FitResponseSurface(x, Evaluate(terms, b, x), {}, "y", FitOptions{});
      ASSERT_TRUE(r.ok()) << r.message;
      ASSERT_EQ(r.model.coefficients.size(), b.size());
      for (Eigen::Index j = 0; j < b.size(); ++j) EXPECT_NEAR(r.model.coefficients[j], b[j], 1e-10);
      EXPECT_NEAR(r.statistics.r2, 1.0, 1e-12);
      EXPECT_EQ(r.rank, static_cast<int>(b.size()));
    }
  }
}

TEST(FitResponseSurface, AnovaIdentityAndProjectionFacts) {
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 1.0);
  const Eigen::MatrixXd x = Ccd(3, 1.682, 6);
  Eigen::VectorXd y(x.rows());
  for (Eigen::Index r = 0; r < x.rows(); ++r)
    y[r] = 10.0 + 2.0 * x(r, 0) - x(r, 1) * x(r, 2) + 0.5 * x(r, 2) * x(r, 2) + noise(rng);
  for (ModelOrder order : {ModelOrder::kLinear, ModelOrder::kTwoFactorInteraction, ModelOrder::kQuadratic}) {
    FitOptions options;
    options.order = order;
    const FitReport r = FitResponseSurface(x, y, {"A", "B", "C"}, "y", options);
    ASSERT_TRUE(r.ok()) << r.message;
    const double sst = r.Row("Cor Total")->ss;
    EXPECT_NEAR(r.Row("Model")->ss + r.Row("Residual")->ss, sst, 1e-12 * sst);
    EXPECT_EQ(r.Row("Model")->df + r.Row("Residual")->df, r.Row("Cor Total")->df);
    EXPECT_NEAR(r.Row("Lack of Fit")->ss + r.Row("Pure Error")->ss, r.Row("Residual")->ss, 1e-12 * sst);
    EXPECT_EQ(r.Row("Lack of Fit")->df + r.Row("Pure Error")->df, r.Row("Residual")->df);
    EXPECT_EQ(r.Row("Pure Error")->df, 5);  // six centre runs
    // Hat matrix: trace = p; residuals orthogonal to every model column.
    const auto p = static_cast<double>(r.model.terms.size());
    EXPECT_NEAR(r.leverage.sum(), p, 1e-12 * p);
    for (const Term& t : r.model.terms) {
      double dot = 0.0;
      for (Eigen::Index run = 0; run < x.rows(); ++run) {
        double m = 1.0;
        for (std::size_t i = 0; i < t.powers.size(); ++i)
          m *= std::pow(x(run, static_cast<Eigen::Index>(i)), t.powers[i]);
        dot += m * r.residuals[run];
      }
      EXPECT_NEAR(dot, 0.0, 1e-11) << t.Name({"A", "B", "C"});
    }
    // One-df terms: partial F equals t^2.
    for (std::size_t j = 1; j < r.coefficients.size(); ++j)
      EXPECT_NEAR(r.Row(r.coefficients[j].term)->f, r.coefficients[j].t * r.coefficients[j].t,
                  1e-10 * r.Row(r.coefficients[j].term)->f);
    // The confidence interval is centred on the estimate.
    for (const Coefficient& c : r.coefficients) EXPECT_NEAR(0.5 * (c.ci_low + c.ci_high), c.estimate, 1e-12 * (std::abs(c.estimate) + c.std_error));
  }
}

TEST(FitResponseSurface, ResultsDoNotDependOnRunOrder) {
  const testing::Table table = testing::ReadCsv(testing::DataPath("doe_10pct_paper_table4.csv"));
  const Eigen::MatrixXd x = testing::PaperDesign(table, 1.682);
  const Eigen::VectorXd y = testing::ToVector(table.Column("hardness_N"));
  Eigen::PermutationMatrix<Eigen::Dynamic> perm(x.rows());
  perm.setIdentity();
  std::mt19937 rng(3);
  std::shuffle(perm.indices().data(), perm.indices().data() + perm.indices().size(), rng);
  const FitReport a = FitResponseSurface(x, y, {}, "Y1", FitOptions{});
  const FitReport b = FitResponseSurface(perm * x, perm * y, {}, "Y1", FitOptions{});
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a.anova.size(), b.anova.size());
  for (std::size_t i = 0; i < a.anova.size(); ++i) EXPECT_NEAR(a.anova[i].ss, b.anova[i].ss, 1e-11 * a.anova.back().ss);
  EXPECT_NEAR(a.statistics.press, b.statistics.press, 1e-10 * a.statistics.press);
}

TEST(FitResponseSurface, ReplicatesAnywhereGivePureError) {
  // Factorial points run twice, no centre runs: pure error from the factorial replicates only.
  Eigen::MatrixXd x(8 + 4, 2);
  x << 1, 1, 1, -1, -1, 1, -1, -1, 1, 1, 1, -1, -1, 1, -1, -1, 1.414, 0, -1.414, 0, 0, 1.414, 0, -1.414;
  Eigen::VectorXd y(12);
  y << 5.0, 3.0, 2.0, 1.0, 5.4, 2.8, 2.3, 0.9, 4.0, 1.5, 3.1, 2.2;
  FitOptions options;
  options.order = ModelOrder::kLinear;
  const FitReport r = FitResponseSurface(x, y, {}, "y", options);
  ASSERT_TRUE(r.ok()) << r.message;
  const AnovaRow* pe = r.Row("Pure Error");
  ASSERT_NE(pe, nullptr);
  EXPECT_EQ(pe->df, 4);
  // Pairs differ by 0.4, 0.2, 0.3, 0.1: SS = sum d^2 / 2.
  EXPECT_NEAR(pe->ss, (0.16 + 0.04 + 0.09 + 0.01) / 2.0, 1e-14);
  EXPECT_EQ(r.Row("Lack of Fit")->df, 8 - 3);
}

TEST(FitResponseSurface, AbsorbedBlockDegreesOfFreedomGiveTheBlockModel) {
  // A complete block design: the 9 distinct points of a 2-factor CCD on each of 3 blocks. The
  // runs with each block's mean effect taken out, fitted with 2 df absorbed, must give the
  // ordinary least squares of the quadratic plus block dummy columns: the same slopes, SSE,
  // residual df and standard errors.
  const Eigen::MatrixXd points = Ccd(2, std::sqrt(2.0), 1);
  const int k = 3;
  const auto p = points.rows();
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.3);
  const double block[k] = {1.5, -0.7, 0.4};
  Eigen::MatrixXd x(p * k, 2), y(p, k);
  for (Eigen::Index i = 0; i < p; ++i)
    for (int s = 0; s < k; ++s) {
      x.row(i * k + s) = points.row(i);
      const double a = points(i, 0), b = points(i, 1);
      y(i, s) = 3.0 + 1.2 * a - 0.8 * b + 0.5 * a * b - 0.3 * a * a + block[s] + noise(rng);
    }
  Eigen::VectorXd adjusted(p * k), raw(p * k);
  const Eigen::RowVectorXd effect = y.colwise().mean().array() - y.mean();
  for (Eigen::Index i = 0; i < p; ++i)
    for (int s = 0; s < k; ++s) {
      adjusted[i * k + s] = y(i, s) - effect[s];
      raw[i * k + s] = y(i, s);
    }
  FitOptions options;
  options.absorbed_df = k - 1;
  const FitReport r = FitResponseSurface(x, adjusted, {}, "y", options);
  ASSERT_TRUE(r.ok()) << r.message;

  const std::vector<Term> terms = ModelTerms(2, ModelOrder::kQuadratic);
  Eigen::MatrixXd full(p * k, static_cast<Eigen::Index>(terms.size()) + k - 1);
  for (Eigen::Index row = 0; row < p * k; ++row) {
    for (std::size_t t = 0; t < terms.size(); ++t) {
      double v = 1.0;
      for (int f = 0; f < 2; ++f) v *= std::pow(x(row, f), terms[t].powers[static_cast<std::size_t>(f)]);
      full(row, static_cast<Eigen::Index>(t)) = v;
    }
    for (int s = 1; s < k; ++s) full(row, static_cast<Eigen::Index>(terms.size()) + s - 1) = row % k == s ? 1.0 : 0.0;
  }
  const Eigen::VectorXd b = full.colPivHouseholderQr().solve(raw);
  const Eigen::VectorXd e = raw - full * b;
  const int df = static_cast<int>(p * k - full.cols());
  const Eigen::MatrixXd inverse = (full.transpose() * full).inverse();
  EXPECT_EQ(r.Row("Residual")->df, df);
  EXPECT_NEAR(r.Row("Residual")->ss, e.squaredNorm(), 1e-10);
  EXPECT_EQ(r.Row("Pure Error")->df, static_cast<int>((p - 1) * (k - 1)));
  EXPECT_EQ(r.Row("Cor Total")->df, static_cast<int>(p * k - 1 - (k - 1)));
  for (std::size_t t = 1; t < terms.size(); ++t) {  // every term but the intercept
    const auto j = static_cast<Eigen::Index>(t);
    EXPECT_NEAR(r.model.coefficients[j], b[j], 1e-10) << t;
    EXPECT_NEAR(r.coefficients[t].std_error, std::sqrt(e.squaredNorm() / df * inverse(j, j)), 1e-10) << t;
  }
  FitOptions bad;
  bad.absorbed_df = -1;
  EXPECT_FALSE(bad.IsValid(nullptr));
  options.absorbed_df = static_cast<int>(p * k) - 6;  // no residual df left
  EXPECT_EQ(FitResponseSurface(x, adjusted, {}, "y", options).status, FitStatus::kTooFewRuns);
}

TEST(FitResponseSurface, NoReplicatesMeansNoLackOfFitRows) {
  const Eigen::MatrixXd x = Ccd(2, std::sqrt(2.0), 1);
  Eigen::VectorXd y(x.rows());
  y << 1.0, 2.0, 3.5, 4.0, 2.2, 2.9, 1.1, 3.3, 2.5;
  const FitReport r = FitResponseSurface(x, y, {}, "y", FitOptions{});
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.Row("Lack of Fit"), nullptr);
  EXPECT_EQ(r.Row("Pure Error"), nullptr);
  ASSERT_EQ(r.anova.size(), 1u + 5u + 2u);
  EXPECT_EQ(r.anova.front().source, "Model");
  EXPECT_EQ(r.anova[r.anova.size() - 2].source, "Residual");
  EXPECT_EQ(r.anova.back().source, "Cor Total");
  EXPECT_TRUE(std::isnan(r.anova.back().ms));
  EXPECT_TRUE(std::isnan(r.Row("Residual")->f));
}

TEST(FitResponseSurface, DeterministicReplicatesHaveZeroPureError) {
  // A deterministic simulator returns identical replicates: SS_PE = 0 exactly. Against a
  // linear model of curved data the lack of fit is then infinitely significant; against the
  // exact quadratic there is none, and F_LOF = 0/0 is undefined.
  const Eigen::MatrixXd x = Ccd(2, std::sqrt(2.0), 5);
  Eigen::VectorXd y(x.rows());
  // The centre value is one whose 5-fold floating-point mean is not itself, so a plain
  // sum of squares about the mean would not be exactly zero.
  const double centre_y = 1.7352320136053179;
  for (Eigen::Index r = 0; r < x.rows(); ++r)
    y[r] = centre_y + x(r, 0) + 0.7 * x(r, 1) * x(r, 1) + 0.1 * x(r, 0) * x(r, 1);
  FitOptions linear;
  linear.order = ModelOrder::kLinear;
  const FitReport curved = FitResponseSurface(x, y, {}, "y", linear);
  ASSERT_TRUE(curved.ok()) << curved.message;
  EXPECT_EQ(curved.Row("Pure Error")->ss, 0.0);
  EXPECT_EQ(curved.Row("Pure Error")->df, 4);
  EXPECT_TRUE(std::isinf(curved.Row("Lack of Fit")->f));
  EXPECT_EQ(curved.Row("Lack of Fit")->p, 0.0);

  const FitReport exact = FitResponseSurface(x, y, {}, "y", FitOptions{});
  ASSERT_TRUE(exact.ok()) << exact.message;
  EXPECT_EQ(exact.Row("Pure Error")->ss, 0.0);
  EXPECT_EQ(exact.Row("Lack of Fit")->ss, 0.0);
  EXPECT_TRUE(std::isnan(exact.Row("Lack of Fit")->f));
  EXPECT_TRUE(std::isnan(exact.Row("Lack of Fit")->p));
}

TEST(FitResponseSurface, ConstantFactorIsRankDeficient) {
  Eigen::MatrixXd x = Ccd(3, 1.682, 3);
  x.col(1).setConstant(0.5);
  const Eigen::VectorXd y = Eigen::VectorXd::LinSpaced(x.rows(), 1.0, 2.0);
  const FitReport r = FitResponseSurface(x, y, {"A", "B", "C"}, "y", FitOptions{});
  EXPECT_EQ(r.status, FitStatus::kRankDeficient);
  EXPECT_LT(r.rank, 10);
  EXPECT_NE(r.message.find("B is aliased with Intercept"), std::string::npos) << r.message;
  EXPECT_EQ(r.message.find('\n'), std::string::npos);
  EXPECT_TRUE(r.coefficients.empty());
}

TEST(FitResponseSurface, DuplicatedFactorIsRankDeficient) {
  Eigen::MatrixXd x = Ccd(3, 1.682, 3);
  x.col(2) = x.col(0);
  const Eigen::VectorXd y = Eigen::VectorXd::LinSpaced(x.rows(), 1.0, 2.0);
  const FitReport r = FitResponseSurface(x, y, {"A", "B", "C"}, "y", FitOptions{});
  EXPECT_EQ(r.status, FitStatus::kRankDeficient);
  // C = A, A*C = A^2, B*C = A*B, C^2 = A^2: four aliased columns.
  EXPECT_EQ(r.rank, 6);
  EXPECT_NE(r.message.find("C is aliased with A"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("C^2 is aliased with"), std::string::npos) << r.message;
}

TEST(FitResponseSurface, ZeroFactorIsRankDeficient) {
  Eigen::MatrixXd x = Ccd(2, 1.414, 3);
  x.col(1).setZero();
  const Eigen::VectorXd y = Eigen::VectorXd::LinSpaced(x.rows(), 1.0, 2.0);
  FitOptions options;
  options.order = ModelOrder::kLinear;
  const FitReport r = FitResponseSurface(x, y, {}, "y", options);
  EXPECT_EQ(r.status, FitStatus::kRankDeficient);
  EXPECT_NE(r.message.find("X2 is zero on every run"), std::string::npos) << r.message;
}

TEST(FitResponseSurface, FewerRunsThanTerms) {
  const Eigen::MatrixXd x = Ccd(3, 1.682, 0).topRows(8);  // factorial only, 10 terms
  const FitReport r = FitResponseSurface(x, Eigen::VectorXd::Ones(8), {}, "y", FitOptions{});
  EXPECT_EQ(r.status, FitStatus::kTooFewRuns);
  EXPECT_EQ(FitStatusName(r.status), "too_few_runs");
  // Saturated: as many runs as terms leaves no residual degree of freedom.
  const Eigen::MatrixXd sat = Ccd(3, 1.682, 0).topRows(10);
  EXPECT_EQ(FitResponseSurface(sat, Eigen::VectorXd::Ones(10), {}, "y", FitOptions{}).status,
            FitStatus::kTooFewRuns);
}

TEST(FitResponseSurface, InvalidInputs) {
  const Eigen::MatrixXd x = Ccd(2, 1.414, 3);
  Eigen::VectorXd y = Eigen::VectorXd::LinSpaced(x.rows(), 1.0, 2.0);
  ASSERT_TRUE(FitResponseSurface(x, y, {}, "y", FitOptions{}).ok());

  Eigen::VectorXd nan_y = y;
  nan_y[4] = std::numeric_limits<double>::quiet_NaN();
  FitReport r = FitResponseSurface(x, nan_y, {}, "y", FitOptions{});
  EXPECT_EQ(r.status, FitStatus::kInvalidInput);
  EXPECT_NE(r.message.find("y[4]"), std::string::npos) << r.message;

  Eigen::MatrixXd inf_x = x;
  inf_x(2, 1) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(FitResponseSurface(inf_x, y, {}, "y", FitOptions{}).status, FitStatus::kInvalidInput);
  EXPECT_EQ(FitResponseSurface(x, y.head(5), {}, "y", FitOptions{}).status, FitStatus::kInvalidInput);
  EXPECT_EQ(FitResponseSurface(x, y, {"A"}, "y", FitOptions{}).status, FitStatus::kInvalidInput);

  FitOptions bad;
  bad.confidence = 1.5;
  r = FitResponseSurface(x, y, {}, "y", bad);
  EXPECT_EQ(r.status, FitStatus::kInvalidInput);
  EXPECT_NE(r.message.find("confidence"), std::string::npos) << r.message;
  EXPECT_EQ(FitStatusName(r.status), "invalid_input");
}

TEST(FitOptions, DefaultsAreValidAndEachRuleRejects) {
  std::string error;
  EXPECT_TRUE(FitOptions{}.IsValid(&error)) << error;
  auto rejects = [](FitOptions o, const std::string& field) {
    std::string message;
    const bool valid = o.IsValid(&message);
    EXPECT_FALSE(valid) << field;
    EXPECT_NE(message.find(field), std::string::npos) << message;
  };
  FitOptions o;
  o.elimination_p = 0.0;
  rejects(o, "elimination_p");
  o = FitOptions{};
  o.elimination_p = 1.0;
  rejects(o, "elimination_p");
  o = FitOptions{};
  o.confidence = std::numeric_limits<double>::quiet_NaN();
  rejects(o, "confidence");
  o = FitOptions{};
  o.confidence = 0.0;
  rejects(o, "confidence");
  o = FitOptions{};
  o.replicate_tolerance = -1e-9;
  rejects(o, "replicate_tolerance");
  o = FitOptions{};
  o.order = static_cast<ModelOrder>(7);
  rejects(o, "order");
}

TEST(FitResponseSurface, ReplicateToleranceGroupsNearlyEqualRuns) {
  Eigen::MatrixXd x = Ccd(2, std::sqrt(2.0), 4);
  x(x.rows() - 1, 0) = 1e-6;  // one "centre" run slightly off centre
  Eigen::VectorXd y(x.rows());
  y << 1.0, 2.0, 3.5, 4.0, 2.2, 2.9, 1.1, 3.3, 2.5, 2.6, 2.4, 2.7;
  FitOptions tight;
  FitOptions loose;
  loose.replicate_tolerance = 1e-3;
  EXPECT_EQ(FitResponseSurface(x, y, {}, "y", tight).Row("Pure Error")->df, 2);
  EXPECT_EQ(FitResponseSurface(x, y, {}, "y", loose).Row("Pure Error")->df, 3);
}

TEST(AnovaRow, SignificanceCodes) {
  AnovaRow row;
  EXPECT_EQ(row.Significance(), "");  // NaN p
  row.p = 0.0099;
  EXPECT_EQ(row.Significance(), "**");
  row.p = 0.01;
  EXPECT_EQ(row.Significance(), "*");
  row.p = 0.0499;
  EXPECT_EQ(row.Significance(), "*");
  row.p = 0.05;
  EXPECT_EQ(row.Significance(), "");
}

TEST(FitStatusName, EveryStatusHasADistinctName) {
  const std::vector<FitStatus> all = {FitStatus::kNotRun, FitStatus::kOk, FitStatus::kInvalidInput,
                                      FitStatus::kTooFewRuns, FitStatus::kRankDeficient};
  for (std::size_t i = 0; i < all.size(); ++i)
    for (std::size_t j = i + 1; j < all.size(); ++j) EXPECT_NE(FitStatusName(all[i]), FitStatusName(all[j]));
  EXPECT_EQ(FitStatusName(FitStatus::kOk), "ok");
  EXPECT_EQ(FitReport{}.status, FitStatus::kNotRun);
}

TEST(BackwardElimination, KeepsALinearTermWhoseSquareIsSignificant) {
  // y = 10 + 3 B + 4 A^2 + noise: A itself has no effect (its p is large) but A^2 has, so
  // hierarchy must keep A. Every other term is noise and goes.
  const Eigen::MatrixXd x = Ccd(3, 1.682, 6);
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.3);
  Eigen::VectorXd y(x.rows());
  for (Eigen::Index r = 0; r < x.rows(); ++r) y[r] = 10.0 + 3.0 * x(r, 1) + 4.0 * x(r, 0) * x(r, 0) + noise(rng);

  const FitReport full = FitResponseSurface(x, y, {"A", "B", "C"}, "y", FitOptions{});
  ASSERT_TRUE(full.ok());
  ASSERT_GT(full.Row("A")->p, 0.1) << "the data must make A insignificant on its own";

  FitOptions options;
  options.backward_elimination = true;
  options.elimination_p = 0.1;
  const FitReport r = FitResponseSurface(x, y, {"A", "B", "C"}, "y", options);
  ASSERT_TRUE(r.ok()) << r.message;
  std::vector<std::string> kept;
  for (const Coefficient& c : r.coefficients) kept.push_back(c.term);
  ASSERT_NE(r.Row("A"), nullptr) << r.message;
  EXPECT_NE(std::find(kept.begin(), kept.end(), "A^2"), kept.end());
  EXPECT_NE(std::find(kept.begin(), kept.end(), "B"), kept.end());
  EXPECT_EQ(kept.front(), "Intercept");
  EXPECT_GT(r.Row("A")->p, 0.1);  // kept only by hierarchy
  EXPECT_EQ(kept.size() + r.removed_terms.size(), 10u);
  for (const std::string& gone : r.removed_terms) {
    EXPECT_EQ(std::find(kept.begin(), kept.end(), gone), kept.end()) << gone;
    EXPECT_EQ(r.Row(gone), nullptr) << gone;
  }
  // Nothing left is removable: every term not needed by hierarchy is significant at 0.1.
  for (std::size_t t = 1; t < r.model.terms.size(); ++t) {
    bool parent = false;
    for (std::size_t o = 0; o < r.model.terms.size(); ++o)
      parent = parent || (o != t && r.model.terms[o].Contains(r.model.terms[t]));
    if (!parent) {
      EXPECT_LE(r.coefficients[t].p, 0.1) << r.coefficients[t].term;
    }
  }
  // The reduced model is consistent: its ANOVA has one row per remaining term.
  EXPECT_EQ(r.Row("Model")->df, static_cast<int>(kept.size()) - 1);
  EXPECT_NEAR(r.Row("Model")->ss + r.Row("Residual")->ss, r.Row("Cor Total")->ss, 1e-12 * r.Row("Cor Total")->ss);
  EXPECT_NE(r.message.find("backward elimination"), std::string::npos);
}

TEST(BackwardElimination, PureNoiseLeavesOnlyTheIntercept) {
  const Eigen::MatrixXd x = Ccd(2, std::sqrt(2.0), 5);
  Eigen::VectorXd y(x.rows());
  y << 5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 4.9, 5.1, 5.0, 5.05, 4.95;
  FitOptions options;
  options.backward_elimination = true;
  const FitReport r = FitResponseSurface(x, y, {}, "y", options);
  ASSERT_TRUE(r.ok()) << r.message;
  ASSERT_EQ(r.model.terms.size(), 1u);
  EXPECT_TRUE(r.model.terms[0].IsIntercept());
  EXPECT_EQ(r.removed_terms.size(), 5u);
  EXPECT_NEAR(r.coefficients[0].estimate, y.mean(), 1e-14);
  EXPECT_EQ(r.Row("Model")->df, 0);
  EXPECT_TRUE(std::isnan(r.Row("Model")->f));
}

}  // namespace
}  // namespace pelletcal::fit
