#pragma once
// Field-by-field comparisons of the plain messages, for the round-trip tests. Exact
// equality on doubles is intended: the wire carries IEEE doubles unchanged.

#include <cmath>

#include <gtest/gtest.h>

#include <cmath>

#include <punctual/core/Messages.hpp>

namespace punctual::test {

/// Equal, or both NaN (a term not known, e.g. in LEARNING mode).
inline void expect_same(double a, double b, const char* what) {
  if (std::isnan(a) && std::isnan(b)) return;
  EXPECT_EQ(a, b) << what;
}

inline void expect_eq(const Point& a, const Point& b) {
  EXPECT_EQ(a.x_m, b.x_m);
  EXPECT_EQ(a.y_m, b.y_m);
}

inline void expect_eq(const Station& a, const Station& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.has_position, b.has_position);
  if (a.has_position && b.has_position) expect_eq(a.position, b.position);
}

inline void expect_eq(const RouteKey& a, const RouteKey& b) {
  EXPECT_EQ(a.environment, b.environment);
  expect_eq(a.home, b.home);
  expect_eq(a.goal, b.goal);
  EXPECT_EQ(a.obstacle_signature, b.obstacle_signature);
}

inline void expect_eq(const TaskStarted& a, const TaskStarted& b) {
  EXPECT_EQ(a.task_id, b.task_id);
  EXPECT_EQ(a.robot_id, b.robot_id);
  expect_eq(a.route, b.route);
  ASSERT_EQ(a.known_obstacles.size(), b.known_obstacles.size());
  for (std::size_t i = 0; i < a.known_obstacles.size(); ++i) {
    expect_eq(a.known_obstacles[i], b.known_obstacles[i]);
  }
  EXPECT_EQ(a.deadline_s, b.deadline_s);
  EXPECT_EQ(a.started_at_s, b.started_at_s);
}

inline void expect_eq(const TaskProgress& a, const TaskProgress& b) {
  EXPECT_EQ(a.task_id, b.task_id);
  EXPECT_EQ(a.robot_id, b.robot_id);
  expect_eq(a.pose, b.pose);
  EXPECT_EQ(a.heading_rad, b.heading_rad);
  EXPECT_EQ(a.velocity_mps, b.velocity_mps);
  EXPECT_EQ(a.leg, b.leg);
  EXPECT_EQ(a.elapsed_s, b.elapsed_s);
  EXPECT_EQ(a.leg_progress, b.leg_progress);
  ASSERT_EQ(a.obstacles.size(), b.obstacles.size());
  for (std::size_t i = 0; i < a.obstacles.size(); ++i) {
    EXPECT_EQ(a.obstacles[i].id, b.obstacles[i].id);
    EXPECT_EQ(a.obstacles[i].moving, b.obstacles[i].moving);
    EXPECT_EQ(a.obstacles[i].leg, b.obstacles[i].leg);
    expect_eq(a.obstacles[i].position, b.obstacles[i].position);
    EXPECT_EQ(a.obstacles[i].avoidance_time_s, b.obstacles[i].avoidance_time_s);
  }
}

inline void expect_eq(const GoalReached& a, const GoalReached& b) {
  EXPECT_EQ(a.task_id, b.task_id);
  EXPECT_EQ(a.robot_id, b.robot_id);
  EXPECT_EQ(a.cet_s, b.cet_s);
  EXPECT_EQ(a.fixed_unknown_outbound, b.fixed_unknown_outbound);
  EXPECT_EQ(a.moving_unknown_outbound, b.moving_unknown_outbound);
  EXPECT_EQ(a.fixed_avoidance_outbound_s, b.fixed_avoidance_outbound_s);
  EXPECT_EQ(a.moving_avoidance_outbound_s, b.moving_avoidance_outbound_s);
  EXPECT_EQ(a.mean_velocity_outbound_mps, b.mean_velocity_outbound_mps);
}

