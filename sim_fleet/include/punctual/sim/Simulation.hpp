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
  AgentEventSink* sink = nullptr;  ///< receives every robot's agent events; nullptr: dropped
};

/// A running simulation.
class Simulation : public TaskSource {
 public:
  /// Builds the world from `scenario`. Throws std::invalid_argument on a bad scenario.
  Simulation(Scenario scenario, SimulationOptions options);
  ~Simulation() override;
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  /// Advances by one fixed time step (Scenario::time_step_s).
  void step();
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
  /// Classifier figures over all robots (counted obstacles).
  ClassifierStats classifier() const;
  /// The scenario.
  const Scenario& scenario() const { return scenario_; }
  /// The world.
  const World& world() const { return *world_; }
  /// The robots.
  const std::vector<std::unique_ptr<SimRobot>>& robots() const { return robots_; }
  /// The unknown obstacles.
  const ObstacleField& obstacles() const { return *obstacles_; }
  /// The options.
  const SimulationOptions& options() const { return options_; }

  // TaskSource
  std::optional<TaskOrder> next_task(const std::string& robot, double t_s) override;
  void on_event(Redraw event, double t_s) override;

 private:
  double deadline_for(const std::string& route, double t_s);
  std::vector<Pose> robot_poses() const;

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
};

}  // namespace punctual::sim
