#include <punctual/core/Outcome.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace punctual {
namespace {

TaskResult result(double pt, double tt, double dl) {
  TaskResult r;
  r.task_id = "task-1";
  r.route.environment = "lab";
  r.route.home.name = "home";
  r.route.goal.name = "goal";
  r.route.obstacle_signature = "sig";
  r.started_at_s = 1.7e9;
  r.deadline_s = dl;
  r.partial_time_s = pt;
  r.total_time_s = tt;
  r.mean_velocity_mps = 0.45;
  r.known_obstacles = {{1, 1}, {2, 2}};
  return r;
}

Prediction prediction(Verdict v, std::size_t count, double estimated_base) {
  Prediction p;
  p.mode = v == Verdict::Unknown ? Mode::Learning : Mode::Prediction;
  p.verdict = v;
  p.history_count = count;
  p.estimated_return_base_s = estimated_base;
  p.estimated_return_s = estimated_base + 5.0;  // a correction must not leak into DifTime
  return p;
}

TEST(Outcome, CleanTaskEntersMainHistory) {
  const Bookkeeping b = book_outcome(result(42.0, 101.0, 103.0), prediction(Verdict::Meet, 20, 60));
  ASSERT_TRUE(b.main_record.has_value());
  EXPECT_FALSE(b.auxiliary_record.has_value());
  EXPECT_EQ(b.main_record->task_id, "task-1");
  EXPECT_DOUBLE_EQ(b.main_record->partial_time_s, 42.0);
  EXPECT_DOUBLE_EQ(b.main_record->total_time_s, 101.0);
  EXPECT_EQ(b.main_record->known_obstacle_count, 2);
  EXPECT_TRUE(b.deadline_met);
  ASSERT_TRUE(b.prediction_correct.has_value());
  EXPECT_TRUE(*b.prediction_correct);
}

TEST(Outcome, UnknownObstaclesGoToTheAuxiliaryHistory) {
  TaskResult r = result(45.0, 117.0, 110.0);
  r.fixed_unknown_outbound = 1;
  r.fixed_unknown_return = 2;
  const Bookkeeping b = book_outcome(r, prediction(Verdict::Meet, 20, 62.5));
  EXPECT_FALSE(b.main_record.has_value());
  ASSERT_TRUE(b.auxiliary_record.has_value());
  EXPECT_EQ(b.auxiliary_record->dif_obstacles, 1);
  EXPECT_DOUBLE_EQ(b.auxiliary_record->dif_time_s, (117.0 - 45.0) - 62.5);
  EXPECT_FALSE(b.deadline_met);
  ASSERT_TRUE(b.prediction_correct.has_value());
  EXPECT_FALSE(*b.prediction_correct);
}

TEST(Outcome, MovingObstaclesAloneKeepATaskOutOfTheMainHistory) {
  TaskResult r = result(44.0, 104.0, 110.0);
  r.moving_unknown_return = 1;
  const Bookkeeping b = book_outcome(r, prediction(Verdict::Meet, 20, 60.0));
  EXPECT_FALSE(b.main_record.has_value());
  ASSERT_TRUE(b.auxiliary_record.has_value());
  EXPECT_EQ(b.auxiliary_record->dif_obstacles, 0);
}

// Counts at the top of their range (a wire `long` can carry them): their sum overflowed and
// such a task entered the main history as if it had met no obstacle (found by fuzz_engine).
TEST(Outcome, HugeObstacleCountsKeepATaskOutOfTheMainHistory) {
  TaskResult r = result(44.0, 104.0, 110.0);
  r.fixed_unknown_outbound = std::numeric_limits<int>::max();
  r.moving_unknown_return = 1;
  const Bookkeeping b = book_outcome(r, prediction(Verdict::Meet, 20, 60.0));
  EXPECT_FALSE(b.main_record.has_value());
  ASSERT_TRUE(b.auxiliary_record.has_value());
  EXPECT_EQ(b.auxiliary_record->dif_obstacles, -std::numeric_limits<int>::max());
}

TEST(Outcome, NoAuxiliaryRecordWithoutAnEstimate) {
  TaskResult r = result(44.0, 110.0, 120.0);
  r.fixed_unknown_outbound = 1;
  const Bookkeeping b = book_outcome(r, prediction(Verdict::Unknown, 0, 0.0));
  EXPECT_FALSE(b.auxiliary_record.has_value());
  EXPECT_FALSE(b.prediction_correct.has_value());  // learning mode is not judged
  const Bookkeeping c = book_outcome(r, std::nullopt);
  EXPECT_FALSE(c.auxiliary_record.has_value());
}

TEST(Outcome, MissPredictedAndMissedIsCorrect) {
  const Bookkeeping b = book_outcome(result(50.0, 112.0, 105.0), prediction(Verdict::Miss, 20, 60));
  EXPECT_FALSE(b.deadline_met);
  ASSERT_TRUE(b.prediction_correct.has_value());
  EXPECT_TRUE(*b.prediction_correct);
}

TEST(Outcome, CancelledTaskLeavesNoRecordAndIsNotJudged) {
  TaskResult r = result(40.0, 41.0, 105.0);
  r.end = EndReason::Cancelled;
  const Bookkeeping b = book_outcome(r, prediction(Verdict::Miss, 20, 60));
  EXPECT_FALSE(b.main_record.has_value());
  EXPECT_FALSE(b.auxiliary_record.has_value());
  EXPECT_FALSE(b.prediction_correct.has_value());
}

TEST(Outcome, BadResultsAreRejected) {
  TaskResult r = result(40.0, 100.0, 105.0);
  r.task_id.clear();
  EXPECT_THROW(book_outcome(r, std::nullopt), std::invalid_argument);
  r = result(40.0, 100.0, 105.0);
  r.route.environment.clear();
  EXPECT_THROW(book_outcome(r, std::nullopt), std::invalid_argument);
  r = result(NAN, 100.0, 105.0);
  EXPECT_THROW(book_outcome(r, std::nullopt), std::invalid_argument);
  r = result(40.0, -1.0, 105.0);
  EXPECT_THROW(book_outcome(r, std::nullopt), std::invalid_argument);
  r = result(60.0, 50.0, 105.0);  // PT > TT
  EXPECT_THROW(book_outcome(r, std::nullopt), std::invalid_argument);
  r = result(40.0, 100.0, 0.0);
  EXPECT_THROW(book_outcome(r, std::nullopt), std::invalid_argument);
  r = result(40.0, 100.0, 105.0);
  r.fixed_unknown_return = -1;
  EXPECT_THROW(book_outcome(r, std::nullopt), std::invalid_argument);
}

TEST(Outcome, EndReasonNames) {
  for (auto e : {EndReason::Completed, EndReason::Cancelled, EndReason::Aborted,
                 EndReason::Abandoned}) {
    EXPECT_EQ(parse_end_reason(to_string(e)), e);
  }
  EXPECT_THROW(parse_end_reason("exploded"), std::invalid_argument);
}

}  // namespace
}  // namespace punctual
