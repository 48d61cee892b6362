#include <punctual/core/Statistics.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace punctual {
namespace {

TEST(Statistics, EmptyHistoryHasNoStatistics) {
  EXPECT_FALSE(compute_statistics(std::vector<HistoryRecord>{}).has_value());
}

TEST(Statistics, MeansSpreadAndRange) {
  const auto s = compute_statistics({40.0, 42.0, 44.0}, {100.0, 102.0, 107.0}, {0.4, 0.5, 0.6});
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->count, 3U);
  EXPECT_DOUBLE_EQ(s->pat_s, 42.0);
  EXPECT_DOUBLE_EQ(s->tat_s, 103.0);
  EXPECT_DOUBLE_EQ(s->pt_stddev_s, 2.0);  // sample standard deviation
  EXPECT_NEAR(s->tt_stddev_s, std::sqrt((9.0 + 1.0 + 16.0) / 2.0), 1e-12);
  // return legs 60, 60, 63
  EXPECT_NEAR(s->rt_stddev_s, std::sqrt((1.0 + 1.0 + 4.0) / 2.0), 1e-12);
  // PT deviations -2, 0, 2 against return deviations -1, -1, 2
  EXPECT_NEAR(s->pt_rt_covariance_s2, (2.0 + 0.0 + 4.0) / 2.0, 1e-12);
  EXPECT_DOUBLE_EQ(s->pt_min_s, 40.0);
  EXPECT_DOUBLE_EQ(s->pt_max_s, 44.0);
  EXPECT_DOUBLE_EQ(s->tt_min_s, 100.0);
  EXPECT_DOUBLE_EQ(s->tt_max_s, 107.0);
  EXPECT_DOUBLE_EQ(s->mean_velocity_mps, 0.5);
}

TEST(Statistics, OneRecordHasZeroSpread) {
  HistoryRecord r;
  r.partial_time_s = 41.0;
  r.total_time_s = 99.0;
  r.mean_velocity_mps = 0.45;
  const auto s = compute_statistics(std::vector<HistoryRecord>{r});
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->count, 1U);
  EXPECT_DOUBLE_EQ(s->pat_s, 41.0);
  EXPECT_DOUBLE_EQ(s->tt_stddev_s, 0.0);
}

TEST(Statistics, BadInput) {
  EXPECT_THROW(compute_statistics({1.0}, {1.0, 2.0}, {1.0}), std::invalid_argument);
  EXPECT_THROW(compute_statistics({NAN}, {1.0}, {1.0}), std::invalid_argument);
  EXPECT_THROW(compute_statistics({1.0}, {INFINITY}, {1.0}), std::invalid_argument);
}

}  // namespace
}  // namespace punctual
