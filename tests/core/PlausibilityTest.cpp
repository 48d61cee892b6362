#include <cmath>
#include <limits>
#include <stdexcept>

#include <gtest/gtest.h>

#include <punctual/core/Plausibility.hpp>

namespace punctual {
namespace {

TEST(Plausibility, AFiniteTimeAboveTheBoundIsToldSoNotCalledInfinite) {
  const PlausibilityBounds b;
  EXPECT_EQ(check_duration(1e13, b).value_or(""), "must be <= 1000000 s, got 1e+13");
  EXPECT_EQ(check_duration(1e308, b).value_or(""), "must be <= 1000000 s, got 1e+308");
  EXPECT_EQ(check_duration(-2.5, b).value_or(""), "must be >= 0 s, got -2.5");
  EXPECT_EQ(check_duration(std::nan(""), b).value_or(""), "must be finite, got nan");
  EXPECT_FALSE(check_duration(0.0, b));
  EXPECT_FALSE(check_duration(1e6, b));
  EXPECT_FALSE(check_duration(123.456, b));
}

TEST(Plausibility, CoordinatesSpeedsCountsAndEpochs) {
  const PlausibilityBounds b;
  EXPECT_EQ(check_position({1e300, 2.0}, b).value_or(""),
            "coordinates must be within +-100000 m, got (1e+300, 2)");
  EXPECT_EQ(check_position({-100001.0, 0.0}, b).value_or(""),
            "coordinates must be within +-100000 m, got (-100001, 0)");
  EXPECT_TRUE(check_position({0.0, std::numeric_limits<double>::infinity()}, b));
  EXPECT_FALSE(check_position({-1e5, 1e5}, b));
  EXPECT_EQ(check_speed(25.0, b).value_or(""), "must be <= 20 m/s, got 25");
  EXPECT_FALSE(check_speed(1.5, b));
  EXPECT_EQ(check_count(257, b).value_or(""), "must be <= 256, got 257");
  EXPECT_EQ(check_count(-1, b).value_or(""), "must be >= 0, got -1");
  EXPECT_FALSE(check_count(256, b));
  EXPECT_TRUE(check_epoch(1.7e12));  // milliseconds given as seconds
  EXPECT_FALSE(check_epoch(1.7e9));
}

TEST(Plausibility, BoundsAreConfigurableUpToTheirCeilings) {
  PlausibilityBounds b;
  b.max_time_s = 1e7;
  EXPECT_NO_THROW(validate_bounds(b, "engine.plausibility."));
  EXPECT_FALSE(check_duration(5e6, b));
  b.max_time_s = 2 * kCeilingTimeS;
  try {
    validate_bounds(b, "engine.plausibility.");
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "engine.plausibility.max_time_s: must be > 0 and <= 1e+09, got 2e+09");
  }
  b = PlausibilityBounds{};
  b.max_speed_mps = 0.0;
  EXPECT_THROW(validate_bounds(b), std::invalid_argument);
  b = PlausibilityBounds{};
  b.max_obstacle_count = 0;
  EXPECT_THROW(validate_bounds(b), std::invalid_argument);
  EXPECT_NO_THROW(validate_bounds(ceiling_bounds()));
}

}  // namespace
}  // namespace punctual
