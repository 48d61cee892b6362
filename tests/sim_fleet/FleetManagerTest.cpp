// The fleet manager with the in-process engine: deadlines from the service's TAT, predictions
// and outcomes per task, corrective actions, the per-task output.
#include <algorithm>
#include <sstream>
#include <stdexcept>

#include <gtest/gtest.h>

#include <punctual/sim/FleetManager.hpp>
#include <punctual/sim/Output.hpp>
#include <punctual/sim/Runner.hpp>

#include "TestWorlds.hpp"

namespace punctual::sim {
namespace {

RunConfig in_process(std::size_t tasks, long long min_history, const std::string& deadline,
                     const std::string& action = "log") {
  RunConfig c;
  c.scenario = "test";
  c.tasks = tasks;
  c.seed = 3;
  c.service = ServiceMode::InProcess;
  c.min_history = min_history;
  c.deadline = deadline;
  c.action = action;
  return c;
}

void run_to_end(FleetRun& run) {
  Simulation& sim = run.simulation();
  while (!sim.done() && sim.time_s() < 20000.0) {
    run.step();
  }
  ASSERT_TRUE(sim.done());
}

/// The empty room with a second robot docked at its own home, which has no route of its
/// own: it is always idle (the candidate for a takeover).
Scenario two_robots() {
  Scenario sc = test::empty_room(20.0, 10.0);
  sc.stations.push_back(StationDef{"home2", Vec2(2.0, 8.0), 0.0});
  RobotDef r2 = sc.robots[0];
  r2.name = "r2";
  r2.home = "home2";
  sc.robots.push_back(r2);
  return sc;
}

TEST(FleetManager, DeadlinesFollowTheServiceTat) {
  FleetRun run(in_process(6, 3, "tat:0:0:3:500"), test::empty_room());
  run_to_end(run);
  const Simulation& sim = run.simulation();
  ASSERT_EQ(sim.results().size(), 6U);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(sim.results()[i].deadline_s, 500.0);
    EXPECT_EQ(run.info(sim.results()[i].task_id)->deadline_source, "fallback");
  }
  // The fourth: the service's TAT over the three clean tasks (times kept to the microsecond).
  double tat = 0.0;
  for (std::size_t i = 0; i < 3; ++i) {
    tat += sim.results()[i].total_time_s;
  }
  EXPECT_NEAR(sim.results()[3].deadline_s, tat / 3.0, 1e-5);
  EXPECT_EQ(run.info(sim.results()[3].task_id)->deadline_source, "tat");
}

TEST(FleetManager, RecordsPredictionsAndOutcomesPerTask) {
  FleetRun run(in_process(8, 3, "uniform:95:110"), test::empty_room());
  run_to_end(run);
  const Simulation& sim = run.simulation();
  std::size_t predicted = 0;
  for (const TaskRecord& r : sim.results()) {
    const auto info = run.info(r.task_id);
    ASSERT_TRUE(info.has_value());
    ASSERT_TRUE(info->prediction.has_value()) << r.task_id;
    ASSERT_TRUE(info->outcome.has_value()) << r.task_id;
    EXPECT_DOUBLE_EQ(info->prediction->deadline_s, r.deadline_s);
    EXPECT_NEAR(info->prediction->cet_s, r.partial_time_s, 1e-6);
    EXPECT_GE(r.deadline_s, 95.0);
    EXPECT_LT(r.deadline_s, 110.0);
    if (info->prediction->mode == Mode::Prediction) {
      ++predicted;
      EXPECT_TRUE(info->outcome->has_correctness);
      EXPECT_EQ(info->outcome->deadline_met, r.deadline_met);
      EXPECT_EQ(info->action.empty(), info->prediction->verdict != Verdict::Miss);
    } else {
      EXPECT_TRUE(info->action.empty());
    }
  }
  EXPECT_EQ(predicted, 5U);  // from the fourth task on
  const FleetStats fs = run.fleet()->stats();
  EXPECT_EQ(fs.prediction_mode, 5U);
  EXPECT_EQ(fs.judged, 5U);
  EXPECT_EQ(fs.outcomes, 8U);
}

TEST(FleetManager, CancelStopsTasksPredictedToMiss) {
  // A deadline nobody meets: every prediction in PREDICTION mode is MISS.
  FleetRun run(in_process(6, 2, "fixed:60", "cancel"), test::empty_room());
  run_to_end(run);
  const Simulation& sim = run.simulation();
  ASSERT_EQ(sim.results().size(), 6U);
  // The two LEARNING tasks complete (and make the history); every later one is cancelled
  // at its goal.
  std::size_t cancelled = 0;
  for (const TaskRecord& r : sim.results()) {
    const auto info = run.info(r.task_id);
    if (info->prediction->mode == Mode::Learning) {
      EXPECT_EQ(r.end, EndReason::Completed);
      EXPECT_TRUE(info->action.empty());
    } else {
      EXPECT_EQ(info->prediction->verdict, Verdict::Miss);
      EXPECT_EQ(info->action, "cancel");
      EXPECT_EQ(r.end, EndReason::Cancelled);
      EXPECT_NEAR(r.total_time_s, r.partial_time_s, 0.06);  // cancelled at the goal
      ++cancelled;
    }
  }
  EXPECT_EQ(cancelled, 4U);
  EXPECT_EQ(run.fleet()->stats().cancelled, 4U);
  // The robot was freed each time: it drove home, docked and took the next task.
  EXPECT_EQ(sim.robots()[0]->phase(), SimRobot::Phase::Recover);
  for (int i = 0; i < 2000 && sim.robots()[0]->phase() != SimRobot::Phase::Idle; ++i) {
    run.step();
  }
  EXPECT_EQ(sim.robots()[0]->phase(), SimRobot::Phase::Idle);
}

TEST(FleetManager, ReassignHandsTheGoalToTheIdleRobot) {
  FleetRun run(in_process(4, 2, "fixed:60", "reassign"), two_robots());
  run_to_end(run);
  const Simulation& sim = run.simulation();
  ASSERT_EQ(sim.results().size(), 4U);
  // r1: two learning tasks, then a MISS at the goal of the third: reassigned to r2.
  const TaskRecord& third = sim.results()[2];
  EXPECT_EQ(third.robot, "r1");
  EXPECT_EQ(third.end, EndReason::Cancelled);
  EXPECT_EQ(run.info(third.task_id)->action, "reassign:r2");
  // r2 (never given a task of its own) carried the load: home2 -> goal -> home2.
  const auto takeover = std::find_if(sim.results().begin(), sim.results().end(),
                                     [](const TaskRecord& r) { return r.robot == "r2"; });
  ASSERT_NE(takeover, sim.results().end());
  EXPECT_EQ(takeover->home, "home2");
  EXPECT_EQ(takeover->goal, "goal");
  EXPECT_EQ(takeover->end, EndReason::Completed);
  EXPECT_EQ(run.info(takeover->task_id)->action, "takeover:" + third.task_id);
  EXPECT_EQ(run.fleet()->stats().reassigned, 1U);
}

TEST(FleetManager, ReassignWithoutAnIdleRobotOnlyLogs) {
  FleetRun run(in_process(4, 2, "fixed:60", "reassign"), test::empty_room());
  run_to_end(run);
  const Simulation& sim = run.simulation();
  EXPECT_EQ(run.info(sim.results()[2].task_id)->action, "reassign-none");
  EXPECT_EQ(sim.results()[2].end, EndReason::Completed);
}

TEST(FleetManager, OutputCarriesThePrediction) {
  FleetRun run(in_process(4, 2, "fixed:60"), test::empty_room());
  run_to_end(run);
  const Simulation& sim = run.simulation();
  std::ostringstream csv;
  write_csv_header(csv);
  for (const TaskRecord& r : sim.results()) {
    const auto info = run.info(r.task_id);
    write_csv_row(csv, r, &*info);
  }
  write_csv_row(csv, sim.results()[0], nullptr);
  std::istringstream lines(csv.str());
  std::string line;
  std::vector<std::string> rows;
  while (std::getline(lines, line)) {
    EXPECT_EQ(static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')) + 1,
              csv_columns().size())
        << line;
    rows.push_back(line);
  }
  ASSERT_EQ(rows.size(), 6U);
  EXPECT_NE(rows[3].find(",fixed,log,prediction,miss,"), std::string::npos) << rows[3];
  EXPECT_NE(rows[1].find(",fixed,,learning,unknown,"), std::string::npos) << rows[1];
  std::ostringstream json;
  const auto third = run.info(sim.results()[3].task_id);
  write_json_line(json, sim.results()[3], &*third);
  EXPECT_NE(json.str().find("\"verdict\":\"miss\""), std::string::npos) << json.str();
  EXPECT_NE(json.str().find("\"action\":\"log\""), std::string::npos);
}

TEST(FleetManager, SettingsAreValidated) {
  EXPECT_EQ(parse_corrective_action("reassign"), CorrectiveAction::Reassign);
  EXPECT_THROW(parse_corrective_action("panic"), std::invalid_argument);
  EXPECT_EQ(parse_deadline_policy("fixed:110").kind, DeadlinePolicy::Kind::Fixed);
  const DeadlinePolicy t = parse_deadline_policy("tat:-10:20:4:300");
  EXPECT_EQ(t.kind, DeadlinePolicy::Kind::RelativeToTat);
  EXPECT_DOUBLE_EQ(t.offset_min_s, -10.0);
  EXPECT_EQ(t.min_history, 4U);
  EXPECT_DOUBLE_EQ(t.fallback_s, 300.0);
  EXPECT_THROW(parse_deadline_policy("uniform:20:10"), std::invalid_argument);
  EXPECT_THROW(parse_deadline_policy("fixed:abc"), std::invalid_argument);
  EXPECT_THROW(parse_deadline_policy("soon"), std::invalid_argument);
  RunConfig c = in_process(3, 2, "fixed:60");
  c.service = ServiceMode::FullStack;
  EXPECT_THROW(validate_run_config(c), std::invalid_argument);  // min_history in-process only
  c.min_history.reset();
  c.action = "hope";
  EXPECT_THROW(validate_run_config(c), std::invalid_argument);
}

}  // namespace
}  // namespace punctual::sim
