#include <punctual/engine/PredictionEngine.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>

#include <punctual/core/Matching.hpp>
#include <punctual/store/MemoryHistoryStore.hpp>

#include "EngineTestSupport.hpp"

namespace punctual {
namespace {

using test::CountingStore;
using test::RecordingOutputSink;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

RouteKey route(const std::string& goal = "shelf-3", const std::string& env = "wh-a") {
  RouteKey r;
  r.environment = env;
  r.home = Station{"dock-1", Point{0.0, 0.0}};
  r.goal = Station{goal, Point{30.0, 12.0}};
  r.obstacle_signature = obstacle_signature({Point{10.0, 4.0}});
  return r;
}

TaskStarted started(const std::string& id, const std::string& robot, double deadline_s = 110.0,
                    const RouteKey& r = route(), double at_s = 1.7e9) {
  TaskStarted e;
  e.task_id = id;
  e.robot_id = robot;
  e.route = r;
  e.known_obstacles = {Point{10.0, 4.0}};
  e.deadline_s = deadline_s;
  e.started_at_s = at_s;
  return e;
}

GoalReached goal(const std::string& id, const std::string& robot, double cet_s, int fixed = 0,
                 int moving = 0, double moving_avoidance_s = 0.0) {
  GoalReached e;
  e.task_id = id;
  e.robot_id = robot;
  e.cet_s = cet_s;
  e.fixed_unknown_outbound = fixed;
  e.moving_unknown_outbound = moving;
  e.moving_avoidance_outbound_s = moving_avoidance_s;
  e.mean_velocity_outbound_mps = 0.8;
  return e;
}

TaskFinished finished(const std::string& id, const std::string& robot, double pt_s, double tt_s,
                      int fixed_out = 0, int fixed_ret = 0, EndReason end = EndReason::Completed) {
  TaskFinished e;
  e.task_id = id;
  e.robot_id = robot;
  e.partial_time_s = pt_s;
  e.total_time_s = tt_s;
  e.fixed_unknown_outbound = fixed_out;
  e.fixed_unknown_return = fixed_ret;
  e.mean_velocity_mps = 0.8;
  e.end = end;
  return e;
}

// Equal, or both NaN (a term not known: LEARNING with no history).
void same_term(double a, double b, const char* what) {
  if (std::isnan(a) || std::isnan(b)) {
    EXPECT_TRUE(std::isnan(a) && std::isnan(b)) << what << ": " << a << " vs " << b;
    return;
  }
  EXPECT_DOUBLE_EQ(a, b) << what;
}

void expect_same(const Prediction& a, const Prediction& b) {
  EXPECT_EQ(a.mode, b.mode);
  EXPECT_EQ(a.verdict, b.verdict);
  EXPECT_EQ(a.history_count, b.history_count);
  EXPECT_EQ(a.min_history, b.min_history);
  same_term(a.deadline_s, b.deadline_s, "deadline_s");
  same_term(a.cet_s, b.cet_s, "cet_s");
  same_term(a.pat_s, b.pat_s, "pat_s");
  same_term(a.tat_s, b.tat_s, "tat_s");
  same_term(a.tafo_s, b.tafo_s, "tafo_s");
  same_term(a.tafo_formula_s, b.tafo_formula_s, "tafo_formula_s");
  same_term(a.tmo_s, b.tmo_s, "tmo_s");
  same_term(a.auxiliary_correction_s, b.auxiliary_correction_s, "auxiliary_correction_s");
  EXPECT_EQ(a.criterion, b.criterion);
  EXPECT_EQ(a.auxiliary_class, b.auxiliary_class);
  EXPECT_EQ(a.auxiliary_count, b.auxiliary_count);
  EXPECT_EQ(a.reduced, b.reduced);
  same_term(a.remaining_s, b.remaining_s, "remaining_s");
  same_term(a.estimated_return_s, b.estimated_return_s, "estimated_return_s");
  same_term(a.estimated_return_base_s, b.estimated_return_base_s, "estimated_return_base_s");
  same_term(a.slack_s, b.slack_s, "slack_s");
}

class EngineTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ring = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(64);
    ring->set_pattern("%v");
    logger = std::make_shared<spdlog::logger>("engine-test", ring);
    logger->set_level(spdlog::level::debug);
    config.prediction.min_history = 3;
    config.prediction.tmo_per_moving_obstacle_s = 2.0;
    config.environments = {"wh-a"};
    config.summary_min_interval_s = 0.0;  // these tests read each summary at once
    config.clock_s = [this] { return service_clock_s; };
    make_engine();
  }

  void make_engine() {
    engine.reset();
    engine = std::make_unique<PredictionEngine>(store, out, config, logger);
  }

  // One whole task; `started_at_s` keeps tasks in order for the auxiliary criteria.
  void run_task(const std::string& id, double pt_s, double tt_s, int fixed_out = 0,
                int fixed_ret = 0, const RouteKey& r = route()) {
    at_s += 1000.0;
    engine->on_task_started(started(id, "robot-1", 110.0, r, at_s));
    engine->on_goal_reached(goal(id, "robot-1", pt_s, fixed_out));
    engine->on_task_finished(finished(id, "robot-1", pt_s, tt_s, fixed_out, fixed_ret));
  }

  std::string last_log() {
    auto lines = ring->last_formatted(1);
    return lines.empty() ? std::string() : lines.back();
  }

  MemoryHistoryStore memory;
  CountingStore store{memory};
  RecordingOutputSink out;
  EngineConfig config;
  std::shared_ptr<spdlog::sinks::ringbuffer_sink_mt> ring;
  std::shared_ptr<spdlog::logger> logger;
  std::unique_ptr<PredictionEngine> engine;
  double at_s = 1.7e9;
  double service_clock_s = 500.0;  ///< the engine's clock (EngineConfig::clock_s)
};

TEST_F(EngineTest, RejectsAMalformedConfig) {
  EngineConfig bad = config;
  bad.prediction.min_history = 0;
  EXPECT_THROW(PredictionEngine(store, out, bad, logger), std::invalid_argument);
  bad = config;
  bad.matching.tolerance_m = -1.0;
  EXPECT_THROW(PredictionEngine(store, out, bad, logger), std::invalid_argument);
  const std::pair<const char*, double EngineConfig::*> graces[] = {
      {"engine.replaced_grace_s", &EngineConfig::replaced_grace_s},
      {"engine.resumed_goal_grace_s", &EngineConfig::resumed_goal_grace_s}};
  for (const auto& [name, field] : graces) {
    for (double grace : {-1.0, kNaN, kInf}) {
      bad = config;
      bad.*field = grace;
      try {
        PredictionEngine e(store, out, bad, logger);
        FAIL() << "accepted " << name << " " << grace;
      } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
      }
    }
  }
  bad = config;
  bad.auxiliary["wh-a"].enabled = true;  // enabled, kind none
  try {
    PredictionEngine e(store, out, bad, logger);
    FAIL() << "accepted an enabled setting without a criterion";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("engine.auxiliary.wh-a"), std::string::npos) << e.what();
  }
}

TEST_F(EngineTest, LearnsThenPredicts) {
  run_task("t1", 40.0, 100.0);
  run_task("t2", 42.0, 104.0);
  run_task("t3", 41.0, 102.0);
  ASSERT_EQ(out.predictions.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(out.predictions[i].prediction.mode, Mode::Learning);
    EXPECT_EQ(out.predictions[i].prediction.verdict, Verdict::Unknown);
    EXPECT_EQ(out.predictions[i].prediction.history_count, i);
  }
  EXPECT_EQ(memory.history_size("wh-a"), 3);

  engine->on_task_started(started("t4", "robot-1", 110.0));
  engine->on_goal_reached(goal("t4", "robot-1", 41.0));
  ASSERT_EQ(out.predictions.size(), 4u);
  const Prediction& p = out.predictions.back().prediction;
  EXPECT_EQ(p.mode, Mode::Prediction);
  EXPECT_EQ(p.history_count, 3u);
  EXPECT_DOUBLE_EQ(p.pat_s, 41.0);
  EXPECT_DOUBLE_EQ(p.tat_s, 102.0);
  EXPECT_EQ(p.verdict, Verdict::Meet);  // 110 - 41 = 69 >= 102 - 41 = 61
  EXPECT_EQ(out.predictions.back().robot_id, "robot-1");
  EXPECT_EQ(out.predictions.back().environment, "wh-a");
  EXPECT_DOUBLE_EQ(out.predictions.back().made_at_s, 1.7e9 + 41.0);  // start + CET

  engine->on_task_finished(finished("t4", "robot-1", 41.0, 115.0));  // missed it after all
  ASSERT_EQ(out.outcomes.size(), 4u);
  const OutcomeMessage& o = out.outcomes.back();
  EXPECT_EQ(o.mode, Mode::Prediction);
  EXPECT_FALSE(o.deadline_met);
  EXPECT_TRUE(o.has_correctness);
  EXPECT_FALSE(o.prediction_correct);
  EXPECT_TRUE(o.entered_main_history);
  const EnvironmentSummary s = out.last_summary("wh-a");
  EXPECT_EQ(s.tasks_finished, 4u);
  EXPECT_EQ(s.predictions, 1u);
  EXPECT_EQ(s.learning, 3u);
  EXPECT_EQ(s.judged, 1u);
  EXPECT_EQ(s.correct, 0u);
  EXPECT_EQ(s.rejected_messages, 0u);
  EXPECT_EQ(engine->stats().rejected, 0u);
  EXPECT_EQ(engine->tasks_in_flight(), 0u);
  EXPECT_EQ(engine->cached_routes(), 0u);
}

TEST_F(EngineTest, PredictionsEqualTheCoreOnTheSameInputs) {
  run_task("t1", 40.0, 100.0);
  run_task("t2", 44.0, 108.0);
  run_task("t3", 41.5, 101.0);
  struct Case {
    double cet;
    int fixed;
    int moving;
    double moving_avoid;
    double deadline;
  };
  const std::vector<Case> cases = {{41.0, 0, 0, 0.0, 110.0},  {52.0, 1, 0, 0.0, 110.0},
                                   {47.0, 1, 2, 3.5, 110.0},  {45.0, 0, 1, 1.0, 100.0},
                                   {95.0, 2, 0, 0.0, 120.0},  {20.0, 0, 0, 0.0, 30.0}};
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const Case& c = cases[i];
    SCOPED_TRACE(i);
    const std::string id = "p" + std::to_string(i);
    engine->on_task_started(started(id, "robot-" + std::to_string(i), c.deadline));
    engine->on_goal_reached(goal(id, "robot-" + std::to_string(i), c.cet, c.fixed, c.moving,
                                 c.moving_avoid));
    GoalState gs;
    gs.deadline_s = c.deadline;
    gs.current_execution_time_s = c.cet;
    gs.fixed_unknown_outbound = c.fixed;
    gs.moving_unknown_outbound = c.moving;
    gs.moving_avoidance_outbound_s = c.moving_avoid;
    const Prediction expected =
        predict(gs, memory.route_statistics(route(), config.matching), config.prediction);
    expect_same(out.predictions.back().prediction, expected);
  }
}

