#include <string>

#include <gtest/gtest.h>

#include <punctual/core/Matching.hpp>
#include <punctual/sim/Scenario.hpp>

#include "TestWorlds.hpp"

namespace punctual::sim {
namespace {

// A minimal valid scenario; the tests below break one line at a time.
const char* kValid = R"(name: t
environment: e
bounds: {min: [0, 0], max: [10, 10]}
shelves:
  - {name: s1, center: [5, 5], size: [1, 2]}
stations:
  - {name: a, position: [2, 2]}
  - {name: b, position: [8, 8]}
robots:
  - {name: r1, home: a}
tasks:
  routes:
    - {home: a, goal: b}
  deadline: {policy: fixed, value_s: 60}
)";

std::string replace_line(int line, const std::string& text) {
  std::string s = kValid;
  std::size_t pos = 0;
  for (int i = 1; i < line; ++i) {
    pos = s.find('\n', pos) + 1;
  }
  const std::size_t end = s.find('\n', pos);
  return s.substr(0, pos) + text + s.substr(end);
}

/// Expects the scenario to be rejected with "bad.yaml:<line>:" and both fragments.
void expect_rejected(const std::string& text, int line, const std::string& field,
                     const std::string& what) {
  try {
    parse_scenario(text, "bad.yaml");
    FAIL() << "accepted:\n" << text;
  } catch (const ScenarioError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind("bad.yaml:" + std::to_string(line) + ":", 0), 0U) << msg;
    EXPECT_NE(msg.find(field), std::string::npos) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
  }
}

TEST(Scenario, ValidMinimalScenarioParses) {
  const Scenario sc = parse_scenario(kValid, "ok.yaml");
  EXPECT_EQ(sc.name, "t");
  ASSERT_EQ(sc.robots.size(), 1U);
  EXPECT_EQ(sc.robots[0].home, "a");
  EXPECT_DOUBLE_EQ(sc.robots[0].max_wheel_speed_mps, 1.6);
  ASSERT_EQ(sc.tasks.routes.size(), 1U);
  EXPECT_EQ(sc.tasks.deadline.kind, DeadlinePolicy::Kind::Fixed);
  EXPECT_DOUBLE_EQ(sc.tasks.deadline.value_s, 60.0);
}

TEST(Scenario, RejectsUnknownStationWithLine) {
  expect_rejected(replace_line(10, "  - {name: r1, home: zz}"), 10, "robots[0].home", "unknown station 'zz'");
}

TEST(Scenario, RejectsMisspelledField) {
  expect_rejected(replace_line(10, "  - {name: r1, home: a, nav_sped_mps: 0.4}"), 10,
                  "robots[0].nav_sped_mps", "unknown field");
}

TEST(Scenario, RejectsADuplicateKeyWithBothLines) {
  expect_rejected(replace_line(10, "  - {name: r1, home: a, home: b}"), 10, "robots[0].home",
                  "duplicate key at lines 10 and 10");
  expect_rejected(kValid + std::string("name: again\n"), 15, "name", "duplicate key at lines 1 and 15");
}

TEST(Scenario, RejectsOutOfRangeNumbers) {
  expect_rejected(replace_line(10, "  - {name: r1, home: a, nav_speed_mps: -1}"), 10,
                  "robots[0].nav_speed_mps", "must be > 0");
  expect_rejected(replace_line(10, "  - {name: r1, home: a, nav_speed_mps: 2.0}"), 10,
                  "robots[0].nav_speed_mps", "must not exceed max_wheel_speed_mps");
  expect_rejected(replace_line(10, "  - {name: r1, home: a, nav_speed_mps: fast}"), 10,
                  "robots[0].nav_speed_mps", "must be a number, got 'fast'");
}

TEST(Scenario, RejectsYamlSyntaxErrorsWithLine) {
  expect_rejected(replace_line(7, "  - {name: a, position: [2, 2]"), 8, "(syntax)", "");
}

TEST(Scenario, RejectsMissingSection) {
  std::string text = kValid;
  text = text.substr(0, text.find("tasks:"));
  expect_rejected(text, 1, "tasks", "missing");
}

TEST(Scenario, RejectsStationInsideAShelf) {
  expect_rejected(replace_line(8, "  - {name: b, position: [5, 5.5]}"), 8, "stations[1].position",
                  "closer than");
}

TEST(Scenario, RejectsBadDeadlinePolicyAndTimes) {
  expect_rejected(replace_line(14, "  deadline: {policy: soon}"), 14, "tasks.deadline.policy",
                  "must be fixed, relative_to_tat or uniform");
  const std::string with_activity = std::string(kValid) + "activity:\n  - {from: \"25:00\", to: \"26:00\", factor: 2}\n";
  expect_rejected(with_activity, 16, "activity[0].from", "time of day");
}

