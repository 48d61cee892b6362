#include <punctual/agent/TaskAgent.hpp>

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include <punctual/core/Matching.hpp>

#include "DifObstacles.hpp"
#include "RecordingAgentSink.hpp"

namespace punctual {
namespace {

using test::RecordingAgentSink;

TaskAssignment assignment(const std::string& id = "task-1") {
  TaskAssignment a;
  a.task_id = id;
  a.route.environment = "warehouse-a";
  a.route.home = Station{"dock-1", Point{0.0, 0.0}};
  a.route.goal = Station{"", Point{10.0, 0.0}};
  a.known_obstacles = {Point{5.0, 2.0}, Point{7.0, -1.0}};
  a.deadline_s = 60.0;
  return a;
}

UnknownObstacle obstacle(std::uint32_t id, bool moving, double avoidance_s) {
  UnknownObstacle o;
  o.id = id;
  o.moving = moving;
  o.position = Point{3.0, 0.5};
  o.avoidance_time_s = avoidance_s;
  return o;
}

class TaskAgentTest : public ::testing::Test {
 protected:
  RecordingAgentSink sink;
  TaskAgent agent{"robot-7", sink};
};

TEST_F(TaskAgentTest, RunsATaskFromAssignmentToHome) {
  agent.start(assignment(), 1000.0);
  EXPECT_EQ(agent.state(), TaskAgent::State::Outbound);
  agent.pose(Point{0.0, 0.0}, 0.0, 1.0, 1001.0);
  agent.pose(Point{10.0, 0.0}, 0.0, 1.0, 1020.0);
  agent.goal_reached(1020.0);
  EXPECT_EQ(agent.state(), TaskAgent::State::AtGoal);
  agent.leave_goal(1025.0);
  EXPECT_EQ(agent.state(), TaskAgent::State::Return);
  agent.pose(Point{0.0, 0.0}, 3.14, 1.0, 1045.0);
  agent.home_reached(1045.0);
  EXPECT_EQ(agent.state(), TaskAgent::State::Done);

  const auto started = sink.all<TaskStarted>();
  ASSERT_EQ(started.size(), 1u);
  EXPECT_EQ(started[0].task_id, "task-1");
  EXPECT_EQ(started[0].robot_id, "robot-7");
  EXPECT_DOUBLE_EQ(started[0].started_at_s, 1000.0);
  EXPECT_DOUBLE_EQ(started[0].deadline_s, 60.0);
  EXPECT_EQ(started[0].route.obstacle_signature, obstacle_signature(assignment().known_obstacles));
  EXPECT_EQ(started[0].known_obstacles.size(), 2u);

  const auto progress = sink.all<TaskProgress>();
  ASSERT_EQ(progress.size(), 3u);
  EXPECT_EQ(progress[0].leg, Leg::Outbound);
  EXPECT_DOUBLE_EQ(progress[1].elapsed_s, 20.0);
  EXPECT_EQ(progress[2].leg, Leg::Return);

  const auto goals = sink.all<GoalReached>();
  ASSERT_EQ(goals.size(), 1u);
  EXPECT_DOUBLE_EQ(goals[0].cet_s, 20.0);
  EXPECT_DOUBLE_EQ(goals[0].mean_velocity_outbound_mps, 10.0 / 20.0);

  const auto finished = sink.all<TaskFinished>();
  ASSERT_EQ(finished.size(), 1u);
  EXPECT_DOUBLE_EQ(finished[0].partial_time_s, 20.0);
  EXPECT_DOUBLE_EQ(finished[0].total_time_s, 45.0);
  EXPECT_DOUBLE_EQ(finished[0].mean_velocity_mps, 20.0 / 45.0);
  EXPECT_EQ(finished[0].end, EndReason::Completed);
  // Order of events: started, progress, progress, goal, progress, finished.
  ASSERT_EQ(sink.events.size(), 6u);
  EXPECT_TRUE(std::holds_alternative<GoalReached>(sink.events[3]));
  EXPECT_TRUE(std::holds_alternative<TaskFinished>(sink.events[5]));
}

// Found by fuzz_agent_stream: leaving the goal a year after the start was taken (nothing is
// published then), and the task's end could never be published after it.
TEST_F(TaskAgentTest, ALineThatWouldMakeTheTaskImplausiblyLongIsRefusedAndTheTaskCanStillEnd) {
  agent.start(assignment(), 1000.0);
  agent.pose(Point{1.0, 0.0}, 0.0, 1.0, 1010.0);
  agent.goal_reached(1010.0);
  EXPECT_THROW(agent.leave_goal(1000.0 + 3.2e7), std::invalid_argument);  // publishes nothing
  EXPECT_EQ(agent.state(), TaskAgent::State::AtGoal);
  EXPECT_NO_THROW(agent.abandon());
  const auto finished = sink.all<TaskFinished>();
  ASSERT_EQ(finished.size(), 1u);
  EXPECT_DOUBLE_EQ(finished[0].total_time_s, 10.0);
  EXPECT_EQ(finished[0].end, EndReason::Abandoned);
}

// Found by fuzz_agent_stream: a pose 3 km away one second later made the task's mean speed
// 300 m/s, and its end could never be published.
TEST_F(TaskAgentTest, APoseJumpCountsNoFartherThanTheTopSpeedAllows) {
  agent.start(assignment(), 1000.0);
  agent.pose(Point{0.0, 0.0}, 0.0, 1.0, 1000.0);
  agent.pose(Point{3000.0, 0.0}, 0.0, 1.0, 1001.0);  // a localisation jump
  agent.pose(Point{3000.0, 5.0}, 0.0, 1.0, 1006.0);  // 1 m/s
  EXPECT_NO_THROW(agent.abandon());
  const auto finished = sink.all<TaskFinished>();
  ASSERT_EQ(finished.size(), 1u);
  EXPECT_NEAR(finished[0].mean_velocity_mps, (20.0 + 5.0) / 6.0, 1e-9);
}

TEST_F(TaskAgentTest, KeepsAGivenSignature) {
  TaskAssignment a = assignment();
  a.route.obstacle_signature = "given";
  agent.start(a, 1.0);
  EXPECT_EQ(sink.all<TaskStarted>()[0].route.obstacle_signature, "given");
}

TEST_F(TaskAgentTest, HomeReachedAtGoalImpliesLeavingIt) {
  agent.start(assignment(), 0.0);
  agent.goal_reached(30.0);
  agent.home_reached(70.0);
  const auto f = sink.all<TaskFinished>();
  ASSERT_EQ(f.size(), 1u);
  EXPECT_DOUBLE_EQ(f[0].partial_time_s, 30.0);
  EXPECT_DOUBLE_EQ(f[0].total_time_s, 70.0);
}

TEST_F(TaskAgentTest, CancelOnTheWayOutCountsAllTimeAsOutbound) {
  agent.start(assignment(), 100.0);
  agent.cancel(112.5);
  EXPECT_EQ(agent.state(), TaskAgent::State::Done);
  const auto f = sink.all<TaskFinished>();
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].end, EndReason::Cancelled);
  EXPECT_DOUBLE_EQ(f[0].partial_time_s, 12.5);
  EXPECT_DOUBLE_EQ(f[0].total_time_s, 12.5);
  EXPECT_TRUE(sink.all<GoalReached>().empty());
}

