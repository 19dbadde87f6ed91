// Statistical properties that define the "quadratic orthogonal rotatable" design: the
// orthogonality of the centred full quadratic model, its VIFs, rotatability of the
// prediction variance, and estimability of the model for every allowed design.
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "pelletcal/doe/design.h"

namespace pelletcal::doe {
namespace {

// Full quadratic model terms at one coded point: 1, X_i, X_i X_j (i < j), X_i^2.
Eigen::VectorXd QuadraticTerms(const Eigen::VectorXd& x) {
  const int k = static_cast<int>(x.size());
  Eigen::VectorXd f(1 + k + k * (k - 1) / 2 + k);
  int c = 0;
  f(c++) = 1.0;
  for (int i = 0; i < k; ++i) f(c++) = x(i);
  for (int i = 0; i < k; ++i) {
    for (int j = i + 1; j < k; ++j) f(c++) = x(i) * x(j);
  }
  for (int i = 0; i < k; ++i) f(c++) = x(i) * x(i);
  return f;
}

Eigen::MatrixXd ModelMatrix(const Eigen::MatrixXd& coded) {
  const int k = static_cast<int>(coded.cols());
  Eigen::MatrixXd m(coded.rows(), 1 + k + k * (k - 1) / 2 + k);
  for (Eigen::Index r = 0; r < coded.rows(); ++r) {
    m.row(r) = QuadraticTerms(coded.row(r).transpose()).transpose();
  }
  return m;
}

int FirstSquareColumn(int k) { return 1 + k + k * (k - 1) / 2; }

// The model matrix with the square columns centred (X_i^2 - mean): the form in which the
// Chinese "orthogonal" design makes every pair of columns orthogonal.
Eigen::MatrixXd CentredModelMatrix(const Eigen::MatrixXd& coded) {
  Eigen::MatrixXd m = ModelMatrix(coded);
  const int k = static_cast<int>(coded.cols());
  for (int c = FirstSquareColumn(k); c < m.cols(); ++c) {
    m.col(c).array() -= m.col(c).mean();
  }
  return m;
}

CcdOptions Options(int k, Fraction fraction = Fraction::kAuto) {
  CcdOptions options;
  options.num_factors = k;
  options.fraction = fraction;
  return options;
}

// Largest off-diagonal |entry| of Z'Z, optionally skipping the square-square block.
double MaxOffDiagonal(const Eigen::MatrixXd& info, int first_square, bool skip_square_pairs) {
  double worst = 0.0;
  for (Eigen::Index a = 0; a < info.rows(); ++a) {
    for (Eigen::Index b = 0; b < info.cols(); ++b) {
      if (a == b) continue;
      if (skip_square_pairs && a >= first_square && b >= first_square) continue;
      worst = std::max(worst, std::abs(info(a, b)));
    }
  }
  return worst;
}

// ----------------------------------------------------------------------------------------
// Orthogonality.

TEST(Orthogonality, ExactWhereTheCentreCountIsAnInteger) {
  // (sqrt(F) + 2)^2 is an integer for F = 4, 16, 64, so the default n0 makes the design
  // exactly orthogonal: k = 2 (n0 8), k = 4 (12), k = 5 half (10), k = 6 full (24).
  for (auto [k, fraction] : {std::pair{2, Fraction::kAuto}, std::pair{4, Fraction::kAuto},
                             std::pair{5, Fraction::kHalf}, std::pair{6, Fraction::kFull}}) {
    SCOPED_TRACE("k = " + std::to_string(k));
    const Design design = MakeCentralComposite(Options(k, fraction));
    const Eigen::MatrixXd z = CentredModelMatrix(design.coded);
    const Eigen::MatrixXd info = z.transpose() * z;
    EXPECT_LE(MaxOffDiagonal(info, FirstSquareColumn(k), false), 1e-12 * info.diagonal().maxCoeff());
    // Orthogonality condition (F + 2 alpha^2)^2 = F N.
    const double f = design.factorial_points, a2 = design.alpha * design.alpha;
    EXPECT_NEAR((f + 2 * a2) * (f + 2 * a2), f * design.NumRuns(), 1e-12 * f * design.NumRuns());
  }
}

TEST(Orthogonality, ThreeFactorsWithNineCentresIsNearlyOrthogonal) {
  const Design design = MakeCentralComposite(CcdOptions{});
  const int k = 3, first_square = FirstSquareColumn(k);
  const Eigen::MatrixXd z = CentredModelMatrix(design.coded);
  const Eigen::MatrixXd info = z.transpose() * z;
  // Every pair except square-square is exactly orthogonal (odd moments vanish).
  EXPECT_LE(MaxOffDiagonal(info, first_square, true), 1e-12);

  // Square-square: sum (X_i^2 - m)(X_j^2 - m) = F - (F + 2 a^2)^2 / N (only the factorial
  // runs have X_i^2 X_j^2 != 0), and the diagonal is F + 2 a^4 - (F + 2 a^2)^2 / N.
  const double f = 8.0, a2 = design.alpha * design.alpha, n = 23.0;
  const double off = f - (f + 2 * a2) * (f + 2 * a2) / n;
  const double diag = f + 2 * a2 * a2 - (f + 2 * a2) * (f + 2 * a2) / n;
  for (int a = first_square; a < first_square + k; ++a) {
    EXPECT_NEAR(info(a, a), diag, 1e-12);
    for (int b = first_square; b < first_square + k; ++b) {
      if (a != b) {
        EXPECT_NEAR(info(a, b), off, 1e-12);
      }
    }
  }
  // Size of the departure: correlation -0.0069 between square columns, because exact
  // orthogonality needs N = (F + 2 a^2)^2 / F = 23.31, i.e. 9.31 centre points.
  EXPECT_NEAR(off / diag, -0.00687, 5e-5);
  const double exact_centres = (f + 2 * a2) * (f + 2 * a2) / f - f - 2 * k;
  EXPECT_NEAR(exact_centres, 9.31, 5e-3);
}

TEST(Orthogonality, CustomAlphaMakesNineCentresExactlyOrthogonal) {
  // For a given N the orthogonal axial distance is alpha^2 = (sqrt(F N) - F) / 2.
  CcdOptions options;
  options.alpha_rule = AlphaRule::kCustom;
  options.alpha = std::sqrt((std::sqrt(8.0 * 23.0) - 8.0) / 2.0);
  const Design design = MakeCentralComposite(options);
  ASSERT_EQ(design.NumRuns(), 23);
  const Eigen::MatrixXd z = CentredModelMatrix(design.coded);
  const Eigen::MatrixXd info = z.transpose() * z;
  EXPECT_LE(MaxOffDiagonal(info, FirstSquareColumn(3), false), 1e-12);
}

// VIF_j = [C^-1]_jj with C the correlation matrix of the non-intercept model columns
// (docs/model.md §7.7; squares uncentred, the correlation centres them).
Eigen::VectorXd VarianceInflation(const Eigen::MatrixXd& coded) {
  const Eigen::MatrixXd m = ModelMatrix(coded).rightCols(ModelMatrix(coded).cols() - 1);
  Eigen::MatrixXd centred = m.rowwise() - m.colwise().mean();
  const Eigen::VectorXd norms = centred.colwise().norm();
  for (Eigen::Index c = 0; c < centred.cols(); ++c) centred.col(c) /= norms(c);
  const Eigen::MatrixXd correlation = centred.transpose() * centred;
  return correlation.inverse().diagonal();
}

TEST(Orthogonality, VarianceInflationOfThePapersDesign) {
  const int k = 3, first_square = FirstSquareColumn(k) - 1;  // without the intercept
  const Design rotatable = MakeCentralComposite(CcdOptions{});
  const Eigen::VectorXd vif = VarianceInflation(rotatable.coded);
  for (int c = 0; c < first_square; ++c) EXPECT_NEAR(vif(c), 1.0, 1e-12);
  // docs/model.md §7.7: 1.0001 for the squares (Design-Expert, alpha = 1.682).
  for (int c = first_square; c < vif.size(); ++c) EXPECT_NEAR(vif(c), 1.0001, 5e-5);
  // Closed form for three equicorrelated columns with correlation r:
  // [C^-1]_jj = (1 + r) / ((1 - r)(1 + 2 r)).
  const double f = 8.0, a2 = rotatable.alpha * rotatable.alpha, n = 23.0;
  const double r = (f - (f + 2 * a2) * (f + 2 * a2) / n) /
                   (f + 2 * a2 * a2 - (f + 2 * a2) * (f + 2 * a2) / n);
  EXPECT_NEAR(vif(first_square), (1 + r) / ((1 - r) * (1 + 2 * r)), 1e-12);

  // With the paper's printed axial level 2 the squares are visibly correlated: 1.0271.
  CcdOptions two;
  two.alpha_rule = AlphaRule::kCustom;
  two.alpha = 2.0;
  const Eigen::VectorXd vif2 = VarianceInflation(MakeCentralComposite(two).coded);
  for (int c = first_square; c < vif2.size(); ++c) EXPECT_NEAR(vif2(c), 1.0271, 5e-5);
}

// ----------------------------------------------------------------------------------------
// Rotatability: Var(y_hat(x)) / sigma^2 = f(x)' (X'X)^-1 f(x) depends on ||x|| only.

double PredictionVariance(const Eigen::MatrixXd& xtx_inv, const Eigen::VectorXd& x) {
  const Eigen::VectorXd f = QuadraticTerms(x);
  return f.dot(xtx_inv * f);
}

// Unit directions: the axes, the main diagonal, and a few irregular ones.
std::vector<Eigen::VectorXd> Directions(int k) {
  std::vector<Eigen::VectorXd> dirs;
  for (int i = 0; i < k; ++i) dirs.push_back(Eigen::VectorXd::Unit(k, i));
  dirs.push_back(Eigen::VectorXd::Ones(k).normalized());
  for (int s = 1; s <= 4; ++s) {
    Eigen::VectorXd v(k);
    for (int i = 0; i < k; ++i) v(i) = std::sin(1.7 * s + 2.3 * i + 0.4 * s * i);
    dirs.push_back(v.normalized());
  }
  return dirs;
}

// Largest relative spread of the prediction variance over directions, for several radii.
double RotatabilitySpread(const Design& design) {
  const Eigen::MatrixXd x = ModelMatrix(design.coded);
  const Eigen::MatrixXd xtx_inv = (x.transpose() * x).inverse();
  double worst = 0.0;
  for (double radius : {0.3, 0.8, 1.0, 1.5, design.alpha}) {
    double lo = 1e300, hi = 0.0;
    for (const Eigen::VectorXd& d : Directions(design.NumFactors())) {
      const double v = PredictionVariance(xtx_inv, radius * d);
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    worst = std::max(worst, (hi - lo) / hi);
  }
  return worst;
}

TEST(Rotatability, PredictionVarianceDependsOnRadiusOnly) {
  for (int k : {2, 3, 4}) {
    SCOPED_TRACE("k = " + std::to_string(k));
    EXPECT_LE(RotatabilitySpread(MakeCentralComposite(Options(k))), 1e-10);
  }
  // Rotatability depends on alpha only, not on the centre count.
  CcdOptions few_centres;
  few_centres.centre_points = 2;
  EXPECT_LE(RotatabilitySpread(MakeCentralComposite(few_centres)), 1e-10);
}

TEST(Rotatability, FaceCentredAndAlphaTwoAreNotRotatable) {
  // Negative controls: the same check detects a non-rotatable alpha for k = 3.
  CcdOptions face;
  face.alpha_rule = AlphaRule::kFaceCentred;
  EXPECT_GT(RotatabilitySpread(MakeCentralComposite(face)), 1e-2);
  CcdOptions two;
  two.alpha_rule = AlphaRule::kCustom;
  two.alpha = 2.0;
  EXPECT_GT(RotatabilitySpread(MakeCentralComposite(two)), 1e-2);
}

// ----------------------------------------------------------------------------------------
// Estimability of the full quadratic model.

TEST(Estimability, EveryAllowedDesignSupportsTheFullQuadraticModel) {
  for (int k = 2; k <= 6; ++k) {
    for (Fraction fraction : {Fraction::kFull, Fraction::kHalf}) {
      for (AlphaRule rule : {AlphaRule::kRotatable, AlphaRule::kFaceCentred}) {
        CcdOptions options = Options(k, fraction);
        options.alpha_rule = rule;
        if (!options.IsValid(nullptr)) continue;
        SCOPED_TRACE("k = " + std::to_string(k) + " " + FractionName(fraction) + " " +
                     AlphaRuleName(rule));
        const Eigen::MatrixXd x = ModelMatrix(MakeCentralComposite(options).coded);
        Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(x);
        EXPECT_EQ(qr.rank(), x.cols());
      }
    }
  }
}

TEST(Estimability, HalfFractionOfFourFactorsAliasesInteractions) {
  // Why IsValid rejects fraction = half for k = 4: keep the runs of the full k = 4 design
  // with X4 = X1 X2 X3; then X1 X2 = X3 X4 on every run (zero on axial and centre runs).
  const Design full = MakeCentralComposite(Options(4, Fraction::kFull));
  std::vector<Eigen::Index> rows;
  for (Eigen::Index r = 0; r < full.NumRuns(); ++r) {
    const bool factorial = r < full.factorial_points;
    if (!factorial ||
        full.coded(r, 3) == full.coded(r, 0) * full.coded(r, 1) * full.coded(r, 2)) {
      rows.push_back(r);
    }
  }
  Eigen::MatrixXd coded(static_cast<Eigen::Index>(rows.size()), 4);
  for (std::size_t i = 0; i < rows.size(); ++i) coded.row(static_cast<Eigen::Index>(i)) = full.coded.row(rows[i]);
  const Eigen::MatrixXd x = ModelMatrix(coded);
  EXPECT_EQ((coded.col(0).cwiseProduct(coded.col(1)) - coded.col(2).cwiseProduct(coded.col(3)))
                .cwiseAbs()
                .maxCoeff(),
            0.0);
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(x);
  EXPECT_LT(qr.rank(), x.cols());
}

}  // namespace
}  // namespace pelletcal::doe
