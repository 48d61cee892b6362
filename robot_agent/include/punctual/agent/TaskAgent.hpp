#pragma once
/// The robot side of Punctual: one task at a time, from assignment to home again.
///
/// A TaskAgent follows a robot through a task and turns what its navigation stack reports
/// into the events the prediction service needs (TaskStarted, TaskProgress, GoalReached,
/// TaskFinished), sent to an AgentEventSink (a DDS writer, or the service in-process).
///
/// States and transitions (anything else throws InvalidTransition and changes nothing):
///
///     Idle --start--> Outbound --goal_reached--> AtGoal --leave_goal--> Return
///     Return --home_reached--> Done          (home_reached in AtGoal implies leave_goal)
///     Outbound | AtGoal | Return --cancel | abort | abandon--> Done
///     Done --start--> Outbound               (the next task)
///
/// Time: the agent never reads a clock. Every call carries `now_s`, the robot's (or the
/// simulation's) clock in seconds since the Unix epoch, so a simulation may run faster
/// than real time. Times must not go backwards within a task.
///
/// Unknown obstacles: each report names a tracker id. An obstacle counts on every leg it
/// is met on: the way out, and the way back (sightings at the goal count for the way back,
/// as they come after the prediction). A tracker that keeps the same id for the same box
/// on both legs (persistent obstacle layers do) gets one entry per id and leg, each with
/// that leg's own classification and avoidance time, so the same fixed box met on both
/// legs gives DifObstacles = 0. Later reports of an id on the same leg update that leg's
/// entry: its classification (fixed or moving) and its avoidance time, the caller's running
/// total for that obstacle on the current leg in seconds (not an increment, and not
/// carried over from the way out). Entries of the way out no longer change after
/// goal_reached, so TaskFinished repeats what GoalReached said about the way out.
///
/// A rejected call changes nothing: a malformed or implausible value (core
/// Plausibility.hpp), a value over a wire limit (ids and names 64 characters, the signature
/// 32, 256 known obstacles, 128 unknown-obstacle entries per task), an invalid transition,
/// or a sink that refuses the event (the wire) all leave the agent as it was.
///
/// Not thread-safe: call it from one thread (the robot's control loop).

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <punctual/core/Messages.hpp>
#include <punctual/core/Plausibility.hpp>
#include <punctual/core/Types.hpp>

namespace punctual {

/// A call that the task's current state does not allow (e.g. goal_reached while idle).
class InvalidTransition : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

/// A task as the fleet manager assigns it.
struct TaskAssignment {
  std::string task_id;                 ///< unique task id; non-empty
  RouteKey route;                      ///< environment, home, goal; signature may be empty
  std::vector<Point> known_obstacles;  ///< known obstacles of the map, metres
  double deadline_s = 0.0;             ///< DL, seconds from the start; > 0
};

/// Figures of the current (or last) task, for the caller and for tests.
struct TaskAccount {
  std::string task_id;
  double started_at_s = 0.0;        ///< epoch seconds
  double partial_time_s = 0.0;      ///< PT once the goal is reached, seconds
  double elapsed_s = 0.0;           ///< seconds from the start to the latest call
  double outbound_distance_m = 0.0; ///< path length on the way out, metres
  double total_distance_m = 0.0;    ///< path length so far, metres
  int fixed_outbound = 0;           ///< fixed unknown obstacles met on the way out
  int moving_outbound = 0;          ///< moving unknown obstacles met on the way out
  int fixed_return = 0;             ///< fixed unknown obstacles met at the goal or after
  int moving_return = 0;            ///< moving unknown obstacles met at the goal or after
  double fixed_avoidance_outbound_s = 0.0;   ///< seconds
  double moving_avoidance_outbound_s = 0.0;  ///< seconds
  double fixed_avoidance_return_s = 0.0;     ///< seconds
  double moving_avoidance_return_s = 0.0;    ///< seconds
  /// Every unknown obstacle met, one entry per tracker id and leg (Outbound; AtGoal or
  /// Return, the leg of its first sighting after the goal), in order of first sight: at
  /// most two entries per id.
  std::vector<UnknownObstacle> obstacles;
};

/// The task state machine of one robot (see the file comment).
class TaskAgent {
 public:
  /// Where the agent is.
  enum class State : std::uint8_t { Idle, Outbound, AtGoal, Return, Done };

