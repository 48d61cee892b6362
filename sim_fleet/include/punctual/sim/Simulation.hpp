#pragma once
/// A simulation run: the world, the robots, the unknown obstacles and the task generator,
/// stepped with a fixed time step. Deterministic: the same scenario and seed give the same
/// results, bit for bit, on the same binary.

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <punctual/core/Messages.hpp>
#include <punctual/sim/Obstacles.hpp>
#include <punctual/sim/Robot.hpp>

namespace punctual::sim {

/// Run settings.
struct SimulationOptions {
  std::uint64_t seed = 1;          ///< seeds every random stream of the run
  std::size_t max_tasks = 0;       ///< tasks to start in total; 0 = no limit
  /// Receives every robot's agent events; nullptr: dropped. Events are delivered
  /// synchronously on the thread that calls step(), from inside step() (obstacle updates
  /// while each robot senses, lifecycle events while it thinks), robot after robot; see
  /// Simulation.
  AgentEventSink* sink = nullptr;
  /// Where idle robots get their tasks (and deadlines) from; nullptr = the scenario's built-in
  /// generator (the Simulation itself). Called synchronously from inside step(), like `sink`;
  /// must outlive the simulation. Its on_event() receives the fixed-obstacle redraw events and
  /// must pass them on to Simulation::on_event() for `redraw: task_start/goal_reached`
  /// obstacles to work (FleetManager does).
  TaskSource* task_source = nullptr;
};

/// A running simulation.
///
/// Threads and re-entrancy: a Simulation is used from one thread. Agent events
/// (SimulationOptions::sink) and task requests (SimulationOptions::task_source) are made
/// synchronously from inside step(), robot after robot: TaskProgress obstacle updates while
/// a robot senses, TaskStarted / progress / GoalReached / TaskFinished while it thinks. So a
/// PredictionEngine as the sink makes its prediction (and calls its output sink) inside the
/// GoalReached call, inside step(). A callee may read
/// anything of the simulation through its const accessors (time_s(), robots(), results(),
/// obstacles(), world(), ...) during such a call: every one of them is in a consistent state
/// (results() holds the tasks finished before this step; the robot that reports has already
/// updated its own record). A callee must not call step(), run_for(), run_tasks() or
/// reseed_noise() from inside the call (it throws std::logic_error); a corrective action
/// (SimRobot::cancel()) decided there is queued and applied after step() (FleetManager
/// does this). A TaskFinished event is
/// delivered inside step() before its TaskRecord appears in results(), which happens at the
/// end of the same step().
class Simulation : public TaskSource {
 public:
  /// Builds the world from `scenario`. Throws std::invalid_argument on a bad scenario.
  Simulation(Scenario scenario, SimulationOptions options);
  ~Simulation() override;
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  /// Advances by one fixed time step (Scenario::time_step_s).
  void step();
  /// Re-seeds every random stream that shapes what happens from now on (each robot's wheel
  /// slip, speed jitter and per-leg speed factor, laser noise, navigator, dwell and idle
  /// times; people's and forklifts' motion, pauses and arrivals; the unknown fixed obstacles'
  /// appear/disappear draws; the built-in task generator) from (SimulationOptions::seed,
  /// `salt`), leaving the world state (poses, velocities, tracks, obstacles present, tasks in
  /// progress, the current slip state) as it is. Used after a process fork() to re-simulate
  /// what follows (e.g. a return leg) with fresh noise from the same state. The same
  /// (seed, salt) from the same state gives the same continuation; different salts give
  /// independent ones.
  void reseed_noise(std::uint64_t salt);
  /// Steps for `seconds` of simulated time.
  void run_for(double seconds);
  /// Steps until `max_tasks` tasks have finished (or `max_sim_s` of simulated time passed).
  /// `progress` is called about every `progress_every_steps` steps.
  void run_tasks(double max_sim_s, const std::function<void(const Simulation&)>& progress = {},
                 std::uint64_t progress_every_steps = 2000);

  /// Simulated time, seconds.
  double time_s() const { return time_s_; }
  /// Steps taken.
  std::uint64_t steps() const { return steps_; }
  /// Tasks started so far.
  std::size_t tasks_started() const { return tasks_started_; }
  /// Finished tasks, in order of completion.
  const std::vector<TaskRecord>& results() const { return results_; }
  /// True when max_tasks tasks have finished.
  bool done() const { return options_.max_tasks > 0 && results_.size() >= options_.max_tasks; }
  /// The robot that drove longest without progress towards where it was going, and that
  /// time, seconds (see Scenario::tasks.stuck_after_s); {"", 0} before any drive.
  std::pair<std::string, double> longest_stall() const;
  /// Classifier figures over all robots (counted obstacles).
  ClassifierStats classifier() const;
  /// The scenario.
  const Scenario& scenario() const { return scenario_; }
  /// The world.
  const World& world() const { return *world_; }
  /// The robots.
  const std::vector<std::unique_ptr<SimRobot>>& robots() const { return robots_; }
  /// The robot named `name`; nullptr when there is none.
  SimRobot* find_robot(const std::string& name);
  /// The unknown obstacles.
  const ObstacleField& obstacles() const { return *obstacles_; }
  /// The options.
  const SimulationOptions& options() const { return options_; }
  /// A redraw event at simulated time `t_s` whose draws are made as if it were
  /// `time_of_day_s` local time (seconds after 00:00): outside the obstacles' appear window
  /// it takes them away. What is put down or taken away is recorded at `t_s`.
  void redraw_at_time_of_day(Redraw event, double t_s, double time_of_day_s);

  // TaskSource
  std::optional<TaskOrder> next_task(const std::string& robot, double t_s) override;
  void on_event(Redraw event, double t_s) override;

 private:
  double deadline_for(const std::string& route, double t_s);
  std::vector<Pose> robot_poses() const;
  void seed_streams(std::uint64_t seed);

  Scenario scenario_;
  SimulationOptions options_;
  std::unique_ptr<AgentEventSink> null_sink_;
  std::unique_ptr<World> world_;
  std::vector<std::unique_ptr<GridPlanner>> planners_;
  std::vector<std::unique_ptr<SimRobot>> robots_;
  std::unique_ptr<ObstacleField> obstacles_;
  Rng task_rng_;
  double time_s_ = 0.0;
  std::uint64_t steps_ = 0;
  std::size_t tasks_started_ = 0;
  std::map<std::string, std::size_t> task_seq_;
  std::map<std::string, std::deque<double>> clean_tt_;  // route -> TT of clean tasks
  std::vector<TaskRecord> results_;
  std::vector<Pose> poses_;
  bool in_step_ = false;
};

}  // namespace punctual::sim
