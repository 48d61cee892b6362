#pragma once
// Sample messages with every field set to a distinct, non-default value, so a field that
// a converter or the wire drops or swaps shows up as a mismatch.

#include <limits>
#include <string>

#include <punctual/core/Messages.hpp>

namespace punctual::test {

inline RouteKey sample_route(const std::string& environment = "warehouse-a") {
  RouteKey r;
  r.environment = environment;
  r.home = Station{"dock-3", Point{1.25, -2.5}};
  r.goal = Station{"", Point{40.125, 17.75}};
  r.obstacle_signature = "0123456789abcdef";
  return r;
}

inline TaskStarted sample_task_started(const std::string& robot = "robot-7",
                                       const std::string& task = "task-1001") {
  TaskStarted e;
  e.task_id = task;
  e.robot_id = robot;
  e.route = sample_route();
  e.known_obstacles = {Point{3.0, 4.0}, Point{-5.5, 6.25}, Point{7.0, 8.0}};
  e.deadline_s = 312.5;
  e.started_at_s = 1717171717.125;
  return e;
}

inline TaskProgress sample_progress(const std::string& robot = "robot-7") {
  TaskProgress e;
  e.task_id = "task-1001";
  e.robot_id = robot;
  e.pose = Point{12.5, 13.75};
  e.heading_rad = 1.0471975511965976;
  e.velocity_mps = 0.85;
  e.leg = Leg::Return;
  e.elapsed_s = 98.25;
  UnknownObstacle a;
  a.id = 4;
  a.moving = true;
  a.leg = Leg::Outbound;
  a.position = Point{20.0, 21.5};
  a.avoidance_time_s = 3.5;
  UnknownObstacle b;
  b.id = 9;
  b.moving = false;
  b.leg = Leg::AtGoal;
  b.position = Point{-1.0, 2.0};
  b.avoidance_time_s = 0.75;
  e.obstacles = {a, b};
  e.leg_progress = 0.625;
  return e;
}

inline GoalReached sample_goal(const std::string& robot = "robot-7") {
  GoalReached e;
  e.task_id = "task-1001";
  e.robot_id = robot;
  e.cet_s = 151.5;
  e.fixed_unknown_outbound = 2;
  e.moving_unknown_outbound = 3;
  e.fixed_avoidance_outbound_s = 11.25;
  e.moving_avoidance_outbound_s = 6.5;
  e.mean_velocity_outbound_mps = 0.92;
  return e;
}

inline TaskFinished sample_finished(const std::string& robot = "robot-7") {
  TaskFinished e;
  e.task_id = "task-1001";
  e.robot_id = robot;
  e.partial_time_s = 151.5;
  e.total_time_s = 300.25;
  e.fixed_unknown_outbound = 2;
  e.fixed_unknown_return = 4;
  e.moving_unknown_outbound = 3;
  e.moving_unknown_return = 1;
  e.mean_velocity_mps = 0.88;
  e.end = EndReason::Aborted;
  return e;
}

inline PredictionMessage sample_prediction(const std::string& robot = "robot-7",
                                           double slack_s = -4.75) {
  PredictionMessage m;
  m.task_id = "task-1001";
  m.robot_id = robot;
  m.environment = "warehouse-a";
  Prediction& p = m.prediction;
  p.mode = Mode::Prediction;
  p.verdict = Verdict::Miss;
  p.history_count = 37;
  p.min_history = 10;
  p.deadline_s = 312.5;
  p.cet_s = 151.5;
  p.pat_s = 140.25;
  p.tat_s = 290.5;
  p.tafo_s = 19.5;
  p.tafo_formula_s = 11.25;
  p.tmo_s = 6.0;
  p.auxiliary_correction_s = 8.25;
  p.criterion = CriterionKind::TimeWindow;
  p.auxiliary_class = MajorityClass::More;
  p.auxiliary_count = 4;
  p.reduced = true;
  p.remaining_s = 161.0;
  p.estimated_return_s = 175.75;
  p.estimated_return_base_s = 167.5;
  p.slack_s = slack_s;
  // Decided by the probability predictor, against the formula's own verdict.
  p.formula_verdict = Verdict::Meet;
  p.predictor = 1;
  p.miss_probability = 0.6875;
  m.made_at_s = 1717171868.625;
  return m;
}

inline TaskAcceptedMessage sample_task_accepted(const std::string& robot = "robot-7",
                                                const std::string& task = "task-1001") {
  TaskAcceptedMessage m;
  m.task_id = task;
  m.robot_id = robot;
  m.environment = "warehouse-a";
  m.mode = Mode::Prediction;
  m.history_count = 37;
  m.min_history = 10;
  m.pat_s = 140.25;
  m.tat_s = 290.5;
  m.deadline_s = 312.5;
  m.expected_total_s = 290.75;
  m.auxiliary_count = 4;
  m.criterion = CriterionKind::LatestN;
  m.accepted_at_s = 1717171717.125;
  return m;
}

/// A task on a route with no record yet: LEARNING, and the times are NaN.
inline TaskAcceptedMessage sample_task_accepted_unknown_route(
    const std::string& robot = "robot-8", const std::string& task = "task-1002") {
  TaskAcceptedMessage m = sample_task_accepted(robot, task);
  m.mode = Mode::Learning;
  m.history_count = 0;
  m.auxiliary_count = 0;
  m.criterion = CriterionKind::None;
  m.pat_s = std::numeric_limits<double>::quiet_NaN();
  m.tat_s = std::numeric_limits<double>::quiet_NaN();
  m.expected_total_s = std::numeric_limits<double>::quiet_NaN();
  return m;
}

inline OutcomeMessage sample_outcome(const std::string& robot = "robot-7") {
  OutcomeMessage m;
  m.task_id = "task-1001";
  m.robot_id = robot;
  m.environment = "warehouse-a";
  m.mode = Mode::Prediction;
  m.verdict = Verdict::Meet;
  m.deadline_met = true;
  m.has_correctness = true;
  m.prediction_correct = true;
  m.deadline_s = 312.5;
  m.total_time_s = 300.25;
  m.end = EndReason::Cancelled;
  m.entered_main_history = true;
  m.entered_auxiliary_history = true;
  return m;
}

inline EnvironmentSummary sample_summary(const std::string& environment = "warehouse-a") {
  EnvironmentSummary s;
  s.environment = environment;
  s.tasks_started = 5000000001ULL;
  s.tasks_finished = 41;
  s.predictions = 30;
  s.learning = 11;
  s.judged = 28;
  s.correct = 25;
  s.correct_rate = 25.0 / 28.0;
  s.rejected_messages = 3;
  s.abandoned = 2;
  return s;
}

inline AuxiliaryCommand sample_auxiliary(const std::string& environment = "warehouse-a") {
  AuxiliaryCommand c;
  c.environment = environment;
  c.enabled = true;
  c.criterion.kind = CriterionKind::TimeWindow;
  c.criterion.latest_n = 7;
  c.criterion.window.start_minute = 22 * 60;
  c.criterion.window.end_minute = 6 * 60;
  c.criterion.window.weekday_mask = 0x1f;
  c.criterion.window.month_mask = 0x0ff0;
  return c;
}

inline EstimateRequest sample_request(const std::string& id = "req-42") {
  EstimateRequest r;
  r.request_id = id;
  r.route = sample_route("warehouse-b");
  return r;
}

inline EstimateReply sample_reply(const std::string& id = "req-42") {
  EstimateReply r;
  r.request_id = id;
  r.route = sample_route("warehouse-b");
  RouteStatistics& s = r.statistics;
  s.count = 12;
  s.pat_s = 140.25;
  s.tat_s = 290.5;
  s.pt_stddev_s = 4.5;
  s.tt_stddev_s = 7.25;
  s.pt_min_s = 131.0;
  s.pt_max_s = 150.0;
  s.tt_min_s = 280.0;
  s.tt_max_s = 305.5;
  s.mean_velocity_mps = 0.91;
  s.rt_stddev_s = 5.75;
  s.pt_rt_covariance_s2 = -3.125;
  return r;
}

}  // namespace punctual::test
