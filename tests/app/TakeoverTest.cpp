// The new leader's output after a takeover: what the old leader was seen publishing is not
// published again, everything else is.

#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <punctual/app/Takeover.hpp>

#include "../engine/EngineTestSupport.hpp"

namespace punctual {
namespace {

PredictionMessage prediction_of(const std::string& task) {
  PredictionMessage m;
  m.task_id = task;
  m.robot_id = "r1";
  return m;
}

OutcomeMessage outcome_of(const std::string& task) {
  OutcomeMessage m;
  m.task_id = task;
  m.robot_id = "r1";
  return m;
}

// The predictions read are kept whole for the new leader's engine, as long as their task
// ids are remembered: the oldest go with their ids.
TEST(TakeoverTest, ThePredictionsReadAreKeptWholeWhileTheirTasksAreRemembered) {
  PublishedByLeader seen(2);
  for (const char* id : {"a", "b", "c"}) {
    PredictionMessage m = prediction_of(id);
    m.prediction.history_count = static_cast<std::uint32_t>(id[0]);
    seen.saw_prediction(m);
  }
  EXPECT_FALSE(seen.prediction("a"));
  EXPECT_FALSE(seen.has_prediction("a"));
  ASSERT_TRUE(seen.prediction("c"));
  EXPECT_EQ(seen.prediction("c")->prediction.history_count, static_cast<std::uint32_t>('c'));
  EXPECT_EQ(seen.predictions(), 2u);
  seen.saw_prediction("d");  // by id alone: remembered, nothing kept whole
  EXPECT_TRUE(seen.has_prediction("d"));
  EXPECT_FALSE(seen.prediction("d"));
  EXPECT_FALSE(seen.prediction("b"));  // pushed out by d
}

TEST(TakeoverTest, WhatTheOldLeaderPublishedIsNotPublishedAgain) {
  auto seen = std::make_shared<PublishedByLeader>();
  seen->saw_prediction("a");
  seen->saw_outcome("a");
  seen->saw_prediction("b");  // at its goal when the leader died: no outcome yet
  TaskAcceptedMessage accepted;
  accepted.task_id = "b";
  seen->saw_accepted("b");
  test::RecordingOutputSink next;
  TakeoverOutput out(next, seen);

  out.publish_prediction(prediction_of("a"));
  out.publish_outcome(outcome_of("a"));
  out.publish_prediction(prediction_of("b"));
  out.publish_task_accepted(accepted);
  out.publish_outcome(outcome_of("b"));        // the leader had not judged it: goes out
  out.publish_prediction(prediction_of("c"));  // its goal came during the takeover
  EnvironmentSummary summary;
  summary.environment = "wh-a";
  out.publish_summary(summary);  // always: the figures are the new leader's

  std::lock_guard<std::mutex> lock(next.mutex);
  ASSERT_EQ(next.predictions.size(), 1u);
  EXPECT_EQ(next.predictions[0].task_id, "c");
  ASSERT_EQ(next.outcomes.size(), 1u);
  EXPECT_EQ(next.outcomes[0].task_id, "b");
  EXPECT_EQ(next.summaries.size(), 1u);
  EXPECT_EQ(out.skipped(), 4u);
}

TEST(TakeoverTest, TheLeadersPublicationsAreRememberedUpToTheCapacity) {
  PublishedByLeader seen(2);
  seen.saw_outcome("a");
  seen.saw_outcome("b");
  seen.saw_outcome("a");  // again: still two
  EXPECT_EQ(seen.outcomes(), 2u);
  seen.saw_outcome("c");  // the oldest goes
  EXPECT_FALSE(seen.has_outcome("a"));
  EXPECT_TRUE(seen.has_outcome("b"));
  EXPECT_TRUE(seen.has_outcome("c"));
  EXPECT_FALSE(seen.has_prediction("b"));
  EXPECT_THROW(PublishedByLeader(0), std::invalid_argument);
}

}  // namespace
}  // namespace punctual
