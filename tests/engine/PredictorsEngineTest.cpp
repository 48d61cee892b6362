// The predictors beside the paper's formula, in the engine: the probability predictor, the
// automatic auxiliary mechanism and the early warning. Expected values come from the core
// functions on the same inputs.
#include <punctual/engine/PredictionEngine.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>

#include <punctual/core/Matching.hpp>
#include <punctual/core/Predictors.hpp>
#include <punctual/store/MemoryHistoryStore.hpp>

#include "EngineTestSupport.hpp"

namespace punctual {
namespace {

using test::CountingStore;
using test::RecordingOutputSink;

constexpr const char* kEnv = "wh-p";
const Point kHome{0.0, 0.0};
const Point kGoal{30.0, 12.0};

RouteKey route() {
  RouteKey r;
  r.environment = kEnv;
  r.home = Station{"dock-1", kHome};
  r.goal = Station{"shelf-3", kGoal};
  r.obstacle_signature = obstacle_signature({});
  return r;
}

GoalState goal_state(double deadline_s, double cet_s, int fixed = 0, int moving = 0,
                     double moving_avoidance_s = 0.0) {
  GoalState g;
  g.deadline_s = deadline_s;
  g.current_execution_time_s = cet_s;
  g.fixed_unknown_outbound = fixed;
  g.moving_unknown_outbound = moving;
  g.moving_avoidance_outbound_s = moving_avoidance_s;
  return g;
}

class PredictorsEngineTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ring = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(256);
    ring->set_pattern("%v");
    logger = std::make_shared<spdlog::logger>("predictors-test", ring);
    logger->set_level(spdlog::level::debug);
    config.prediction.min_history = 3;
    config.environments = {"wh-p"};
  }

  void make_engine() {
    engine.reset();
    engine = std::make_unique<PredictionEngine>(store, out, config, logger);
  }

  void start(const std::string& id, const std::string& robot, double deadline_s) {
    at_s += 1000.0;
    TaskStarted e;
    e.task_id = id;
    e.robot_id = robot;
    e.route = route();
    e.deadline_s = deadline_s;
    e.started_at_s = at_s;
    engine->on_task_started(e);
  }

  void goal(const std::string& id, const std::string& robot, const GoalState& g) {
    GoalReached e;
    e.task_id = id;
    e.robot_id = robot;
    e.cet_s = g.current_execution_time_s;
    e.fixed_unknown_outbound = g.fixed_unknown_outbound;
    e.moving_unknown_outbound = g.moving_unknown_outbound;
    e.moving_avoidance_outbound_s = g.moving_avoidance_outbound_s;
    e.mean_velocity_outbound_mps = 0.8;
    engine->on_goal_reached(e);
  }

  void finish(const std::string& id, const std::string& robot, double pt_s, double tt_s,
              int fixed_out = 0, int fixed_ret = 0) {
    TaskFinished e;
    e.task_id = id;
    e.robot_id = robot;
    e.partial_time_s = pt_s;
    e.total_time_s = tt_s;
    e.fixed_unknown_outbound = fixed_out;
    e.fixed_unknown_return = fixed_ret;
    e.mean_velocity_mps = 0.8;
    engine->on_task_finished(e);
  }

  // A whole task of robot-1: start, goal at `pt_s`, home at `tt_s`.
  void run(const std::string& id, double pt_s, double tt_s, int fixed_out = 0, int fixed_ret = 0,
           double deadline_s = 110.0) {
    start(id, "robot-1", deadline_s);
    goal(id, "robot-1", goal_state(deadline_s, pt_s, fixed_out));
    finish(id, "robot-1", pt_s, tt_s, fixed_out, fixed_ret);
  }

  // A history with a spread, and a return leg correlated with the way out.
  void seed_history() {
    run("h1", 40.0, 100.0);
    run("h2", 44.0, 108.0);
    run("h3", 41.5, 101.0);
    run("h4", 38.0, 96.5);
    run("h5", 42.5, 104.0);
  }

