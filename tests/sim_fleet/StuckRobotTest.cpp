// A robot that can never reach where it is going stops the run with a reason, instead of
// keeping it running until --max-sim-hours; and the shipped scenarios come nowhere near that.
#include <cmath>
#include <optional>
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

/// A task that ends where it starts (people are on the floor once a task has started), then
/// one from the robot's alcove beside the chair to the lab (ending there: the alcove is too
/// tight beside the chair for a plan back into it), handed out as the person walking up the
/// wing comes within 2.5 m, so that they pass behind the robot as it turns to set off.
class WhenThePersonComes : public TaskSource {
 public:
  explicit WhenThePersonComes(Simulation*& sim) : sim_(sim) {}
  std::optional<TaskOrder> next_task(const std::string& robot, double t_s) override {
    (void)t_s;
    if (!first_) {
      first_ = true;
      return TaskOrder{"wing-0", "alcove", "alcove", 200.0};
    }
    if (given_) return std::nullopt;
    const World& world = sim_->world();
    const Vec2 me = sim_->find_robot(robot)->pose().position;
    for (EntityId id = 1; id < world.entity_count(); ++id) {
      if (world.entity(id).kind == EntityKind::Person && world.entity(id).enabled &&
          (world.pose(id).position - me).norm() < 2.5) {
        given_ = true;
        return TaskOrder{"wing-1", "lab", "lab", 200.0};  // ends at the lab
      }
    }
    return std::nullopt;
  }
  void on_event(Redraw event, double t_s) override { sim_->on_event(event, t_s); }
  bool given() const { return given_; }

 private:
  Simulation*& sim_;
  bool first_ = false;
  bool given_ = false;
};

TEST(StuckRobot, ARobotTurningBesideAChairIsNotPinnedThereByAPersonGoingToTheDoor) {
  // Task 200 of the calibrated auxiliary run: the robot, beside the chair at (22.8, 6.5) in
  // the 2.4 m wing, turned on the spot to set off as the person came up the wing behind it
  // to the door at (22.1, 6.0). The person stepped into it and held it against the chair,
  // unable to turn, until the run stopped.
  Scenario sc = load_scenario(test::shipped("corridor"));
  sc.fixed_obstacles.clear();
  KnownRect chair;
  chair.rect.center = Vec2(22.8, 6.5);
  chair.rect.size_m = Vec2(0.5, 0.5);
  sc.shelves.push_back(chair);  // put down before the robot came (no redraw to wait for)
  sc.stations.push_back(StationDef{"alcove", Vec2(22.45, 5.95), 60.0 * M_PI / 180.0});
  sc.robots.at(0).home = "alcove";
  MovingObstacleDef& student = sc.moving_obstacles.at(0);
  student.points = {Vec2(22.3, 3.0), Vec2(22.1, 6.0)};
  student.speed_min_mps = student.speed_max_mps = 1.2;
  student.pause_min_s = student.pause_max_s = 0.0;
  student.after_tasks = 0;
  sc.activity.clear();
  sc.tasks.abort_after_s = 300.0;
  sc.tasks.stuck_after_s = 120.0;
  Simulation* sim_ptr = nullptr;
  WhenThePersonComes source(sim_ptr);
  SimulationOptions opt;
  opt.seed = 3;
  opt.task_source = &source;
  opt.max_tasks = 2;
  Simulation sim(sc, opt);
  sim_ptr = &sim;
  try {
    sim.run_tasks(900.0);
  } catch (const StuckRobot& e) {
    FAIL() << e.what();
  }
  ASSERT_TRUE(source.given()) << "no task was handed out: docked, the robot polls for one when it faces its "
                                 "station's heading, and it never did while the person was near ("
                              << sim.results().size() << " tasks, " << sim.time_s() << " s)";
  ASSERT_EQ(sim.results().size(), 2U);
  EXPECT_EQ(sim.results()[1].end, EndReason::Completed);
  EXPECT_LT(sim.results()[1].total_time_s, 150.0);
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
