// The agent's side of TaskAccepted: events pass through unchanged, only the first
// acknowledgement of a task this agent started counts, and the log line carries the
// service's expectation (unknown times named as such).
#include <gtest/gtest.h>

#include <limits>
#include <string>

#include <punctual/agent/TaskAcceptance.hpp>
#include <punctual/agent/TaskAgent.hpp>

#include "RecordingAgentSink.hpp"

namespace punctual {
namespace {

TaskAssignment assignment(const std::string& id) {
  TaskAssignment a;
  a.task_id = id;
  a.route.environment = "wh-a";
  a.route.home = Station{"dock-1", Point{0.0, 0.0}};
  a.route.goal = Station{"shelf-4", Point{10.0, 0.0}};
  a.deadline_s = 95.0;
  return a;
}

TaskAcceptedMessage accepted(const std::string& robot, const std::string& task) {
  TaskAcceptedMessage m;
  m.robot_id = robot;
  m.task_id = task;
  m.environment = "wh-a";
  m.mode = Mode::Prediction;
  m.history_count = 12;
  m.min_history = 10;
  m.pat_s = 41.5;
  m.tat_s = 88.25;
  m.deadline_s = 95.0;
  m.expected_total_s = 88.25;
  return m;
}

TEST(TaskAcceptance, EventsPassThroughUnchanged) {
  test::RecordingAgentSink next;
  AcceptanceWatch watch("robot-1", next);
  TaskAgent agent("robot-1", watch);
  agent.start(assignment("t-1"), 1000.0);
  agent.goal_reached(1040.0);
  agent.leave_goal(1041.0);
  agent.home_reached(1085.0);
  ASSERT_EQ(next.all<TaskStarted>().size(), 1u);
  EXPECT_EQ(next.all<TaskStarted>()[0].task_id, "t-1");
  EXPECT_EQ(next.all<GoalReached>().size(), 1u);
  EXPECT_EQ(next.all<TaskFinished>().size(), 1u);
  EXPECT_EQ(watch.started(), 1u);
  EXPECT_EQ(watch.accepted(), 0u);
}

TEST(TaskAcceptance, OnlyTheFirstAcknowledgementOfOwnStartedTasksCounts) {
  test::RecordingAgentSink next;
  AcceptanceWatch watch("robot-1", next);
  TaskAgent agent("robot-1", watch);
  // Before the task starts (a stale acknowledgement kept by the topic): not ours yet.
  EXPECT_FALSE(watch.on_task_accepted(accepted("robot-1", "t-1")));
  agent.start(assignment("t-1"), 1000.0);
  EXPECT_FALSE(watch.on_task_accepted(accepted("robot-2", "t-1")));  // another robot's
  EXPECT_FALSE(watch.on_task_accepted(accepted("robot-1", "t-0")));  // a task it never ran
  EXPECT_FALSE(watch.is_accepted("t-1"));
  EXPECT_TRUE(watch.on_task_accepted(accepted("robot-1", "t-1")));
  EXPECT_FALSE(watch.on_task_accepted(accepted("robot-1", "t-1")));  // a repeat
  EXPECT_TRUE(watch.is_accepted("t-1"));
  agent.cancel(1010.0);
  agent.start(assignment("t-2"), 1020.0);
  EXPECT_EQ(watch.started(), 2u);
  EXPECT_EQ(watch.accepted(), 1u);  // t-2 not acknowledged: a lost start, or a slow one
  EXPECT_TRUE(watch.on_task_accepted(accepted("robot-1", "t-2")));
  EXPECT_EQ(watch.accepted(), 2u);
}

TEST(TaskAcceptance, LogLineCarriesModeRecordsAndTimes) {
  test::RecordingAgentSink next;
  AcceptanceWatch watch("robot-1", next);
  TaskAgent agent("robot-1", watch);
  agent.start(assignment("t-1"), 1000.0);
  const auto line = watch.on_task_accepted(accepted("robot-1", "t-1"));
  ASSERT_TRUE(line);
  EXPECT_EQ(*line,
            "accepted task=t-1 mode=prediction records=12 needed=10 PAT=41.50s TAT=88.25s "
            "expected_total=88.25s DL=95.00s");
}

TEST(TaskAcceptance, UnknownTimesAreNamedUnknown) {
  TaskAcceptedMessage m = accepted("robot-1", "t-9");
  m.mode = Mode::Learning;
  m.history_count = 0;
  m.pat_s = std::numeric_limits<double>::quiet_NaN();
  m.tat_s = std::numeric_limits<double>::quiet_NaN();
  m.expected_total_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(describe_acceptance(m),
            "accepted task=t-9 mode=learning records=0 needed=10 PAT=unknown TAT=unknown "
            "expected_total=unknown DL=95.00s");
}

}  // namespace
}  // namespace punctual

namespace punctual {
namespace {

TEST(TaskAcceptance, ATaskIdWithControlCharactersLogsAsOneLine) {
  const TaskAcceptedMessage m = accepted("robot-1", "t\"1\nforged \x1b[2J");
  const std::string line = describe_acceptance(m);
  for (unsigned char c : line) EXPECT_FALSE(c < 0x20 || c == 0x7f) << line;
  EXPECT_NE(line.find("task=t\\\"1\\nforged \\x1b[2J mode="), std::string::npos) << line;
}

}  // namespace
}  // namespace punctual