inline void expect_eq(const TaskFinished& a, const TaskFinished& b) {
  EXPECT_EQ(a.task_id, b.task_id);
  EXPECT_EQ(a.robot_id, b.robot_id);
  EXPECT_EQ(a.partial_time_s, b.partial_time_s);
  EXPECT_EQ(a.total_time_s, b.total_time_s);
  EXPECT_EQ(a.fixed_unknown_outbound, b.fixed_unknown_outbound);
  EXPECT_EQ(a.fixed_unknown_return, b.fixed_unknown_return);
  EXPECT_EQ(a.moving_unknown_outbound, b.moving_unknown_outbound);
  EXPECT_EQ(a.moving_unknown_return, b.moving_unknown_return);
  EXPECT_EQ(a.mean_velocity_mps, b.mean_velocity_mps);
  EXPECT_EQ(a.end, b.end);
}

inline void expect_eq(const PredictionMessage& a, const PredictionMessage& b) {
  EXPECT_EQ(a.task_id, b.task_id);
  EXPECT_EQ(a.robot_id, b.robot_id);
  EXPECT_EQ(a.environment, b.environment);
  EXPECT_EQ(a.made_at_s, b.made_at_s);
  const Prediction& p = a.prediction;
  const Prediction& q = b.prediction;
  EXPECT_EQ(p.mode, q.mode);
  EXPECT_EQ(p.verdict, q.verdict);
  EXPECT_EQ(p.history_count, q.history_count);
  EXPECT_EQ(p.min_history, q.min_history);
  expect_same(p.deadline_s, q.deadline_s, "deadline_s");
  expect_same(p.cet_s, q.cet_s, "cet_s");
  expect_same(p.pat_s, q.pat_s, "pat_s");
  expect_same(p.tat_s, q.tat_s, "tat_s");
  expect_same(p.tafo_s, q.tafo_s, "tafo_s");
  expect_same(p.tafo_formula_s, q.tafo_formula_s, "tafo_formula_s");
  expect_same(p.tmo_s, q.tmo_s, "tmo_s");
  expect_same(p.auxiliary_correction_s, q.auxiliary_correction_s, "auxiliary_correction_s");
  EXPECT_EQ(p.criterion, q.criterion);
  EXPECT_EQ(p.auxiliary_class, q.auxiliary_class);
  EXPECT_EQ(p.auxiliary_count, q.auxiliary_count);
  EXPECT_EQ(p.reduced, q.reduced);
  expect_same(p.remaining_s, q.remaining_s, "remaining_s");
  expect_same(p.estimated_return_s, q.estimated_return_s, "estimated_return_s");
  expect_same(p.estimated_return_base_s, q.estimated_return_base_s, "estimated_return_base_s");
  expect_same(p.slack_s, q.slack_s, "slack_s");
  EXPECT_EQ(p.formula_verdict, q.formula_verdict);
  EXPECT_EQ(p.predictor, q.predictor);
  expect_same(p.miss_probability, q.miss_probability, "miss_probability");
}

/// Equal doubles, or both NaN (a time the service does not know travels as NaN).
inline void expect_same_double(double a, double b, const char* field) {
  EXPECT_TRUE((std::isnan(a) && std::isnan(b)) || a == b) << field << ": " << a << " vs " << b;
}

inline void expect_eq(const TaskAcceptedMessage& a, const TaskAcceptedMessage& b) {
  EXPECT_EQ(a.task_id, b.task_id);
  EXPECT_EQ(a.robot_id, b.robot_id);
  EXPECT_EQ(a.environment, b.environment);
  EXPECT_EQ(a.mode, b.mode);
  EXPECT_EQ(a.history_count, b.history_count);
  EXPECT_EQ(a.min_history, b.min_history);
  expect_same_double(a.pat_s, b.pat_s, "pat_s");
  expect_same_double(a.tat_s, b.tat_s, "tat_s");
  EXPECT_EQ(a.deadline_s, b.deadline_s);
  expect_same_double(a.expected_total_s, b.expected_total_s, "expected_total_s");
  EXPECT_EQ(a.auxiliary_count, b.auxiliary_count);
  EXPECT_EQ(a.criterion, b.criterion);
  EXPECT_EQ(a.accepted_at_s, b.accepted_at_s);
}

