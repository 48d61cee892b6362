#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include <punctual/sim/Random.hpp>

namespace punctual::sim {
namespace {

TEST(Random, EngineIsTheStandardMt19937_64) {
  // The standard fixes the 10000th output of a default-seeded mt19937_64; our Rng wraps the
  // same engine, so its raw stream is portable across standard libraries.
  Rng rng(5489U);
  std::uint64_t v = 0;
  for (int i = 0; i < 10000; ++i) {
    v = rng.next();
  }
  EXPECT_EQ(v, 9981545732273789042ULL);
}

TEST(Random, SameSeedSameSequence) {
  Rng a(42);
  Rng b(42);
  Rng c(43);
  bool differs = false;
  for (int i = 0; i < 1000; ++i) {
    const double x = a.normal(0.0, 1.0);
    EXPECT_EQ(x, b.normal(0.0, 1.0));
    differs = differs || x != c.normal(0.0, 1.0);
  }
  EXPECT_TRUE(differs);
}

TEST(Random, DistributionsHaveTheirMoments) {
  Rng rng(7);
  const int n = 200000;
  double su = 0.0;
  double sn = 0.0;
  double sn2 = 0.0;
  double umin = 1.0;
  double umax = 0.0;
  int heads = 0;
  for (int i = 0; i < n; ++i) {
    const double u = rng.uniform();
    umin = std::min(umin, u);
    umax = std::max(umax, u);
    su += u;
    const double g = rng.normal(3.0, 2.0);
    sn += g;
    sn2 += g * g;
    heads += rng.bernoulli(0.3) ? 1 : 0;
  }
  EXPECT_GE(umin, 0.0);
  EXPECT_LT(umax, 1.0);
  EXPECT_NEAR(su / n, 0.5, 0.005);
  const double mean = sn / n;
  EXPECT_NEAR(mean, 3.0, 0.02);
  EXPECT_NEAR(std::sqrt(sn2 / n - mean * mean), 2.0, 0.02);
  EXPECT_NEAR(static_cast<double>(heads) / n, 0.3, 0.005);
}

TEST(Random, IndexStaysInRange) {
  Rng rng(1);
  std::vector<int> hits(7, 0);
  for (int i = 0; i < 7000; ++i) {
    const std::size_t k = rng.index(7);
    ASSERT_LT(k, 7U);
    ++hits[k];
  }
  for (int h : hits) {
    EXPECT_GT(h, 800);
  }
}

TEST(Random, MixSeedGivesDistinctStreams) {
  EXPECT_NE(mix_seed(1, 0), mix_seed(1, 1));
  EXPECT_NE(mix_seed(1, 0), mix_seed(2, 0));
  EXPECT_EQ(mix_seed(9, 3), mix_seed(9, 3));
  EXPECT_NE(hash_name("amr-01"), hash_name("amr-02"));
}

}  // namespace
}  // namespace punctual::sim
