#include <cmath>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include <punctual/core/RateLimit.hpp>

namespace punctual {
namespace {

TEST(RateLimiter, LetsTheFirstEventsOfAWindowThroughAndCountsTheRest) {
  RateLimiter limiter(3, 1.0);
  int passed = 0;
  for (int i = 0; i < 100; ++i) passed += limiter.admit("kind", 10.0 + i * 0.001).pass ? 1 : 0;
  EXPECT_EQ(passed, 3);
  // The next window reports the 97 suppressed once, with the event that opens it.
  const RateLimiter::Admission a = limiter.admit("kind", 11.5);
  EXPECT_TRUE(a.pass);
  EXPECT_EQ(a.suppressed, 97u);
  EXPECT_DOUBLE_EQ(a.window_s, 1.0);
  EXPECT_EQ(limiter.admit("kind", 11.6).suppressed, 0u);
}

TEST(RateLimiter, KeysAreLimitedSeparately) {
  RateLimiter limiter(1, 1.0);
  EXPECT_TRUE(limiter.admit("a", 0.0).pass);
  EXPECT_FALSE(limiter.admit("a", 0.1).pass);
  EXPECT_TRUE(limiter.admit("b", 0.1).pass);
  EXPECT_FALSE(limiter.admit("b", 0.2).pass);
}

TEST(RateLimiter, AFloodThatStopsIsReportedByExpire) {
  RateLimiter limiter(2, 1.0);
  for (int i = 0; i < 10; ++i) limiter.admit("a", 5.0 + i * 0.01);
  limiter.admit("quiet", 5.0);
  ASSERT_TRUE(limiter.next_expiry().has_value());
  EXPECT_DOUBLE_EQ(*limiter.next_expiry(), 6.0);
  EXPECT_TRUE(limiter.expire(5.9).empty());
  const auto out = limiter.expire(6.0);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].key, "a");
  EXPECT_EQ(out[0].count, 8u);
  // Reported once only, by expire or by the next admit, never both.
  EXPECT_TRUE(limiter.expire(7.0).empty());
  EXPECT_EQ(limiter.admit("a", 7.0).suppressed, 0u);
  EXPECT_FALSE(limiter.next_expiry().has_value());
}

TEST(RateLimiter, RefusesUnusableParameters) {
  EXPECT_THROW(RateLimiter(0, 1.0), std::invalid_argument);
  EXPECT_THROW(RateLimiter(1, 0.0), std::invalid_argument);
  EXPECT_THROW(RateLimiter(1, std::nan("")), std::invalid_argument);
}

TEST(Coalescer, PublishesAtOnceThenAtMostOncePerInterval) {
  Coalescer c(0.25);
  EXPECT_TRUE(c.request("wh", 0.0));
  int now = 0;
  for (int i = 1; i < 1000; ++i) now += c.request("wh", i * 0.0001) ? 1 : 0;
  EXPECT_EQ(now, 0);
  ASSERT_TRUE(c.next_due().has_value());
  EXPECT_DOUBLE_EQ(*c.next_due(), 0.25);
  EXPECT_TRUE(c.due(0.2).empty());
  const auto due = c.due(0.25);
  ASSERT_EQ(due.size(), 1u);  // the burst's last state, once
  EXPECT_EQ(due[0], "wh");
  EXPECT_FALSE(c.next_due().has_value());
  EXPECT_FALSE(c.request("wh", 0.3));  // within the interval of that publication
  EXPECT_TRUE(c.request("other", 0.3));
  EXPECT_EQ(c.due(0.5).size(), 1u);
  EXPECT_TRUE(c.request("wh", 2.0));  // quiet for long: at once again
}

TEST(Coalescer, ZeroIntervalPublishesEveryUpdate) {
  Coalescer c(0.0);
  for (int i = 0; i < 10; ++i) EXPECT_TRUE(c.request("wh", 1.0));
  EXPECT_FALSE(c.next_due().has_value());
  EXPECT_THROW(Coalescer(-1.0), std::invalid_argument);
}

}  // namespace
}  // namespace punctual