  std::vector<std::string> logs() { return ring->last_formatted(256); }
  std::size_t count_logs(const std::string& text) {
    const auto lines = logs();
    return static_cast<std::size_t>(std::count_if(
        lines.begin(), lines.end(),
        [&](const std::string& l) { return l.find(text) != std::string::npos; }));
  }

  MemoryHistoryStore memory;
  CountingStore store{memory};
  RecordingOutputSink out;
  EngineConfig config;
  std::shared_ptr<spdlog::sinks::ringbuffer_sink_mt> ring;
  std::shared_ptr<spdlog::logger> logger;
  std::unique_ptr<PredictionEngine> engine;
  double at_s = 1.7e9;
};

struct GoalCase {
  double deadline_s;
  double cet_s;
  int fixed;
  int moving;
  double moving_avoidance_s;
};

const std::vector<GoalCase> kGoalCases = {
    {110.0, 41.0, 0, 0, 0.0}, {104.0, 42.0, 0, 0, 0.0}, {103.0, 42.0, 0, 0, 0.0},
    {108.0, 46.0, 0, 0, 0.0}, {112.0, 50.0, 1, 0, 0.0}, {120.0, 47.0, 1, 2, 3.5},
    {100.0, 45.0, 0, 1, 1.0}, {130.0, 95.0, 2, 0, 0.0}, {101.5, 39.0, 0, 0, 0.0},
};

// ---- the paper stays the default ------------------------------------------------------

TEST_F(PredictorsEngineTest, TheDefaultConfigGivesExactlyThePapersVerdicts) {
  make_engine();
  // LEARNING with 0 and 1 records: no P(miss) (-1).
  run("l1", 40.0, 100.0);
  run("l2", 44.0, 108.0);
  ASSERT_EQ(out.predictions.size(), 2u);
  for (const auto& m : out.predictions) {
    EXPECT_EQ(m.prediction.mode, Mode::Learning);
    EXPECT_LT(m.prediction.miss_probability, 0.0);
    EXPECT_EQ(m.prediction.predictor, 0);
  }
  run("l3", 41.5, 101.0);  // 2 records behind it: P(miss) published, still LEARNING
  EXPECT_EQ(out.predictions.back().prediction.mode, Mode::Learning);
  EXPECT_EQ(out.predictions.back().prediction.verdict, Verdict::Unknown);
  EXPECT_GE(out.predictions.back().prediction.miss_probability, 0.0);
  run("l4", 38.0, 96.5);
  run("l5", 42.5, 104.0);

  const auto stats = memory.route_statistics(route(), config.matching);
  ASSERT_TRUE(stats);
  for (std::size_t i = 0; i < kGoalCases.size(); ++i) {
    SCOPED_TRACE(i);
    const GoalCase& c = kGoalCases[i];
    const std::string id = "p" + std::to_string(i);
    const std::string robot = "robot-p" + std::to_string(i);
    const GoalState g = goal_state(c.deadline_s, c.cet_s, c.fixed, c.moving, c.moving_avoidance_s);
    start(id, robot, c.deadline_s);
    goal(id, robot, g);
    const Prediction& got = out.predictions.back().prediction;
    const Prediction paper = predict(g, stats, config.prediction);
    EXPECT_EQ(got.mode, Mode::Prediction);
    EXPECT_EQ(got.verdict, paper.verdict);
    EXPECT_EQ(got.formula_verdict, paper.verdict);
    EXPECT_EQ(got.predictor, static_cast<std::uint8_t>(PredictorKind::PaperFormula));
    EXPECT_DOUBLE_EQ(got.slack_s, paper.slack_s);
    EXPECT_DOUBLE_EQ(got.estimated_return_s, paper.estimated_return_s);
    const MissRisk risk = miss_probability_at_goal(g, &*stats, paper, ProbabilityConfig{});
    ASSERT_TRUE(risk.valid);
    EXPECT_DOUBLE_EQ(got.miss_probability, risk.probability);
  }
}

// ---- the probability predictor --------------------------------------------------------