TEST_F(EngineTest, TheObservedTmoPolicyIsUsed) {
  config.prediction.tmo_policy = TmoPolicy::Observed;
  make_engine();
  run_task("t1", 40.0, 100.0);
  run_task("t2", 40.0, 100.0);
  run_task("t3", 40.0, 100.0);
  engine->on_task_started(started("t4", "robot-1"));
  engine->on_goal_reached(goal("t4", "robot-1", 45.0, 0, 2, 7.5));
  EXPECT_DOUBLE_EQ(out.predictions.back().prediction.tmo_s, 7.5);
}

// Seeds the auxiliary history: three tasks that met one more fixed obstacle on the way
// back than on the way out, one that met the same ones.
class AuxiliaryEngineTest : public EngineTest {
 protected:
  void SetUp() override {
    EngineTest::SetUp();
    run_task("m1", 40.0, 100.0);
    run_task("m2", 40.0, 100.0);
    run_task("m3", 40.0, 100.0);
    // cet 50 with one fixed obstacle: TAFO 10, estimated return 60 + 10 = 70.
    run_task("a1", 50.0, 50.0 + 77.2, 1, 2);  // +1 obstacle, DifTime +7.2
    run_task("a2", 50.0, 50.0 + 70.3, 1, 1);  // same,        DifTime +0.3
    run_task("a3", 50.0, 50.0 + 78.6, 1, 2);  // +1,          DifTime +8.6
    run_task("a4", 50.0, 50.0 + 78.4, 1, 2);  // +1,          DifTime +8.4
    ASSERT_EQ(memory.history_size("wh-a"), 3);
  }

  AuxiliaryCommand command(bool enabled, int latest_n = 4) {
    AuxiliaryCommand c;
    c.environment = "wh-a";
    c.enabled = enabled;
    c.criterion.kind = CriterionKind::LatestN;
    c.criterion.latest_n = latest_n;
    return c;
  }
};

TEST_F(AuxiliaryEngineTest, TheCommandChangesPredictions) {
  engine->on_task_started(started("off", "robot-2", 120.0));
  engine->on_goal_reached(goal("off", "robot-2", 50.0, 1));
  const Prediction off = out.predictions.back().prediction;
  EXPECT_EQ(off.criterion, CriterionKind::None);
  EXPECT_DOUBLE_EQ(off.auxiliary_correction_s, 0.0);
  EXPECT_DOUBLE_EQ(off.estimated_return_s, 70.0);

  engine->on_auxiliary_command(command(true, 4));
  EXPECT_TRUE(engine->auxiliary_setting("wh-a").enabled);
  engine->on_task_started(started("on", "robot-3", 120.0));
  engine->on_goal_reached(goal("on", "robot-3", 50.0, 1));
  const Prediction on = out.predictions.back().prediction;
  EXPECT_EQ(on.criterion, CriterionKind::LatestN);
  EXPECT_EQ(on.auxiliary_class, MajorityClass::More);
  EXPECT_EQ(on.auxiliary_count, 4u);
  EXPECT_NEAR(on.auxiliary_correction_s, (7.2 + 8.6 + 8.4) / 3.0, 1e-9);
  EXPECT_NEAR(on.estimated_return_s, 70.0 + (7.2 + 8.6 + 8.4) / 3.0, 1e-9);

  // The same as the core computes from the store's records.
  AuxiliaryCriterion crit = command(true, 4).criterion;
  GoalState gs;
  gs.deadline_s = 120.0;
  gs.current_execution_time_s = 50.0;
  gs.fixed_unknown_outbound = 1;
  const Prediction expected =
      predict(gs, memory.route_statistics(route(), config.matching), config.prediction,
              apply_majority_rule(memory.auxiliary_records(route(), config.matching, crit)),
              CriterionKind::LatestN);
  expect_same(on, expected);

  engine->on_auxiliary_command(command(false));
  engine->on_task_started(started("off2", "robot-4", 120.0));
  engine->on_goal_reached(goal("off2", "robot-4", 50.0, 1));
  EXPECT_DOUBLE_EQ(out.predictions.back().prediction.auxiliary_correction_s, 0.0);
  EXPECT_EQ(out.predictions.back().prediction.criterion, CriterionKind::None);
}

// With store.auxiliary_max_per_trip K, a command for latest N > K would quietly see only K
// records: it is refused, and the setting stays as it was.
TEST_F(AuxiliaryEngineTest, ACommandForMoreRecordsThanTheStoreKeepsPerTripIsRefused) {
  config.auxiliary_max_per_trip = 3;
  make_engine();
  engine->on_auxiliary_command(command(true, 4));
  EXPECT_EQ(engine->stats().rejected, 1u);
  EXPECT_FALSE(engine->auxiliary_setting("wh-a").enabled);
  engine->on_auxiliary_command(command(true, 3));
  EXPECT_EQ(engine->stats().rejected, 1u);
  EXPECT_TRUE(engine->auxiliary_setting("wh-a").enabled);
  EXPECT_EQ(engine->auxiliary_setting("wh-a").criterion.latest_n, 3);
}

// A retention pass removed records: a route cached for a task in flight is read again, so
// that the next task on it is predicted from the records kept.
TEST_F(AuxiliaryEngineTest, AfterARetentionPassTheCachedRoutesSeeOnlyTheKeptRecords) {
  AuxiliaryCommand all = command(true);
  all.criterion.kind = CriterionKind::All;
  engine->on_auxiliary_command(all);
  engine->on_task_started(started("x", "robot-2", 120.0));  // the route is cached
  AuxiliaryRetention cap;
  cap.max_per_trip = 2;  // keeps a4 (+1, 8.4) and a3 (+1, 8.6)
  ASSERT_EQ(memory.apply_auxiliary_retention(cap), 2);
  EXPECT_EQ(engine->on_auxiliary_history_trimmed(), 1u);
  engine->on_task_started(started("y", "robot-3", 120.0));
  engine->on_goal_reached(goal("y", "robot-3", 50.0, 1));
  const Prediction& p = out.predictions.back().prediction;
  EXPECT_EQ(p.auxiliary_count, 2u);
  EXPECT_EQ(p.auxiliary_class, MajorityClass::More);
  EXPECT_NEAR(p.auxiliary_correction_s, (8.4 + 8.6) / 2.0, 1e-9);
}

TEST_F(AuxiliaryEngineTest, ACommandTakesEffectFromTheNextTaskStarted) {
  // Paper III-A: what a task is predicted from is read when it starts.
  engine->on_task_started(started("before", "robot-2", 120.0));
  engine->on_auxiliary_command(command(true, 1));  // latest only: +8.4
  engine->on_task_started(started("after", "robot-3", 120.0));
  const std::uint64_t before = store.calls();
  engine->on_goal_reached(goal("before", "robot-2", 50.0, 1));
  engine->on_goal_reached(goal("after", "robot-3", 50.0, 1));
  EXPECT_EQ(store.calls(), before + 2);  // record_goal twice, after publishing
  ASSERT_GE(out.predictions.size(), 2u);
  const Prediction& first = out.predictions[out.predictions.size() - 2].prediction;
  const Prediction& second = out.predictions.back().prediction;
  EXPECT_EQ(first.criterion, CriterionKind::None);
  EXPECT_DOUBLE_EQ(first.auxiliary_correction_s, 0.0);
  EXPECT_EQ(second.criterion, CriterionKind::LatestN);
  EXPECT_NEAR(second.auxiliary_correction_s, 8.4, 1e-9);
}

TEST_F(AuxiliaryEngineTest, WithHistoryReadAtGoalACommandReachesTasksInFlightWithoutAStoreCall) {
  config.history_read = HistoryRead::Goal;
  make_engine();
  engine->on_task_started(started("x", "robot-2", 120.0));
  engine->on_auxiliary_command(command(true, 1));  // latest only: +8.4
  const std::uint64_t before = store.calls();
  engine->on_goal_reached(goal("x", "robot-2", 50.0, 1));
  EXPECT_EQ(store.calls(), before + 1);  // record_goal, after publishing
  EXPECT_NEAR(out.predictions.back().prediction.auxiliary_correction_s, 8.4, 1e-9);
}

TEST_F(AuxiliaryEngineTest, AnAuxiliaryRecordOfATaskFinishedMeanwhileDoesNotCount) {
  engine->on_auxiliary_command(command(true, 1));
  const auto at_start =
      memory.auxiliary_records(route(), config.matching, command(true, 1).criterion);
  ASSERT_EQ(at_start.size(), 1u);
  engine->on_task_started(started("late", "robot-9", 120.0));
  at_s += 10.0;
  run_task("a5", 50.0, 50.0 + 69.0, 1, 0);  // -1 obstacle, newest record now
  engine->on_goal_reached(goal("late", "robot-9", 50.0, 1));
  const Prediction& p = out.predictions.back().prediction;
  // The latest record when "late" started was a4 (+1 obstacle), not a5 (-1).
  EXPECT_EQ(at_start[0].task_id, "a4");
  EXPECT_EQ(p.auxiliary_class, MajorityClass::More);
  EXPECT_DOUBLE_EQ(p.auxiliary_correction_s, at_start[0].dif_time_s);
}

TEST_F(AuxiliaryEngineTest, WithHistoryReadAtGoalANewAuxiliaryRecordRefreshesTheCache) {
  config.history_read = HistoryRead::Goal;
  make_engine();
  engine->on_auxiliary_command(command(true, 1));
  engine->on_task_started(started("late", "robot-9", 120.0));  // cached: latest is a4
  at_s += 10.0;
  run_task("a5", 50.0, 50.0 + 69.0, 1, 0);  // -1 obstacle, newest record now
  engine->on_goal_reached(goal("late", "robot-9", 50.0, 1));
  const Prediction& p = out.predictions.back().prediction;
  EXPECT_EQ(p.auxiliary_class, MajorityClass::Fewer);
  const auto records =
      memory.auxiliary_records(route(), config.matching, command(true, 1).criterion);
  ASSERT_EQ(records.size(), 1u);
  EXPECT_EQ(records[0].task_id, "a5");
  EXPECT_DOUBLE_EQ(p.auxiliary_correction_s, records[0].dif_time_s);
}

