// Scenarios a careless author writes: each is refused at load with the file, the line and
// the field, never run (for ever, or until memory runs out).
#include <string>

#include <gtest/gtest.h>

#include <punctual/sim/Scenario.hpp>

namespace punctual::sim {
namespace {

// A valid scenario; each test breaks it in one place. {{X}} markers are replaced.
const char* kBase = R"(name: t
environment: e
time_zone: {{ZONE}}
start: "{{START}}"
bounds: {min: [{{X0}}, {{Y0}}], max: [{{X1}}, {{Y1}}]}
walls:
{{WALLS}}
stations:
  - {name: a, position: [{{AX}}, {{AY}}]}
  - {name: b, position: [{{BX}}, {{BY}}]}
  - {name: c, position: [{{CX}}, {{CY}}]}
robots:
  - {name: r1, home: a}
  - {name: r2, home: c}
moving_obstacles:
  - {name: walker, kind: person, points: [[{{PX}}, {{PY}}], [8, 8]]}
fixed_obstacles:
  - {name: box, candidates: [[{{FX}}, {{FY}}]]}
navigation: {map_resolution_m: {{RES}}}
tasks:
  routes:
    - {home: a, goal: b}
    - {home: c, goal: b}
  deadline: {policy: fixed, value_s: 60}
)";

struct Fill {
  std::string zone = "Europe/Lisbon";
  std::string start = "2024-02-29T08:00:00Z";
  std::string x0 = "0", y0 = "0", x1 = "10", y1 = "10";
  std::string walls = "  - {from: [0, 0], to: [10, 0]}";
  std::string ax = "2", ay = "2", bx = "8", by = "2", cx = "2", cy = "5";
  std::string px = "5", py = "5";
  std::string fx = "5", fy = "8";
  std::string res = "0.05";
};

std::string text(const Fill& f) {
  std::string s = kBase;
  auto put = [&s](const std::string& key, const std::string& value) {
    for (std::size_t at = s.find(key); at != std::string::npos; at = s.find(key)) {
      s.replace(at, key.size(), value);
    }
  };
  put("{{ZONE}}", f.zone);
  put("{{START}}", f.start);
  put("{{X0}}", f.x0);
  put("{{Y0}}", f.y0);
  put("{{X1}}", f.x1);
  put("{{Y1}}", f.y1);
  put("{{WALLS}}", f.walls);
  put("{{AX}}", f.ax);
  put("{{AY}}", f.ay);
  put("{{BX}}", f.bx);
  put("{{BY}}", f.by);
  put("{{CX}}", f.cx);
  put("{{CY}}", f.cy);
  put("{{PX}}", f.px);
  put("{{PY}}", f.py);
  put("{{FX}}", f.fx);
  put("{{FY}}", f.fy);
  put("{{RES}}", f.res);
  return s;
}

/// Expects a refusal "bad.yaml:<line>:<col>: <field>: ...<what>...".
void expect_refused(const Fill& f, int line, const std::string& field, const std::string& what) {
  try {
    (void)parse_scenario(text(f), "bad.yaml");
    ADD_FAILURE() << "accepted:\n" << text(f);
  } catch (const ScenarioError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind("bad.yaml:" + std::to_string(line) + ":", 0), 0U) << msg;
    EXPECT_NE(msg.find(": " + field + ": "), std::string::npos) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
  }
}

TEST(ScenarioLimits, TheBaseScenarioIsValid) {
  EXPECT_NO_THROW((void)parse_scenario(text(Fill{}), "ok.yaml"));
}

TEST(ScenarioLimits, AnUnknownTimeZoneIsRefused) {
  Fill f;
  f.zone = "Europe/Atlantis";
  expect_refused(f, 3, "time_zone", "unknown time zone 'Europe/Atlantis'");
}

TEST(ScenarioLimits, AnImpossibleDateIsRefused) {
  Fill f;
  f.start = "2024-02-30T08:00:00Z";
  expect_refused(f, 4, "start", "2024-02 has 29 days");
  f.start = "2023-02-29T08:00:00Z";  // not a leap year
  expect_refused(f, 4, "start", "2023-02 has 28 days");
  f.start = "2024-04-31T08:00:00Z";
  expect_refused(f, 4, "start", "2024-04 has 30 days");
}

TEST(ScenarioLimits, AWalkPointOutsideTheMapIsRefused) {
  Fill f;
  f.px = "15";
  expect_refused(f, 16, "moving_obstacles[0].points[0]", "lies outside the bounds");
}

TEST(ScenarioLimits, AWalkPointInsideAWallIsRefused) {
  Fill f;
  f.px = "5";
  f.py = "0";
  expect_refused(f, 16, "moving_obstacles[0].points[0]", "inside a wall or shelf");
}

TEST(ScenarioLimits, AnObstaclePlaceOutsideTheMapIsRefused) {
  Fill f;
  f.fy = "-3";
  expect_refused(f, 18, "fixed_obstacles[0].candidates[0]", "lies outside the bounds");
}

