// A robot that can never reach where it is going stops the run with a reason, instead of
// keeping it running until --max-sim-hours; and the shipped scenarios come nowhere near that.
#include <string>

#include <gtest/gtest.h>

#include <punctual/sim/Simulation.hpp>

#include "TestWorlds.hpp"

namespace punctual::sim {
namespace {

/// The empty room with a box that appears on the home station when the robot reaches its
/// goal: the robot can never dock again.
Scenario box_on_home() {
  Scenario sc = test::empty_room();
  FixedObstacleDef box;
  box.name = "box-on-home";
  box.size_m = Vec2(0.6, 0.6);
  Pose at;
  at.position = sc.station("home").position;
  box.candidates.push_back(at);
  box.probability = 1.0;
  box.redraw = Redraw::GoalReached;
  sc.fixed_obstacles.push_back(box);
  sc.tasks.abort_after_s = 200.0;
  sc.tasks.stuck_after_s = 60.0;
  return sc;
}

TEST(StuckRobot, ARobotThatCanNeverDockStopsTheRunNamingItsTaskAndPlace) {
  SimulationOptions opt;
  opt.max_tasks = 3;
  Simulation sim(box_on_home(), opt);
  try {
    sim.run_tasks(24 * 3600.0);
    FAIL() << "ran to the end: " << sim.results().size() << " tasks, " << sim.time_s() << " s";
  } catch (const StuckRobot& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("robot 'r1' is stuck: no progress towards its home 'home' for 60"), std::string::npos)
        << what;
    EXPECT_NE(what.find("task test-room-r1-000001 (return)"), std::string::npos) << what;
    EXPECT_NE(what.find(", at ("), std::string::npos) << what;
    // Stopped after the limit, not hours later.
    EXPECT_LT(sim.time_s(), 200.0 + 60.0 + 100.0);
  }
}

TEST(StuckRobot, AfterAnAbortTheWayHomeIsWatchedToo) {
  // The abort comes first (the goal leg is stuck past abort_after_s): the robot then drives
  // home with no task, and that drive is what stops the run.
  Scenario sc = box_on_home();
  sc.tasks.stuck_after_s = 300.0;
  sc.tasks.abort_after_s = 100.0;
  SimulationOptions opt;
  opt.max_tasks = 3;
  Simulation sim(sc, opt);
  try {
    sim.run_tasks(24 * 3600.0);
    FAIL() << "ran to the end";
  } catch (const StuckRobot& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("no task (driving home after task test-room-r1-000001 was aborted or cancelled)"),
              std::string::npos)
        << what;
  }
  ASSERT_EQ(sim.results().size(), 1U);
  EXPECT_EQ(sim.results()[0].end, EndReason::Aborted);
}

TEST(StuckRobot, ARobotThatOnlyWaitsAtHomeIsNotStuck) {
  // Idle at home with no task for far longer than the limit: nothing to reach, not stuck.
  Scenario sc = test::empty_room();
  sc.tasks.stuck_after_s = 15.0;
  SimulationOptions opt;
  opt.max_tasks = 1;
  Simulation sim(sc, opt);
  EXPECT_NO_THROW(sim.run_for(300.0));
  EXPECT_EQ(sim.results().size(), 1U);
}

TEST(StuckRobot, TheShippedScenariosStayFarFromTheLimit) {
  for (const char* name : {"paper_c1", "corridor", "warehouse"}) {
    SCOPED_TRACE(name);
    const Scenario sc = load_scenario(test::shipped(name));
    SimulationOptions opt;
    opt.seed = 5;
    opt.max_tasks = std::string(name) == "warehouse" ? 40 : 4;
    Simulation sim(sc, opt);
    ASSERT_NO_THROW(sim.run_tasks(4 * 3600.0));
    const auto [robot, stalled_s] = sim.longest_stall();
    EXPECT_LT(stalled_s, sc.tasks.stuck_after_s / 4.0) << robot;
  }
}

}  // namespace
}  // namespace punctual::sim