// The goal path reads nothing from the store: with a store that records goals locally (the
// write-behind journal, memory) its one call, record_goal, comes before the prediction goes
// out; with one that writes through to PostgreSQL, after it.
TEST_F(EngineTest, NoStoreReadOnTheGoalPath) {
  for (bool remote : {false, true}) {
    SCOPED_TRACE(remote ? "store writing through" : "store recording locally");
    store.act_remote(remote);
    run_task("t1" + std::to_string(remote), 40.0, 100.0);
    run_task("t2" + std::to_string(remote), 40.0, 100.0);
    run_task("t3" + std::to_string(remote), 40.0, 100.0, 1, 1);  // an auxiliary record too
    AuxiliaryCommand c;
    c.environment = "wh-a";
    c.enabled = true;
    c.criterion.kind = CriterionKind::All;
    engine->on_auxiliary_command(c);

    std::uint64_t at_publish = 0;
    out.on_prediction = [&](const PredictionMessage&) { at_publish = store.calls(); };
    for (int fixed : {0, 1}) {
      const std::string id = "g" + std::to_string(fixed) + std::to_string(remote);
      engine->on_task_started(started(id, "robot-" + id));
      const std::uint64_t before = store.calls();
      const std::size_t log_before = store.log().size();
      engine->on_goal_reached(goal(id, "robot-" + id, 41.0, fixed));
      EXPECT_EQ(at_publish, before + (remote ? 0 : 1));
      const auto log = store.log();
      ASSERT_EQ(log.size(), log_before + 1);
      EXPECT_EQ(log.back(), "record_goal");
    }
    out.on_prediction = nullptr;
    EXPECT_EQ(engine->stats().cache_misses, 0u);
  }
}

TEST_F(EngineTest, TheHistoryIsReadWhenTheTaskStarts) {
  // Robot A starts on a route with 1 record (return leg 60 s); robot B finishes a task on
  // the same route (return leg 120 s); A reaches its goal. Paper III-A: A is predicted from
  // the 1 record it started with: 115 - 40 >= 100 - 40, slack +15 s, MEET.
  config.prediction.min_history = 1;
  make_engine();
  run_task("first", 40.0, 100.0);
  engine->on_task_started(started("a", "robot-a", 115.0));
  engine->on_task_started(started("b", "robot-b", 200.0));
  engine->on_goal_reached(goal("b", "robot-b", 40.0));
  engine->on_task_finished(finished("b", "robot-b", 40.0, 160.0));
  ASSERT_EQ(memory.route_statistics(route(), config.matching)->count, 2u);
  engine->on_goal_reached(goal("a", "robot-a", 40.0));
  const Prediction& p = out.predictions.back().prediction;
  EXPECT_EQ(out.predictions.back().task_id, "a");
  EXPECT_EQ(p.history_count, 1u);
  EXPECT_DOUBLE_EQ(p.tat_s, 100.0);
  EXPECT_NEAR(p.slack_s, 15.0, 1e-9);
  EXPECT_EQ(p.verdict, Verdict::Meet);
}

TEST_F(EngineTest, ARestartedEnginePredictsFromTheSnapshotTheTaskStartedWith) {
  config.prediction.min_history = 1;
  make_engine();
  run_task("first", 40.0, 100.0);
  engine->on_task_started(started("a", "robot-a", 115.0));
  engine->on_task_started(started("b", "robot-b", 200.0));
  engine->on_goal_reached(goal("b", "robot-b", 40.0));
  engine->on_task_finished(finished("b", "robot-b", 40.0, 160.0));
  make_engine();  // as after a kill -9 between A's start and its goal
  ASSERT_TRUE(memory.task("a")->snapshot);
  engine->on_goal_reached(goal("a", "robot-a", 40.0));
  const Prediction& p = out.predictions.back().prediction;
  EXPECT_EQ(p.history_count, 1u);
  EXPECT_NEAR(p.slack_s, 15.0, 1e-9);
}

// A prediction is in the store before anyone sees it: a service killed right after the
// publication would otherwise come back without it (the robot's goal already acknowledged,
// so never delivered again), and book the task with no prediction while the fleet holds one.
// Stored first, a kill before the publication is repaired: the restarted engine publishes
// what it stored.
TEST_F(EngineTest, APredictionIsStoredBeforeItIsPublishedAndARestartPublishesIt) {
  config.prediction.min_history = 1;
  make_engine();
  run_task("first", 40.0, 100.0);
  engine->on_task_started(started("a", "robot-a", 115.0));
  bool stored_when_published = false;
  out.on_prediction = [&](const PredictionMessage& m) {
    const std::optional<TaskRow> row = memory.task(m.task_id);
    stored_when_published = row && row->prediction && row->prediction->verdict == m.prediction.verdict;
  };
  engine->on_goal_reached(goal("a", "robot-a", 40.0));
  out.on_prediction = nullptr;
  EXPECT_TRUE(stored_when_published);
  const Prediction published = out.predictions.back().prediction;
  // Killed after storing, before or while publishing: the restart publishes it again.
  out.predictions.clear();
  make_engine();
  ASSERT_EQ(out.predictions.size(), 1u);
  EXPECT_EQ(out.predictions.back().task_id, "a");
  expect_same(out.predictions.back().prediction, published);
}

// A hot standby taking over: the old leader published predictions its last writes did not
// bring to the store. The new leader keeps those (the fleet acted on them): for a goal it
// receives again, and for a task whose goal went to the old leader only (acknowledged, never
// delivered again), booked with the old leader's prediction instead of none.
TEST_F(EngineTest, ATakeoverKeepsThePredictionsTheOldLeaderPublished) {
  config.prediction.min_history = 1;
  make_engine();
  run_task("first", 40.0, 100.0);
  engine->on_task_started(started("a", "robot-a", 115.0));
  engine->on_task_started(started("b", "robot-b", 115.0));
  std::map<std::string, PredictionMessage> led;
  for (const char* id : {"a", "b"}) {
    PredictionMessage m;
    m.task_id = id;
    m.robot_id = std::string("robot-") + id;
    m.environment = "wh-a";
    m.prediction.mode = Mode::Prediction;
    m.prediction.verdict = Verdict::Miss;  // the engine here would say meet (slack 15 s)
    m.prediction.history_count = 99;       // more records than this store holds
    m.made_at_s = 1.7e9 + 40.0;
    led[id] = m;
  }
  config.leader_prediction = [&led](const std::string& id) -> std::optional<PredictionMessage> {
    auto it = led.find(id);
    if (it == led.end()) return std::nullopt;
    return it->second;
  };
  make_engine();  // the new leader, resuming a and b from the store
  engine->on_goal_reached(goal("a", "robot-a", 40.0));
  ASSERT_TRUE(memory.task("a")->prediction);
  EXPECT_EQ(memory.task("a")->prediction->history_count, 99u);
  EXPECT_EQ(memory.task("a")->prediction->verdict, Verdict::Miss);
  EXPECT_EQ(out.predictions.back().prediction.history_count, 99u);
  engine->on_task_finished(finished("b", "robot-b", 40.0, 100.0));
  const std::optional<TaskRow> b = memory.task("b");
  ASSERT_TRUE(b && b->result);
  ASSERT_TRUE(b->prediction);
  EXPECT_EQ(b->prediction->history_count, 99u);
  ASSERT_TRUE(b->prediction_correct);
  EXPECT_FALSE(*b->prediction_correct);  // it said miss; 100 s met the 115 s deadline
  ASSERT_TRUE(b->goal);
  EXPECT_NEAR(b->goal->cet_s, 40.0, 1e-6);
  // A task the old leader never predicted is predicted as always.
  engine->on_task_started(started("c", "robot-c", 115.0));
  engine->on_goal_reached(goal("c", "robot-c", 40.0));
  EXPECT_EQ(memory.task("c")->prediction->history_count, 2u);  // "first" and b
}

TEST_F(EngineTest, TaskAcceptedSaysWhatTheServiceExpectsAtTheStart) {
  config.prediction.min_history = 2;
  make_engine();
  engine->on_task_started(started("none", "robot-n", 115.0));
  ASSERT_EQ(out.accepted.size(), 1u);
  const TaskAcceptedMessage& empty = out.accepted.back();
  EXPECT_EQ(empty.task_id, "none");
  EXPECT_EQ(empty.robot_id, "robot-n");
  EXPECT_EQ(empty.environment, "wh-a");
  EXPECT_EQ(empty.mode, Mode::Learning);
  EXPECT_EQ(empty.history_count, 0u);
  EXPECT_EQ(empty.min_history, 2u);
  EXPECT_TRUE(std::isnan(empty.pat_s));
  EXPECT_TRUE(std::isnan(empty.tat_s));
  EXPECT_TRUE(std::isnan(empty.expected_total_s));
  EXPECT_DOUBLE_EQ(empty.deadline_s, 115.0);

  run_task("r1", 40.0, 100.0);
  run_task("r2", 44.0, 110.0);
  out.accepted.clear();
  engine->on_task_started(started("full", "robot-f", 120.0));
  ASSERT_EQ(out.accepted.size(), 1u);
  const TaskAcceptedMessage& full = out.accepted.back();
  EXPECT_EQ(full.mode, Mode::Prediction);
  EXPECT_EQ(full.history_count, 2u);
  EXPECT_DOUBLE_EQ(full.pat_s, 42.0);
  EXPECT_DOUBLE_EQ(full.tat_s, 105.0);
  EXPECT_DOUBLE_EQ(full.expected_total_s, 105.0);
  EXPECT_EQ(full.criterion, CriterionKind::None);
  // A repeated TaskStarted (the agent missed the acknowledgement) is acknowledged again.
  engine->on_task_started(started("full", "robot-f", 120.0));
  ASSERT_EQ(out.accepted.size(), 2u);
  EXPECT_EQ(out.accepted.back().history_count, 2u);
}

