// What the engine accepts from whoever publishes: a task id used before (by the same or
// another robot, ended or in flight) and environments that are not configured.

#include <punctual/engine/PredictionEngine.hpp>

#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>

#include <punctual/core/Matching.hpp>
#include <punctual/store/MemoryHistoryStore.hpp>

#include "EngineTestSupport.hpp"

namespace punctual {
namespace {

using test::RecordingOutputSink;

RouteKey route(const std::string& env = "wh-a") {
  RouteKey r;
  r.environment = env;
  r.home = Station{"dock-1", Point{0.0, 0.0}};
  r.goal = Station{"shelf-3", Point{30.0, 12.0}};
  return r;
}

TaskStarted started(const std::string& id, const std::string& robot, double at_s,
                    const std::string& env = "wh-a") {
  TaskStarted e;
  e.task_id = id;
  e.robot_id = robot;
  e.route = route(env);
  e.deadline_s = 110.0;
  e.started_at_s = at_s;
  return e;
}

GoalReached goal(const std::string& id, const std::string& robot) {
  GoalReached e;
  e.task_id = id;
  e.robot_id = robot;
  e.cet_s = 40.0;
  e.mean_velocity_outbound_mps = 0.8;
  return e;
}

TaskFinished finished(const std::string& id, const std::string& robot) {
  TaskFinished e;
  e.task_id = id;
  e.robot_id = robot;
  e.partial_time_s = 40.0;
  e.total_time_s = 100.0;
  e.mean_velocity_mps = 0.8;
  e.end = EndReason::Completed;
  return e;
}

class TrustTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ring = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(1024);
    ring->set_pattern("%l %v");
    logger = std::make_shared<spdlog::logger>("trust-test", ring);
    logger->set_level(spdlog::level::debug);
    config.environments = {"wh-a"};
    make_engine();
  }

  void make_engine() {
    engine.reset();
    engine = std::make_unique<PredictionEngine>(memory, out, config, logger);
  }

  void run_task(const std::string& id, const std::string& robot, double at_s) {
    engine->on_task_started(started(id, robot, at_s));
    engine->on_goal_reached(goal(id, robot));
    engine->on_task_finished(finished(id, robot));
  }

  // Warning lines since the last call that contain every one of `parts`.
  std::vector<std::string> warnings_with(const std::vector<std::string>& parts) {
    std::vector<std::string> found;
    const std::vector<std::string> lines = ring->last_formatted();
    for (std::size_t i = seen_lines; i < lines.size(); ++i) {
      if (lines[i].rfind("warning", 0) != 0) continue;
      bool all = true;
      for (const std::string& p : parts) all = all && lines[i].find(p) != std::string::npos;
      if (all) found.push_back(lines[i]);
    }
    return found;
  }
  void mark_log() { seen_lines = ring->last_formatted().size(); }

  MemoryHistoryStore memory;
  RecordingOutputSink out;
  EngineConfig config;
  std::shared_ptr<spdlog::sinks::ringbuffer_sink_mt> ring;
  std::shared_ptr<spdlog::logger> logger;
  std::unique_ptr<PredictionEngine> engine;
  std::size_t seen_lines = 0;
};

TEST_F(TrustTest, AnEndedTaskIdReusedByAnotherRobotIsRejectedOnceWithTheRobots) {
  run_task("t1", "robot-1", 1.7e9);
  ASSERT_EQ(engine->stats().finished, 1u);
  mark_log();

  engine->on_task_started(started("t1", "robot-2", 1.7e9 + 500.0));
  EXPECT_EQ(engine->stats().rejected, 1u);
  EXPECT_EQ(engine->rejected("wh-a"), 1u);
  EXPECT_EQ(engine->tasks_in_flight(), 0u);
  const auto lines = warnings_with({"event=rejected", "task=\"t1\"", "robot-1", "robot-2"});
  ASSERT_EQ(lines.size(), 1u) << "no warning naming the task and both robots";
  EXPECT_NE(lines[0].find("already used"), std::string::npos) << lines[0];

  // The same reusing start again (a replay of it): not logged or counted twice.
  mark_log();
  engine->on_task_started(started("t1", "robot-2", 1.7e9 + 500.0));
  EXPECT_EQ(engine->stats().rejected, 1u);
  EXPECT_TRUE(warnings_with({"event=rejected"}).empty());

  // A replay of the original start is what it always was: a duplicate.
  const std::uint64_t duplicates = engine->stats().duplicates;
  engine->on_task_started(started("t1", "robot-1", 1.7e9));
  EXPECT_EQ(engine->stats().rejected, 1u);
  EXPECT_EQ(engine->stats().duplicates, duplicates + 1);
}