TEST_F(PredictorsEngineTest, TheProbabilityPredictorDecidesAndTheFormulaIsStillPublished) {
  config.predictor = PredictorKind::MissProbability;
  config.probability.risk_threshold = 0.2;
  config.probability.obstacle_sigma_s = 3.0;
  make_engine();
  seed_history();
  // LEARNING: the formula's rule (not enough history) decides, whoever is configured.
  EXPECT_EQ(out.predictions[0].prediction.verdict, Verdict::Unknown);
  EXPECT_EQ(out.predictions[0].prediction.predictor, 0);

  const auto stats = memory.route_statistics(route(), config.matching);
  ASSERT_TRUE(stats);
  std::size_t disagreements = 0;
  std::size_t misses = 0;
  for (std::size_t i = 0; i < kGoalCases.size(); ++i) {
    SCOPED_TRACE(i);
    const GoalCase& c = kGoalCases[i];
    const std::string id = "q" + std::to_string(i);
    const std::string robot = "robot-q" + std::to_string(i);
    const GoalState g = goal_state(c.deadline_s, c.cet_s, c.fixed, c.moving, c.moving_avoidance_s);
    start(id, robot, c.deadline_s);
    goal(id, robot, g);
    const Prediction& got = out.predictions.back().prediction;
    const Prediction paper = predict(g, stats, config.prediction);
    const MissRisk risk = miss_probability_at_goal(g, &*stats, paper, config.probability);
    ASSERT_TRUE(risk.valid);
    EXPECT_EQ(got.formula_verdict, paper.verdict);  // the formula, unchanged
    EXPECT_DOUBLE_EQ(got.slack_s, paper.slack_s);
    EXPECT_DOUBLE_EQ(got.miss_probability, risk.probability);
    EXPECT_EQ(got.predictor, static_cast<std::uint8_t>(PredictorKind::MissProbability));
    EXPECT_EQ(got.verdict, risk.probability >= 0.2 ? Verdict::Miss : Verdict::Meet)
        << "P(miss) " << risk.probability;
    if (got.verdict != got.formula_verdict) ++disagreements;
    if (got.verdict == Verdict::Miss) ++misses;
  }
  // The cases straddle the threshold, and the verdict follows P(miss), not the formula.
  EXPECT_GE(disagreements, 1u);
  EXPECT_GE(misses, 1u);
  EXPECT_LT(misses, kGoalCases.size());
}

// ---- configuration --------------------------------------------------------------------

