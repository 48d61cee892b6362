#include <punctual/core/Formula.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace punctual {
namespace {

RouteStatistics stats(std::size_t count, double pat, double tat) {
  RouteStatistics s;
  s.count = count;
  s.pat_s = pat;
  s.tat_s = tat;
  return s;
}

PredictionConfig config(std::size_t min_history = 10) {
  PredictionConfig c;
  c.min_history = min_history;
  c.tmo_policy = TmoPolicy::Fixed;
  c.tmo_per_moving_obstacle_s = 3.0;
  return c;
}

TEST(Formula, ReducedFormWhenNoUnknownObstacle) {
  GoalState g;
  g.deadline_s = 104.0;
  g.current_execution_time_s = 43.0;
  const Prediction p = predict(g, stats(50, 42.5, 102.2), config());
  EXPECT_EQ(p.mode, Mode::Prediction);
  EXPECT_TRUE(p.reduced);
  EXPECT_DOUBLE_EQ(p.tafo_s, 0.0);
  EXPECT_DOUBLE_EQ(p.tmo_s, 0.0);
  // (3): DL - CET = 61.0 >= TAT - PAT = 59.7
  EXPECT_DOUBLE_EQ(p.remaining_s, 61.0);
  EXPECT_NEAR(p.estimated_return_s, 59.7, 1e-12);
  EXPECT_NEAR(p.slack_s, 1.3, 1e-12);
  EXPECT_EQ(p.verdict, Verdict::Meet);
  EXPECT_EQ(p.formula_verdict, Verdict::Meet);
  EXPECT_EQ(p.predictor, 0);
  EXPECT_LT(p.miss_probability, 0.0);  // no probabilistic predictor ran
}

TEST(Formula, ReducedFormPredictsMissWhenReturnDoesNotFit) {
  GoalState g;
  g.deadline_s = 100.0;
  g.current_execution_time_s = 43.0;
  const Prediction p = predict(g, stats(50, 42.5, 102.2), config());
  EXPECT_EQ(p.verdict, Verdict::Miss);
  EXPECT_LT(p.slack_s, 0.0);
}

TEST(Formula, EqualityMeetsTheDeadline) {
  GoalState g;
  g.deadline_s = 100.0;
  g.current_execution_time_s = 40.0;
  const Prediction p = predict(g, stats(10, 40.0, 100.0), config());
  EXPECT_DOUBLE_EQ(p.slack_s, 0.0);
  EXPECT_EQ(p.verdict, Verdict::Meet);  // ">=" in (1)
}

TEST(Formula, FixedUnknownObstaclesAddTafo) {
  GoalState g;
  g.deadline_s = 120.0;
  g.current_execution_time_s = 50.0;  // 7.5 s lost to a box on the way out
  g.fixed_unknown_outbound = 1;
  const Prediction p = predict(g, stats(20, 42.5, 102.5), config());
  EXPECT_FALSE(p.reduced);
  EXPECT_DOUBLE_EQ(p.tafo_formula_s, 7.5);  // (2): CET - PAT
  EXPECT_DOUBLE_EQ(p.tafo_s, 7.5);
  EXPECT_DOUBLE_EQ(p.tmo_s, 0.0);
  EXPECT_DOUBLE_EQ(p.estimated_return_s, 60.0 + 7.5);
  EXPECT_DOUBLE_EQ(p.slack_s, 70.0 - 67.5);
  EXPECT_EQ(p.verdict, Verdict::Meet);
}

TEST(Formula, TafoMayBeNegativeAsPublished) {
  GoalState g;
  g.deadline_s = 120.0;
  g.current_execution_time_s = 41.0;
  g.fixed_unknown_outbound = 2;
  const Prediction p = predict(g, stats(20, 42.5, 102.5), config());
  EXPECT_DOUBLE_EQ(p.tafo_s, -1.5);
}

TEST(Formula, FixedTmoPerMovingObstacle) {
  GoalState g;
  g.deadline_s = 110.0;
  g.current_execution_time_s = 45.0;
  g.moving_unknown_outbound = 2;
  g.moving_avoidance_outbound_s = 2.5;
  const Prediction p = predict(g, stats(20, 42.5, 102.5), config());
  EXPECT_DOUBLE_EQ(p.tafo_s, 0.0);  // moving obstacles are not expected again
  EXPECT_DOUBLE_EQ(p.tmo_s, 6.0);   // 2 x 3.0 s
  EXPECT_DOUBLE_EQ(p.estimated_return_s, 66.0);
  EXPECT_EQ(p.verdict, Verdict::Miss);  // 65 < 66
}

TEST(Formula, ObservedTmoUsesOutboundAvoidanceTime) {
  GoalState g;
  g.deadline_s = 110.0;
  g.current_execution_time_s = 45.0;
  g.moving_unknown_outbound = 2;
  g.moving_avoidance_outbound_s = 2.5;
  PredictionConfig c = config();
  c.tmo_policy = TmoPolicy::Observed;
  const Prediction p = predict(g, stats(20, 42.5, 102.5), c);
  EXPECT_DOUBLE_EQ(p.tmo_s, 2.5);
  EXPECT_EQ(p.verdict, Verdict::Meet);  // 65 >= 62.5
}

TEST(Formula, BothKindsOfObstacles) {
  GoalState g;
  g.deadline_s = 130.0;
  g.current_execution_time_s = 52.0;
  g.fixed_unknown_outbound = 1;
  g.moving_unknown_outbound = 1;
  const Prediction p = predict(g, stats(20, 42.0, 102.0), config());
  EXPECT_DOUBLE_EQ(p.tafo_s, 10.0);
  EXPECT_DOUBLE_EQ(p.tmo_s, 3.0);
  EXPECT_DOUBLE_EQ(p.estimated_return_s, 73.0);
  EXPECT_DOUBLE_EQ(p.slack_s, 78.0 - 73.0);
}

TEST(Formula, AuxiliaryCorrectionIsAddedToTafo) {
  GoalState g;
  g.deadline_s = 110.0;
  g.current_execution_time_s = 43.0;
  AuxiliaryCorrection corr;
  corr.correction_s = 8.0;
  corr.winner = MajorityClass::More;
  corr.records = 4;
  corr.winning = 3;
  const Prediction without = predict(g, stats(20, 42.5, 102.5), config());
  const Prediction with =
      predict(g, stats(20, 42.5, 102.5), config(), corr, CriterionKind::LatestN);
  EXPECT_EQ(without.verdict, Verdict::Meet);  // 67 >= 60
  EXPECT_DOUBLE_EQ(with.auxiliary_correction_s, 8.0);
  EXPECT_DOUBLE_EQ(with.tafo_s, 8.0);
  EXPECT_DOUBLE_EQ(with.estimated_return_base_s, 60.0);
  EXPECT_DOUBLE_EQ(with.estimated_return_s, 68.0);
  EXPECT_EQ(with.verdict, Verdict::Miss);  // 67 < 68
  EXPECT_EQ(with.criterion, CriterionKind::LatestN);
  EXPECT_EQ(with.auxiliary_class, MajorityClass::More);
  EXPECT_EQ(with.auxiliary_count, 4U);
}

TEST(Formula, CorrectionIgnoredWhenCriterionIsNone) {
  GoalState g;
  g.deadline_s = 110.0;
  g.current_execution_time_s = 43.0;
  AuxiliaryCorrection corr;
  corr.correction_s = 8.0;
  const Prediction p = predict(g, stats(20, 42.5, 102.5), config(), corr, CriterionKind::None);
  EXPECT_DOUBLE_EQ(p.auxiliary_correction_s, 0.0);
  EXPECT_EQ(p.criterion, CriterionKind::None);
}

TEST(Formula, LearningModeBelowMinHistory) {
  GoalState g;
  g.deadline_s = 110.0;
  g.current_execution_time_s = 43.0;
  const Prediction p = predict(g, stats(9, 42.5, 102.5), config(10));
  EXPECT_EQ(p.mode, Mode::Learning);
  EXPECT_EQ(p.verdict, Verdict::Unknown);
  EXPECT_EQ(p.history_count, 9U);
  EXPECT_EQ(p.min_history, 10U);
  const Prediction q = predict(g, stats(10, 42.5, 102.5), config(10));
  EXPECT_EQ(q.mode, Mode::Prediction);
}

TEST(Formula, UnknownRouteIsLearningWithZeroCount) {
  GoalState g;
  g.deadline_s = 110.0;
  g.current_execution_time_s = 43.0;
  const Prediction p = predict(g, std::nullopt, config(1));
  EXPECT_EQ(p.mode, Mode::Learning);
  EXPECT_EQ(p.verdict, Verdict::Unknown);
  EXPECT_EQ(p.history_count, 0U);
}

TEST(Formula, ReducedMeansFormulaThreeWasApplied) {
  GoalState g;
  g.deadline_s = 110.0;
  g.current_execution_time_s = 43.0;
  const std::optional<RouteStatistics> s = stats(20, 42.5, 102.5);
  EXPECT_TRUE(predict(g, s, config()).reduced);
  // A correction added to TAFO (more or fewer won): (1), not (3).
  for (MajorityClass added : {MajorityClass::More, MajorityClass::Fewer}) {
    AuxiliaryCorrection corr;
    corr.winner = added;
    corr.correction_s = added == MajorityClass::More ? 8.0 : -3.0;
    corr.records = 4;
    const Prediction p = predict(g, s, config(), corr, CriterionKind::LatestN);
    EXPECT_FALSE(p.reduced) << to_string(added);
    EXPECT_DOUBLE_EQ(p.estimated_return_s, 60.0 + corr.correction_s);
  }
  // Nothing added (same, a tie, no records): still (3).
  for (MajorityClass nothing : {MajorityClass::Same, MajorityClass::Tie, MajorityClass::Empty}) {
    AuxiliaryCorrection corr;
    corr.winner = nothing;
    EXPECT_TRUE(predict(g, s, config(), corr, CriterionKind::All).reduced) << to_string(nothing);
  }
  // Any unknown obstacle met on the way out: (1).
  GoalState fixed = g;
  fixed.fixed_unknown_outbound = 1;
  EXPECT_FALSE(predict(fixed, s, config()).reduced);
  GoalState moving = g;
  moving.moving_unknown_outbound = 1;
  EXPECT_FALSE(predict(moving, s, config()).reduced);
  // LEARNING with no records: nothing was applied.
  EXPECT_FALSE(predict(g, std::nullopt, config()).reduced);
  // LEARNING with a few records computes the terms as PREDICTION would.
  EXPECT_TRUE(predict(g, stats(3, 42.5, 102.5), config(10)).reduced);
}

TEST(Formula, LearningWithoutHistoryLeavesUnknownTermsNaN) {
  GoalState g;
  g.deadline_s = 110.0;
  g.current_execution_time_s = 43.0;
  g.fixed_unknown_outbound = 1;
  g.moving_unknown_outbound = 2;
  AuxiliaryCorrection corr;
  corr.winner = MajorityClass::More;
  corr.correction_s = 5.0;
  corr.records = 3;
  const Prediction p = predict(g, std::nullopt, config(), corr, CriterionKind::LatestN);
  EXPECT_EQ(p.mode, Mode::Learning);
  EXPECT_EQ(p.verdict, Verdict::Unknown);
  EXPECT_EQ(p.history_count, 0U);
  // Not a fake TAFO = CET, nor PAT = TAT = 0.
  for (double unknown : {p.pat_s, p.tat_s, p.tafo_s, p.tafo_formula_s, p.estimated_return_s,
                         p.estimated_return_base_s, p.slack_s}) {
    EXPECT_TRUE(std::isnan(unknown)) << unknown;
  }
  // What is known is published.
  EXPECT_DOUBLE_EQ(p.deadline_s, 110.0);
  EXPECT_DOUBLE_EQ(p.cet_s, 43.0);
  EXPECT_DOUBLE_EQ(p.remaining_s, 67.0);
  EXPECT_DOUBLE_EQ(p.tmo_s, 6.0);
  EXPECT_DOUBLE_EQ(p.auxiliary_correction_s, 5.0);
  EXPECT_EQ(p.auxiliary_class, MajorityClass::More);
  EXPECT_FALSE(p.reduced);
}

TEST(Formula, LearningWithAFewRecordsComputesEveryTerm) {
  GoalState g;
  g.deadline_s = 110.0;
  g.current_execution_time_s = 50.0;
  g.fixed_unknown_outbound = 1;
  const Prediction p = predict(g, stats(3, 42.5, 102.5), config(10));
  EXPECT_EQ(p.mode, Mode::Learning);
  EXPECT_EQ(p.verdict, Verdict::Unknown);
  EXPECT_EQ(p.formula_verdict, Verdict::Unknown);
  EXPECT_DOUBLE_EQ(p.pat_s, 42.5);
  EXPECT_DOUBLE_EQ(p.tat_s, 102.5);
  EXPECT_DOUBLE_EQ(p.tafo_s, 7.5);
  EXPECT_DOUBLE_EQ(p.estimated_return_s, 67.5);
  EXPECT_DOUBLE_EQ(p.slack_s, 60.0 - 67.5);
  EXPECT_FALSE(p.reduced);
}

TEST(Formula, DeadlineAlreadyPassedIsAMiss) {
  GoalState g;
  g.deadline_s = 40.0;
  g.current_execution_time_s = 43.0;
  const Prediction p = predict(g, stats(20, 42.5, 102.5), config());
  EXPECT_DOUBLE_EQ(p.remaining_s, -3.0);
  EXPECT_EQ(p.verdict, Verdict::Miss);
}

TEST(Formula, BadInputIsRejected) {
  const auto st = stats(20, 42.5, 102.5);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  auto expect_bad = [&](GoalState g, const char* field) {
    try {
      predict(g, st, config());
      ADD_FAILURE() << "accepted bad " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  GoalState ok;
  ok.deadline_s = 100.0;
  ok.current_execution_time_s = 40.0;
  GoalState g = ok;
  g.deadline_s = nan;
  expect_bad(g, "deadline_s");
  g = ok;
  g.deadline_s = 0.0;
  expect_bad(g, "deadline_s");
  g = ok;
  g.deadline_s = -5.0;
  expect_bad(g, "deadline_s");
  g = ok;
  g.current_execution_time_s = inf;
  expect_bad(g, "cet_s");
  g = ok;
  g.current_execution_time_s = -1.0;  // CET before the start
  expect_bad(g, "cet_s");
  g = ok;
  g.fixed_unknown_outbound = -1;
  expect_bad(g, "fixed_unknown_outbound");
  g = ok;
  g.moving_avoidance_outbound_s = nan;
  expect_bad(g, "moving_avoidance_outbound_s");
}

TEST(Formula, BadConfigIsRejected) {
  PredictionConfig c = config();
  c.min_history = 0;
  EXPECT_THROW(validate_config(c), std::invalid_argument);
  c = config();
  c.tmo_per_moving_obstacle_s = -1.0;
  EXPECT_THROW(validate_config(c), std::invalid_argument);
  c = config();
  c.tmo_per_moving_obstacle_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(validate_config(c), std::invalid_argument);
}

}  // namespace
}  // namespace punctual
