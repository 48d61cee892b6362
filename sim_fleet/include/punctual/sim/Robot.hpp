#pragma once
/// A simulated Pioneer 3-DX-like robot: differential drive with limits and noise, a laser,
/// perception, navigation (A* global plan, pure-pursuit local control that slows and stops
/// for obstacles, replanning around perceived ones) and the task cycle home -> goal -> home,
/// reported through the robot agent (punctual::TaskAgent) to an AgentEventSink.

#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <punctual/agent/TaskAgent.hpp>
#include <punctual/core/Messages.hpp>
#include <punctual/sim/Laser.hpp>
#include <punctual/sim/NoiseModel.hpp>
#include <punctual/sim/Perception.hpp>
#include <punctual/sim/Planner.hpp>

namespace punctual::sim {

/// Differential-drive kinematics: acceleration and wheel-speed limits, wheel slip and
/// speed jitter.
class DiffDrive {
 public:
  /// @param seed seeds the slip and jitter
  DiffDrive(const RobotDef& def, std::uint64_t seed);

  /// Advances the drive by `dt_s` towards the command (v m/s, w rad/s).
  void step(double v_cmd_mps, double w_cmd_rps, double dt_s);
  /// Commanded velocity after the limits (what the wheels are asked for), m/s.
  double v() const { return v_; }
  /// Commanded turn rate after the limits, rad/s.
  double w() const { return w_; }
  /// Velocity the body really gets (slip, jitter, speed factor), m/s.
  double body_v() const { return body_v_; }
  /// Turn rate the body really gets, rad/s.
  double body_w() const { return body_w_; }
  /// A factor on the wheels' effective speed (floor, battery, load).
  void set_speed_factor(double factor) { speed_factor_ = factor; }
  /// Draws a new speed factor (one per leg) from the noise settings, times the bias.
  void draw_speed_factor();
  /// The factor the next draw_speed_factor() multiplies its per-leg draw by (robot, task,
  /// drift and payload: NoiseModel); 1 in the legacy preset.
  void set_bias(double bias) { bias_ = bias; }
  /// The current leg's speed factor (per-leg draw times the bias).
  double speed_factor() const { return speed_factor_; }
  /// Stops at once (v = w = 0), e.g. when a task is aborted.
  void halt();
  /// Replaces the slip/jitter/speed-factor stream with one seeded by `seed`; the current
  /// slip state and speed factor are kept.
  void reseed(std::uint64_t seed) { rng_ = Rng(seed); }

 private:
  RobotDef def_;
  Rng rng_;
  double v_ = 0.0;
  double w_ = 0.0;
  double body_v_ = 0.0;
  double body_w_ = 0.0;
  double slip_l_ = 0.0;
  double slip_r_ = 0.0;
  double speed_factor_ = 1.0;
  double bias_ = 1.0;
};

/// What the navigator asks of the drive.
struct NavOutput {
  double v_mps = 0.0;            ///< m/s
  double w_rps = 0.0;            ///< rad/s
  std::uint32_t slowed_by = 0;   ///< track that limits the speed (0: none)
  bool blocked = false;          ///< wants to move but an obstacle stops it
};

/// Navigation to one goal at a time.
class Navigator {
 public:
  /// Navigation state.
  enum class State : std::uint8_t { Idle, Driving, Arrived };

  /// @param planner shared global planner; must outlive the navigator
  Navigator(const NavigationConfig& config, const RobotDef& robot, GridPlanner& planner,
            std::uint64_t seed);

  /// Starts towards `goal` at `speed_mps` from `pose`. Plans at once (retries if no path).
  void start(const Vec2& goal, double speed_mps, const Pose& pose, const Perception& perception,
             double t_s);
  /// One control step. `scan` is the latest scan (or nullptr).
  NavOutput update(const Pose& pose, const Scan* scan, const Perception& perception, double t_s,
                   double dt_s);
  /// Stops navigating.
  void stop() { state_ = State::Idle; }