  /// @param robot_id the robot's id, non-empty, at most 64 characters (the wire's limit)
  /// @param sink receives the events; must outlive the agent
  /// @param bounds physical plausibility of what it publishes (core Plausibility.hpp)
  TaskAgent(std::string robot_id, AgentEventSink& sink, PlausibilityBounds bounds = {});

  /// Starts a task: emits TaskStarted. Allowed when Idle or Done.
  /// An empty route.obstacle_signature is filled from known_obstacles.
  /// @param now_s robot clock, epoch seconds; becomes the task's start
  /// Throws std::invalid_argument naming the field for a malformed assignment.
  void start(const TaskAssignment& assignment, double now_s);

  /// The robot's pose: adds to the path length and emits TaskProgress.
  /// Allowed in Outbound, AtGoal, Return.
  /// @param pose metres; @param heading_rad radians; @param velocity_mps m/s
  void pose(const Point& pose, double heading_rad, double velocity_mps, double now_s,
            double leg_progress = -1.0);

  /// Adds or updates the current leg's entry of an unknown obstacle (see the file comment).
  /// `obstacle.leg` is ignored: the agent sets it. Allowed in Outbound, AtGoal, Return.
  /// @param obstacle avoidance_time_s: running total on the current leg, seconds, >= 0
  /// Throws std::invalid_argument for a negative or non-finite avoidance time.
  void obstacle(const UnknownObstacle& obstacle, double now_s);

  /// The robot reached its goal: emits GoalReached (the moment of the prediction).
  /// Allowed in Outbound.
  void goal_reached(double now_s);

  /// The robot leaves the goal for home. Allowed in AtGoal.
  void leave_goal(double now_s);

  /// The robot is home again: emits TaskFinished (Completed). Allowed in AtGoal, Return.
  void home_reached(double now_s);

  /// The task was cancelled: emits TaskFinished (Cancelled). Allowed in Outbound, AtGoal,
  /// Return.
  void cancel(double now_s);

  /// Navigation gave up: emits TaskFinished (Aborted). Allowed in Outbound, AtGoal, Return.
  void abort(double now_s);

  /// The agent stops with the task in flight (end of its input, SIGTERM): emits
  /// TaskFinished (Abandoned) at the time of the latest call, since the agent reads no
  /// clock. Allowed in Outbound, AtGoal, Return.
  void abandon();

  /// True while a task is in flight (Outbound, AtGoal, Return).
  bool in_flight() const {
    return state_ == State::Outbound || state_ == State::AtGoal || state_ == State::Return;
  }

  /// Current state.
  State state() const { return state_; }
  /// The robot's id.
  const std::string& robot_id() const { return robot_id_; }
  /// Figures of the current (or last) task; empty before the first task.
  const TaskAccount& account() const { return account_; }
  /// The current (or last) assignment; nullopt before the first task.
  const std::optional<TaskAssignment>& assignment() const { return assignment_; }

 private:
  // Runs `body`; when it throws (a refused value, a refused publication), the agent is put
  // back as it was, so a rejected call changes nothing.
  template <typename Body>
  void atomically(Body&& body);
  // Refuses an event with an implausible value (field: reason), then hands it to the sink.
  template <typename Event, typename Publish>
  void publish(const Event& event, Publish&& to_sink);
  void require(bool allowed, const char* action) const;
  void advance_clock(double now_s);
  void finish(EndReason end, double now_s);
  void tally();
  Leg leg() const;

  std::string robot_id_;
  AgentEventSink& sink_;
  PlausibilityBounds bounds_;
  State state_ = State::Idle;
  std::optional<TaskAssignment> assignment_;
  TaskAccount account_;
  std::optional<Point> last_pose_;
  double last_now_s_ = 0.0;
};

/// "idle" / "outbound" / "at_goal" / "return" / "done".
const char* to_string(TaskAgent::State state);

}  // namespace punctual
