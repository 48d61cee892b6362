#include <gtest/gtest.h>

#include <punctual/sim/Planner.hpp>
#include <punctual/sim/Simulation.hpp>
#include <punctual/sim/World.hpp>

#include "TestWorlds.hpp"

namespace punctual::sim {
namespace {

PlannerConfig robot_planner() {
  PlannerConfig pc;
  pc.resolution_m = 0.1;
  pc.radius_m = 0.32;
  return pc;
}

// A shape far larger than the map (a scenario's wall to 1e52 m, found by fuzzing) covers
// the cells it crosses: its cell range is clipped to the grid before it becomes an int.
TEST(KnownMapGrid, AShapeFarLargerThanTheMapCoversItWithoutOverflowingACellIndex) {
  KnownShape huge;
  huge.rect.center = Vec2(5.0, 5.0);
  huge.rect.size_m = Vec2(1e40, 0.2);  // a wall along y = 5 through and far past the map
  const KnownMap map({huge}, Vec2(0.0, 0.0), Vec2(10.0, 10.0), 0.1);
  for (double x : {0.05, 3.0, 9.95}) {
    EXPECT_EQ(map.distance(Vec2(x, 5.0)), 0.0) << "x " << x;
    EXPECT_GT(map.distance(Vec2(x, 8.0)), 2.5) << "x " << x;
  }
}

/// Every point along the path keeps `clearance` from the known map.
void expect_clear(const KnownMap& map, const Path& path, double clearance) {
  for (std::size_t k = 0; k + 1 < path.size(); ++k) {
    const double len = (path[k + 1] - path[k]).norm();
    for (double s = 0.0; s <= len; s += 0.02) {
      const Vec2 p = path[k] + (path[k + 1] - path[k]) * (s / std::max(len, 1e-9));
      ASSERT_GE(map.exact_distance(p), clearance) << "segment " << k << " at " << p.transpose();
    }
  }
}

TEST(Planner, ReachesTheGoalAroundKnownObstacles) {
  const Scenario sc = load_scenario(test::shipped("paper_c3"));
  World world(sc);
  GridPlanner planner(world.known_map(), sc.bounds_min, sc.bounds_max, robot_planner());
  const Vec2 home = sc.station("home").position;
  const Vec2 goal = sc.station("goal").position;
  const auto path = planner.plan(home, goal);
  ASSERT_TRUE(path.has_value());
  EXPECT_EQ(path->front(), home);
  EXPECT_EQ(path->back(), goal);
  // The long obstacle in the middle forces a detour well beyond the straight line.
  EXPECT_GT(path_length(*path), (goal - home).norm() + 1.0);
  // Smoothing leaves few waypoints, and the path keeps (about) the robot radius clear.
  EXPECT_LT(path->size(), 30U);
  expect_clear(world.known_map(), *path, 0.26);
}

TEST(Planner, PathIsShortInTheOpen) {
  const Scenario sc = test::empty_room(20.0, 10.0);
  World world(sc);
  GridPlanner planner(world.known_map(), sc.bounds_min, sc.bounds_max, robot_planner());
  const auto path = planner.plan(Vec2(2.0, 5.0), Vec2(18.0, 5.0));
  ASSERT_TRUE(path.has_value());
  EXPECT_NEAR(path_length(*path), 16.0, 0.1);
}

TEST(Planner, GoesAroundDynamicObstaclesAndFailsWhenWalledIn) {
  const Scenario sc = test::empty_room(20.0, 4.0);
  World world(sc);
  GridPlanner planner(world.known_map(), sc.bounds_min, sc.bounds_max, robot_planner());
  const Vec2 a(2.0, 2.0);
  const Vec2 b(18.0, 2.0);
  // A box on the straight line: the plan bends round it.
  std::vector<Vec2> box;
  for (double y = 1.6; y <= 2.4; y += 0.1) {
    box.emplace_back(10.0, y);
  }
  const auto around = planner.plan(a, b, box);
  ASSERT_TRUE(around.has_value());
  EXPECT_GT(path_length(*around), 16.05);
  for (const Vec2& p : box) {
    for (std::size_t k = 0; k + 1 < around->size(); ++k) {
      EXPECT_GE(point_segment_distance(p, (*around)[k], (*around)[k + 1]), 0.3);
    }
  }
  // A wall of perceived obstacles across the room: no way through.
  std::vector<Vec2> wall;
  for (double y = 0.0; y <= 4.0; y += 0.1) {
    wall.emplace_back(10.0, y);
  }
  EXPECT_FALSE(planner.plan(a, b, wall).has_value());
  // The dynamic layer is per plan: without it the way is open again.
  EXPECT_TRUE(planner.plan(a, b).has_value());
}

// A planner keeps its search state between plans (node stamps, the open list's storage):
// each plan must still be the one a fresh planner makes, point for point, after searches of
// any size, a failed one included.
TEST(Planner, APlanAfterOthersIsTheOneAFreshPlannerMakes) {
  const Scenario sc = load_scenario(test::shipped("paper_c3"));
  World world(sc);
  GridPlanner used(world.known_map(), sc.bounds_min, sc.bounds_max, robot_planner());
  const Vec2 home = sc.station("home").position;
  const Vec2 goal = sc.station("goal").position;
  std::vector<Vec2> box;
  for (double y = -0.4; y <= 0.4; y += 0.1) box.emplace_back(0.5 * (home.x() + goal.x()), 0.5 * (home.y() + goal.y()) + y);
  std::vector<Vec2> wall;
  for (double y = sc.bounds_min.y(); y <= sc.bounds_max.y(); y += 0.05) {
    wall.emplace_back(0.5 * (home.x() + goal.x()), y);
  }
  const struct {
    Vec2 from, to;
    const std::vector<Vec2>* dynamic;
  } plans[] = {{home, goal, nullptr}, {goal, home, &box}, {home, goal, &wall},
               {home, goal, &box},    {goal, home, nullptr}};
  for (const auto& p : plans) {
    static const std::vector<Vec2> none;
    const std::vector<Vec2>& dyn = p.dynamic ? *p.dynamic : none;
    GridPlanner fresh(world.known_map(), sc.bounds_min, sc.bounds_max, robot_planner());
    const auto expected = fresh.plan(p.from, p.to, dyn);
    const auto got = used.plan(p.from, p.to, dyn);
    ASSERT_EQ(got.has_value(), expected.has_value());
    if (!got) continue;
    ASSERT_EQ(got->size(), expected->size());
    for (std::size_t k = 0; k < got->size(); ++k) {
      EXPECT_EQ((*got)[k], (*expected)[k]) << "point " << k;
    }
    EXPECT_EQ(used.last_expansions(), fresh.last_expansions());
  }
}

TEST(Planner, StartInsideTheInflationZoneStillPlans) {
  const Scenario sc = test::empty_room(20.0, 10.0);
  World world(sc);
  GridPlanner planner(world.known_map(), sc.bounds_min, sc.bounds_max, robot_planner());
  // 0.2 m from the south wall's face: inside the 0.32 m inflation.
  const auto path = planner.plan(Vec2(5.0, 0.25), Vec2(15.0, 5.0));
  ASSERT_TRUE(path.has_value());
  EXPECT_EQ(path->front(), Vec2(5.0, 0.25));
}

// A corridor task with a chair always on the robot's way: the robot must detect it with its
// laser, replan round it, and reach the goal; the chair counts as a fixed unknown obstacle
// on both legs.
const char* kCorridorWithChair = R"(name: chair-test
environment: chair-test
bounds: {min: [0, 0], max: [16, 3]}
walls:
  - {from: [0, 0], to: [16, 0], thickness: 0.1}
  - {from: [0, 3], to: [16, 3], thickness: 0.1}
  - {from: [0, 0], to: [0, 3], thickness: 0.1}
  - {from: [16, 0], to: [16, 3], thickness: 0.1}
stations:
  - {name: a, position: [1.0, 1.5]}
  - {name: b, position: [15.0, 1.5]}
robot_defaults: {nav_speed_mps: 0.5}
robots:
  - {name: r1, home: a}
fixed_obstacles:
  - {name: chair, size: [0.5, 0.5], candidates: [[8.0, 1.5]], probability: 1.0, redraw: task_start}
tasks:
  routes:
    - {home: a, goal: b}
  idle_s: [1, 1]
  goal_dwell_s: [2, 2]
  deadline: {policy: fixed, value_s: 100}
)";

TEST(Planner, RobotReplansAroundAChairItPerceives) {
  Scenario sc = parse_scenario(kCorridorWithChair, "chair-test");
  Scenario clear = sc;
  clear.fixed_obstacles.clear();
  SimulationOptions opt;
  opt.seed = 3;
  opt.max_tasks = 2;
  Simulation with_chair(sc, opt);
  Simulation without(clear, opt);
  with_chair.run_tasks(600.0);
  without.run_tasks(600.0);
  ASSERT_EQ(with_chair.results().size(), 2U);
  ASSERT_EQ(without.results().size(), 2U);
  for (std::size_t i = 0; i < 2; ++i) {
    const TaskRecord& r = with_chair.results()[i];
    const TaskRecord& c = without.results()[i];
    EXPECT_EQ(r.end, EndReason::Completed);
    EXPECT_EQ(r.fixed_unknown_outbound, 1);
    EXPECT_EQ(r.fixed_unknown_return, 1);
    EXPECT_EQ(r.moving_unknown_outbound + r.moving_unknown_return, 0);
    EXPECT_GT(r.replans, c.replans);            // it planned again round the chair
    EXPECT_GT(r.distance_m, c.distance_m);      // and drove further
    EXPECT_GT(r.fixed_avoidance_outbound_s, 0.5);
    EXPECT_EQ(c.fixed_unknown_outbound + c.fixed_unknown_return, 0);
  }
}

}  // namespace
}  // namespace punctual::sim
