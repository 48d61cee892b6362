#include <punctual/core/Evaluation.hpp>

#include <gtest/gtest.h>

#include <stdexcept>

namespace punctual {
namespace {

TEST(Evaluation, WilsonInterval) {
  const RateInterval r = wilson_interval(90, 100);
  EXPECT_DOUBLE_EQ(r.rate, 0.9);
  EXPECT_NEAR(r.low, 0.8256, 1e-3);   // textbook values for 90/100
  EXPECT_NEAR(r.high, 0.9448, 1e-3);
  const RateInterval all = wilson_interval(100, 100);
  EXPECT_DOUBLE_EQ(all.high, 1.0);
  EXPECT_LT(all.low, 1.0);
  EXPECT_DOUBLE_EQ(wilson_interval(0, 0).rate, 0.0);
}

TEST(Evaluation, ConfusionMatrix) {
  Confusion c;
  c.add(true, true);
  c.add(true, false);
  c.add(false, false);
  c.add(false, false);
  c.add(false, true);
  EXPECT_EQ(c.total(), 5U);
  EXPECT_EQ(c.correct(), 3U);
  EXPECT_DOUBLE_EQ(c.precision_miss(), 0.5);
  EXPECT_DOUBLE_EQ(c.recall_miss(), 0.5);
  EXPECT_DOUBLE_EQ(c.correct_rate().rate, 0.6);
}

TEST(Evaluation, BrierAndReliability) {
  const ProbabilityScore s = score_probabilities({0.0, 1.0, 0.25, 0.25}, {false, true, true, false}, 4);
  EXPECT_DOUBLE_EQ(s.brier, (0.0 + 0.0 + 0.5625 + 0.0625) / 4.0);
  ASSERT_EQ(s.bins.size(), 4U);
  EXPECT_EQ(s.bins[0].count, 1U);
  EXPECT_EQ(s.bins[1].count, 2U);
  EXPECT_DOUBLE_EQ(s.bins[1].observed, 0.5);
  EXPECT_EQ(s.bins[3].count, 1U);  // p = 1.0 falls in the last bin
  EXPECT_THROW(score_probabilities({1.5}, {true}), std::invalid_argument);
  EXPECT_THROW(score_probabilities({0.5}, {true, false}), std::invalid_argument);
}

}  // namespace
}  // namespace punctual
