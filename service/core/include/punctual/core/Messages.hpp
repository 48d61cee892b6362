#pragma once
/// The plain messages that flow between robot agents, the prediction service and its
/// clients, independent of any middleware. The DDS layer converts these to and from the
/// IDL types in idl/; in-process runs pass them directly.
/// All times are the robot's (or the simulation's) clock; the service never reads its own.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <punctual/core/Auxiliary.hpp>
#include <punctual/core/Formula.hpp>
#include <punctual/core/Outcome.hpp>
#include <punctual/core/Statistics.hpp>
#include <punctual/core/Types.hpp>

namespace punctual {

/// Which part of the task the robot is on.
enum class Leg : std::uint8_t { Outbound = 0, AtGoal = 1, Return = 2, Done = 3 };

/// "outbound" / "at_goal" / "return" / "done".
const char* to_string(Leg leg);

/// An unknown obstacle the robot met on one leg (not explained by the known map). The same
/// obstacle met on the way out and on the way back is two of these with the same id.
struct UnknownObstacle {
  std::uint32_t id = 0;        ///< tracker id, the same obstacle's on both legs
  bool moving = false;         ///< classified moving (true) or fixed (false) on this leg
  Leg leg = Leg::Outbound;     ///< where it was met (AtGoal/Return: first seen after the goal)
  Point position;              ///< where it was first seen on this leg, metres
  double avoidance_time_s = 0.0;  ///< time spent avoiding it on this leg, seconds
};

/// A task was assigned and the robot starts moving.
struct TaskStarted {
  std::string task_id;
  std::string robot_id;
  RouteKey route;                  ///< environment, home, goal, known-obstacle signature
  std::vector<Point> known_obstacles;  ///< metres
  double deadline_s = 0.0;         ///< DL, seconds from the start
  double started_at_s = 0.0;       ///< start, seconds since the Unix epoch (robot clock)
};

/// Periodic progress of a task.
struct TaskProgress {
  std::string task_id;
  std::string robot_id;
  Point pose;                      ///< metres
  double heading_rad = 0.0;        ///< radians
  double velocity_mps = 0.0;       ///< m/s
  Leg leg = Leg::Outbound;
  double elapsed_s = 0.0;          ///< seconds since the start
  std::vector<UnknownObstacle> obstacles;  ///< met so far in this task
  /// Share of the current leg's planned path done, 0..1, as the robot's navigation knows
  /// it; negative: not reported (the service then measures the straight line between the
  /// stations).
  double leg_progress = -1.0;
};

/// The robot reached its goal: the moment of the paper's prediction.
struct GoalReached {
  std::string task_id;
  std::string robot_id;
  double cet_s = 0.0;                 ///< CET, seconds since the start
  int fixed_unknown_outbound = 0;
  int moving_unknown_outbound = 0;
  double fixed_avoidance_outbound_s = 0.0;   ///< seconds
  double moving_avoidance_outbound_s = 0.0;  ///< seconds
  double mean_velocity_outbound_mps = 0.0;   ///< m/s
};

/// The task ended.
struct TaskFinished {
  std::string task_id;
  std::string robot_id;
  double partial_time_s = 0.0;     ///< PT, seconds
  double total_time_s = 0.0;       ///< TT, seconds
  int fixed_unknown_outbound = 0;
  int fixed_unknown_return = 0;
  int moving_unknown_outbound = 0;
  int moving_unknown_return = 0;
  double mean_velocity_mps = 0.0;  ///< m/s
  EndReason end = EndReason::Completed;
};

/// A prediction as published by the service.
struct PredictionMessage {
  std::string task_id;
  std::string robot_id;
  std::string environment;
  Prediction prediction;
  double made_at_s = 0.0;  ///< robot-clock epoch seconds at which the goal was reached
};

/// An early warning: the miss risk of a running task, before (or after) its goal.
struct EarlyWarningMessage {
  std::string task_id;
  std::string robot_id;
  std::string environment;
  Leg leg = Leg::Outbound;         ///< where the robot is
  double elapsed_s = 0.0;          ///< seconds since the start
  double deadline_s = 0.0;         ///< DL, seconds
  double miss_probability = 0.0;   ///< P(TT > DL), 0..1
  double expected_total_s = 0.0;   ///< expected TT, seconds
  double sigma_s = 0.0;            ///< predictive spread of TT, seconds
  bool warning = false;            ///< miss_probability >= the configured risk level
  std::size_t history_count = 0;   ///< records behind the estimate
};

/// The service took a task (published once, at its TaskStarted): what the history said
/// when the task started, which is what its prediction at the goal will be computed from
/// (prediction.history_read: task_start). Lets a fleet manager see at assignment what the
/// service expects, and an agent tell a lost start from a slow one.
struct TaskAcceptedMessage {
  std::string task_id;
  std::string robot_id;
  std::string environment;
  Mode mode = Mode::Learning;         ///< the mode the goal will be predicted in
  std::size_t history_count = 0;      ///< main-history records of the route in the snapshot
  std::size_t min_history = 0;        ///< records needed for PREDICTION mode
  double pat_s = 0.0;                 ///< PAT, seconds; NaN when the route has no record
  double tat_s = 0.0;                 ///< TAT, seconds; NaN when the route has no record
  double deadline_s = 0.0;            ///< DL, seconds from the start
  double expected_total_s = 0.0;      ///< TT expected with no unknown obstacle (TAT), s; NaN
                                      ///< when the route has no record
  std::size_t auxiliary_count = 0;    ///< auxiliary records in the snapshot
  CriterionKind criterion = CriterionKind::None;  ///< auxiliary criterion in force (none: off)
  double accepted_at_s = 0.0;         ///< the task's start, robot-clock epoch seconds
};

/// What happened, against what was predicted.
struct OutcomeMessage {
  std::string task_id;
  std::string robot_id;
  std::string environment;
  Mode mode = Mode::Learning;
  Verdict verdict = Verdict::Unknown;
  bool deadline_met = false;
  bool has_correctness = false;    ///< false when nothing could be judged
  bool prediction_correct = false;
  double deadline_s = 0.0;         ///< seconds
  double total_time_s = 0.0;       ///< seconds
  EndReason end = EndReason::Completed;
  bool entered_main_history = false;
  bool entered_auxiliary_history = false;
};

/// Running figures per environment, for dashboards.
struct EnvironmentSummary {
  std::string environment;
  std::uint64_t tasks_started = 0;
  std::uint64_t tasks_finished = 0;
  std::uint64_t predictions = 0;        ///< in PREDICTION mode
  std::uint64_t learning = 0;           ///< goal reached in LEARNING mode
  std::uint64_t judged = 0;             ///< predictions with a known correctness
  std::uint64_t correct = 0;
  double correct_rate = 0.0;            ///< correct / judged, 0 when nothing judged
  std::uint64_t rejected_messages = 0;  ///< malformed or out-of-order input
  std::uint64_t abandoned = 0;          ///< tasks whose agent died
};

/// A fleet manager turns the auxiliary mechanism on or off for an environment.
struct AuxiliaryCommand {
  std::string environment;
  bool enabled = false;
  AuxiliaryCriterion criterion;
};

/// Estimate request for a route before a task is assigned.
struct EstimateRequest {
  std::string request_id;
  RouteKey route;
};

/// Estimate reply: the route's statistics (count 0 when unknown).
struct EstimateReply {
  std::string request_id;
  RouteKey route;
  RouteStatistics statistics;
};

/// Where a robot agent sends its events (DDS writer, or the service in-process).
class AgentEventSink {
 public:
  virtual ~AgentEventSink() = default;
  /// A task started.
  virtual void on_task_started(const TaskStarted& event) = 0;
  /// Progress of a running task.
  virtual void on_progress(const TaskProgress& event) = 0;
  /// The robot reached its goal.
  virtual void on_goal_reached(const GoalReached& event) = 0;
  /// The task ended.
  virtual void on_task_finished(const TaskFinished& event) = 0;
};

/// Where the service sends what it computes (DDS writers, or a recorder in-process).
class ServiceOutputSink {
 public:
  virtual ~ServiceOutputSink() = default;
  /// A prediction was made (at goal).
  virtual void publish_prediction(const PredictionMessage& message) = 0;
  /// A task ended and was judged.
  virtual void publish_outcome(const OutcomeMessage& message) = 0;
  /// The environment's running figures changed.
  virtual void publish_summary(const EnvironmentSummary& summary) = 0;
  /// Reply to an estimate request.
  virtual void publish_estimate(const EstimateReply& reply) = 0;
  /// A running task's miss risk (early warning); sinks that do not carry it ignore it.
  virtual void publish_early_warning(const EarlyWarningMessage& message) { (void)message; }
  /// A task was taken (at its TaskStarted); sinks that do not carry it ignore it.
  virtual void publish_task_accepted(const TaskAcceptedMessage& message) { (void)message; }
};

}  // namespace punctual