TEST_F(TaskAgentTest, AbortOnTheWayBack) {
  agent.start(assignment(), 0.0);
  agent.goal_reached(20.0);
  agent.leave_goal(21.0);
  agent.abort(50.0);
  const auto f = sink.all<TaskFinished>();
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].end, EndReason::Aborted);
  EXPECT_DOUBLE_EQ(f[0].partial_time_s, 20.0);
  EXPECT_DOUBLE_EQ(f[0].total_time_s, 50.0);
}

TEST_F(TaskAgentTest, AbandonEndsTheTaskInFlightAtTheLatestTime) {
  EXPECT_THROW(agent.abandon(), InvalidTransition) << "no task in flight";
  agent.start(assignment(), 100.0);
  agent.goal_reached(120.0);
  agent.pose(Point{1.0, 0.0}, 0.0, 0.5, 131.0);
  EXPECT_TRUE(agent.in_flight());
  agent.abandon();
  EXPECT_FALSE(agent.in_flight());
  const auto f = sink.all<TaskFinished>();
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].end, EndReason::Abandoned);
  EXPECT_DOUBLE_EQ(f[0].partial_time_s, 20.0);
  EXPECT_DOUBLE_EQ(f[0].total_time_s, 31.0);
  EXPECT_THROW(agent.abandon(), InvalidTransition) << "already ended";
}