TEST_F(EngineTest, WithHistoryReadAtGoalAFinishedTaskRefreshesTheCacheOfItsRoute) {
  config.history_read = HistoryRead::Goal;
  config.prediction.min_history = 1;
  make_engine();
  engine->on_task_started(started("a", "robot-a"));
  engine->on_task_started(started("b", "robot-b"));
  engine->on_goal_reached(goal("a", "robot-a", 40.0));
  EXPECT_EQ(out.predictions.back().prediction.mode, Mode::Learning);
  engine->on_task_finished(finished("a", "robot-a", 40.0, 100.0));
  const std::uint64_t before = store.calls();
  engine->on_goal_reached(goal("b", "robot-b", 40.0));
  EXPECT_EQ(store.calls(), before + 1);
  EXPECT_EQ(out.predictions.back().prediction.mode, Mode::Prediction);
  EXPECT_EQ(out.predictions.back().prediction.history_count, 1u);
  EXPECT_DOUBLE_EQ(out.predictions.back().prediction.tat_s, 100.0);
}

TEST_F(EngineTest, WithHistoryReadAtGoalAnEvictionByCapacityRefreshesOtherRoutes) {
  config.history_read = HistoryRead::Goal;
  Environment env;
  env.id = "wh-a";
  env.history_capacity = 2;
  memory.put_environment(env);
  config.prediction.min_history = 1;
  make_engine();
  run_task("a1", 40.0, 100.0, 0, 0, route("shelf-A"));
  run_task("a2", 42.0, 104.0, 0, 0, route("shelf-A"));
  engine->on_task_started(started("a3", "robot-a", 110.0, route("shelf-A")));  // cached: 2
  run_task("b1", 30.0, 60.0, 0, 0, route("shelf-B"));  // evicts a1
  engine->on_goal_reached(goal("a3", "robot-a", 41.0));
  const auto truth = memory.route_statistics(route("shelf-A"), config.matching);
  ASSERT_TRUE(truth);
  EXPECT_EQ(truth->count, 1u);
  EXPECT_EQ(out.predictions.back().prediction.history_count, truth->count);
  EXPECT_DOUBLE_EQ(out.predictions.back().prediction.tat_s, truth->tat_s);
}

TEST_F(EngineTest, ReplayedEventsAreAppliedOnce) {
  const TaskStarted s = started("t1", "robot-1");
  const GoalReached g = goal("t1", "robot-1", 40.0);
  const TaskFinished f = finished("t1", "robot-1", 40.0, 100.0);
  engine->on_task_started(s);
  engine->on_task_started(s);
  engine->on_goal_reached(g);
  engine->on_goal_reached(g);
  engine->on_task_started(s);
  engine->on_task_finished(f);
  engine->on_task_finished(f);
  engine->on_goal_reached(g);
  engine->on_task_started(s);
  EXPECT_EQ(out.predictions.size(), 1u);
  EXPECT_EQ(out.outcomes.size(), 1u);
  EXPECT_EQ(memory.history_size("wh-a"), 1);
  EXPECT_EQ(engine->stats().duplicates, 6u);
  EXPECT_EQ(engine->stats().rejected, 0u);
  EXPECT_EQ(memory.summary("wh-a").tasks_started, 1u);

  // After a restart the ended task is only in the store: still recognised.
  make_engine();
  engine->on_task_started(s);
  engine->on_goal_reached(g);
  engine->on_task_finished(f);
  EXPECT_EQ(out.predictions.size(), 1u);
  EXPECT_EQ(memory.history_size("wh-a"), 1);
  EXPECT_EQ(engine->stats().duplicates, 3u);
  EXPECT_EQ(engine->stats().rejected, 0u);
}

TEST_F(EngineTest, ASecondDifferentGoalIsRejectedAndNotPublished) {
  engine->on_task_started(started("t1", "robot-1"));
  engine->on_goal_reached(goal("t1", "robot-1", 40.0));
  engine->on_goal_reached(goal("t1", "robot-1", 47.0));
  EXPECT_EQ(out.predictions.size(), 1u);
  EXPECT_DOUBLE_EQ(out.predictions[0].prediction.cet_s, 40.0);
  EXPECT_EQ(engine->stats().rejected, 1u);
  EXPECT_NE(last_log().find("field=cet_s"), std::string::npos) << last_log();
}

TEST_F(EngineTest, AShardResumesOnlyTheTasksOfItsOwnEnvironments) {
  engine->on_task_started(started("a", "robot-a"));  // in wh-a
  config.environments = {"wh-a", "wh-b"};
  config.owned_environments = {"wh-b"};  // another instance's store holds wh-a's task
  make_engine();
  EXPECT_EQ(engine->tasks_in_flight(), 0u);
  EXPECT_EQ(engine->stats().resumed, 0u);
  config.owned_environments = {"wh-a"};
  make_engine();
  EXPECT_EQ(engine->tasks_in_flight(), 1u);
  EXPECT_EQ(engine->stats().resumed, 1u);
}

TEST_F(EngineTest, ARestartedEngineResumesTasksInFlight) {
  run_task("h1", 40.0, 100.0);
  run_task("h2", 40.0, 100.0);
  run_task("h3", 40.0, 100.0);
  engine->on_task_started(started("a", "robot-a"));
  engine->on_goal_reached(goal("a", "robot-a", 41.0));
  engine->on_task_started(started("b", "robot-b"));
  const PredictionMessage before = out.predictions.back();
  const std::size_t published = out.predictions.size();

  make_engine();  // the old engine is gone; the store remains
  EXPECT_EQ(engine->tasks_in_flight(), 2u);
  EXPECT_EQ(engine->stats().resumed, 2u);
  ASSERT_EQ(out.predictions.size(), published + 1);  // "a" republished, unchanged
  EXPECT_EQ(out.predictions.back().task_id, "a");
  expect_same(out.predictions.back().prediction, before.prediction);

  engine->on_goal_reached(goal("a", "robot-a", 41.0));  // replay: ignored
  EXPECT_EQ(out.predictions.size(), published + 1);
  const std::uint64_t calls = store.calls();
  engine->on_goal_reached(goal("b", "robot-b", 43.0));
  EXPECT_EQ(store.calls(), calls + 1);  // the resumed route is cached too
  EXPECT_EQ(out.predictions.back().prediction.mode, Mode::Prediction);
  engine->on_task_finished(finished("a", "robot-a", 41.0, 101.0));
  engine->on_task_finished(finished("b", "robot-b", 43.0, 104.0));
  EXPECT_EQ(memory.history_size("wh-a"), 5);
  EXPECT_EQ(engine->tasks_in_flight(), 0u);
  EXPECT_EQ(engine->stats().rejected, 0u);
  const OutcomeMessage& oa = out.outcomes[out.outcomes.size() - 2];
  EXPECT_EQ(oa.task_id, "a");
  EXPECT_EQ(oa.mode, Mode::Prediction);
  EXPECT_TRUE(oa.has_correctness);

  make_engine();
  EXPECT_EQ(engine->tasks_in_flight(), 0u);
}

TEST_F(EngineTest, AGoalMissedWhileNoEngineRanDoesNotLoseTheHistoryRecord) {
  engine->on_task_started(started("t1", "robot-1"));
  make_engine();  // the goal_reached is sent while no engine listens
  engine->on_task_finished(finished("t1", "robot-1", 40.0, 100.0));
  EXPECT_EQ(engine->stats().rejected, 0u);
  // It waits for its goal (which may come later on its topic), then is booked without it.
  EXPECT_EQ(memory.task("t1")->state, TaskState::Started);
  EXPECT_TRUE(out.outcomes.empty());
  service_clock_s += config.resumed_goal_grace_s / 2;
  engine->expire_replaced();
  EXPECT_TRUE(out.outcomes.empty());
  service_clock_s += config.resumed_goal_grace_s / 2;
  engine->expire_replaced();
  EXPECT_EQ(engine->stats().rejected, 0u);
  bool missed = false;
  for (const std::string& line : ring->last_formatted()) {
    missed = missed ||
             line == "event=goal_missed task=t1 reason=\"no goal_reached within 5 s of its "
                     "finish (reached while the service was down); booked without a "
                     "prediction\"\n";
  }
  EXPECT_TRUE(missed);
  EXPECT_EQ(memory.task("t1")->state, TaskState::Finished);
  EXPECT_EQ(memory.history_size("wh-a"), 1);
  ASSERT_EQ(out.outcomes.size(), 1u);
  EXPECT_FALSE(out.outcomes[0].has_correctness);
  EXPECT_TRUE(out.predictions.empty());
  // Without a restart the same order is still an error.
  engine->on_task_started(started("t2", "robot-1"));
  engine->on_task_finished(finished("t2", "robot-1", 40.0, 100.0));
  EXPECT_EQ(engine->stats().rejected, 1u);
}

// A restarted service receives each robot's latest events again, but on three topics: a
// resumed task's finish may come before its goal. The goal is then still predicted, and the
// task booked with that prediction (not "goal_missed", and the goal not refused).
TEST_F(EngineTest, AResumedTasksFinishThatCameBeforeItsGoalWaitsForItAndIsBookedWithIt) {
  config.prediction.min_history = 1;
  make_engine();
  run_task("first", 40.0, 100.0);
  engine->on_task_started(started("a", "robot-a", 115.0));
  make_engine();  // killed before a's goal; restarted
  const std::size_t outcomes = out.outcomes.size();
  const std::size_t predictions = out.predictions.size();
  engine->on_task_finished(finished("a", "robot-a", 40.0, 100.0));
  EXPECT_EQ(out.outcomes.size(), outcomes);
  EXPECT_EQ(engine->tasks_in_flight(), 1u);
  EXPECT_EQ(last_log(),
            "event=finish_waits_for_goal task=a wait_s=5 (resumed before its goal; the goal's "
            "topic may deliver it later)\n");
  service_clock_s += config.resumed_goal_grace_s / 2;
  engine->expire_replaced();
  EXPECT_EQ(out.outcomes.size(), outcomes);
  engine->on_goal_reached(goal("a", "robot-a", 40.0));
  ASSERT_EQ(out.predictions.size(), predictions + 1);
  EXPECT_EQ(out.predictions.back().task_id, "a");
  EXPECT_EQ(out.predictions.back().prediction.mode, Mode::Prediction);
  ASSERT_EQ(out.outcomes.size(), outcomes + 1);
  EXPECT_EQ(out.outcomes.back().task_id, "a");
  EXPECT_TRUE(out.outcomes.back().has_correctness);
  const std::optional<TaskRow> row = memory.task("a");
  ASSERT_TRUE(row && row->result && row->prediction);
  EXPECT_EQ(row->state, TaskState::Finished);
  EXPECT_EQ(engine->stats().rejected, 0u);
  EXPECT_EQ(engine->tasks_in_flight(), 0u);
  // Past the wait, nothing more is booked.
  service_clock_s += config.resumed_goal_grace_s;
  engine->expire_replaced();
  EXPECT_EQ(out.outcomes.size(), outcomes + 1);
  EXPECT_EQ(memory.history_size("wh-a"), 2);
}

