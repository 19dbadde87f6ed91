// Student-t intervals of a mean against tabulated quantiles and a hand computation.
#include "pelletcal/fit/mean_interval.h"

#include <gtest/gtest.h>

namespace pelletcal::fit {
namespace {

TEST(StudentTQuantile, MatchesTabulatedValues) {
  // Two-sided 95 % critical values (any statistics table; scipy.stats.t.ppf(0.975, df)).
  EXPECT_NEAR(StudentTQuantile(0.975, 1), 12.706204736, 1e-8);
  EXPECT_NEAR(StudentTQuantile(0.975, 2), 4.302652730, 1e-8);
  EXPECT_NEAR(StudentTQuantile(0.975, 9), 2.262157163, 1e-8);
  EXPECT_NEAR(StudentTQuantile(0.975, 29), 2.045229642, 1e-8);
  EXPECT_NEAR(StudentTQuantile(0.995, 29), 2.756385904, 1e-8);
  EXPECT_NEAR(StudentTQuantile(0.5, 7), 0.0, 1e-14);
  EXPECT_TRUE(std::isnan(StudentTQuantile(1.0, 5)));
  EXPECT_TRUE(std::isnan(StudentTQuantile(0.9, 0)));
}

TEST(MeanInterval, HandComputedCase) {
  // mean 5, sample SD sqrt(2.5), n = 5: half width t_{0.975,4} sqrt(2.5 / 5).
  const MeanInterval m = ComputeMeanInterval({3, 4, 5, 6, 7});
  EXPECT_EQ(m.n, 5);
  EXPECT_DOUBLE_EQ(m.mean, 5.0);
  EXPECT_NEAR(m.sd, std::sqrt(2.5), 1e-14);
  EXPECT_NEAR(m.half_width, 2.776445105 * std::sqrt(0.5), 1e-8);
  EXPECT_NEAR(m.low(), 5.0 - m.half_width, 1e-15);
}

TEST(MeanInterval, LargeOffsetDoesNotCancel) {
  const MeanInterval m = ComputeMeanInterval({1e9 + 1, 1e9 + 2, 1e9 + 3});
  EXPECT_NEAR(m.sd, 1.0, 1e-6);
}

TEST(MeanInterval, TooFewOrUndefinedValues) {
  const MeanInterval one = ComputeMeanInterval({2.0});
  EXPECT_EQ(one.mean, 2.0);
  EXPECT_TRUE(std::isnan(one.half_width));
  EXPECT_TRUE(std::isnan(ComputeMeanInterval({}).mean));
  const MeanInterval bad = ComputeMeanInterval({1.0, std::nan(""), 2.0});
  EXPECT_TRUE(std::isnan(bad.mean));
  EXPECT_TRUE(std::isnan(bad.half_width));
}

}  // namespace
}  // namespace pelletcal::fit