TEST_F(PredictorsEngineTest, BadSettingsAreRejectedWithTheFieldNamed) {
  const auto error_of = [&](const EngineConfig& c) -> std::string {
    try {
      PredictionEngine e(store, out, c, logger);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "(accepted)";
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  struct Case {
    std::function<void(EngineConfig&)> change;
    const char* field;
  };
  const std::vector<Case> cases = {
      {[](EngineConfig& c) { c.predictor = static_cast<PredictorKind>(7); }, "engine.predictor"},
      {[](EngineConfig& c) { c.probability.risk_threshold = 1.0; },
       "engine.probability.risk_threshold"},
      {[nan](EngineConfig& c) { c.probability.risk_threshold = nan; },
       "engine.probability.risk_threshold"},
      {[](EngineConfig& c) { c.probability.min_sigma_s = 0.0; }, "engine.probability.min_sigma_s"},
      {[](EngineConfig& c) { c.probability.obstacle_sigma_s = -1.0; },
       "engine.probability.obstacle_sigma_s"},
      {[](EngineConfig& c) {
         c.predictor = PredictorKind::MissProbability;
         c.prediction.min_history = 1;
       },
       "engine.prediction.min_history"},
      {[](EngineConfig& c) { c.early_warning.risk_threshold = 0.0; },
       "engine.early_warning.risk_threshold"},
      {[](EngineConfig& c) { c.early_warning.min_interval_s = -1.0; },
       "engine.early_warning.min_interval_s"},
      {[nan](EngineConfig& c) { c.early_warning.min_interval_s = nan; },
       "engine.early_warning.min_interval_s"},
      {[](EngineConfig& c) {
         c.auxiliary[kEnv].mode = AuxiliaryMode::Auto;
         c.auxiliary[kEnv].enabled = true;
       },
       "engine.auxiliary.wh-p.enabled"},
      {[](EngineConfig& c) {
         c.auxiliary[kEnv].mode = AuxiliaryMode::Auto;
         c.auxiliary[kEnv].automatic.window = 0;
       },
       "engine.auxiliary.wh-p.auto.window"},
      {[](EngineConfig& c) {
         c.auxiliary[kEnv].mode = AuxiliaryMode::Auto;
         c.auxiliary[kEnv].automatic.window = 2;
         c.auxiliary[kEnv].automatic.enable_after_wrong = 3;
       },
       "engine.auxiliary.wh-p.auto.enable_after_wrong"},
      {[](EngineConfig& c) {
         c.auxiliary[kEnv].mode = AuxiliaryMode::Auto;
         c.auxiliary[kEnv].automatic.candidates = {AuxiliaryCriterion{}};
       },
       "engine.auxiliary.wh-p.auto.candidates[0].criterion"},
      {[](EngineConfig& c) {
         AuxiliaryCriterion bad;
         bad.kind = CriterionKind::LatestN;
         bad.latest_n = 0;
         c.auxiliary[kEnv].mode = AuxiliaryMode::Auto;
         c.auxiliary[kEnv].automatic.candidates = {bad};
       },
       "engine.auxiliary.wh-p.auto.candidates[0]"},
      {[](EngineConfig& c) { c.auxiliary[kEnv].mode = static_cast<AuxiliaryMode>(5); },
       "engine.auxiliary.wh-p.mode"},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    SCOPED_TRACE(cases[i].field);
    EngineConfig c = config;
    cases[i].change(c);
    const std::string error = error_of(c);
    EXPECT_NE(error.find(cases[i].field), std::string::npos) << error;
  }
  EXPECT_EQ(error_of(config), "(accepted)");
}

// ---- the automatic auxiliary mechanism ------------------------------------------------

class AutoAuxiliaryEngineTest : public PredictorsEngineTest {
 protected:
  void SetUp() override {
    PredictorsEngineTest::SetUp();
    latest3.kind = CriterionKind::LatestN;
    latest3.latest_n = 3;
    AuxiliarySetting& s = config.auxiliary[kEnv];
    s.mode = AuxiliaryMode::Auto;
    s.automatic.window = 4;
    s.automatic.enable_after_wrong = 2;
    s.automatic.candidates = {latest3};
    make_engine();
    // Clean runs: PAT 40, TAT 100.
    run("m1", 40.0, 100.0);
    run("m2", 41.0, 101.0);
    run("m3", 39.0, 99.0);
  }

  // One fixed unknown obstacle on the way out (CET 50: TAFO 10, estimated return 70,
  // formula says MEET for the deadline 125). Changed environment: one more on the way back
  // costing 8 s more (TT 128, missed). Normal: the same one again (TT 120, met).
  Prediction changed(const std::string& id) { return obstacle_task(id, 2, 78.0); }
  Prediction normal(const std::string& id) { return obstacle_task(id, 1, 70.0); }

  Prediction obstacle_task(const std::string& id, int fixed_back, double return_s) {
    start(id, "robot-1", 125.0);
    const std::uint64_t calls = store.calls();
    const std::size_t log_size = store.log().size();
    goal(id, "robot-1", goal_state(125.0, 50.0, 1));
    // The goal path replays every candidate from the cache: one store call, record_goal.
    EXPECT_EQ(store.calls(), calls + 1) << id;
    EXPECT_EQ(store.log().at(log_size), "record_goal") << id;
    const Prediction published = out.predictions.back().prediction;
    // As the core computes it with the criterion in force.
    const GoalState g = goal_state(125.0, 50.0, 1);
    const auto stats = memory.route_statistics(route(), config.matching);
    const Prediction want =
        published.criterion == CriterionKind::LatestN
            ? predict(g, stats, config.prediction,
                      apply_majority_rule(memory.auxiliary_records(route(), config.matching,
                                                                   latest3)),
                      CriterionKind::LatestN)
            : predict(g, stats, config.prediction);
    EXPECT_EQ(published.verdict, want.verdict) << id;
    EXPECT_DOUBLE_EQ(published.auxiliary_correction_s, want.auxiliary_correction_s) << id;
    finish(id, "robot-1", 50.0, 50.0 + return_s, 1, fixed_back);
    return published;
  }

  AuxiliaryCriterion latest3;
};

TEST_F(AutoAuxiliaryEngineTest, TurnsOnAfterWrongPredictionsAndOffWhenItNoLongerHelps) {
  EXPECT_EQ(engine->auxiliary_setting(kEnv).mode, AuxiliaryMode::Auto);
  EXPECT_FALSE(engine->auxiliary_setting(kEnv).enabled);

  // The environment changes: the formula alone says MEET and is wrong.
  EXPECT_EQ(changed("c1").criterion, CriterionKind::None);
  EXPECT_FALSE(engine->auxiliary_setting(kEnv).enabled);  // 1 wrong, no candidate better
  const Prediction c2 = changed("c2");
  EXPECT_EQ(c2.criterion, CriterionKind::None);
  EXPECT_EQ(c2.verdict, Verdict::Meet);
  // 2 wrong, and latest_n 3 would have been right on c2: on.
  EXPECT_TRUE(engine->auxiliary_setting(kEnv).enabled);
  EXPECT_EQ(engine->auxiliary_setting(kEnv).criterion.kind, CriterionKind::LatestN);
  EXPECT_EQ(engine->auxiliary_setting(kEnv).criterion.latest_n, 3);
  EXPECT_EQ(engine->stats().auxiliary_switches, 1u);
  EXPECT_EQ(count_logs("event=auxiliary_switch environment=wh-p task=c2 from=none "
                       "to=latest_n(3)"),
            1u);

  const Prediction c3 = changed("c3");
  EXPECT_EQ(c3.criterion, CriterionKind::LatestN);
  EXPECT_EQ(c3.auxiliary_class, MajorityClass::More);
  EXPECT_NEAR(c3.auxiliary_correction_s, 8.0, 1e-9);
  EXPECT_EQ(c3.verdict, Verdict::Miss);  // right now
  EXPECT_EQ(c3.formula_verdict, Verdict::Miss);
  EXPECT_EQ(changed("c4").verdict, Verdict::Miss);
  EXPECT_TRUE(out.outcomes.back().prediction_correct);

  // Back to normal: the correction now makes it wrong, and the formula alone is right.
  EXPECT_EQ(normal("n1").criterion, CriterionKind::LatestN);
  EXPECT_FALSE(out.outcomes.back().prediction_correct);
  EXPECT_TRUE(engine->auxiliary_setting(kEnv).enabled);  // still ahead in the window
  EXPECT_EQ(normal("n2").criterion, CriterionKind::LatestN);
  EXPECT_FALSE(engine->auxiliary_setting(kEnv).enabled);  // no longer helps: off
  EXPECT_EQ(engine->stats().auxiliary_switches, 2u);
  EXPECT_EQ(count_logs("event=auxiliary_switch environment=wh-p task=n2 from=latest_n(3) "
                       "to=none"),
            1u);
  const Prediction n3 = normal("n3");
  EXPECT_EQ(n3.criterion, CriterionKind::None);
  EXPECT_EQ(n3.verdict, Verdict::Meet);
  EXPECT_TRUE(out.outcomes.back().prediction_correct);
  EXPECT_EQ(engine->stats().cache_misses, 0u);
}

TEST_F(AutoAuxiliaryEngineTest, ACommandSwitchesTheEnvironmentToManual) {
  changed("c1");
  changed("c2");
  ASSERT_TRUE(engine->auxiliary_setting(kEnv).enabled);
  AuxiliaryCommand off;
  off.environment = kEnv;
  off.enabled = false;
  engine->on_auxiliary_command(off);
  EXPECT_EQ(engine->auxiliary_setting(kEnv).mode, AuxiliaryMode::Manual);
  EXPECT_FALSE(engine->auxiliary_setting(kEnv).enabled);
  // Wrong again and again: a manual environment stays as commanded.
  for (const char* id : {"c3", "c4", "c5"}) {
    start(id, "robot-1", 125.0);
    goal(id, "robot-1", goal_state(125.0, 50.0, 1));
    EXPECT_EQ(out.predictions.back().prediction.criterion, CriterionKind::None) << id;
    finish(id, "robot-1", 50.0, 128.0, 1, 2);
  }
  EXPECT_FALSE(engine->auxiliary_setting(kEnv).enabled);
  EXPECT_EQ(engine->stats().auxiliary_switches, 1u);
}

// ---- early warnings -------------------------------------------------------------------

class EarlyWarningEngineTest : public PredictorsEngineTest {
 protected:
  void SetUp() override {
    PredictorsEngineTest::SetUp();
    config.early_warning.enabled = true;
    config.early_warning.risk_threshold = 0.5;
    config.early_warning.min_interval_s = 5.0;
    make_engine();
    seed_history();
    stats = *memory.route_statistics(route(), config.matching);
  }

  // Progress at `elapsed_s`, `share` of the way from `from` to `to` in a straight line.
  TaskProgress progress(const std::string& id, const std::string& robot, double elapsed_s,
                        double share, Leg leg = Leg::Outbound) {
    const Point from = leg == Leg::Outbound ? kHome : kGoal;
    const Point to = leg == Leg::Outbound ? kGoal : kHome;
    TaskProgress p;
    p.task_id = id;
    p.robot_id = robot;
    p.pose = Point{from.x_m + share * (to.x_m - from.x_m), from.y_m + share * (to.y_m - from.y_m)};
    p.velocity_mps = 0.4;
    p.leg = leg;
    p.elapsed_s = elapsed_s;
    return p;
  }

  RouteStatistics stats;
};

TEST_F(EarlyWarningEngineTest, ASlowRobotGetsRisingWarningsRateLimitedByRobotTime) {
  start("slow", "robot-s", 110.0);
  out.early_warnings.clear();
  const std::uint64_t calls = store.calls();
  // Half the usual pace: 80 s to the goal instead of about 41. A sample every second.
  for (int t = 1; t <= 79; ++t) {
    engine->on_progress(progress("slow", "robot-s", t, t / 80.0));
  }
  EXPECT_EQ(store.calls(), calls) << "the early warning must not read the store";
  const auto& w = out.early_warnings;
  ASSERT_EQ(w.size(), 16u);  // t = 1, 6, ..., 76
  PaceReference pace;  // the engine's, replayed: the reference is the t = 11 sample (share 0.14)
  for (std::size_t i = 0; i < w.size(); ++i) {
    SCOPED_TRACE(i);
    const double t = 1.0 + 5.0 * static_cast<double>(i);
    EXPECT_DOUBLE_EQ(w[i].elapsed_s, t);
    EXPECT_EQ(w[i].task_id, "slow");
    EXPECT_EQ(w[i].robot_id, "robot-s");
    EXPECT_EQ(w[i].environment, kEnv);
    EXPECT_EQ(w[i].leg, Leg::Outbound);
    EXPECT_DOUBLE_EQ(w[i].deadline_s, 110.0);
    EXPECT_EQ(w[i].history_count, 5u);
    ProgressState s;
    s.deadline_s = 110.0;
    s.elapsed_s = t;
    s.leg_fraction = t / 80.0;
    s.leg_elapsed_s = t;
    apply_pace_reference(s, pace);
    const MissRisk want = early_miss_probability(s, stats, config.probability);
    EXPECT_NEAR(w[i].miss_probability, want.probability, 1e-12);
    EXPECT_NEAR(w[i].expected_total_s, want.expected_total_s, 1e-9);
    EXPECT_NEAR(w[i].sigma_s, want.sigma_s, 1e-12);
    EXPECT_EQ(w[i].warning, w[i].miss_probability >= 0.5);
    // Before the pace is measured (up to the reference at i = 2) the history alone speaks;
    // from then on the risk rises strictly until it saturates at 1 in double precision.
    if (i >= 3) {
      EXPECT_GE(w[i].miss_probability, w[i - 1].miss_probability);
      if (w[i - 1].miss_probability < 0.999) {
        EXPECT_GT(w[i].miss_probability, w[i - 1].miss_probability);
      }
    }
  }
  EXPECT_FALSE(w.front().warning);
  EXPECT_LT(w.front().miss_probability, 0.1);
  EXPECT_TRUE(w.back().warning);
  EXPECT_GT(w.back().miss_probability, 0.9);
  EXPECT_EQ(engine->stats().early_warnings, 16u);
  EXPECT_EQ(count_logs("event=early_warning task=slow robot=robot-s"), 1u);  // once, at info

  // A late sample from before the last warning changes nothing.
  engine->on_progress(progress("slow", "robot-s", 70.0, 70.0 / 80.0));
  EXPECT_EQ(w.size(), 16u);
}

TEST_F(EarlyWarningEngineTest, AnOnTimeRobotIsNotWarnedAndTheReturnLegIsCovered) {
  start("ok", "robot-o", 110.0);
  out.early_warnings.clear();
  for (int t = 0; t <= 40; t += 5) engine->on_progress(progress("ok", "robot-o", t, t / 41.0));
  ASSERT_EQ(out.early_warnings.size(), 9u);
  for (const auto& m : out.early_warnings) {
    EXPECT_FALSE(m.warning) << m.elapsed_s;
    EXPECT_LT(m.miss_probability, 0.2) << m.elapsed_s;
  }
  // A return-leg sample that overtook its goal is skipped (the leg's start is unknown).
  engine->on_progress(progress("ok", "robot-o", 46.0, 0.05, Leg::Return));
  EXPECT_EQ(out.early_warnings.size(), 9u);

  goal("ok", "robot-o", goal_state(110.0, 41.0));
  engine->on_progress(progress("ok", "robot-o", 71.0, 0.5, Leg::Return));
  ASSERT_EQ(out.early_warnings.size(), 10u);
  const EarlyWarningMessage& r = out.early_warnings.back();
  EXPECT_EQ(r.leg, Leg::Return);
  ProgressState s;
  s.deadline_s = 110.0;
  s.elapsed_s = 71.0;
  s.returning = true;
  s.leg_fraction = 0.5;
  s.leg_elapsed_s = 30.0;
  EXPECT_NEAR(r.miss_probability, early_miss_probability(s, stats, config.probability).probability,
              1e-12);
  finish("ok", "robot-o", 41.0, 101.0);
  engine->on_progress(progress("ok", "robot-o", 90.0, 0.9, Leg::Return));  // ended: dropped
  EXPECT_EQ(out.early_warnings.size(), 10u);
}

TEST_F(EarlyWarningEngineTest, NoWarningsWhenTurnedOffOrWithoutHistory) {
  config.early_warning.enabled = false;
  make_engine();
  start("off", "robot-f", 110.0);
  for (int t = 1; t <= 30; ++t) engine->on_progress(progress("off", "robot-f", t, t / 80.0));
  EXPECT_TRUE(out.early_warnings.empty());

  // A route without records: no spread, no estimate.
  config.early_warning.enabled = true;
  make_engine();
  TaskStarted e;
  e.task_id = "new-route";
  e.robot_id = "robot-n";
  e.route = route();
  e.route.goal = Station{"shelf-9", Point{5.0, 5.0}};
  e.deadline_s = 50.0;
  e.started_at_s = 1.9e9;
  engine->on_task_started(e);
  for (int t = 1; t <= 30; ++t) engine->on_progress(progress("new-route", "robot-n", t, 0.1));
  EXPECT_TRUE(out.early_warnings.empty());
}

}  // namespace
}  // namespace punctual