TEST_F(EngineTest, AFinishWaitingForItsGoalIsBookedNotAbandonedWhenItsAgentIsLost) {
  engine->on_task_started(started("t1", "robot-1"));
  make_engine();
  engine->on_task_finished(finished("t1", "robot-1", 40.0, 100.0));
  EXPECT_TRUE(out.outcomes.empty());
  engine->on_agent_lost("robot-1");
  ASSERT_EQ(out.outcomes.size(), 1u);
  EXPECT_EQ(out.outcomes[0].end, EndReason::Completed);
  EXPECT_EQ(memory.task("t1")->state, TaskState::Finished);
  EXPECT_EQ(memory.history_size("wh-a"), 1);
}

TEST_F(EngineTest, WithNoResumedGoalGraceAResumedTasksFinishIsBookedAtOnce) {
  config.resumed_goal_grace_s = 0.0;
  engine->on_task_started(started("t1", "robot-1"));
  make_engine();
  engine->on_task_finished(finished("t1", "robot-1", 40.0, 100.0));
  ASSERT_EQ(out.outcomes.size(), 1u);
  EXPECT_FALSE(out.outcomes[0].has_correctness);
  EXPECT_EQ(memory.task("t1")->state, TaskState::Finished);
}

TEST_F(EngineTest, AnAgentLostAbandonsItsTasks) {
  engine->on_task_started(started("t1", "robot-1"));
  engine->on_goal_reached(goal("t1", "robot-1", 40.0));
  engine->on_task_started(started("t2", "robot-2"));
  engine->on_agent_lost("robot-1");
  ASSERT_TRUE(memory.task("t1"));
  EXPECT_EQ(memory.task("t1")->state, TaskState::Abandoned);
  EXPECT_EQ(memory.task("t2")->state, TaskState::Started);
  ASSERT_EQ(out.outcomes.size(), 1u);
  EXPECT_EQ(out.outcomes[0].task_id, "t1");
  EXPECT_EQ(out.outcomes[0].end, EndReason::Abandoned);
  EXPECT_FALSE(out.outcomes[0].entered_main_history);
  EXPECT_EQ(out.last_summary("wh-a").abandoned, 1u);
  EXPECT_EQ(engine->tasks_in_flight(), 1u);
  // A late end of the abandoned task changes nothing.
  engine->on_task_finished(finished("t1", "robot-1", 40.0, 100.0));
  EXPECT_EQ(memory.history_size("wh-a"), 0);
  EXPECT_EQ(engine->stats().rejected, 0u);
  engine->on_agent_lost("robot-unknown");
  EXPECT_EQ(engine->tasks_in_flight(), 1u);
}

TaskProgress progress(const std::string& id, const std::string& robot, double elapsed_s) {
  TaskProgress p;
  p.task_id = id;
  p.robot_id = robot;
  p.pose = Point{5.0, 2.0};
  p.leg = Leg::Outbound;
  p.elapsed_s = elapsed_s;
  return p;
}

TEST_F(EngineTest, AStartThatOvertookThePreviousFinishDoesNotAbandonThePreviousTask) {
  const double t0 = 1.7e9;
  engine->on_task_started(started("t1", "robot-1", 110.0, route(), t0));
  engine->on_goal_reached(goal("t1", "robot-1", 40.0));
  // t1 ended at t0 + 100; its TaskFinished is still being repaired when t2 starts.
  engine->on_task_started(started("t2", "robot-1", 110.0, route(), t0 + 101.0));
  engine->on_progress(progress("t2", "robot-1", 1.0));
  EXPECT_EQ(engine->tasks_in_flight(), 2u);
  EXPECT_EQ(memory.task("t1")->state, TaskState::AtGoal);
  EXPECT_TRUE(out.outcomes.empty());

  engine->on_task_finished(finished("t1", "robot-1", 40.0, 100.0));
  ASSERT_EQ(out.outcomes.size(), 1u);
  EXPECT_EQ(out.outcomes[0].task_id, "t1");
  EXPECT_EQ(out.outcomes[0].end, EndReason::Completed);
  EXPECT_TRUE(out.outcomes[0].deadline_met);
  EXPECT_TRUE(out.outcomes[0].entered_main_history);
  EXPECT_EQ(memory.task("t1")->state, TaskState::Finished);
  EXPECT_EQ(memory.history_size("wh-a"), 1);
  EXPECT_EQ(engine->stats().abandoned, 0u);
  EXPECT_EQ(engine->stats().duplicates, 0u);

  // t2 goes on as the robot's only task.
  engine->on_goal_reached(goal("t2", "robot-1", 42.0));
  engine->on_task_finished(finished("t2", "robot-1", 42.0, 99.0));
  EXPECT_EQ(memory.history_size("wh-a"), 2);
  EXPECT_EQ(engine->tasks_in_flight(), 0u);
  EXPECT_EQ(engine->stats().rejected, 0u);
}

TEST_F(EngineTest, AReplacedTaskWhoseFinishNeverComesIsAbandonedAfterTheGrace) {
  const double t0 = 1.7e9;
  const double grace = config.replaced_grace_s;
  ASSERT_GT(grace, 1.0);
  engine->on_task_started(started("t1", "robot-1", 110.0, route(), t0));
  engine->on_goal_reached(goal("t1", "robot-1", 40.0));
  engine->on_task_started(started("t2", "robot-1", 110.0, route(), t0 + 101.0));
  engine->on_progress(progress("t2", "robot-1", grace - 1.0));
  EXPECT_EQ(engine->tasks_in_flight(), 2u);
  EXPECT_TRUE(out.outcomes.empty());
  // A sample of t1 itself does not count against it.
  engine->on_progress(progress("t1", "robot-1", 101.0 + grace + 1.0));
  EXPECT_EQ(engine->tasks_in_flight(), 2u);

  service_clock_s += grace;  // the service's clock: grace over as well
  engine->on_progress(progress("t2", "robot-1", grace));  // the robot's clock: grace over
  EXPECT_EQ(engine->tasks_in_flight(), 1u);
  EXPECT_EQ(memory.task("t1")->state, TaskState::Abandoned);
  EXPECT_EQ(memory.task("t2")->state, TaskState::Started);
  ASSERT_EQ(out.outcomes.size(), 1u);
  EXPECT_EQ(out.outcomes[0].task_id, "t1");
  EXPECT_EQ(out.outcomes[0].end, EndReason::Abandoned);
  EXPECT_EQ(out.outcomes[0].mode, Mode::Learning);
  EXPECT_EQ(engine->stats().abandoned, 1u);
  EXPECT_EQ(out.last_summary("wh-a").abandoned, 1u);
  // Its finish after all: too late, nothing changes.
  engine->on_task_finished(finished("t1", "robot-1", 40.0, 100.0));
  EXPECT_EQ(memory.history_size("wh-a"), 0);
  EXPECT_EQ(out.outcomes.size(), 1u);
}

TEST_F(EngineTest, AReplacedTaskWaitsTheGraceOnTheServicesClockTooWhenTheRobotsClockRunsAhead) {
  // A robot fed from a file: its clock runs 100 s per task while the events arrive within
  // milliseconds, and the previous task's finish is still being repaired on its topic.
  const double t0 = 1.7e9;
  engine->on_task_started(started("t1", "robot-1", 110.0, route(), t0));
  engine->on_goal_reached(goal("t1", "robot-1", 40.0));
  engine->on_task_started(started("t2", "robot-1", 110.0, route(), t0 + 100.0));
  engine->on_progress(progress("t2", "robot-1", 50.0));  // far past the grace, robot time
  engine->on_goal_reached(goal("t2", "robot-1", 40.0));
  EXPECT_EQ(engine->tasks_in_flight(), 2u);
  EXPECT_EQ(memory.task("t1")->state, TaskState::AtGoal);
  engine->expire_replaced();
  EXPECT_EQ(memory.task("t1")->state, TaskState::AtGoal);
  service_clock_s += config.replaced_grace_s / 2;
  engine->on_task_finished(finished("t1", "robot-1", 40.0, 100.0));  // repaired, in time
  EXPECT_EQ(memory.task("t1")->state, TaskState::Finished);
  EXPECT_EQ(engine->stats().abandoned, 0u);
  EXPECT_EQ(memory.history_size("wh-a"), 1);
}

TEST_F(EngineTest, AReplacedTaskOfARobotThatSendsNothingMoreEndsWhenTheServicesGraceIsOver) {
  const double t0 = 1.7e9;
  engine->on_task_started(started("t1", "robot-1", 110.0, route(), t0));
  engine->on_task_started(started("t2", "robot-1", 110.0, route(), t0 + 100.0));
  engine->on_progress(progress("t2", "robot-1", 50.0));
  engine->expire_replaced();
  EXPECT_EQ(memory.task("t1")->state, TaskState::Started);
  service_clock_s += config.replaced_grace_s;
  engine->expire_replaced();  // nothing came from the robot: the sweep ends it
  EXPECT_EQ(memory.task("t1")->state, TaskState::Abandoned);
  EXPECT_EQ(memory.task("t2")->state, TaskState::Started);
  EXPECT_EQ(engine->tasks_in_flight(), 1u);
}

TEST_F(EngineTest, TheNextTaskFinishingEndsTheWaitForTheReplacedOne) {
  // The robot's finishes come in order: t2's finish here means t1's was lost.
  const double t0 = 1.7e9;
  engine->on_task_started(started("t1", "robot-1", 110.0, route(), t0));
  engine->on_task_started(started("t2", "robot-1", 110.0, route(), t0 + 50.0));
  engine->on_task_finished(finished("t2", "robot-1", 0.5, 1.0, 0, 0, EndReason::Cancelled));
  EXPECT_EQ(engine->tasks_in_flight(), 0u);
  EXPECT_EQ(memory.task("t1")->state, TaskState::Abandoned);
  ASSERT_EQ(out.outcomes.size(), 2u);
  EXPECT_EQ(out.outcomes[0].task_id, "t2");
  EXPECT_EQ(out.outcomes[1].task_id, "t1");
  EXPECT_EQ(out.outcomes[1].end, EndReason::Abandoned);
}

