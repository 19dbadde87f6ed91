// Net properties of the scrambled Sobol starts (Owen 1997; Matousek 1998: linear matrix
// scrambling and digital shifts keep the t-value of the sequence).
#include <cstdint>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "sobol.h"

namespace pelletcal::optimize::internal {
namespace {

// Counts points per elementary interval [a/2^p, (a+1)/2^p) x [b/2^q, (b+1)/2^q).
std::vector<int> CellCounts(const ScrambledSobol& sobol, int num_points, int dim_a, int dim_b,
                            int p, int q) {
  std::vector<int> counts(static_cast<std::size_t>(1 << (p + q)), 0);
  for (int i = 0; i < num_points; ++i) {
    const std::vector<double> u = sobol.Point(static_cast<std::uint32_t>(i));
    const int a = static_cast<int>(u[static_cast<std::size_t>(dim_a)] * (1 << p));
    const int b = static_cast<int>(u[static_cast<std::size_t>(dim_b)] * (1 << q));
    ++counts[static_cast<std::size_t>((a << q) | b)];
  }
  return counts;
}

TEST(ScrambledSobol, UnscrambledStartsWithTheKnownPoints) {
  // Plain Sobol in natural order: 0, 1/2, 1/4 | 3/4 ... in dimension 1; the second
  // dimension (m_1 = 1, x^1 + 1) gives 0, 1/2, 3/4, 1/4. Point() adds half a 2^-32 digit.
  const ScrambledSobol sobol(2, 0, /*scramble=*/false);
  const double half_ulp = 0.5 / 4294967296.0;
  const double expected[4][2] = {{0.0, 0.0}, {0.5, 0.5}, {0.25, 0.75}, {0.75, 0.25}};
  for (int i = 0; i < 4; ++i) {
    const std::vector<double> u = sobol.Point(static_cast<std::uint32_t>(i));
    EXPECT_DOUBLE_EQ(u[0], expected[i][0] + half_ulp) << "point " << i;
    EXPECT_DOUBLE_EQ(u[1], expected[i][1] + half_ulp) << "point " << i;
  }
}

TEST(ScrambledSobol, EveryCoordinateIsStratifiedAfterScrambling) {
  // The first 2^m points of each 1-D projection hit every interval of width 2^-m once.
  const int m = 7;
  for (std::uint64_t seed : {1ULL, 2ULL, 12345ULL}) {
    const ScrambledSobol sobol(ScrambledSobol::kMaxSobolDimension, seed);
    for (int d = 0; d < ScrambledSobol::kMaxSobolDimension; ++d) {
      std::set<int> cells;
      for (int i = 0; i < (1 << m); ++i) {
        const std::vector<double> u = sobol.Point(static_cast<std::uint32_t>(i));
        cells.insert(static_cast<int>(u[static_cast<std::size_t>(d)] * (1 << m)));
      }
      EXPECT_EQ(cells.size(), static_cast<std::size_t>(1 << m)) << "seed " << seed << " dim " << d;
    }
  }
}

TEST(ScrambledSobol, FirstTwoDimensionsRemainAZeroMTwoNet) {
  const int m = 6;
  const ScrambledSobol sobol(3, 7);
  for (int p = 0; p <= m; ++p) {
    const std::vector<int> counts = CellCounts(sobol, 1 << m, 0, 1, p, m - p);
    for (int c : counts) EXPECT_EQ(c, 1) << "p = " << p;
  }
}

TEST(ScrambledSobol, SeedChangesThePointsAndRepeatsThem) {
  const ScrambledSobol a(3, 1), b(3, 1), c(3, 2);
  EXPECT_EQ(a.Point(5), b.Point(5));
  EXPECT_NE(a.Point(5), c.Point(5));
}

TEST(ScrambledSobol, HighDimensionsStayInsideTheUnitCube) {
  const ScrambledSobol sobol(30, 3);
  for (int i = 0; i < 50; ++i)
    for (double u : sobol.Point(static_cast<std::uint32_t>(i))) {
      EXPECT_GT(u, 0.0);
      EXPECT_LT(u, 1.0);
    }
}

}  // namespace
}  // namespace pelletcal::optimize::internal
