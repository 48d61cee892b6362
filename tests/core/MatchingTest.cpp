#include <punctual/core/Matching.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace punctual {
namespace {

Station named(const char* name, double x, double y) { return Station{name, Point{x, y}}; }
Station at(double x, double y) { return Station{"", Point{x, y}}; }

TEST(Matching, NamedStationMatchesByNameOnly) {
  MatchingRule rule;
  EXPECT_TRUE(station_matches(named("dock-1", 0, 0), named("dock-1", 5, 5), rule));
  EXPECT_FALSE(station_matches(named("dock-1", 0, 0), named("dock-2", 0, 0), rule));
  // A name on one side only: coordinates decide, whichever side has the name.
  EXPECT_TRUE(station_matches(named("dock-1", 0, 0), at(0.1, 0), rule));
  EXPECT_FALSE(station_matches(named("dock-1", 0, 0), at(1, 0), rule));
}

TEST(Matching, ANameOnlyStationNeverMatchesByCoordinates) {
  MatchingRule rule;
  const Station dock = station_by_name("dock-1");
  EXPECT_FALSE(dock.has_position);
  // Not the map origin, whichever side asks.
  EXPECT_FALSE(station_matches(dock, at(0, 0), rule));
  EXPECT_FALSE(station_matches(at(0, 0), dock, rule));
  EXPECT_FALSE(station_matches(dock, at(0.1, 0.1), MatchingRule{100.0}));
  // By name it matches, with or without coordinates on the other side.
  EXPECT_TRUE(station_matches(dock, named("dock-1", 0, 0), rule));
  EXPECT_TRUE(station_matches(named("dock-1", 3, 4), dock, rule));
  EXPECT_TRUE(station_matches(dock, station_by_name("dock-1"), rule));
  EXPECT_FALSE(station_matches(dock, station_by_name("dock-2"), rule));
  EXPECT_FALSE(station_matches(dock, named("dock-2", 0, 0), rule));
  const RouteKey name_only{"w", dock, station_by_name("shelf"), "sig"};
  const RouteKey origin{"w", at(0, 0), at(0, 0), "sig"};
  EXPECT_FALSE(route_matches(name_only, origin, rule));
  EXPECT_FALSE(route_matches(origin, name_only, rule));
}

TEST(Matching, CoordinatesMatchWithinTolerance) {
  MatchingRule rule;
  rule.tolerance_m = 0.25;
  EXPECT_TRUE(station_matches(at(1.0, 2.0), at(1.0, 2.0), rule));
  EXPECT_TRUE(station_matches(at(1.0, 2.0), at(1.15, 2.19), rule));  // 0.24 m away
  EXPECT_FALSE(station_matches(at(1.0, 2.0), at(1.2, 2.2), rule));   // 0.28 m away
  EXPECT_TRUE(station_matches(at(1.0, 2.0), named("dock", 1.1, 2.0), rule));
}

TEST(Matching, RouteNeedsEnvironmentSignatureHomeAndGoal) {
  MatchingRule rule;
  RouteKey a{"env", at(0, 0), at(10, 0), "sig"};
  RouteKey b = a;
  EXPECT_TRUE(route_matches(a, b, rule));
  b.environment = "other";
  EXPECT_FALSE(route_matches(a, b, rule));
  b = a;
  b.obstacle_signature = "sig2";
  EXPECT_FALSE(route_matches(a, b, rule));
  b = a;
  b.goal = at(0, 0);
  EXPECT_FALSE(route_matches(a, b, rule));
  b = a;
  b.home = at(10, 0);
  b.goal = at(0, 0);  // the reverse trip is a different route
  EXPECT_FALSE(route_matches(a, b, rule));
}

TEST(Matching, AuxiliaryIgnoresSignature) {
  MatchingRule rule;
  RouteKey key{"env", at(0, 0), at(10, 0), "sig"};
  AuxiliaryRecord r;
  r.environment = "env";
  r.home = at(0.1, 0);
  r.goal = at(10, 0.1);
  EXPECT_TRUE(auxiliary_matches(key, r, rule));
  r.environment = "x";
  EXPECT_FALSE(auxiliary_matches(key, r, rule));
}

TEST(Matching, SignatureIsOrderIndependentAndQuantized) {
  const std::vector<Point> a = {{1.0, 2.0}, {3.0, 4.0}, {5.0, 6.0}};
  const std::vector<Point> b = {{5.0, 6.0}, {1.01, 2.01}, {3.0, 4.0}};
  const std::vector<Point> c = {{5.0, 6.0}, {1.5, 2.0}, {3.0, 4.0}};
  EXPECT_EQ(obstacle_signature(a), obstacle_signature(b));
  EXPECT_NE(obstacle_signature(a), obstacle_signature(c));
  EXPECT_NE(obstacle_signature(a), obstacle_signature({{1.0, 2.0}, {3.0, 4.0}}));
  EXPECT_EQ(obstacle_signature(a).size(), 16U);
  EXPECT_THROW(obstacle_signature(a, 0.0), std::invalid_argument);
  EXPECT_THROW(obstacle_signature({{std::nan(""), 0.0}}), std::invalid_argument);
}

TEST(Matching, Validation) {
  EXPECT_NO_THROW(validate_station(at(1, 2), "home"));
  EXPECT_THROW(validate_station(at(std::nan(""), 2), "home"), std::invalid_argument);
  EXPECT_NO_THROW(validate_station(station_by_name("dock"), "home"));
  EXPECT_THROW(validate_station(station_by_name(""), "home"), std::invalid_argument);
  MatchingRule rule;
  rule.tolerance_m = 0.0;
  EXPECT_THROW(validate_rule(rule), std::invalid_argument);
  rule.tolerance_m = INFINITY;
  EXPECT_THROW(validate_rule(rule), std::invalid_argument);
}

}  // namespace
}  // namespace punctual
