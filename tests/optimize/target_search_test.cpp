// Target search on response surfaces: analytic optima, reachability, the paper's two-target
// calibration (docs/model.md §8.2), desirability (§8.3) and option validation.
#include "pelletcal/optimize/target_search.h"

#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>

namespace pelletcal::optimize {
namespace {

using fit::ModelOrder;
using fit::ModelTerms;
using fit::ResponseSurface;

const std::vector<std::string> kFactors = {"X1", "X2", "X3"};

// Coefficients in ModelTerms order: 1, X1, X2, X3, X1X2, X1X3, X2X3, X1^2, X2^2, X3^2.
ResponseSurface Quadratic3(const std::vector<double>& c) {
  return ResponseSurface{kFactors, ModelTerms(3, ModelOrder::kQuadratic),
                         Eigen::Map<const Eigen::VectorXd>(c.data(), 10)};
}

// y = b0 + b'x + x'Bx written in the model's terms (x_i x_j carries 2 B_ij).
ResponseSurface FromMatrixForm(double b0, const Eigen::Vector3d& b, const Eigen::Matrix3d& B) {
  return Quadratic3({b0, b[0], b[1], b[2], 2 * B(0, 1), 2 * B(0, 2), 2 * B(1, 2), B(0, 0),
                     B(1, 1), B(2, 2)});
}

// The paper's equations (10) (hardness, N) and (11) (chewiness, mJ) in coded units, as
// printed; the table of docs/model.md §8.2 was computed from these.
const std::vector<double> kEq10 = {13.70, 3.83, 2.85, 3.22, 1.58, 0.54, -0.04, 0.27, -0.39, -0.83};
const std::vector<double> kEq11 = {12.23, 2.98, 2.92, 2.89, 1.29, 1.56, 0.89, 0.69, 0.59, 8.06e-3};

// Independent evaluation of a coefficient list at a point (not through fit::Predict).
double Eval3(const std::vector<double>& c, const Eigen::VectorXd& x) {
  return c[0] + c[1] * x[0] + c[2] * x[1] + c[3] * x[2] + c[4] * x[0] * x[1] +
         c[5] * x[0] * x[2] + c[6] * x[1] * x[2] + c[7] * x[0] * x[0] + c[8] * x[1] * x[1] +
         c[9] * x[2] * x[2];
}

std::vector<NamedResponse> PaperResponses() {
  return {{"hardness", Quadratic3(kEq10)}, {"chewiness", Quadratic3(kEq11)}};
}

Target MakeTarget(const std::string& response, double value) {
  Target t;
  t.response = response;
  t.value = value;
  return t;
}

// 10 % moisture, axial loading: hardness 14.02 N, chewiness 13.41 mJ.
std::vector<Target> PaperTargets() {
  return {MakeTarget("hardness", 14.02), MakeTarget("chewiness", 13.41)};
}

// Minimum-norm exact solution of eqs. (10)-(11) at the targets (docs/model.md §8.2).
const Eigen::Vector3d kMinimumNorm(-0.350, 0.640, 0.109);

// ---------------------------------------------------------------------------------------

TEST(TargetSearch, InteriorStationaryPointIsFound) {
  // A concave quadratic whose maximum lies inside the region; the target is its value there,
  // so the only exact match is the stationary point x* = -1/2 B^-1 b.
  const Eigen::Vector3d b(1.0, -0.6, 0.4);
  Eigen::Matrix3d B;
  B << -1.0, 0.2, 0.1, 0.2, -0.8, 0.05, 0.1, 0.05, -0.6;
  const ResponseSurface model = FromMatrixForm(5.0, b, B);
  const Eigen::Vector3d x_star = -0.5 * B.ldlt().solve(b);
  const double y_star = 5.0 + b.dot(x_star) + x_star.dot(B * x_star);
  ASSERT_LT(x_star.norm(), 1.0);

  for (const Region region : {Region::kBox, Region::kBoxAndSphere}) {
    SearchOptions options;
    options.region = region;
    const SearchResult r =
        FindTargetSettings({{"y", model}}, {MakeTarget("y", y_star)}, options);
    ASSERT_EQ(r.status, SearchStatus::kMatched) << r.message;
    EXPECT_FALSE(r.solutions_not_unique) << r.message;
    // J grows like |x - x*|^4 here, so x is fixed to about the square root of round-off.
    EXPECT_LT((r.best.x - x_star).norm(), 1e-5) << r.best.x.transpose();
    EXPECT_NEAR(r.best.predicted[0], y_star, 1e-10 * y_star);
    EXPECT_TRUE(r.best.matches);
  }
}

TEST(TargetSearch, TargetAboveTheReachableMaximumEndsOnTheBoundary) {
  // Linear surface: the maximum over the box is at alpha sign(g), over the ball at
  // alpha g / |g|. A target above both is unreachable and the closest point is the maximiser.
  const Eigen::Vector3d g(2.0, -1.5, 0.8);
  const ResponseSurface model{kFactors, ModelTerms(3, ModelOrder::kLinear),
                              Eigen::Vector4d(10.0, g[0], g[1], g[2])};
  SearchOptions options;
  options.alpha = 1.682;
  SearchResult r =
      FindTargetSettings({{"hardness", model}}, {MakeTarget("hardness", 40.0)}, options);
  ASSERT_EQ(r.status, SearchStatus::kUnreachable) << r.message;
  const Eigen::Vector3d box_max(1.682, -1.682, 1.682);
  EXPECT_LT((r.best.x - box_max).norm(), 1e-7) << r.best.x.transpose();
  EXPECT_FALSE(r.best.matches);
  EXPECT_NE(r.message.find("hardness"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("closest prediction"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("40"), std::string::npos) << r.message;

  options.region = Region::kBoxAndSphere;
  r = FindTargetSettings({{"hardness", model}}, {MakeTarget("hardness", 40.0)}, options);
  ASSERT_EQ(r.status, SearchStatus::kUnreachable) << r.message;
  const Eigen::Vector3d ball_max = 1.682 * g.normalized();
  EXPECT_LE(r.best.x.norm(), 1.682 + 1e-9);
  EXPECT_LT((r.best.x - ball_max).norm(), 1e-5) << r.best.x.transpose();
  EXPECT_NEAR(r.best.predicted[0], 10.0 + g.dot(ball_max), 1e-8);
}

TEST(TargetSearch, UnreachableQuadraticTargetAgreesWithADenseGrid) {
  // Curved surface whose maximum over the box lies on a face, not at a vertex.
  const std::vector<double> c = {10.0, 2.0, -1.5, 0.8, 0.5, 0.0, 0.3, -0.9, 0.2, -0.6};
  const double alpha = 1.682;
  SearchOptions options;
  options.alpha = alpha;
  const SearchResult r =
      FindTargetSettings({{"y", Quadratic3(c)}}, {MakeTarget("y", 100.0)}, options);
  ASSERT_EQ(r.status, SearchStatus::kUnreachable) << r.message;

  const int n = 81;
  const double h = 2.0 * alpha / (n - 1);
  double grid_max = -1e300;
  Eigen::VectorXd grid_arg(3);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        Eigen::VectorXd x(3);
        x << -alpha + i * h, -alpha + j * h, -alpha + k * h;
        const double y = Eval3(c, x);
        if (y > grid_max) grid_max = y;
        if (y == grid_max) grid_arg = x;
      }
  // The search is at least as high as every grid point and within one cell of the best one.
  EXPECT_GE(Eval3(c, r.best.x), grid_max - 1e-12);
  EXPECT_LT((r.best.x - grid_arg).norm(), std::sqrt(3.0) * h);
  EXPECT_NEAR(std::abs(r.best.x[1]), alpha, 1e-9) << "the maximiser is on the X2 face";
}

TEST(TargetSearch, PaperTargetsAreMatchedButNotUnique) {
  for (const double alpha : {2.0, 1.682}) {
    SearchOptions options;
    options.alpha = alpha;
    const SearchResult r = FindTargetSettings(PaperResponses(), PaperTargets(), options);
    ASSERT_EQ(r.status, SearchStatus::kMatched) << r.message;
    EXPECT_TRUE(r.solutions_not_unique);
    EXPECT_NE(r.selection_rule.find("nearest the design centre"), std::string::npos)
        << r.selection_rule;
    EXPECT_NE(r.message.find("not unique"), std::string::npos) << r.message;
    // Both responses reproduced (far inside 0.5 %), checked with an independent evaluation:
    // the nearest-centre point is an exact solution.
    EXPECT_LE(std::abs(Eval3(kEq10, r.best.x) - 14.02) / 14.02, 1e-9);
    EXPECT_LE(std::abs(Eval3(kEq11, r.best.x) - 13.41) / 13.41, 1e-9);
    // The minimum-norm exact solution of model.md §8.2 (given there to 3 decimals).
    EXPECT_LT((r.best.x - kMinimumNorm).cwiseAbs().maxCoeff(), 1e-3) << r.best.x.transpose();
    EXPECT_NEAR(r.best.norm, 0.737, 1e-3);
    EXPECT_GE(r.alternatives.size(), 2u);
    // Every other exact match is farther from the centre.
    for (const Candidate& c : r.alternatives) {
      if (c.matches) {
        EXPECT_GE(c.norm, r.best.norm - 1e-9);
      }
    }
  }
}

TEST(TargetSearch, NearestCentreRuleGivesTheMinimumNormSolutionOnTheSphere) {
  SearchOptions options;
  options.alpha = 1.682;
  options.region = Region::kBoxAndSphere;
  const SearchResult r = FindTargetSettings(PaperResponses(), PaperTargets(), options);
  ASSERT_EQ(r.status, SearchStatus::kMatched) << r.message;
  EXPECT_TRUE(r.solutions_not_unique);
  EXPECT_LT((r.best.x - kMinimumNorm).cwiseAbs().maxCoeff(), 1e-3) << r.best.x.transpose();
}

TEST(TargetSearch, NearestCentreSolutionDoesNotDependOnTheTolerance) {
  // The polish moves along the exact solutions, so the tolerance only decides what counts
  // as a match, not where the chosen point lies.
  SearchOptions options;
  options.alpha = 2.0;
  const SearchResult loose = FindTargetSettings(PaperResponses(), PaperTargets(), options);
  options.match_tolerance = 1e-7;
  const SearchResult tight = FindTargetSettings(PaperResponses(), PaperTargets(), options);
  ASSERT_EQ(loose.status, SearchStatus::kMatched);
  ASSERT_EQ(tight.status, SearchStatus::kMatched);
  EXPECT_TRUE(tight.solutions_not_unique);
  EXPECT_LT((loose.best.x - tight.best.x).norm(), 1e-6);
}

TEST(TargetSearch, ApproximateMatchesArePolishedWithinTheTolerance) {
  // Two targets on proportional surfaces (y_b = 2 y_a) that disagree by 0.05 %: no exact
  // solution exists, but every X with 11.994 <= y_a <= 12.012 matches both within 0.1 %.
  // On the plane X1 + X2 + X3 = s the point nearest the centre is (s/3)(1, 1, 1), so the
  // rule must pick s = 1.994, the low end of the band.
  const ResponseSurface a{kFactors, ModelTerms(3, ModelOrder::kLinear),
                          Eigen::Vector4d(10.0, 1.0, 1.0, 1.0)};
  const ResponseSurface b{kFactors, ModelTerms(3, ModelOrder::kLinear),
                          Eigen::Vector4d(20.0, 2.0, 2.0, 2.0)};
  SearchOptions options;
  const SearchResult r = FindTargetSettings({{"a", a}, {"b", b}},
                                            {MakeTarget("a", 12.0), MakeTarget("b", 24.012)},
                                            options);
  ASSERT_EQ(r.status, SearchStatus::kMatched) << r.message;
  EXPECT_TRUE(r.solutions_not_unique);
  EXPECT_LT((r.best.x - Eigen::Vector3d::Constant(1.994 / 3.0)).norm(), 1e-4)
      << r.best.x.transpose();
  EXPECT_LE(r.best.relative_error[0], 1e-3);
  EXPECT_LE(r.best.relative_error[1], 1e-3);
}

TEST(TargetSearch, AlternativesLieOnTheSolutionCurve) {
  SearchOptions options;
  options.alpha = 2.0;
  const SearchResult r = FindTargetSettings(PaperResponses(), PaperTargets(), options);
  ASSERT_EQ(r.status, SearchStatus::kMatched) << r.message;
  int matching = 0;
  double min_x1 = 1e9, max_x1 = -1e9;
  for (const Candidate& c : r.alternatives) {
    if (!c.matches) continue;
    ++matching;
    EXPECT_LE(std::abs(Eval3(kEq10, c.x) - 14.02) / 14.02, 1e-3 + 1e-12) << c.x.transpose();
    EXPECT_LE(std::abs(Eval3(kEq11, c.x) - 13.41) / 13.41, 1e-3 + 1e-12) << c.x.transpose();
    // model.md §8.2: the two branches meet at X1 = -0.588; no exact solution lies below it.
    EXPECT_GE(c.x[0], -0.6) << c.x.transpose();
    min_x1 = std::min(min_x1, c.x[0]);
    max_x1 = std::max(max_x1, c.x[0]);
  }
  EXPECT_GE(matching, 5);
  // The matches spread along the curve rather than clustering at one point.
  EXPECT_GT(max_x1 - min_x1, 1.0);
  // Alternatives are distinct, exclude the best, and come best objective first.
  for (std::size_t i = 0; i < r.alternatives.size(); ++i) {
    EXPECT_GT((r.alternatives[i].x - r.best.x).norm(), options.distinct_distance);
    if (i > 0) {
      EXPECT_LE(r.alternatives[i - 1].objective, r.alternatives[i].objective);
    }
    for (std::size_t j = 0; j < i; ++j)
      EXPECT_GT((r.alternatives[i].x - r.alternatives[j].x).norm(), options.distinct_distance);
  }
}

TEST(TargetSearch, PaperOptimumPredictionsMatchTheReference) {
  // model.md §8.2: the paper's X = (1.65, -0.89, -0.35) predicts (14.04, 13.37); checks the
  // transcription of eqs. (10)-(11) used by the tests above.
  Eigen::VectorXd x(3);
  x << 1.65, -0.89, -0.35;
  EXPECT_NEAR(Eval3(kEq10, x), 14.04, 0.005);
  EXPECT_NEAR(Eval3(kEq11, x), 13.37, 0.005);
  EXPECT_NEAR(Quadratic3(kEq10).Predict(x), Eval3(kEq10, x), 1e-12);
}

// Eqs. (10)-(11) with X1 fixed: two equations in (X2, X3), whose isolated solutions are the
// rows of the branch table of docs/model.md §8.2.
std::vector<NamedResponse> PaperAtFixedX1(double x1) {
  std::vector<NamedResponse> out;
  for (const auto* c : {&kEq10, &kEq11}) {
    const std::vector<double>& b = *c;
    Eigen::VectorXd r(6);  // 1, X2, X3, X2X3, X2^2, X3^2
    r << b[0] + b[1] * x1 + b[7] * x1 * x1, b[2] + b[4] * x1, b[3] + b[5] * x1, b[6], b[8], b[9];
    out.push_back({c == &kEq10 ? "hardness" : "chewiness",
                   ResponseSurface{{"X2", "X3"}, ModelTerms(2, ModelOrder::kQuadratic), r}});
  }
  return out;
}

TEST(TargetSearch, BranchTableOfTheReferenceIsReproduced) {
  struct Row {
    double x1;
    std::vector<Eigen::Vector2d> branches;
  };
  const std::vector<Row> table = {
      {-0.5, {{-0.183, 1.477}, {0.469, 0.514}}},
      {0.0, {{-0.848, 1.505}, {0.923, -0.544}}},
      {0.5, {{-1.059, 0.962}, {1.318, -1.284}}},
      {1.0, {{-1.037, 0.352}, {1.754, -1.950}}},
      {1.5, {{-0.945, -0.178}}},
      {2.0, {{-0.845, -0.631}}},
  };
  SearchOptions options;
  options.alpha = 2.0;
  options.match_tolerance = 1e-8;
  for (const Row& row : table) {
    const SearchResult r = FindTargetSettings(PaperAtFixedX1(row.x1), PaperTargets(), options);
    ASSERT_EQ(r.status, SearchStatus::kMatched) << "X1 = " << row.x1 << ": " << r.message;
    std::vector<Eigen::VectorXd> found = {r.best.x};
    for (const Candidate& c : r.alternatives)
      if (c.matches) found.push_back(c.x);
    EXPECT_EQ(found.size(), row.branches.size()) << "X1 = " << row.x1;
    EXPECT_EQ(r.solutions_not_unique, row.branches.size() > 1) << "X1 = " << row.x1;
    for (const Eigen::Vector2d& expected : row.branches) {
      double nearest = 1e9;
      for (const Eigen::VectorXd& x : found) nearest = std::min(nearest, (x - expected).norm());
      EXPECT_LT(nearest, 1.5e-3) << "X1 = " << row.x1 << ", branch " << expected.transpose();
    }
  }
}

TEST(TargetSearch, SphereConstraintIsRespected) {
  for (const Objective objective : {Objective::kRelativeSquaredError, Objective::kDesirability}) {
    SearchOptions options;
    options.alpha = 1.682;
    options.region = Region::kBoxAndSphere;
    options.objective = objective;
    const SearchResult r = FindTargetSettings(PaperResponses(), PaperTargets(), options);
    ASSERT_EQ(r.status, SearchStatus::kMatched) << r.message;
    EXPECT_LE(r.best.x.norm(), options.alpha + 1e-9);
    for (const Candidate& c : r.alternatives) {
      EXPECT_LE(c.x.norm(), options.alpha + 1e-9) << c.x.transpose();
      EXPECT_LE(c.x.cwiseAbs().maxCoeff(), options.alpha);
    }
  }
  // A target reachable only outside the ball (on the box corner) is out of reach with it.
  const ResponseSurface linear{kFactors, ModelTerms(3, ModelOrder::kLinear),
                               Eigen::Vector4d(0.0, 1.0, 1.0, 1.0)};
  SearchOptions options;
  options.alpha = 1.0;
  const std::vector<Target> corner = {MakeTarget("y", 2.9)};  // box max 3, ball max sqrt(3)
  EXPECT_EQ(FindTargetSettings({{"y", linear}}, corner, options).status, SearchStatus::kMatched);
  options.region = Region::kBoxAndSphere;
  const SearchResult r = FindTargetSettings({{"y", linear}}, corner, options);
  EXPECT_EQ(r.status, SearchStatus::kUnreachable) << r.message;
  EXPECT_NEAR(r.best.predicted[0], std::sqrt(3.0), 1e-7);
  EXPECT_LE(r.best.x.norm(), 1.0 + 1e-9);
}

TEST(TargetSearch, LowestObjectiveRuleIsStated) {
  SearchOptions options;
  options.alpha = 2.0;
  options.selection = Selection::kLowestObjective;
  const SearchResult r = FindTargetSettings(PaperResponses(), PaperTargets(), options);
  ASSERT_EQ(r.status, SearchStatus::kMatched) << r.message;
  EXPECT_TRUE(r.solutions_not_unique);
  EXPECT_NE(r.selection_rule.find("lowest objective"), std::string::npos) << r.selection_rule;
  for (const Candidate& c : r.alternatives) EXPECT_GE(c.objective, r.best.objective - 1e-12);
}

TEST(TargetSearch, SameSeedGivesTheSameResult) {
  SearchOptions options;
  options.alpha = 2.0;
  options.seed = 42;
  const SearchResult a = FindTargetSettings(PaperResponses(), PaperTargets(), options);
  const SearchResult b = FindTargetSettings(PaperResponses(), PaperTargets(), options);
  ASSERT_EQ(a.status, SearchStatus::kMatched);
  EXPECT_EQ(a.best.x, b.best.x);  // bit for bit
  EXPECT_EQ(a.evaluations, b.evaluations);
  EXPECT_EQ(a.message, b.message);
  ASSERT_EQ(a.alternatives.size(), b.alternatives.size());
  for (std::size_t i = 0; i < a.alternatives.size(); ++i)
    EXPECT_EQ(a.alternatives[i].x, b.alternatives[i].x);
  // Another seed explores other starts but the rule picks (nearly) the same setting.
  options.seed = 7;
  const SearchResult c = FindTargetSettings(PaperResponses(), PaperTargets(), options);
  ASSERT_EQ(c.status, SearchStatus::kMatched);
  EXPECT_NE(a.evaluations, c.evaluations);
  EXPECT_LT((a.best.x - c.best.x).norm(), 1e-3);
}

// ---------------------------------------------------------------------------------------
// Desirability

TEST(Desirability, HandComputedIndividualValues) {
  Target t = MakeTarget("y", 10.0);  // default limits 5 and 15
  EXPECT_DOUBLE_EQ(Desirability(10.0, t), 1.0);
  EXPECT_DOUBLE_EQ(Desirability(7.5, t), 0.5);
  EXPECT_DOUBLE_EQ(Desirability(12.5, t), 0.5);
  EXPECT_DOUBLE_EQ(Desirability(5.0, t), 0.0);
  EXPECT_DOUBLE_EQ(Desirability(4.0, t), 0.0);
  EXPECT_DOUBLE_EQ(Desirability(16.0, t), 0.0);
  t.shape_lower = 2.0;
  t.shape_upper = 0.5;
  EXPECT_DOUBLE_EQ(Desirability(7.5, t), 0.25);
  EXPECT_DOUBLE_EQ(Desirability(12.5, t), std::sqrt(0.5));
  // Explicit, asymmetric limits: d = (y - L)/(T - L) = (9 - 8)/(10 - 8).
  Target e = MakeTarget("y", 10.0);
  e.lower = 8.0;
  e.upper = 20.0;
  EXPECT_DOUBLE_EQ(Desirability(9.0, e), 0.5);
  EXPECT_DOUBLE_EQ(Desirability(17.0, e), 0.3);
  // Negative target: limits T -/+ 50 % |T| = -15 and -5.
  const Target neg = MakeTarget("y", -10.0);
  EXPECT_DOUBLE_EQ(Desirability(-12.5, neg), 0.5);
  EXPECT_DOUBLE_EQ(Desirability(-6.0, neg), 0.2);

  Target up = MakeTarget("y", 10.0);
  up.goal = Goal::kMaximize;
  EXPECT_DOUBLE_EQ(Desirability(12.5, up), 0.75);
  EXPECT_DOUBLE_EQ(Desirability(20.0, up), 1.0);
  EXPECT_DOUBLE_EQ(Desirability(3.0, up), 0.0);
  Target down = up;
  down.goal = Goal::kMinimize;
  EXPECT_DOUBLE_EQ(Desirability(12.5, down), 0.25);
  EXPECT_DOUBLE_EQ(Desirability(3.0, down), 1.0);
  EXPECT_DOUBLE_EQ(Desirability(15.5, down), 0.0);
  Target range = up;
  range.goal = Goal::kInRange;
  EXPECT_DOUBLE_EQ(Desirability(14.9, range), 1.0);
  EXPECT_DOUBLE_EQ(Desirability(15.1, range), 0.0);
  // Limits that do not bracket the target have no desirability.
  Target bad = MakeTarget("y", 10.0);
  bad.upper = 9.0;
  EXPECT_TRUE(std::isnan(Desirability(10.0, bad)));
  EXPECT_TRUE(std::isnan(Desirability(0.0, MakeTarget("y", 0.0))));
}

TEST(Desirability, OverallValueIsTheWeightedGeometricMean) {
  // Constant surfaces make every prediction known: d_a = 0.5 (target 10, y = 7.5, r = 1),
  // d_b = 0.75 (maximise in [5, 15], y = 12.5, r = 3): D = (0.5 * 0.75^3)^(1/4).
  auto constant = [](double value) {
    return ResponseSurface{kFactors, ModelTerms(3, ModelOrder::kLinear),
                           Eigen::Vector4d(value, 0.0, 0.0, 0.0)};
  };
  std::vector<NamedResponse> responses = {{"a", constant(7.5)}, {"b", constant(12.5)},
                                          {"c", constant(3.0)}};
  Target b = MakeTarget("b", 10.0);
  b.goal = Goal::kMaximize;
  b.weight = 3.0;
  SearchOptions options;
  options.objective = Objective::kDesirability;
  options.num_starts = 2;
  options.max_evaluations = 200;
  SearchResult r = FindTargetSettings(responses, {MakeTarget("a", 10.0), b}, options);
  ASSERT_EQ(r.status, SearchStatus::kUnreachable) << r.message;
  const double expected = std::pow(0.5 * 0.75 * 0.75 * 0.75, 0.25);
  EXPECT_NEAR(r.best.desirability, expected, 1e-14);
  EXPECT_NEAR(r.best.objective, 1.0 - expected, 1e-14);

  // An "in range" goal multiplies in its 0 or 1 without entering the exponent.
  Target c = MakeTarget("c", 4.0);  // default range [2, 6]: 3 is inside
  c.goal = Goal::kInRange;
  c.weight = 5.0;
  r = FindTargetSettings(responses, {MakeTarget("a", 10.0), b, c}, options);
  EXPECT_NEAR(r.best.desirability, expected, 1e-14);
  c.value = 10.0;  // range [5, 15]: 3 is outside
  r = FindTargetSettings(responses, {MakeTarget("a", 10.0), b, c}, options);
  EXPECT_EQ(r.best.desirability, 0.0);
}

TEST(Desirability, MaximisingDReachesTheTargetsOfThePaper) {
  SearchOptions options;
  options.alpha = 2.0;
  options.objective = Objective::kDesirability;
  const SearchResult r = FindTargetSettings(PaperResponses(), PaperTargets(), options);
  ASSERT_EQ(r.status, SearchStatus::kMatched) << r.message;
  EXPECT_NEAR(r.best.desirability, 1.0, 1e-9);
  EXPECT_NEAR(r.best.objective, 1.0 - r.best.desirability, 1e-15);
  EXPECT_TRUE(r.solutions_not_unique);
  EXPECT_LE(std::abs(Eval3(kEq10, r.best.x) - 14.02) / 14.02, 5e-3);
  EXPECT_LE(std::abs(Eval3(kEq11, r.best.x) - 13.41) / 13.41, 5e-3);
  // Same rule, same exact solution set: the nearest-centre point of model.md §8.2 again.
  EXPECT_LT((r.best.x - kMinimumNorm).cwiseAbs().maxCoeff(), 1e-3) << r.best.x.transpose();
}

TEST(Desirability, StartsInTheFlatRegionAreLedBackByTheTail) {
  // Target band [9.5, 10.5] is a thin slab of a linear surface ranging over [-20, 40]:
  // D is zero almost everywhere, yet every search must find the slab.
  const ResponseSurface model{kFactors, ModelTerms(3, ModelOrder::kLinear),
                              Eigen::Vector4d(10.0, 10.0, 5.0, 3.0)};
  Target t = MakeTarget("y", 10.0);
  t.lower = 9.5;
  t.upper = 10.5;
  t.value = 10.2;
  SearchOptions options;
  options.alpha = 1.5;
  options.objective = Objective::kDesirability;
  const SearchResult r = FindTargetSettings({{"y", model}}, {t}, options);
  ASSERT_EQ(r.status, SearchStatus::kMatched) << r.message;
  EXPECT_NEAR(r.best.predicted[0], 10.2, 1e-9);
  EXPECT_NEAR(r.best.desirability, 1.0, 1e-9);
  // Nearest the centre on the plane 10 + g.x = 10.2: x = 0.2 g / |g|^2.
  const Eigen::Vector3d g(10.0, 5.0, 3.0);
  EXPECT_LT((r.best.x - 0.2 * g / g.squaredNorm()).norm(), 1e-8) << r.best.x.transpose();
}

// ---------------------------------------------------------------------------------------
// Validation

TEST(SearchOptions, DefaultsAreValid) {
  std::string error;
  EXPECT_TRUE(SearchOptions{}.IsValid(&error)) << error;
  EXPECT_TRUE(SearchOptions{}.IsValid(nullptr));
}

TEST(SearchOptions, EachBadOptionIsRejectedByName) {
  struct Case {
    std::string field;
    void (*apply)(SearchOptions*);
  };
  const std::vector<Case> cases = {
      {"alpha", [](SearchOptions* o) { o->alpha = 0.0; }},
      {"alpha", [](SearchOptions* o) { o->alpha = -1.0; }},
      {"alpha", [](SearchOptions* o) { o->alpha = std::nan(""); }},
      {"alpha", [](SearchOptions* o) { o->alpha = INFINITY; }},
      {"num_starts", [](SearchOptions* o) { o->num_starts = 0; }},
      {"max_evaluations", [](SearchOptions* o) { o->max_evaluations = 9; }},
      {"xtol_rel", [](SearchOptions* o) { o->xtol_rel = 0.0; }},
      {"xtol_rel", [](SearchOptions* o) { o->xtol_rel = 1.0; }},
      {"match_tolerance", [](SearchOptions* o) { o->match_tolerance = 0.0; }},
      {"match_tolerance", [](SearchOptions* o) { o->match_tolerance = 1.5; }},
      {"match_tolerance", [](SearchOptions* o) { o->match_tolerance = std::nan(""); }},
      {"distinct_distance", [](SearchOptions* o) { o->distinct_distance = 0.0; }},
      {"distinct_distance", [](SearchOptions* o) { o->distinct_distance = INFINITY; }},
      {"objective", [](SearchOptions* o) { o->objective = static_cast<Objective>(9); }},
      {"region", [](SearchOptions* o) { o->region = static_cast<Region>(9); }},
      {"selection", [](SearchOptions* o) { o->selection = static_cast<Selection>(9); }},
  };
  for (const Case& c : cases) {
    SearchOptions options;
    c.apply(&options);
    std::string error;
    EXPECT_FALSE(options.IsValid(&error)) << c.field;
    EXPECT_EQ(error.rfind(c.field + " = ", 0), 0u) << "message: " << error;
    EXPECT_EQ(error.find('\n'), std::string::npos);
    const SearchResult r = FindTargetSettings(PaperResponses(), PaperTargets(), options);
    EXPECT_EQ(r.status, SearchStatus::kInvalidInput);
    EXPECT_EQ(r.message, error);
  }
}

SearchResult RunWith(const std::vector<NamedResponse>& responses,
                     const std::vector<Target>& targets,
                     Objective objective = Objective::kRelativeSquaredError) {
  SearchOptions options;
  options.objective = objective;
  return FindTargetSettings(responses, targets, options);
}

void ExpectInvalid(const SearchResult& r, const std::string& needle) {
  EXPECT_EQ(r.status, SearchStatus::kInvalidInput) << r.message;
  EXPECT_NE(r.message.find(needle), std::string::npos) << r.message;
  EXPECT_TRUE(r.alternatives.empty());
}

TEST(TargetSearch, BadInputsAreRejectedWithAReason) {
  const std::vector<NamedResponse> paper = PaperResponses();
  ExpectInvalid(RunWith(paper, {}), "targets is empty");
  ExpectInvalid(RunWith({}, PaperTargets()), "responses is empty");
  ExpectInvalid(RunWith(paper, {MakeTarget("springiness", 1.0)}), "springiness");
  ExpectInvalid(RunWith(paper, {MakeTarget("hardness", 0.0)}), "targets[0].value = 0");
  ExpectInvalid(RunWith(paper, {MakeTarget("hardness", 14.0), MakeTarget("hardness", 15.0)}),
                "targets[1].response");
  Target t = MakeTarget("hardness", 14.0);
  t.weight = 0.0;
  ExpectInvalid(RunWith(paper, {t}), "targets[0].weight");
  t = MakeTarget("hardness", NAN);
  ExpectInvalid(RunWith(paper, {t}), "targets[0].value");
  t = MakeTarget("hardness", 14.0);
  t.goal = Goal::kMaximize;
  ExpectInvalid(RunWith(paper, {t}), "targets[0].goal");
  t = MakeTarget("hardness", 14.0);
  t.shape_upper = -1.0;
  ExpectInvalid(RunWith(paper, {t}, Objective::kDesirability), "targets[0].shape_upper");
  t = MakeTarget("hardness", 14.0);
  t.lower = 15.0;
  ExpectInvalid(RunWith(paper, {t}, Objective::kDesirability), "targets[0]");
  // A zero target needs explicit limits for the desirability, and then is allowed.
  t = MakeTarget("hardness", 0.0);
  ExpectInvalid(RunWith(paper, {t}, Objective::kDesirability), "explicit limits");
  t.lower = -1.0;
  t.upper = 20.0;
  EXPECT_NE(RunWith(paper, {t}, Objective::kDesirability).status, SearchStatus::kInvalidInput);

  std::vector<NamedResponse> broken = paper;
  broken[1].model.coefficients.conservativeResize(9);
  ExpectInvalid(RunWith(broken, PaperTargets()), "responses[1].model");
  broken = paper;
  broken[0].model.coefficients[3] = NAN;
  ExpectInvalid(RunWith(broken, PaperTargets()), "responses[0].model.coefficients[3]");
  broken = paper;
  broken[1].model = ResponseSurface{{"X1", "X2"}, ModelTerms(2, ModelOrder::kQuadratic),
                                    Eigen::VectorXd::Ones(6)};
  ExpectInvalid(RunWith(broken, PaperTargets()), "same factors");
  broken = paper;
  broken[1].name = "hardness";
  ExpectInvalid(RunWith(broken, PaperTargets()), "responses[1].name");
}

TEST(TargetSearch, StatusNames) {
  EXPECT_EQ(SearchStatusName(SearchStatus::kNotRun), "not_run");
  EXPECT_EQ(SearchStatusName(SearchStatus::kMatched), "matched");
  EXPECT_EQ(SearchStatusName(SearchStatus::kUnreachable), "unreachable");
  EXPECT_EQ(SearchStatusName(SearchStatus::kInvalidInput), "invalid_input");
  EXPECT_EQ(SearchStatusName(SearchStatus::kFailure), "failure");
  const SearchResult not_run;
  EXPECT_EQ(not_run.status, SearchStatus::kNotRun);
}

}  // namespace
}  // namespace pelletcal::optimize