TEST_F(EngineTest, AReplacedTaskWithAHeldFinishStillWaitsForItsGoal) {
  const double t0 = 1.7e9;
  engine->on_task_started(started("t1", "robot-1", 110.0, route(), t0));
  engine->on_task_finished(finished("t1", "robot-1", 40.0, 100.0));  // held: no goal yet
  engine->on_task_started(started("t2", "robot-1", 110.0, route(), t0 + 101.0));
  engine->on_task_finished(finished("t2", "robot-1", 0.5, 1.0, 0, 0, EndReason::Cancelled));
  EXPECT_EQ(memory.task("t1")->state, TaskState::Started);
  engine->on_goal_reached(goal("t1", "robot-1", 40.0));
  EXPECT_EQ(memory.task("t1")->state, TaskState::Finished);
  EXPECT_EQ(memory.history_size("wh-a"), 1);
  EXPECT_EQ(engine->stats().abandoned, 0u);
}

TEST_F(EngineTest, ARestartedEngineStillWaitsForAReplacedTasksFinish) {
  const double t0 = 1.7e9;
  engine->on_task_started(started("t1", "robot-1", 110.0, route(), t0));
  engine->on_goal_reached(goal("t1", "robot-1", 40.0));
  engine->on_task_started(started("t2", "robot-1", 110.0, route(), t0 + 101.0));
  make_engine();
  EXPECT_EQ(engine->tasks_in_flight(), 2u);
  engine->on_task_finished(finished("t1", "robot-1", 40.0, 100.0));
  EXPECT_EQ(memory.task("t1")->state, TaskState::Finished);
  EXPECT_EQ(memory.history_size("wh-a"), 1);
  // And the grace still runs: a third task of the robot is the last one left.
  engine->on_task_started(started("t3", "robot-1", 110.0, route(), t0 + 200.0));
  service_clock_s += config.replaced_grace_s;
  engine->on_progress(progress("t3", "robot-1", config.replaced_grace_s));
  EXPECT_EQ(memory.task("t2")->state, TaskState::Abandoned);
  EXPECT_EQ(engine->tasks_in_flight(), 1u);
}

TEST_F(EngineTest, WithNoGraceANewTaskOfTheSameRobotAbandonsTheOldOneAtOnce) {
  config.replaced_grace_s = 0.0;
  make_engine();
  engine->on_task_started(started("t1", "robot-1"));
  engine->on_task_started(started("t2", "robot-1"));
  EXPECT_EQ(memory.task("t1")->state, TaskState::Abandoned);
  EXPECT_EQ(engine->tasks_in_flight(), 1u);
}

TEST_F(EngineTest, AReplayedFinishRepublishesTheStoredOutcome) {
  run_task("h1", 40.0, 100.0);
  run_task("h2", 40.0, 100.0);
  run_task("h3", 40.0, 100.0);
  at_s += 1000.0;
  const TaskStarted s = started("t4", "robot-1", 110.0, route(), at_s);
  const GoalReached g = goal("t4", "robot-1", 44.0);
  const TaskFinished f = finished("t4", "robot-1", 44.0, 104.0);
  engine->on_task_started(s);
  engine->on_goal_reached(g);
  ASSERT_EQ(out.predictions.back().task_id, "t4");
  const Prediction prediction = out.predictions.back().prediction;
  ASSERT_EQ(prediction.mode, Mode::Prediction);
  // Killed between the finish's commit and the outcome's publication.
  out.on_outcome = [](const OutcomeMessage&) { throw std::runtime_error("killed"); };
  engine->on_task_finished(f);
  ASSERT_EQ(memory.task("t4")->state, TaskState::Finished);
  const std::size_t before = out.outcomes.size();
  out.on_outcome = nullptr;

  make_engine();  // the agent's writer replays the task's latest events
  engine->on_task_started(s);
  engine->on_goal_reached(g);
  engine->on_task_finished(f);
  engine->on_task_finished(f);
  ASSERT_EQ(out.outcomes.size(), before + 1);
  const OutcomeMessage& o = out.outcomes.back();
  EXPECT_EQ(o.task_id, "t4");
  EXPECT_EQ(o.robot_id, "robot-1");
  EXPECT_EQ(o.environment, "wh-a");
  EXPECT_EQ(o.end, EndReason::Completed);
  EXPECT_EQ(o.mode, Mode::Prediction);
  EXPECT_EQ(o.verdict, prediction.verdict);
  EXPECT_TRUE(o.deadline_met);
  EXPECT_TRUE(o.has_correctness);
  EXPECT_EQ(o.prediction_correct, prediction.verdict == Verdict::Meet);
  EXPECT_DOUBLE_EQ(o.deadline_s, 110.0);
  EXPECT_DOUBLE_EQ(o.total_time_s, 104.0);
  EXPECT_TRUE(o.entered_main_history);
  EXPECT_FALSE(o.entered_auxiliary_history);
  EXPECT_EQ(memory.history_size("wh-a"), 4);
  EXPECT_EQ(engine->stats().rejected, 0u);
  EXPECT_EQ(out.predictions.size(), 4u);

  // Published by this engine: a further replay is only a duplicate.
  make_engine();
  engine->on_task_finished(f);
  EXPECT_EQ(out.outcomes.size(), before + 2);  // a new engine cannot know it went out
  engine->on_task_finished(f);
  EXPECT_EQ(out.outcomes.size(), before + 2);
}

TEST_F(EngineTest, AFinishWhoseOutcomeCouldNotBePublishedIsPublishedOnItsRedelivery) {
  engine->on_task_started(started("t1", "robot-1"));
  engine->on_goal_reached(goal("t1", "robot-1", 40.0));
  out.on_outcome = [](const OutcomeMessage&) { throw std::runtime_error("writer gone"); };
  engine->on_task_finished(finished("t1", "robot-1", 40.0, 100.0));
  out.on_outcome = nullptr;
  EXPECT_TRUE(out.outcomes.empty());
  engine->on_task_finished(finished("t1", "robot-1", 40.0, 100.0));
  ASSERT_EQ(out.outcomes.size(), 1u);
  EXPECT_EQ(out.outcomes[0].task_id, "t1");
  EXPECT_EQ(memory.history_size("wh-a"), 1);
  engine->on_task_finished(finished("t1", "robot-1", 40.0, 100.0));
  EXPECT_EQ(out.outcomes.size(), 1u);
}

TEST_F(EngineTest, CancelledAndAbortedTasksEndWithoutAGoal) {
  engine->on_task_started(started("c", "robot-1"));
  engine->on_task_finished(finished("c", "robot-1", 12.0, 12.0, 0, 0, EndReason::Cancelled));
  engine->on_task_started(started("d", "robot-2"));
  engine->on_goal_reached(goal("d", "robot-2", 40.0));
  engine->on_task_finished(finished("d", "robot-2", 40.0, 70.0, 0, 0, EndReason::Aborted));
  EXPECT_EQ(engine->stats().rejected, 0u);
  EXPECT_EQ(memory.history_size("wh-a"), 0);
  ASSERT_EQ(out.outcomes.size(), 2u);
  EXPECT_EQ(out.outcomes[0].end, EndReason::Cancelled);
  EXPECT_EQ(out.outcomes[1].end, EndReason::Aborted);
  EXPECT_FALSE(out.outcomes[1].has_correctness);
}

TEST_F(EngineTest, AnEstimateRequestGetsTheRouteStatistics) {
  run_task("t1", 40.0, 100.0);
  run_task("t2", 44.0, 104.0);
  EstimateRequest r;
  r.request_id = "q1";
  r.route = route();
  engine->on_estimate_request(r);
  r.request_id = "q2";
  r.route = route("nowhere");
  engine->on_estimate_request(r);
  ASSERT_EQ(out.estimates.size(), 2u);
  EXPECT_EQ(out.estimates[0].request_id, "q1");
  EXPECT_EQ(out.estimates[0].statistics.count, 2u);
  EXPECT_DOUBLE_EQ(out.estimates[0].statistics.pat_s, 42.0);
  EXPECT_DOUBLE_EQ(out.estimates[0].statistics.tat_s, 102.0);
  EXPECT_EQ(out.estimates[1].statistics.count, 0u);
}

TEST_F(EngineTest, AFinishBeforeItsGoalIsRejectedAndHeld) {
  engine->on_task_started(started("t1", "robot-1"));
  engine->on_task_finished(finished("t1", "robot-1", 40.0, 100.0));
  EXPECT_EQ(engine->stats().rejected, 1u);
  EXPECT_NE(last_log().find("field=order"), std::string::npos) << last_log();
  EXPECT_EQ(memory.task("t1")->state, TaskState::Started);
  EXPECT_EQ(out.last_summary("wh-a").rejected_messages, 1u);
  // The goal arrives after all: predicted, then the held finish is applied.
  engine->on_goal_reached(goal("t1", "robot-1", 40.0));
  EXPECT_EQ(memory.task("t1")->state, TaskState::Finished);
  EXPECT_EQ(memory.history_size("wh-a"), 1);
  EXPECT_EQ(engine->stats().recovered, 1u);
  EXPECT_EQ(out.predictions.size(), 1u);
  // It was early, not bad: no longer counted as rejected.
  EXPECT_EQ(engine->stats().rejected, 0u);
  EXPECT_EQ(out.last_summary("wh-a").rejected_messages, 0u);
}

TEST_F(EngineTest, EventsThatOvertookTheirStartAreRecovered) {
  engine->on_goal_reached(goal("t1", "robot-1", 40.0));
  engine->on_task_finished(finished("t1", "robot-1", 40.0, 100.0));
  EXPECT_EQ(engine->rejected(kUnattributed), 2u);
  engine->on_task_started(started("t1", "robot-1"));
  EXPECT_EQ(engine->stats().recovered, 2u);
  EXPECT_EQ(out.predictions.size(), 1u);
  EXPECT_EQ(memory.task("t1")->state, TaskState::Finished);
  EXPECT_EQ(engine->rejected(kUnattributed), 0u);
  EXPECT_EQ(engine->stats().rejected, 0u);
}

TEST_F(EngineTest, AHeldEventThatIsNeverFollowedStaysRejected) {
  engine->on_goal_reached(goal("ghost", "robot-9", 40.0));
  engine->on_goal_reached(goal("early", "robot-1", 40.0));
  EXPECT_EQ(engine->rejected(kUnattributed), 2u);
  engine->on_task_started(started("early", "robot-1"));  // only this one comes
  EXPECT_EQ(engine->stats().recovered, 1u);
  EXPECT_EQ(engine->rejected(kUnattributed), 1u);
  EXPECT_EQ(engine->stats().rejected, 1u);
}