  /// Current state.
  State state() const { return state_; }
  /// The path being followed, metres.
  const Path& path() const { return path_; }
  /// The plan on the known map alone for the current goal, metres.
  const Path& nominal_path() const { return nominal_; }
  /// True while following a plan that goes around perceived obstacles.
  bool on_detour() const { return detour_; }
  /// Track most responsible for the current detour (0: none).
  std::uint32_t detour_cause() const { return detour_cause_; }
  /// Distance from `p` to the nominal path near the robot's progress, metres.
  double deviation(const Vec2& p);
  /// Share of the nominal path done at its point closest to `p`, 0..1 (what a navigation
  /// stack reports as route progress); 0 without a path.
  double progress(const Vec2& p) const;
  /// Path ahead of the robot (from its projection, up to `length_m`), as samples.
  void path_ahead(double length_m, double step_m, std::vector<Vec2>& out) const;
  /// Replans so far (for this navigator's life).
  int replans() const { return replans_; }
  /// Replaces the navigator's random stream (blocked-replan thresholds) with one seeded by
  /// `seed`.
  void reseed(std::uint64_t seed) { rng_ = Rng(seed); }

 private:
  bool replan(const Pose& pose, const Perception& perception, double t_s);
  void collect_dynamic(const Perception& perception, double t_s, std::vector<Vec2>& pts,
                       std::vector<std::uint32_t>& ids);
  bool path_blocked(const std::vector<Vec2>& pts, const std::vector<std::uint32_t>& ids,
                    std::uint32_t* cause) const;
  void project(const Vec2& p);

  struct Blocker {
    std::vector<Vec2> points;
    std::uint32_t track = 0;
    double until_s = 0.0;
  };

  NavigationConfig config_;
  RobotDef robot_;
  GridPlanner& planner_;
  Rng rng_;
  State state_ = State::Idle;
  Vec2 goal_ = Vec2::Zero();
  double speed_mps_ = 0.4;
  Path path_;
  Path nominal_;
  std::size_t seg_ = 0;        // path segment the robot is on
  std::size_t nominal_seg_ = 0;
  bool detour_ = false;
  bool have_path_ = false;
  std::uint32_t detour_cause_ = 0;
  std::vector<std::uint32_t> detour_tracks_;
  std::vector<Blocker> blockers_;
  double blocked_s_ = 0.0;
  double blocked_threshold_s_ = 2.0;
  double last_replan_s_ = -1e9;
  double backup_until_s_ = -1.0;
  Vec2 progress_mark_ = Vec2::Zero();
  double progress_time_s_ = 0.0;
  int replans_ = 0;
  std::vector<Vec2> scratch_pts_;
  std::vector<std::uint32_t> scratch_ids_;
};

/// A robot that came no closer to its goal or home for Scenario::tasks.stuck_after_s: the run
/// cannot go on (it would wait for that robot for ever). The message names the robot, its
/// task, where it stands and where it was going.
class StuckRobot : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A task the fleet gives a robot.
struct TaskOrder {
  std::string task_id;
  std::string home;     ///< station name
  std::string goal;     ///< station name
  double deadline_s = 0.0;  ///< DL, seconds from the start
  /// Which robot of a fleet sharing this body runs the task (its persistent factor:
  /// NoiseModel::robot_factor); -1: the robot itself.
  int unit = -1;
};

/// Where a robot gets its next task from (the simulation's task generator, later a fleet
/// manager).
class TaskSource {
 public:
  virtual ~TaskSource() = default;
  /// The next task for robot `robot` at its home, or nullopt for none (yet).
  virtual std::optional<TaskOrder> next_task(const std::string& robot, double t_s) = 0;
  /// A fixed-obstacle redraw event (task start or goal reached somewhere).
  virtual void on_event(Redraw event, double t_s) = 0;
};

/// An unknown obstacle met on one leg of a task, as perception saw it.
struct Encounter {
  /// Tracker id reported to the agent: an obstacle of the way out met again on the way
  /// back keeps its id (one encounter per leg, each with its own avoidance time).
  std::uint32_t id = 0;
  Leg leg = Leg::Outbound;       ///< Outbound, or Return (goal dwell counts as return)
  std::uint32_t track = 0;       ///< perception track
  std::vector<std::uint32_t> merged;  ///< later tracks found to be the same fixed obstacle
  Vec2 position = Vec2::Zero();  ///< where it was met, metres
  bool moving = false;           ///< perceived class
  bool spurious = false;         ///< seen once only: not counted
  double avoidance_s = 0.0;      ///< time spent avoiding it, seconds
  int truth = -1;                ///< ground truth: 1 moving, 0 fixed, -1 known/none
  EntityId truth_entity = 0;     ///< ground truth body
  bool final = false;            ///< track retired: class no longer changes
  bool frozen = false;           ///< its leg ended: figures no longer change
  int observations = 0;          ///< of its track(s)
  double seen_s = 0.0;           ///< seconds
  double speed_mps = 0.0;        ///< perceived, m/s
  bool reported_moving = false;
  double reported_avoidance_s = -1.0;
};

/// A counted obstacle with what perception measured and what it really was.
struct PerceivedObstacle {
  UnknownObstacle obstacle;         ///< as reported to the agent
  int truth = -1;                   ///< 1 really moving, 0 really fixed, -1 map geometry
  EntityKind truth_kind = EntityKind::None;  ///< what it really was
  EntityId truth_entity = 0;        ///< which body it really was
  int observations = 0;             ///< scans its track was seen in
  double seen_s = 0.0;              ///< from first to last sighting, seconds
  double speed_mps = 0.0;           ///< perceived speed (window estimate), m/s
};

/// One finished task: one output row.
struct TaskRecord {
  std::string task_id;
  std::string robot;
  std::string home;
  std::string goal;
  double start_sim_s = 0.0;        ///< simulation time at the start, seconds
  double started_at_s = 0.0;       ///< epoch seconds
  double time_of_day_s = 0.0;      ///< local time of day at the start, seconds
  double activity = 1.0;           ///< activity factor at the start
  double deadline_s = 0.0;         ///< DL, seconds
  double partial_time_s = 0.0;     ///< PT, seconds
  double total_time_s = 0.0;       ///< TT, seconds
  int fixed_unknown_outbound = 0;
  int fixed_unknown_return = 0;
  int moving_unknown_outbound = 0;
  int moving_unknown_return = 0;
  double fixed_avoidance_outbound_s = 0.0;
  double fixed_avoidance_return_s = 0.0;
  double moving_avoidance_outbound_s = 0.0;
  double moving_avoidance_return_s = 0.0;
  double distance_m = 0.0;         ///< path driven, metres
  double mean_velocity_mps = 0.0;  ///< distance / TT, m/s
  double mean_velocity_outbound_mps = 0.0;  ///< m/s
  int replans = 0;
  EndReason end = EndReason::Completed;
  bool deadline_met = false;
  // Ground truth of the counted obstacles (for measuring perception).
  int truth_fixed_outbound = 0;
  int truth_moving_outbound = 0;
  int truth_fixed_return = 0;
  int truth_moving_return = 0;
  int misclassified = 0;           ///< counted obstacles whose class is wrong
  std::vector<UnknownObstacle> obstacles;  ///< as reported to the agent
  std::vector<PerceivedObstacle> perceived;  ///< the same, with ground truth
};

/// Pictures keep at most this many samples per robot (trajectory, obstacles met), so that
/// long runs stay in bounded memory; the picture then shows the run's beginning.
constexpr std::size_t kMaxPictureSamples = 20000;

/// A robot in the simulation.
class SimRobot {
 public:
  /// Task cycle state.
  enum class Phase : std::uint8_t { Idle, Outbound, AtGoal, Return, Recover };