TEST(ScenarioLimits, AWalledInGoalIsRefused) {
  // A closed box of walls round b: no way in from a.
  Fill f;
  f.walls =
      "  - {from: [7, 1], to: [9, 1]}\n  - {from: [9, 1], to: [9, 3]}\n"
      "  - {from: [9, 3], to: [7, 3]}\n  - {from: [7, 3], to: [7, 1]}";
  expect_refused(f, 25, "tasks.routes[0].goal", "'b' cannot be reached from home 'a' by robot 'r1'");
}

TEST(ScenarioLimits, AWalledInHomeIsRefused) {
  // The box round a: r1 could never leave its dock, nor come back to it.
  Fill f;
  f.walls =
      "  - {from: [1, 1], to: [3, 1]}\n  - {from: [3, 1], to: [3, 3]}\n"
      "  - {from: [3, 3], to: [1, 3]}\n  - {from: [1, 3], to: [1, 1]}";
  expect_refused(f, 25, "tasks.routes[0].goal", "cannot be reached from home 'a'");
}

TEST(ScenarioLimits, StackedRobotsAreRefused) {
  Fill f;
  f.cx = "2.2";  // r2's home 0.2 m from r1's
  f.cy = "2";
  expect_refused(f, 14, "robots[1].home", "overlaps robot 'r1'");
}

TEST(ScenarioLimits, AMapFarFromTheOriginIsRefused) {
  // UTM-like coordinates: Box2D's float32 cannot resolve a step of a robot there.
  Fill f;
  f.x0 = "500000";
  f.y0 = "5000000";
  f.x1 = "500010";
  f.y1 = "5000010";
  f.walls = "  - {from: [500000, 5000000], to: [500010, 5000000]}";
  f.ax = "500002";
  f.ay = "5000002";
  f.bx = "500008";
  f.by = "5000002";
  f.cx = "500002";
  f.cy = "5000005";
  f.px = "500005";
  f.py = "5000005";
  f.fx = "500005";
  f.fy = "5000008";
  expect_refused(f, 5, "bounds", "local origin");
}

TEST(ScenarioLimits, AGridTooLargeForMemoryIsRefusedBeforeItIsAllocated) {
  // 1 cm cells on a 500 x 500 m map: 2.5e9 cells, std::bad_alloc when the world is built.
  Fill f;
  f.x1 = "500";
  f.y1 = "500";
  f.res = "0.01";
  expect_refused(f, 19, "navigation.map_resolution_m", "at most 25000000 are supported");
}

TEST(ScenarioLimits, TooManyRobotsAreRefused) {
  std::string s =
      "name: t\nenvironment: e\nbounds: {min: [0, 0], max: [100, 100]}\nstations:\n";
  for (int i = 0; i < 1001; ++i) {
    s += "  - {name: d" + std::to_string(i) + ", position: [" + std::to_string(2 + (i % 40) * 1.2) + ", " +
         std::to_string(2 + (i / 40) * 1.2) + "]}\n";
  }
  s += "  - {name: goal, position: [90, 90]}\nrobots:\n";
  for (int i = 0; i < 1001; ++i) {
    s += "  - {name: r" + std::to_string(i) + ", home: d" + std::to_string(i) + "}\n";
  }
  s += "tasks:\n  routes:\n    - {home: [";
  for (int i = 0; i < 1001; ++i) s += (i ? ", d" : "d") + std::to_string(i);
  s += "], goal: goal}\n  deadline: {policy: fixed, value_s: 60}\n";
  try {
    (void)parse_scenario(s, "big.yaml");
    ADD_FAILURE() << "1001 robots accepted";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("robots: 1001 robots; at most 1000"), std::string::npos) << e.what();
  }
}

TEST(ScenarioLimits, StuckAfterIsReadAndChecked) {
  std::string s = text(Fill{});
  const std::string key = "  deadline:";
  s.insert(s.find(key), "  stuck_after_s: 120\n");
  EXPECT_DOUBLE_EQ(parse_scenario(s, "ok.yaml").tasks.stuck_after_s, 120.0);
  EXPECT_DOUBLE_EQ(parse_scenario(text(Fill{}), "ok.yaml").tasks.stuck_after_s, 1800.0);  // 2 x 900
  std::string aborting = text(Fill{});
  aborting.insert(aborting.find(key), "  abort_after_s: 1200\n");
  EXPECT_DOUBLE_EQ(parse_scenario(aborting, "ok.yaml").tasks.stuck_after_s, 2400.0);
  std::string bad = text(Fill{});
  bad.insert(bad.find(key), "  stuck_after_s: 0\n");
  EXPECT_THROW((void)parse_scenario(bad, "bad.yaml"), ScenarioError);
}

TEST(ScenarioLimits, EveryShippedScenarioPassesTheChecks) {
  for (const char* name : {"paper_c1", "paper_c2", "paper_c3", "corridor", "warehouse"}) {
    SCOPED_TRACE(name);
    EXPECT_NO_THROW((void)load_scenario(std::string(PUNCTUAL_SIM_TEST_SCENARIOS) + "/" + name + ".yaml"));
  }
}

}  // namespace
}  // namespace punctual::sim