// ---- bad input -------------------------------------------------------------------------

struct BadCase {
  const char* name;
  std::function<void(PredictionEngine&)> send;
  const char* task;         // as the log line must name it
  const char* field;        // as the log line must name it
  const char* environment;  // where it is counted
};

TEST_F(EngineTest, EachBadInputIsRejectedLoggedAndCounted) {
  engine->on_task_started(started("open", "robot-1"));
  engine->on_task_started(started("at-goal", "robot-2"));
  engine->on_goal_reached(goal("at-goal", "robot-2", 40.0));
  const std::string long_id(65, 'x');

  const std::vector<BadCase> cases = {
      {"goal of an unknown task", [](PredictionEngine& e) { e.on_goal_reached(goal("ghost", "robot-9", 40.0)); },
       "ghost", "task_id", kUnattributed},
      {"finish of an unknown task",
       [](PredictionEngine& e) { e.on_task_finished(finished("ghost2", "robot-9", 40.0, 90.0)); },
       "ghost2", "task_id", kUnattributed},
      {"completed before its goal",
       [](PredictionEngine& e) { e.on_task_finished(finished("open", "robot-1", 40.0, 90.0)); },
       "open", "order", "wh-a"},
      {"NaN cet", [](PredictionEngine& e) { e.on_goal_reached(goal("open", "robot-1", kNaN)); },
       "open", "cet_s", "wh-a"},
      {"negative cet", [](PredictionEngine& e) { e.on_goal_reached(goal("open", "robot-1", -1.0)); },
       "open", "cet_s", "wh-a"},
      {"infinite cet", [](PredictionEngine& e) { e.on_goal_reached(goal("open", "robot-1", kInf)); },
       "open", "cet_s", "wh-a"},
      {"negative obstacle count",
       [](PredictionEngine& e) { e.on_goal_reached(goal("open", "robot-1", 40.0, -1)); }, "open",
       "fixed_unknown_outbound", "wh-a"},
      {"NaN avoidance time",
       [](PredictionEngine& e) { e.on_goal_reached(goal("open", "robot-1", 40.0, 0, 1, kNaN)); },
       "open", "moving_avoidance_outbound_s", "wh-a"},
      {"goal from another robot",
       [](PredictionEngine& e) { e.on_goal_reached(goal("open", "robot-7", 40.0)); }, "open",
       "robot_id", "wh-a"},
      {"second goal with other values",
       [](PredictionEngine& e) { e.on_goal_reached(goal("at-goal", "robot-2", 41.0)); }, "at-goal",
       "cet_s", "wh-a"},
      {"deadline 0", [](PredictionEngine& e) { e.on_task_started(started("d0", "robot-3", 0.0)); },
       "d0", "deadline_s", "wh-a"},
      {"negative deadline",
       [](PredictionEngine& e) { e.on_task_started(started("dn", "robot-3", -5.0)); }, "dn",
       "deadline_s", "wh-a"},
      {"infinite deadline",
       [](PredictionEngine& e) { e.on_task_started(started("di", "robot-3", kInf)); }, "di",
       "deadline_s", "wh-a"},
      {"NaN deadline", [](PredictionEngine& e) { e.on_task_started(started("dnan", "robot-3", kNaN)); },
       "dnan", "deadline_s", "wh-a"},
      {"NaN start time",
       [](PredictionEngine& e) { e.on_task_started(started("sn", "robot-3", 100.0, route(), kNaN)); },
       "sn", "started_at_s", "wh-a"},
      {"start time beyond any calendar (UB in to_local_time)",
       [](PredictionEngine& e) { e.on_task_started(started("sb", "robot-3", 100.0, route(), 1e300)); },
       "sb", "started_at_s", "wh-a"},
      {"empty task id", [](PredictionEngine& e) { e.on_task_started(started("", "robot-3")); }, "",
       "task_id", "wh-a"},
      {"empty robot id", [](PredictionEngine& e) { e.on_task_started(started("er", "")); }, "er",
       "robot_id", "wh-a"},
      {"over-long task id",
       [long_id](PredictionEngine& e) { e.on_task_started(started(long_id, "robot-3")); },
       "xxxxxxxx", "task_id", "wh-a"},
      {"over-long environment",
       [long_id](PredictionEngine& e) {
         e.on_task_started(started("le", "robot-3", 100.0, route("shelf-3", long_id)));
       },
       "le", "route.environment", kUnattributed},
      {"deadline 0 in an environment never used",
       [](PredictionEngine& e) {
         e.on_task_started(started("nw", "robot-3", 0.0, route("shelf-3", "brand-new")));
       },
       "nw", "deadline_s", kUnattributed},
      {"empty environment",
       [](PredictionEngine& e) { e.on_task_started(started("ee", "robot-3", 100.0, route("shelf-3", ""))); },
       "ee", "route.environment", kUnattributed},
      {"over-long station name",
       [long_id](PredictionEngine& e) { e.on_task_started(started("ls", "robot-3", 100.0, route(long_id))); },
       "ls", "route.goal.name", "wh-a"},
      {"station without name or finite position",
       [](PredictionEngine& e) {
         RouteKey r = route();
         r.home = Station{"", Point{kNaN, 0.0}};
         e.on_task_started(started("sp", "robot-3", 100.0, r));
       },
       "sp", "route.home", "wh-a"},
      {"NaN known obstacle",
       [](PredictionEngine& e) {
         TaskStarted s = started("ko", "robot-3");
         s.known_obstacles.push_back(Point{kNaN, 1.0});
         e.on_task_started(s);
       },
       "ko", "known_obstacles", "wh-a"},
      {"partial time above total",
       [](PredictionEngine& e) { e.on_task_finished(finished("at-goal", "robot-2", 50.0, 40.0)); },
       "at-goal", "partial_time_s", "wh-a"},
      {"negative total time",
       [](PredictionEngine& e) { e.on_task_finished(finished("at-goal", "robot-2", 0.0, -3.0)); },
       "at-goal", "total_time_s", "wh-a"},
      {"NaN velocity",
       [](PredictionEngine& e) {
         TaskFinished f = finished("at-goal", "robot-2", 40.0, 100.0);
         f.mean_velocity_mps = kNaN;
         e.on_task_finished(f);
       },
       "at-goal", "mean_velocity_mps", "wh-a"},
      {"negative return count",
       [](PredictionEngine& e) { e.on_task_finished(finished("at-goal", "robot-2", 40.0, 100.0, 0, -2)); },
       "at-goal", "fixed_unknown_return", "wh-a"},
      {"NaN pose",
       [](PredictionEngine& e) {
         TaskProgress p;
         p.task_id = "open";
         p.robot_id = "robot-1";
         p.pose = Point{kNaN, 0.0};
         e.on_progress(p);
       },
       "open", "pose", "wh-a"},
      {"progress beyond the leg",
       [](PredictionEngine& e) {
         TaskProgress p;
         p.task_id = "open";
         p.robot_id = "robot-1";
         p.leg_progress = 1.5;
         e.on_progress(p);
       },
       "open", "leg_progress", "wh-a"},
      {"NaN progress",
       [](PredictionEngine& e) {
         TaskProgress p;
         p.task_id = "open";
         p.robot_id = "robot-1";
         p.leg_progress = kNaN;
         e.on_progress(p);
       },
       "open", "leg_progress", "wh-a"},
      {"auxiliary on without a criterion",
       [](PredictionEngine& e) {
         AuxiliaryCommand c;
         c.environment = "wh-a";
         c.enabled = true;
         e.on_auxiliary_command(c);
       },
       "", "criterion.kind", "wh-a"},
      {"auxiliary latest 0",
       [](PredictionEngine& e) {
         AuxiliaryCommand c;
         c.environment = "wh-a";
         c.enabled = true;
         c.criterion.kind = CriterionKind::LatestN;
         c.criterion.latest_n = 0;
         e.on_auxiliary_command(c);
       },
       "", "criterion", "wh-a"},
      {"estimate without request id",
       [](PredictionEngine& e) {
         EstimateRequest r;
         r.route = route();
         e.on_estimate_request(r);
       },
       "", "request_id", "wh-a"},
  };

  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.name);
    const std::uint64_t total = engine->stats().rejected;
    const std::uint64_t here = engine->rejected(c.environment);
    const std::size_t predictions = out.predictions.size();
    const std::size_t summaries = out.summaries.size();
    c.send(*engine);
    EXPECT_EQ(engine->stats().rejected, total + 1);
    EXPECT_EQ(engine->rejected(c.environment), here + 1);
    EXPECT_EQ(out.predictions.size(), predictions);
    ASSERT_EQ(out.summaries.size(), summaries + 1);
    EXPECT_EQ(out.summaries.back().environment, c.environment);
    EXPECT_EQ(out.summaries.back().rejected_messages, here + 1);
    const std::string line = last_log();
    EXPECT_NE(line.find("event=rejected"), std::string::npos) << line;
    EXPECT_NE(line.find(std::string("task=\"") + c.task), std::string::npos) << line;
    EXPECT_NE(line.find(std::string("field=") + c.field + " "), std::string::npos) << line;
  }
  EXPECT_FALSE(engine->auxiliary_setting("wh-a").enabled);
  EXPECT_EQ(memory.history_size("wh-a"), 0);
  EXPECT_FALSE(memory.environment("brand-new")) << "bad input created an environment";

  // And it keeps going.
  engine->on_task_finished(finished("at-goal", "robot-2", 40.0, 100.0));
  EXPECT_EQ(memory.task("at-goal")->state, TaskState::Finished);
  EXPECT_EQ(memory.history_size("wh-a"), 1);
  const EnvironmentSummary s = out.last_summary("wh-a");
  EXPECT_EQ(s.rejected_messages, engine->rejected("wh-a"));
  EXPECT_EQ(s.tasks_finished, 1u);
}


// Finite but impossible values: each is refused at the wire with what was wrong and counted,
// never handed to the store (where 1e308 overflowed the route's statistics for good).
struct ImplausibleCase {
  const char* name;
  std::function<void(PredictionEngine&)> send;
  const char* task;
  const char* field;
  const char* reason;  // part of the log line's reason
};