TEST_F(TaskAgentTest, NextTaskAfterDone) {
  agent.start(assignment("a"), 0.0);
  agent.goal_reached(10.0);
  agent.obstacle(obstacle(1, false, 2.0), 12.0);
  agent.home_reached(20.0);
  agent.start(assignment("b"), 25.0);
  agent.goal_reached(33.0);
  const auto g = sink.all<GoalReached>();
  ASSERT_EQ(g.size(), 2u);
  EXPECT_EQ(g[1].task_id, "b");
  EXPECT_DOUBLE_EQ(g[1].cet_s, 8.0);
  EXPECT_EQ(g[1].fixed_unknown_outbound, 0);  // the first task's obstacles are gone
  EXPECT_EQ(agent.account().obstacles.size(), 0u);
}

TEST_F(TaskAgentTest, CountsUnknownObstaclesByKindAndLeg) {
  agent.start(assignment(), 0.0);
  agent.obstacle(obstacle(1, false, 4.0), 5.0);
  agent.obstacle(obstacle(2, true, 1.5), 6.0);
  agent.obstacle(obstacle(3, false, 2.0), 7.0);
  agent.obstacle(obstacle(1, false, 6.0), 8.0);  // same obstacle: running total grows
  agent.goal_reached(20.0);

  auto g = sink.all<GoalReached>();
  ASSERT_EQ(g.size(), 1u);
  EXPECT_EQ(g[0].fixed_unknown_outbound, 2);
  EXPECT_EQ(g[0].moving_unknown_outbound, 1);
  EXPECT_DOUBLE_EQ(g[0].fixed_avoidance_outbound_s, 8.0);
  EXPECT_DOUBLE_EQ(g[0].moving_avoidance_outbound_s, 1.5);

  agent.obstacle(obstacle(4, true, 0.5), 21.0);   // at goal: counts for the return
  agent.leave_goal(22.0);
  agent.obstacle(obstacle(5, false, 3.0), 30.0);
  agent.obstacle(obstacle(6, false, 3.0), 31.0);
  agent.home_reached(45.0);

  const auto f = sink.all<TaskFinished>();
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].fixed_unknown_outbound, 2);
  EXPECT_EQ(f[0].moving_unknown_outbound, 1);
  EXPECT_EQ(f[0].fixed_unknown_return, 2);
  EXPECT_EQ(f[0].moving_unknown_return, 1);
  const TaskAccount& acc = agent.account();
  EXPECT_DOUBLE_EQ(acc.fixed_avoidance_outbound_s, 8.0);
  EXPECT_DOUBLE_EQ(acc.fixed_avoidance_return_s, 6.0);
  EXPECT_DOUBLE_EQ(acc.moving_avoidance_return_s, 0.5);
  ASSERT_EQ(acc.obstacles.size(), 6u);
  EXPECT_EQ(acc.obstacles[0].leg, Leg::Outbound);
  EXPECT_EQ(acc.obstacles[3].leg, Leg::AtGoal);
  EXPECT_EQ(acc.obstacles[4].leg, Leg::Return);
}

