// The engine's metrics seam: what the engine tells an EngineMetrics (here the in-memory
// CountingEngineMetrics) for a scripted stream with bad input, held events, LEARNING and
// PREDICTION mode, right and wrong verdicts.

#include <cmath>
#include <limits>
#include <memory>
#include <set>
#include <string>

#include <gtest/gtest.h>
#include <spdlog/sinks/null_sink.h>
#include <spdlog/spdlog.h>

#include <punctual/core/Matching.hpp>
#include <punctual/engine/EngineMetrics.hpp>
#include <punctual/engine/PredictionEngine.hpp>
#include <punctual/store/MemoryHistoryStore.hpp>

#include "EngineTestSupport.hpp"

namespace punctual {
namespace {

RouteKey route(const std::string& env = "wh-a") {
  RouteKey r;
  r.environment = env;
  r.home = Station{"dock-1", Point{0.0, 0.0}};
  r.goal = Station{"shelf-3", Point{30.0, 12.0}};
  r.obstacle_signature = obstacle_signature({});
  return r;
}

TaskStarted started(const std::string& id, double at_s, double deadline_s = 110.0,
                    const std::string& env = "wh-a") {
  TaskStarted e;
  e.task_id = id;
  e.robot_id = "robot-1";
  e.route = route(env);
  e.deadline_s = deadline_s;
  e.started_at_s = at_s;
  return e;
}

GoalReached goal(const std::string& id, double cet_s) {
  GoalReached e;
  e.task_id = id;
  e.robot_id = "robot-1";
  e.cet_s = cet_s;
  e.mean_velocity_outbound_mps = 0.8;
  return e;
}

TaskFinished finished(const std::string& id, double pt_s, double tt_s) {
  TaskFinished e;
  e.task_id = id;
  e.robot_id = "robot-1";
  e.partial_time_s = pt_s;
  e.total_time_s = tt_s;
  e.mean_velocity_mps = 0.8;
  e.end = EndReason::Completed;
  return e;
}

TEST(EngineMetrics, CountsEventsRejectionsPredictionsAndOutcomesByLabel) {
  MemoryHistoryStore store;
  test::RecordingOutputSink out;
  CountingEngineMetrics metrics;
  EngineConfig config;
  config.prediction.min_history = 3;
  config.environments = {"wh-a"};
  config.summary_min_interval_s = 0.0;
  auto quiet = std::make_shared<spdlog::logger>("metrics-test",
                                                std::make_shared<spdlog::sinks::null_sink_mt>());
  PredictionEngine engine(store, out, config, quiet, &metrics);

  double at = 1.7e9;
  auto task = [&](const std::string& id, double deadline_s, double pt_s, double tt_s) {
    at += 1000.0;
    engine.on_task_started(started(id, at, deadline_s));
    engine.on_goal_reached(goal(id, pt_s));
    engine.on_task_finished(finished(id, pt_s, tt_s));
  };
  task("t1", 110.0, 40.0, 100.0);  // LEARNING x3
  task("t2", 110.0, 42.0, 104.0);
  task("t3", 110.0, 41.0, 102.0);
  task("t4", 110.0, 41.0, 115.0);  // MEET, missed: wrong
  task("t5", 60.0, 41.0, 100.0);   // MISS, missed: right

  // Bad input: a NaN deadline (its environment is known), an unknown environment, a goal
  // before its task's start (held, then applied), an undecodable sample.
  at += 1000.0;
  engine.on_task_started(started("bad", at, std::numeric_limits<double>::quiet_NaN()));
  engine.on_task_started(started("far", at, 110.0, "elsewhere"));
  engine.on_goal_reached(goal("early", 41.0));
  engine.on_task_started(started("early", at, 110.0));
  engine.on_undecodable("unknown enumerator");

  EXPECT_EQ(metrics.rejected("wh-a", RejectReason::InvalidField), 1u);
  EXPECT_EQ(metrics.rejected(kUnattributed, RejectReason::UnknownEnvironment), 1u);
  EXPECT_EQ(metrics.rejected(kUnattributed, RejectReason::UnknownTask), 1u);
  EXPECT_EQ(metrics.rejected(kUnattributed, RejectReason::Undecodable), 1u);
  EXPECT_EQ(metrics.applied(kUnattributed), 1u);  // the early goal, counted where rejected
  // Every event once: 5 tasks x 3, then 5 more.
  EXPECT_EQ(metrics.received("wh-a") + metrics.received(kUnattributed), 20u);
  EXPECT_EQ(metrics.received("wh-a") + metrics.received(kUnattributed),
            engine.stats().events);
  EXPECT_EQ(metrics.received("elsewhere"), 0u);  // never a label from a refused event

  const auto paper = PredictorKind::PaperFormula;
  EXPECT_EQ(metrics.predictions("wh-a", Verdict::Unknown, paper), 3u);
  EXPECT_EQ(metrics.predictions("wh-a", Verdict::Meet, paper), 2u);  // t4 and "early"
  EXPECT_EQ(metrics.predictions("wh-a", Verdict::Miss, paper), 1u);
  EXPECT_EQ(metrics.goals(), 6u);
  EXPECT_EQ(metrics.paired_predictions(), 6u);  // the held goal's too

  EXPECT_EQ(metrics.outcomes("wh-a"), 5u);
  EXPECT_EQ(metrics.judged("wh-a"), 2u);
  EXPECT_EQ(metrics.correct("wh-a"), 1u);
  EXPECT_EQ(metrics.missed("wh-a"), 2u);
  const auto summary = metrics.last_summary("wh-a");
  ASSERT_TRUE(summary);
  EXPECT_EQ(summary->judged, 2u);
  EXPECT_DOUBLE_EQ(summary->correct_rate, 0.5);
  EXPECT_EQ(engine.tasks_in_flight_by_environment().at("wh-a"), 1u);  // "early"
}

TEST(EngineMetrics, RejectReasonsHaveDistinctLabelNames) {
  std::set<std::string> names;
  for (int i = 0; i <= static_cast<int>(RejectReason::Undecodable); ++i) {
    names.insert(to_string(static_cast<RejectReason>(i)));
  }
  EXPECT_EQ(names.size(), static_cast<std::size_t>(RejectReason::Undecodable) + 1);
  EXPECT_EQ(names.count("invalid"), 0u);
}

}  // namespace
}  // namespace punctual
