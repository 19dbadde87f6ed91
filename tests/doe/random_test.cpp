// Randomised run order: the project's generators (pelletcal/base/random.h, also used for
// packings and Sobol scrambling) against their published test vectors, and the shuffle's
// permutation, reproducibility and uniformity.
#include <algorithm>
#include <array>
#include <cstdint>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "pelletcal/base/random.h"
#include "pelletcal/doe/design.h"

namespace pelletcal::doe {
namespace {

TEST(Generators, SplitMix64MatchesReferenceOutputs) {
  // First outputs of Vigna's splitmix64.c from state 0.
  base::SplitMix64 rng(0);
  EXPECT_EQ(rng.Next(), 0xE220A8397B1DCDAFULL);
  EXPECT_EQ(rng.Next(), 0x6E789E6AA1B965F4ULL);
  EXPECT_EQ(rng.Next(), 0x06C45D188009454FULL);
  EXPECT_EQ(rng.Next(), 0xF88BB8A8724C81ECULL);
}

TEST(Generators, SplitMixHashIsOneSplitMix64Step) {
  // The campaign's run-seed hash: SplitMixHash(x) is the first output from state x.
  EXPECT_EQ(base::SplitMixHash(0), 0xE220A8397B1DCDAFULL);
  for (std::uint64_t x : {1ULL, 42ULL, 0x9e3779b97f4a7c15ULL, ~0ULL}) {
    base::SplitMix64 rng(x);
    const std::uint64_t first = rng.Next();
    EXPECT_EQ(base::SplitMixHash(x), first);
    EXPECT_EQ(base::SplitMixHash(x + 0x9e3779b97f4a7c15ULL), rng.Next());  // the state advances by the increment
  }
}

TEST(Generators, Xoshiro256StarStarMatchesReferenceOutputs) {
  // Outputs of the reference xoshiro256starstar.c from the state {1, 2, 3, 4}.
  base::Xoshiro256StarStar rng(std::array<std::uint64_t, 4>{1, 2, 3, 4});
  const std::uint64_t expected[] = {11520ULL,
                                    0ULL,
                                    1509978240ULL,
                                    1215971899390074240ULL,
                                    1216172134540287360ULL,
                                    607988272756665600ULL,
                                    16172922978634559625ULL,
                                    8476171486693032832ULL,
                                    10595114339597558777ULL,
                                    2904607092377533576ULL};
  for (std::uint64_t e : expected) EXPECT_EQ(rng.Next(), e);
}

TEST(Generators, UniformDoublesTakeTheTop53Bits) {
  // The packing generator's draws: (Next() >> 11) * 2^-53 in [0, 1), and lo + (hi - lo) * u.
  base::Xoshiro256StarStar a(2024), b(2024);
  for (int i = 0; i < 1000; ++i) {
    const double u = a.Uniform();
    EXPECT_EQ(u, static_cast<double>(b.Next() >> 11) * 0x1.0p-53);
    EXPECT_GE(u, 0.0);
    EXPECT_LT(u, 1.0);
  }
  base::Xoshiro256StarStar c(7), d(7);
  EXPECT_EQ(c.Uniform(-3.0, 3.0), -3.0 + 6.0 * d.Uniform());
  // A seed fills the state from SplitMix64(seed), so the first output is fixed by both
  // reference implementations.
  base::SplitMix64 expand(7);
  std::array<std::uint64_t, 4> state{};
  for (auto& word : state) word = expand.Next();
  base::Xoshiro256StarStar seeded(7), raw(state);
  for (int i = 0; i < 8; ++i) EXPECT_EQ(seeded.Next(), raw.Next());
}

TEST(Generators, UniformBelowStaysInRange) {
  base::Xoshiro256StarStar rng(12345);
  for (std::uint64_t bound : {1ULL, 2ULL, 3ULL, 23ULL, (1ULL << 63) + 1}) {
    for (int i = 0; i < 1000; ++i) EXPECT_LT(rng.UniformBelow(bound), bound);
  }
}

bool IsPermutation(const std::vector<int>& order, int n) {
  if (static_cast<int>(order.size()) != n) return false;
  std::vector<int> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  for (int i = 0; i < n; ++i) {
    if (sorted[i] != i) return false;
  }
  return true;
}

TEST(RunOrder, RandomizedOrderIsAReproduciblePermutation) {
  Design a = MakeCentralComposite(CcdOptions{});
  Design b = MakeCentralComposite(CcdOptions{});
  Design c = MakeCentralComposite(CcdOptions{});
  RandomizeRunOrder(a, 20240611);
  RandomizeRunOrder(b, 20240611);
  RandomizeRunOrder(c, 20240612);
  EXPECT_TRUE(IsPermutation(a.run_order, 23));
  EXPECT_TRUE(IsPermutation(c.run_order, 23));
  EXPECT_EQ(a.run_order, b.run_order);
  EXPECT_NE(a.run_order, c.run_order);
  EXPECT_EQ(a.run_order_seed, 20240611u);
  std::vector<int> identity(23);
  for (int i = 0; i < 23; ++i) identity[i] = i;
  EXPECT_NE(a.run_order, identity);
  // The coded points are untouched: only the order changes.
  EXPECT_EQ(a.coded, MakeCentralComposite(CcdOptions{}).coded);

  // The result depends on the seed only, not on an earlier shuffle.
  RandomizeRunOrder(c, 20240611);
  EXPECT_EQ(c.run_order, a.run_order);
  // Seed 0 restores the standard order.
  RandomizeRunOrder(c, 0);
  EXPECT_EQ(c.run_order, identity);
  EXPECT_EQ(c.run_order_seed, 0u);
}

TEST(RunOrder, ManySeedsGiveManyDistinctOrders) {
  Design design = MakeCentralComposite(CcdOptions{});
  std::set<std::vector<int>> orders;
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    RandomizeRunOrder(design, seed);
    ASSERT_TRUE(IsPermutation(design.run_order, 23));
    orders.insert(design.run_order);
  }
  EXPECT_EQ(orders.size(), 200u);  // 23! orders: a repeat would mean a broken generator
}

TEST(RunOrder, EveryRowIsEquallyLikelyAtEveryPosition) {
  // k = 2 without centres: 8 runs. Over 16000 seeds each (position, row) cell expects 2000.
  // Pearson chi-square over the 64 cells has (8 - 1)^2 = 49 degrees of freedom; its
  // 1 - 1e-6 quantile is about 111 (Wilson-Hilferty). A shuffle that draws j from [0, n)
  // instead of [0, i] exceeds it many times over.
  CcdOptions options;
  options.num_factors = 2;
  options.centre_points = 0;
  Design design = MakeCentralComposite(options);
  ASSERT_EQ(design.NumRuns(), 8);
  const int n = 8, draws = 16000;
  std::vector<std::array<int, 8>> counts(n, std::array<int, 8>{});
  for (int seed = 1; seed <= draws; ++seed) {
    RandomizeRunOrder(design, static_cast<std::uint64_t>(seed));
    for (int p = 0; p < n; ++p) ++counts[p][design.run_order[p]];
  }
  const double expected = static_cast<double>(draws) / n;
  double chi2 = 0.0;
  for (int p = 0; p < n; ++p) {
    for (int r = 0; r < n; ++r) {
      const double d = counts[p][r] - expected;
      chi2 += d * d / expected;
    }
  }
  EXPECT_LT(chi2, 111.0);
  EXPECT_GT(chi2, 15.0);  // 1e-6 lower quantile: counts this even would be suspicious
}

}  // namespace
}  // namespace pelletcal::doe