TEST_F(TaskAgentTest, SameTrackerIdOnBothLegsCountsOnBoth) {
  // A persistent obstacle layer keeps id 1 for the box: met on the way out and again on
  // the way back, it counts on both legs, each with the avoidance time of that leg.
  agent.start(assignment(), 0.0);
  agent.obstacle(obstacle(1, false, 0.0), 3.0);
  agent.obstacle(obstacle(1, false, 4.5), 8.0);
  agent.goal_reached(20.0);
  agent.obstacle(obstacle(1, false, 0.0), 21.0);  // seen again from the goal
  agent.leave_goal(22.0);
  agent.obstacle(obstacle(1, false, 2.5), 30.0);
  agent.obstacle(obstacle(1, false, 4.0), 33.0);  // the running total of this leg
  agent.pose(Point{1.0, 0.0}, 3.14, 0.5, 40.0);
  agent.home_reached(45.0);

  const auto g = sink.all<GoalReached>();
  ASSERT_EQ(g.size(), 1u);
  EXPECT_EQ(g[0].fixed_unknown_outbound, 1);
  EXPECT_DOUBLE_EQ(g[0].fixed_avoidance_outbound_s, 4.5);
  const auto f = sink.all<TaskFinished>();
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].fixed_unknown_outbound, 1);
  EXPECT_EQ(f[0].fixed_unknown_return, 1);
  EXPECT_EQ(f[0].moving_unknown_outbound + f[0].moving_unknown_return, 0);
  EXPECT_EQ(test::dif_obstacles(f[0]), 0);  // the paper's "found again on the way back"

  const TaskAccount& acc = agent.account();
  EXPECT_DOUBLE_EQ(acc.fixed_avoidance_outbound_s, 4.5);
  EXPECT_DOUBLE_EQ(acc.fixed_avoidance_return_s, 4.0);
  ASSERT_EQ(acc.obstacles.size(), 2u);  // one entry per leg
  EXPECT_EQ(acc.obstacles[0].id, 1u);
  EXPECT_EQ(acc.obstacles[0].leg, Leg::Outbound);
  EXPECT_DOUBLE_EQ(acc.obstacles[0].avoidance_time_s, 4.5);
  EXPECT_EQ(acc.obstacles[1].id, 1u);
  EXPECT_EQ(acc.obstacles[1].leg, Leg::AtGoal);  // first seen again at the goal
  EXPECT_DOUBLE_EQ(acc.obstacles[1].avoidance_time_s, 4.0);
  const auto p = sink.all<TaskProgress>();
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0].obstacles.size(), 2u);  // progress carries both entries
}

TEST_F(TaskAgentTest, TheWayOutStaysAsGoalReachedReportedIt) {
  // What the tracker says about an id on the way back is about the way back: the way out's
  // entry keeps its class and time, so TaskFinished repeats GoalReached's outbound counts.
  agent.start(assignment(), 0.0);
  agent.obstacle(obstacle(4, false, 2.0), 5.0);
  agent.goal_reached(10.0);
  agent.leave_goal(11.0);
  agent.obstacle(obstacle(4, true, 0.5), 15.0);  // on the way back it is seen to move
  agent.home_reached(25.0);

  const auto g = sink.all<GoalReached>();
  const auto f = sink.all<TaskFinished>();
  ASSERT_EQ(g.size(), 1u);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].fixed_unknown_outbound, g[0].fixed_unknown_outbound);
  EXPECT_EQ(f[0].moving_unknown_outbound, g[0].moving_unknown_outbound);
  EXPECT_EQ(f[0].fixed_unknown_outbound, 1);
  EXPECT_EQ(f[0].moving_unknown_return, 1);
  EXPECT_EQ(f[0].fixed_unknown_return, 0);
  EXPECT_DOUBLE_EQ(agent.account().fixed_avoidance_outbound_s, 2.0);
  EXPECT_DOUBLE_EQ(agent.account().moving_avoidance_return_s, 0.5);
}

TEST_F(TaskAgentTest, ReclassifiedObstacleMovesBetweenCounts) {
  agent.start(assignment(), 0.0);
  agent.obstacle(obstacle(9, false, 1.0), 2.0);
  agent.obstacle(obstacle(9, true, 1.0), 3.0);  // the tracker saw it move
  agent.goal_reached(10.0);
  const auto g = sink.all<GoalReached>();
  EXPECT_EQ(g[0].fixed_unknown_outbound, 0);
  EXPECT_EQ(g[0].moving_unknown_outbound, 1);
}

TEST_F(TaskAgentTest, ProgressCarriesObstaclesSoFar) {
  agent.start(assignment(), 0.0);
  agent.obstacle(obstacle(1, false, 1.0), 1.0);
  agent.pose(Point{1.0, 1.0}, 0.0, 0.5, 2.0);
  const auto p = sink.all<TaskProgress>();
  ASSERT_EQ(p.size(), 1u);
  ASSERT_EQ(p[0].obstacles.size(), 1u);
  EXPECT_EQ(p[0].obstacles[0].id, 1u);
}