  /// @param world, planner, scenario must outlive the robot
  /// @param sink receives the agent's events; must outlive the robot
  SimRobot(const Scenario& scenario, std::size_t index, World& world, GridPlanner& planner,
           AgentEventSink& sink, std::uint64_t seed);

  /// Laser and perception, when a scan is due.
  void sense(double t_s);
  /// Task cycle and navigation; sets the wheel commands.
  void think(double t_s, double dt_s, TaskSource& tasks);
  /// Sends the wheel commands to the body.
  void act(double dt_s);
  /// Cancels the task in progress (a fleet manager's corrective action): the agent reports
  /// TaskFinished (Cancelled), the task's record ends as cancelled, and the robot drives
  /// home unloaded (nav_speed_mps) without a task and is free again once docked. False (and
  /// nothing changes) when the robot has no task. Call between steps, never from inside
  /// step().
  bool cancel(double t_s);
  /// True while the robot is on a task (outbound, at its goal or on its way back).
  bool in_task() const {
    return phase_ == Phase::Outbound || phase_ == Phase::AtGoal || phase_ == Phase::Return;
  }
  /// The task in progress (nullopt when none).
  const std::optional<TaskOrder>& order() const { return order_; }
  /// Re-seeds every random stream of the robot (drive slip/jitter/speed factor, laser noise,
  /// navigator, dwell and idle times) from `seed`, derived exactly as at construction; the
  /// robot's state is kept.
  void reseed(std::uint64_t seed);