TEST(Scenario, RejectsBadObstacleDefinitions) {
  const std::string fixed = std::string(kValid) +
                            "fixed_obstacles:\n  - {name: c, candidates: [[3, 3]], probabilty: 0.5}\n";
  expect_rejected(fixed, 16, "fixed_obstacles[0].probabilty", "unknown field");
  const std::string moving = std::string(kValid) +
                             "moving_obstacles:\n  - {name: p, kind: ghost, points: [[1, 1], [2, 2]]}\n";
  expect_rejected(moving, 16, "moving_obstacles[0].kind", "must be person or forklift");
  const std::string one_point = std::string(kValid) +
                                "moving_obstacles:\n  - {name: p, kind: person, points: [[1, 1]]}\n";
  expect_rejected(one_point, 16, "moving_obstacles[0].points", "at least two points");
}

TEST(Scenario, RejectsTwoRobotsOnOneHome) {
  std::string text = replace_line(10, "  - {name: r1, home: a}\n  - {name: r2, home: a}");
  expect_rejected(text, 11, "robots[1].home", "already the home of robot 'r1'");
}

TEST(Scenario, MissingFileIsReported) {
  try {
    load_scenario("/nonexistent/dir/none.yaml");
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/none.yaml"), std::string::npos);
  }
}

TEST(Scenario, ShippedScenariosLoad) {
  for (const char* name : {"paper_c1", "paper_c2", "paper_c3", "corridor", "warehouse"}) {
    SCOPED_TRACE(name);
    const Scenario sc = load_scenario(test::shipped(name));
    EXPECT_EQ(sc.name, name);
    EXPECT_FALSE(sc.robots.empty());
    EXPECT_FALSE(sc.tasks.routes.empty());
  }
  // Also by name, from the shipped folder.
  EXPECT_EQ(load_scenario("paper_c2").name, "paper_c2");
}

TEST(Scenario, PaperConfigurationsHaveFiveKnownObstaclesInDifferentPlaces) {
  const Scenario c1 = load_scenario(test::shipped("paper_c1"));
  const Scenario c2 = load_scenario(test::shipped("paper_c2"));
  const Scenario c3 = load_scenario(test::shipped("paper_c3"));
  for (const Scenario* sc : {&c1, &c2, &c3}) {
    EXPECT_EQ(sc->shelves.size(), 5U);
    EXPECT_EQ(sc->robots.size(), 1U);
    EXPECT_EQ(sc->tasks.routes.size(), 1U);
    EXPECT_TRUE(sc->fixed_obstacles.empty());
    EXPECT_TRUE(sc->moving_obstacles.empty());
  }
  EXPECT_NE(c1.obstacle_signature(), c2.obstacle_signature());
  EXPECT_NE(c2.obstacle_signature(), c3.obstacle_signature());
  // The signature is the core's, over the shelf centres.
  EXPECT_EQ(c1.obstacle_signature(), obstacle_signature(c1.known_obstacle_points()));
  const RouteKey key = c1.route_key("home", "goal");
  EXPECT_EQ(key.environment, "paper-room-c1");
  EXPECT_EQ(key.home.name, "home");
  EXPECT_EQ(key.obstacle_signature, c1.obstacle_signature());
}

TEST(Scenario, WarehouseHasAFleetAndPeakHours) {
  const Scenario sc = load_scenario(test::shipped("warehouse"));
  EXPECT_GE(sc.robots.size(), 10U);
  EXPECT_GE(sc.stations.size(), 20U);
  EXPECT_FALSE(sc.activity.empty());
  EXPECT_GT(sc.activity_factor(10.5 * 3600), 1.0);  // morning peak
  EXPECT_LT(sc.activity_factor(12.5 * 3600), 1.0);  // lunch
  EXPECT_DOUBLE_EQ(sc.activity_factor(8 * 3600), 1.0);
}

TEST(Scenario, RouteListsExpandToEveryPair) {
  const std::string text = replace_line(13, "    - {home: [a], goal: [b, c]}") ;
  std::string with_c = text;
  with_c.replace(with_c.find("robots:"), 0, "  - {name: c, position: [2, 8]}\n");
  const Scenario sc = parse_scenario(with_c, "ok.yaml");
  ASSERT_EQ(sc.tasks.routes.size(), 2U);
  EXPECT_EQ(sc.tasks.routes[1].goal, "c");
}

}  // namespace
}  // namespace punctual::sim