TEST_F(TaskAgentTest, InvalidTransitionsThrowAndChangeNothing) {
  EXPECT_THROW(agent.goal_reached(1.0), InvalidTransition);
  EXPECT_THROW(agent.home_reached(1.0), InvalidTransition);
  EXPECT_THROW(agent.leave_goal(1.0), InvalidTransition);
  EXPECT_THROW(agent.cancel(1.0), InvalidTransition);
  EXPECT_THROW(agent.abort(1.0), InvalidTransition);
  EXPECT_THROW(agent.pose(Point{}, 0.0, 0.0, 1.0), InvalidTransition);
  EXPECT_THROW(agent.obstacle(obstacle(1, false, 0.0), 1.0), InvalidTransition);
  EXPECT_TRUE(sink.events.empty());
  EXPECT_EQ(agent.state(), TaskAgent::State::Idle);

  agent.start(assignment(), 0.0);
  EXPECT_THROW(agent.start(assignment("other"), 1.0), InvalidTransition);
  EXPECT_THROW(agent.home_reached(1.0), InvalidTransition);
  EXPECT_THROW(agent.leave_goal(1.0), InvalidTransition);
  agent.goal_reached(5.0);
  EXPECT_THROW(agent.goal_reached(6.0), InvalidTransition);
  agent.leave_goal(7.0);
  EXPECT_THROW(agent.leave_goal(8.0), InvalidTransition);
  EXPECT_THROW(agent.goal_reached(8.0), InvalidTransition);
  agent.home_reached(9.0);
  EXPECT_THROW(agent.home_reached(10.0), InvalidTransition);
  EXPECT_THROW(agent.cancel(10.0), InvalidTransition);
  EXPECT_THROW(agent.pose(Point{}, 0.0, 0.0, 10.0), InvalidTransition);
  EXPECT_EQ(agent.state(), TaskAgent::State::Done);
  EXPECT_EQ(sink.all<TaskFinished>().size(), 1u);
  EXPECT_EQ(agent.assignment()->task_id, "task-1");
}

TEST_F(TaskAgentTest, TimeMustNotGoBackwards) {
  agent.start(assignment(), 100.0);
  agent.pose(Point{}, 0.0, 0.0, 110.0);
  EXPECT_THROW(agent.goal_reached(105.0), std::invalid_argument);
  EXPECT_EQ(agent.state(), TaskAgent::State::Outbound);
  EXPECT_THROW(agent.goal_reached(std::nan("")), std::invalid_argument);
  agent.goal_reached(110.0);  // equal is fine
  EXPECT_DOUBLE_EQ(sink.all<GoalReached>()[0].cet_s, 10.0);
}

TEST_F(TaskAgentTest, RejectsMalformedAssignments) {
  TaskAssignment a = assignment();
  a.task_id.clear();
  EXPECT_THROW(agent.start(a, 0.0), std::invalid_argument);
  a = assignment();
  a.deadline_s = 0.0;
  EXPECT_THROW(agent.start(a, 0.0), std::invalid_argument);
  a.deadline_s = std::numeric_limits<double>::infinity();
  EXPECT_THROW(agent.start(a, 0.0), std::invalid_argument);
  a = assignment();
  a.route.environment.clear();
  EXPECT_THROW(agent.start(a, 0.0), std::invalid_argument);
  a = assignment();
  a.known_obstacles.push_back(Point{std::nan(""), 0.0});
  EXPECT_THROW(agent.start(a, 0.0), std::invalid_argument);
  EXPECT_THROW(agent.start(assignment(), -1.0), std::invalid_argument);
  EXPECT_TRUE(sink.events.empty());
  EXPECT_EQ(agent.state(), TaskAgent::State::Idle);
  EXPECT_THROW(TaskAgent("", sink), std::invalid_argument);
}

TEST_F(TaskAgentTest, RejectsMalformedPosesAndObstacles) {
  agent.start(assignment(), 0.0);
  EXPECT_THROW(agent.pose(Point{std::nan(""), 0.0}, 0.0, 0.0, 1.0), std::invalid_argument);
  EXPECT_THROW(agent.pose(Point{}, 0.0, -1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(agent.obstacle(obstacle(1, false, -2.0), 1.0), std::invalid_argument);
  EXPECT_EQ(sink.events.size(), 1u);  // only TaskStarted
  EXPECT_TRUE(agent.account().obstacles.empty());
}

}  // namespace
}  // namespace punctual