TEST_F(EngineTest, ImplausibleValuesAreRejectedWithWhatWasWrongAndCounted) {
  engine->on_task_started(started("open", "robot-1"));
  engine->on_task_started(started("at-goal", "robot-2"));
  engine->on_goal_reached(goal("at-goal", "robot-2", 40.0));
  const std::vector<ImplausibleCase> cases = {
      {"total time 1e308",
       [](PredictionEngine& e) { e.on_task_finished(finished("at-goal", "robot-2", 40.0, 1e308)); },
       "at-goal", "total_time_s", "must be <= 1000000 s, got 1e+308"},
      {"partial time 1e13",
       [](PredictionEngine& e) { e.on_task_finished(finished("at-goal", "robot-2", 1e13, 1e13)); },
       "at-goal", "partial_time_s", "must be <= 1000000 s, got 1e+13"},
      {"start time 1e13 (milliseconds)",
       [](PredictionEngine& e) { e.on_task_started(started("ms", "robot-3", 110.0, route(), 1e13)); },
       "ms", "started_at_s", "must be <= 1e+11 s since the Unix epoch, got 1e+13"},
      {"deadline 1e13",
       [](PredictionEngine& e) { e.on_task_started(started("dl", "robot-3", 1e13)); }, "dl",
       "deadline_s", "must be <= 1000000 s, got 1e+13"},
      {"station at 1e300",
       [](PredictionEngine& e) {
         RouteKey r = route();
         r.goal.position = Point{1e300, 0.0};
         e.on_task_started(started("far", "robot-3", 110.0, r));
       },
       "far", "route.goal", "coordinates must be within +-100000 m, got (1e+300, 0)"},
      {"known obstacle at 1e300",
       [](PredictionEngine& e) {
         TaskStarted s = started("ko", "robot-3");
         s.known_obstacles.push_back(Point{0.0, -1e300});
         e.on_task_started(s);
       },
       "ko", "known_obstacles", "coordinates must be within +-100000 m"},
      {"300 known obstacles",
       [](PredictionEngine& e) {
         TaskStarted s = started("many", "robot-3");
         s.known_obstacles.assign(300, Point{1.0, 1.0});
         e.on_task_started(s);
       },
       "many", "known_obstacles", "must be <= 256, got 300"},
      {"cet 1e13", [](PredictionEngine& e) { e.on_goal_reached(goal("open", "robot-1", 1e13)); },
       "open", "cet_s", "must be <= 1000000 s, got 1e+13"},
      {"10000 obstacles met",
       [](PredictionEngine& e) { e.on_goal_reached(goal("open", "robot-1", 40.0, 10000)); }, "open",
       "fixed_unknown_outbound", "must be <= 256, got 10000"},
      {"velocity 1000 m/s",
       [](PredictionEngine& e) {
         TaskFinished f = finished("at-goal", "robot-2", 40.0, 100.0);
         f.mean_velocity_mps = 1000.0;
         e.on_task_finished(f);
       },
       "at-goal", "mean_velocity_mps", "must be <= 20 m/s, got 1000"},
      {"pose at 1e300",
       [](PredictionEngine& e) {
         TaskProgress p;
         p.task_id = "open";
         p.robot_id = "robot-1";
         p.pose = Point{1e300, 1e300};
         e.on_progress(p);
       },
       "open", "pose", "coordinates must be within +-100000 m"},
      {"elapsed 1e13",
       [](PredictionEngine& e) {
         TaskProgress p;
         p.task_id = "open";
         p.robot_id = "robot-1";
         p.elapsed_s = 1e13;
         e.on_progress(p);
       },
       "open", "elapsed_s", "must be <= 1000000 s, got 1e+13"},
      {"estimate for a station at 1e300",
       [](PredictionEngine& e) {
         EstimateRequest r;
         r.request_id = "q1";
         r.route = route();
         r.route.home.position = Point{0.0, 1e300};
         e.on_estimate_request(r);
       },
       "q1", "route.home", "coordinates must be within +-100000 m"},
  };
  for (const ImplausibleCase& c : cases) {
    SCOPED_TRACE(c.name);
    const std::uint64_t total = engine->stats().rejected;
    c.send(*engine);
    EXPECT_EQ(engine->stats().rejected, total + 1);
    const std::string line = last_log();
    EXPECT_NE(line.find("event=rejected"), std::string::npos) << line;
    EXPECT_NE(line.find(std::string("task=\"") + c.task + "\""), std::string::npos) << line;
    EXPECT_NE(line.find(std::string("field=") + c.field + " "), std::string::npos) << line;
    EXPECT_NE(line.find(c.reason), std::string::npos) << line;
  }
  EXPECT_EQ(out.last_summary("wh-a").rejected_messages, engine->rejected("wh-a"));
  EXPECT_EQ(memory.history_size("wh-a"), 0);
  // The task stays usable, and a plausible finish is taken.
  engine->on_task_finished(finished("at-goal", "robot-2", 40.0, 100.0));
  EXPECT_EQ(memory.history_size("wh-a"), 1);
}


TEST_F(EngineTest, PlausibilityBoundsAreConfigurable) {
  config.plausibility.max_time_s = 1e8;
  make_engine();
  engine->on_task_started(started("long", "robot-1", 5e7));
  EXPECT_EQ(engine->stats().rejected, 0u);
  config.plausibility.max_time_s = 0.0;
  EXPECT_THROW(validate_config(config), std::invalid_argument);
}

}  // namespace
}  // namespace punctual

namespace punctual {
namespace {

// True when `line` is one line with no control character (no terminal escape, no line break).
bool plain_line(const std::string& line) {
  for (unsigned char c : line) {
    if (c < 0x20 || c == 0x7f) return false;
  }
  return true;
}

std::size_t count_containing(const std::vector<std::string>& lines, const std::string& what) {
  std::size_t n = 0;
  for (const std::string& l : lines) n += l.find(what) != std::string::npos ? 1 : 0;
  return n;
}

// Sums the counts of "event=rejected_suppressed ... count=K" lines.
std::uint64_t suppressed_total(const std::vector<std::string>& lines) {
  std::uint64_t total = 0;
  for (const std::string& l : lines) {
    if (l.find("event=rejected_suppressed") == std::string::npos) continue;
    const auto at = l.find(" count=");
    if (at != std::string::npos) total += std::stoull(l.substr(at + 7));
  }
  return total;
}

class EngineFloodTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ring = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(200000);
    ring->set_pattern("%v");
    logger = std::make_shared<spdlog::logger>("engine-flood", ring);
    logger->set_level(spdlog::level::info);
    config.prediction.min_history = 3;
  }

  // The lines logged, each without the sink's end of line.
  std::vector<std::string> lines() {
    std::vector<std::string> l = ring->last_formatted();
    for (std::string& line : l) {
      if (!line.empty() && line.back() == '\n') line.pop_back();
    }
    return l;
  }

  MemoryHistoryStore memory;
  RecordingOutputSink out;
  EngineConfig config;
  std::shared_ptr<spdlog::sinks::ringbuffer_sink_mt> ring;
  std::shared_ptr<spdlog::logger> logger;
};

TEST_F(EngineFloodTest, AFloodOfRejectionsLogsAndPublishesABoundedAmountWithExactCounts) {
  config.summary_min_interval_s = 0.2;
  config.rejection_log_per_s = 5;
  PredictionEngine engine(memory, out, config, logger);
  engine.add_environment("wh-a");
  const std::size_t flood = 20000;
  const auto start = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < flood; ++i) {
    engine.on_task_started(started("bad-" + std::to_string(i), "robot-1", kNaN));
  }
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(engine.rejected("wh-a"), flood);
  // The last summary after the burst carries the exact count, and comes by itself.
  ASSERT_TRUE(out.wait_for([&] {
    return !out.summaries.empty() && out.summaries.back().rejected_messages == flood;
  })) << "no final summary with every rejection counted";
  // Every suppressed warning is reported in a "suppressed" line once its second is over.
  const std::uint64_t want = flood;
  for (int i = 0; i < 400; ++i) {
    const auto l = lines();
    if (count_containing(l, "event=rejected ") + suppressed_total(l) >= want) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const auto l = lines();
  const std::size_t warned = count_containing(l, "event=rejected ");
  EXPECT_EQ(warned + suppressed_total(l), flood)
      << "every rejection logged or counted as suppressed";
  const double seconds = elapsed_s + 2.0;
  EXPECT_LE(warned, static_cast<std::size_t>(5 * (seconds + 1))) << warned << " warning lines";
  EXPECT_LE(l.size(), static_cast<std::size_t>(10 * (seconds + 1) + 10)) << l.size() << " lines";
  std::size_t summaries = 0;
  {
    std::lock_guard<std::mutex> lock(out.mutex);
    summaries = out.summaries.size();
  }
  EXPECT_LE(summaries, static_cast<std::size_t>(seconds / 0.2 + 3)) << summaries << " summaries";
  std::printf("%zu rejections in %.2f s: %zu warning lines, %zu lines in all, %zu summaries\n",
              flood, elapsed_s, warned, l.size(), summaries);
  for (const std::string& line : l) {
    if (line.find("event=rejected_suppressed") == std::string::npos) continue;
    EXPECT_NE(line.find("field=deadline_s"), std::string::npos) << line;
  }
}

TEST_F(EngineFloodTest, ATaskIdWithControlCharactersNeverBreaksALogLine) {
  config.summary_min_interval_s = 0.0;
  config.accept_unknown_environments = true;  // the environment's name is hostile too
  logger->set_level(spdlog::level::debug);
  PredictionEngine engine(memory, out, config, logger);
  const std::string id = "t\"1\nevent=forged \x1b[2J\x1b]0;x\x07\xff";
  const std::string robot = "r\x1b[2J\"";
  RouteKey r = route();
  r.environment = "wh\n\x1b[2J";
  engine.on_task_started(started(id, robot, 110.0, r));
  engine.on_goal_reached(goal(id, robot, 40.0));
  engine.on_task_finished(finished(id, robot, 40.0, 100.0));
  engine.on_task_finished(finished(id, robot, 40.0, 100.0));     // a replay
  engine.on_goal_reached(goal(id + "\n", robot, kNaN));          // rejected
  engine.on_task_started(started(id + "\r", robot, -1.0, r));     // rejected
  engine.on_agent_lost(robot);
  EXPECT_EQ(engine.stats().finished, 1u);
  const auto l = lines();
  ASSERT_GE(l.size(), 4u);
  for (const std::string& line : l) EXPECT_TRUE(plain_line(line)) << line;
  EXPECT_EQ(count_containing(l, "event=forged"), count_containing(l, "\\nevent=forged"));
  EXPECT_GE(count_containing(l, "t\\\"1\\nevent=forged \\x1b[2J"), 2u);
}

}  // namespace
}  // namespace punctual