inline void expect_eq(const OutcomeMessage& a, const OutcomeMessage& b) {
  EXPECT_EQ(a.task_id, b.task_id);
  EXPECT_EQ(a.robot_id, b.robot_id);
  EXPECT_EQ(a.environment, b.environment);
  EXPECT_EQ(a.mode, b.mode);
  EXPECT_EQ(a.verdict, b.verdict);
  EXPECT_EQ(a.deadline_met, b.deadline_met);
  EXPECT_EQ(a.has_correctness, b.has_correctness);
  EXPECT_EQ(a.prediction_correct, b.prediction_correct);
  EXPECT_EQ(a.deadline_s, b.deadline_s);
  EXPECT_EQ(a.total_time_s, b.total_time_s);
  EXPECT_EQ(a.end, b.end);
  EXPECT_EQ(a.entered_main_history, b.entered_main_history);
  EXPECT_EQ(a.entered_auxiliary_history, b.entered_auxiliary_history);
}

inline void expect_eq(const EnvironmentSummary& a, const EnvironmentSummary& b) {
  EXPECT_EQ(a.environment, b.environment);
  EXPECT_EQ(a.tasks_started, b.tasks_started);
  EXPECT_EQ(a.tasks_finished, b.tasks_finished);
  EXPECT_EQ(a.predictions, b.predictions);
  EXPECT_EQ(a.learning, b.learning);
  EXPECT_EQ(a.judged, b.judged);
  EXPECT_EQ(a.correct, b.correct);
  EXPECT_EQ(a.correct_rate, b.correct_rate);
  EXPECT_EQ(a.rejected_messages, b.rejected_messages);
  EXPECT_EQ(a.abandoned, b.abandoned);
}

inline void expect_eq(const AuxiliaryCommand& a, const AuxiliaryCommand& b) {
  EXPECT_EQ(a.environment, b.environment);
  EXPECT_EQ(a.enabled, b.enabled);
  EXPECT_EQ(a.criterion.kind, b.criterion.kind);
  EXPECT_EQ(a.criterion.latest_n, b.criterion.latest_n);
  EXPECT_EQ(a.criterion.window.start_minute, b.criterion.window.start_minute);
  EXPECT_EQ(a.criterion.window.end_minute, b.criterion.window.end_minute);
  EXPECT_EQ(a.criterion.window.weekday_mask, b.criterion.window.weekday_mask);
  EXPECT_EQ(a.criterion.window.month_mask, b.criterion.window.month_mask);
}

inline void expect_eq(const EstimateRequest& a, const EstimateRequest& b) {
  EXPECT_EQ(a.request_id, b.request_id);
  expect_eq(a.route, b.route);
}

inline void expect_eq(const EstimateReply& a, const EstimateReply& b) {
  EXPECT_EQ(a.request_id, b.request_id);
  expect_eq(a.route, b.route);
  EXPECT_EQ(a.statistics.count, b.statistics.count);
  EXPECT_EQ(a.statistics.pat_s, b.statistics.pat_s);
  EXPECT_EQ(a.statistics.tat_s, b.statistics.tat_s);
  EXPECT_EQ(a.statistics.pt_stddev_s, b.statistics.pt_stddev_s);
  EXPECT_EQ(a.statistics.tt_stddev_s, b.statistics.tt_stddev_s);
  EXPECT_EQ(a.statistics.pt_min_s, b.statistics.pt_min_s);
  EXPECT_EQ(a.statistics.pt_max_s, b.statistics.pt_max_s);
  EXPECT_EQ(a.statistics.tt_min_s, b.statistics.tt_min_s);
  EXPECT_EQ(a.statistics.tt_max_s, b.statistics.tt_max_s);
  EXPECT_EQ(a.statistics.mean_velocity_mps, b.statistics.mean_velocity_mps);
  EXPECT_EQ(a.statistics.rt_stddev_s, b.statistics.rt_stddev_s);
  EXPECT_EQ(a.statistics.pt_rt_covariance_s2, b.statistics.pt_rt_covariance_s2);
}

}  // namespace punctual::test
