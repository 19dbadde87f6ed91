// The least-squares line against closed forms and an independent solve.
#include "pelletcal/fit/line_fit.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>

namespace pelletcal::fit {
namespace {

TEST(LineFit, ExactLineIsRecovered) {
  const std::vector<double> x{8, 10, 12, 14, 16};
  std::vector<double> y;
  for (double v : x) y.push_back(3.5e9 - 1.25e8 * v);
  const LineFit line = FitLine(x, y);
  ASSERT_TRUE(line.ok());
  EXPECT_NEAR(line.slope, -1.25e8, 1e-6 * 1.25e8);
  EXPECT_NEAR(line.intercept, 3.5e9, 1e-9 * 3.5e9);
  EXPECT_NEAR(line.r2, 1.0, 1e-12);
  EXPECT_NEAR(line.At(11.0), 3.5e9 - 1.25e8 * 11.0, 1e-3);
  EXPECT_EQ(line.points, 5);
}

TEST(LineFit, NoisyPointsMatchTheNormalEquationsSolvedByQr) {
  const std::vector<double> x{8, 10, 12, 14, 16, 11};
  const std::vector<double> y{1.02e6, 0.81e6, 0.47e6, 0.41e6, 0.33e6, 0.70e6};
  const LineFit line = FitLine(x, y);
  Eigen::MatrixXd a(6, 2);
  Eigen::VectorXd b(6);
  for (int i = 0; i < 6; ++i) {
    a(i, 0) = 1.0;
    a(i, 1) = x[static_cast<std::size_t>(i)];
    b[i] = y[static_cast<std::size_t>(i)];
  }
  const Eigen::VectorXd beta = a.colPivHouseholderQr().solve(b);
  EXPECT_NEAR(line.intercept, beta[0], 1e-9 * std::abs(beta[0]));
  EXPECT_NEAR(line.slope, beta[1], 1e-9 * std::abs(beta[1]));
  // R^2 = 1 - SS_res / SS_tot.
  const Eigen::VectorXd residual = b - a * beta;
  const double ss_tot = (b.array() - b.mean()).square().sum();
  EXPECT_NEAR(line.r2, 1.0 - residual.squaredNorm() / ss_tot, 1e-12);
  EXPECT_LT(line.r2, 1.0);
}

TEST(LineFit, ConstantResponseHasZeroSlopeAndUnitR2) {
  const LineFit line = FitLine({8, 12, 16}, {1.1, 1.1, 1.1});
  ASSERT_TRUE(line.ok());
  EXPECT_EQ(line.slope, 0.0);
  EXPECT_EQ(line.r2, 1.0);
}

TEST(LineFit, TooFewOrCoincidentPointsAreNotFitted) {
  EXPECT_FALSE(FitLine({}, {}).ok());
  EXPECT_FALSE(FitLine({10}, {2.0}).ok());
  const LineFit same_x = FitLine({10, 10, 10}, {1.0, 2.0, 3.0});
  EXPECT_FALSE(same_x.ok());
  EXPECT_TRUE(std::isnan(same_x.intercept));
}

}  // namespace
}  // namespace pelletcal::fit