TEST_F(TrustTest, AnEndedTaskIdReusedByTheSameRobotLaterIsRejected) {
  run_task("t1", "robot-1", 1.7e9);
  mark_log();
  engine->on_task_started(started("t1", "robot-1", 1.7e9 + 3600.0));  // another task
  EXPECT_EQ(engine->stats().rejected, 1u);
  EXPECT_EQ(warnings_with({"event=rejected", "task=\"t1\"", "robot-1"}).size(), 1u);
}

TEST_F(TrustTest, ATaskIdInFlightReusedByALaterStartOfTheSameRobotIsRejected) {
  engine->on_task_started(started("t2", "robot-1", 1.7e9));
  mark_log();
  engine->on_task_started(started("t2", "robot-1", 1.7e9 + 300.0));
  EXPECT_EQ(engine->stats().rejected, 1u);
  EXPECT_EQ(warnings_with({"event=rejected", "task=\"t2\"", "robot-1"}).size(), 1u);
  EXPECT_EQ(engine->tasks_in_flight(), 1u);
}

TEST_F(TrustTest, ATaskIdEndedInTheStoreOnlyIsRecognisedAsReusedToo) {
  run_task("t1", "robot-1", 1.7e9);
  make_engine();  // a restarted engine: t1 is known to the store only
  mark_log();
  engine->on_task_started(started("t1", "robot-3", 1.7e9 + 10.0));
  EXPECT_EQ(engine->stats().rejected, 1u);
  EXPECT_EQ(warnings_with({"event=rejected", "task=\"t1\"", "robot-1", "robot-3"}).size(), 1u);
  engine->on_task_started(started("t1", "robot-1", 1.7e9));  // the original, replayed
  EXPECT_EQ(engine->stats().rejected, 1u);
}

TEST_F(TrustTest, AStartInAnEnvironmentNotConfiguredIsRefusedAndCreatesNothing) {
  mark_log();
  engine->on_task_started(started("t1", "robot-1", 1.7e9, "wh-typo"));
  EXPECT_EQ(engine->stats().rejected, 1u);
  EXPECT_EQ(engine->stats().started, 0u);
  EXPECT_EQ(engine->tasks_in_flight(), 0u);
  EXPECT_EQ(engine->rejected(kUnattributed), 1u);
  EXPECT_EQ(engine->rejected("wh-typo"), 0u);
  EXPECT_FALSE(memory.environment("wh-typo").has_value());
  EXPECT_EQ(warnings_with({"event=rejected", "task=\"t1\"", "wh-typo", "not configured"}).size(),
            1u);

  // A command for it is refused too: it must not create the environment either.
  AuxiliaryCommand c;
  c.environment = "wh-typo";
  c.enabled = true;
  c.criterion.kind = CriterionKind::All;
  engine->on_auxiliary_command(c);
  EXPECT_EQ(engine->stats().rejected, 2u);
  EXPECT_FALSE(engine->auxiliary_setting("wh-typo").enabled);

  // The configured one works as ever.
  run_task("t2", "robot-1", 1.7e9 + 100.0);
  EXPECT_EQ(engine->stats().finished, 1u);
  EXPECT_EQ(engine->stats().rejected, 2u);
}

TEST_F(TrustTest, AcceptUnknownEnvironmentsLetsAnyEnvironmentIn) {
  config.accept_unknown_environments = true;
  make_engine();
  engine->on_task_started(started("t1", "robot-1", 1.7e9, "wh-new"));
  EXPECT_EQ(engine->stats().rejected, 0u);
  EXPECT_EQ(engine->tasks_in_flight(), 1u);
}

}  // namespace
}  // namespace punctual