  /// The robot's name.
  const std::string& name() const { return def_.name; }
  /// The robot's body.
  EntityId entity() const { return entity_; }
  /// Current pose.
  Pose pose() const;
  /// Current phase.
  Phase phase() const { return phase_; }
  /// Finished tasks since the last call (moved out).
  std::vector<TaskRecord> take_finished();
  /// Classifier figures over every obstacle met so far.
  const ClassifierStats& classifier() const { return classifier_; }
  /// Sampled trajectory (every ~0.5 s, capped), metres.
  const std::vector<Vec2>& trajectory() const { return trajectory_; }
  /// Every obstacle met (all tasks), for pictures: position and class.
  const std::vector<std::pair<Vec2, bool>>& met_obstacles() const { return met_log_; }
  /// The latest scan.
  const Scan& last_scan() const { return scan_; }
  /// Perception.
  const Perception& perception() const { return perception_; }
  /// Navigation.
  const Navigator& navigator() const { return nav_; }
  /// The drive.
  const DiffDrive& drive() const { return drive_; }
  /// The agent.
  const TaskAgent& agent() const { return agent_; }
  /// Longest time so far the robot drove without coming kStuckProgressM closer to where it
  /// was going (see Scenario::tasks.stuck_after_s), seconds.
  double longest_stall_s() const { return longest_stall_s_; }

 private:
  void begin_task(const TaskOrder& order, double t_s);
  void navigate(const std::string& station, double speed_mps, const Pose& pose, double t_s);
  void check_progress(const Pose& pose, double t_s);
  void end_leg(Leg leg, double t_s);
  void finish_task(EndReason end, double t_s, Phase next);
  void note_encounters(double t_s);
  bool is_fleet_mate(const Track& track, double radius_m) const;
  void resolve_retired();
  Encounter* encounter_for(std::uint32_t track, Leg leg, const Vec2& where, bool create);
  std::uint32_t encounter_id(std::uint32_t track, Leg leg, const Vec2& where, bool maybe_fixed);
  void refresh_class(Encounter& e) const;
  bool walked_off(const Track& track, const Encounter& e) const;
  void report(double t_s, bool force);
  Leg counting_leg() const { return phase_ == Phase::Outbound ? Leg::Outbound : Leg::Return; }
  double epoch(double t_s) const { return scenario_.start_epoch_s + t_s; }

  const Scenario& scenario_;
  RobotDef def_;
  World& world_;
  EntityId entity_ = 0;
  DiffDrive drive_;
  NoiseModel noise_;
  double move_off_s_ = 0.0;  ///< the outbound leg's start delay ends at this time, seconds
  Laser laser_;
  Perception perception_;
  Navigator nav_;
  TaskAgent agent_;
  Scan scan_;
  bool have_scan_ = false;
  double next_scan_s_ = 0.0;
  double scan_period_s_ = 0.1;
  Rng rng_;
  Phase phase_ = Phase::Idle;
  double next_poll_s_ = 0.0;
  std::optional<TaskOrder> order_;
  double task_start_s_ = 0.0;
  double goal_time_s_ = 0.0;
  double dwell_until_s_ = 0.0;
  double next_progress_s_ = 0.0;
  double distance_m_ = 0.0;
  double distance_outbound_m_ = 0.0;
  Vec2 last_position_ = Vec2::Zero();
  int replans_at_start_ = 0;
  std::uint32_t next_encounter_id_ = 1;
  std::vector<Encounter> encounters_;
  std::vector<Track> retired_;     // retired tracks still referenced by live encounters
  TaskRecord record_;
  std::vector<TaskRecord> finished_;
  ClassifierStats classifier_;
  std::vector<Vec2> trajectory_;
  double next_traj_s_ = 0.0;
  std::vector<std::pair<Vec2, bool>> met_log_;
  std::vector<Vec2> ahead_;
  std::vector<Vec2> mates_;        // fleet-mates' positions (perception.fleet_known)
  std::vector<EntityId> mate_ids_;
  double cmd_v_ = 0.0;
  double cmd_w_ = 0.0;
  std::string nav_station_;        // where the navigator is driving to
  std::string last_task_id_;       // the latest task, for messages
  double best_distance_m_ = 0.0;   // closest the robot came to nav_station_ so far
  double stall_since_s_ = 0.0;     // when it last came kStuckProgressM closer
  double longest_stall_s_ = 0.0;
};

/// "idle" / "outbound" / "at_goal" / "return" / "recover".
const char* to_string(SimRobot::Phase phase);

}  // namespace punctual::sim
