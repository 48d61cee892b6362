#pragma once
/// What each experiment runs: one JobSpec per independent simulation run. A job is run in
/// its own process (one b2World each), so jobs run in parallel and a job may fork() itself
/// to re-simulate a return leg.

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <punctual/engine/EngineConfig.hpp>
#include <punctual/sim/Scenario.hpp>

namespace punctual::experiments {

/// A phase of predictions: `tasks` tasks judged under one label.
struct PhaseSpec {
  std::string name;     ///< label written in the rows' `phase` column
  std::size_t tasks = 0;  ///< tasks in the phase; > 0
  /// When set, the engine's auxiliary mechanism is switched to this at the phase start
  /// (an AuxiliaryCommand, as a fleet manager would send).
  std::optional<AuxiliarySetting> engine_auxiliary;
};

/// One simulation run of an experiment.
struct JobSpec {
  std::string name;          ///< unique job name (file names)
  /// "static", "corridor", "aux-return", "warehouse", "shared-route"; "-cal" appended
  /// for a rerun under the calibrated drive noise ("static-cal", ...).
  std::string experiment;
  std::string config;        ///< label of the configuration (scenario name)
  std::string scenario;      ///< scenario path, or a shipped name
  std::uint64_t seed = 1;    ///< simulation seed
  std::int64_t history_capacity = 1000;  ///< main-history records kept (environment)
  std::size_t min_history = 10;          ///< engine: fewer records means LEARNING mode
  /// Learning ends when the route's main history holds this many records (0: unused).
  std::size_t learn_until_history = 0;
  /// Learning is exactly this many tasks (used when learn_until_history is 0).
  std::size_t learn_tasks = 0;
  /// Prediction phases, in order (task-count runs).
  std::vector<PhaseSpec> phases;
  /// > 0: a time-based run (many robots) that stops starting tasks after this much
  /// simulated time, seconds; phases are then named by the activity at the task's start.
  double run_for_s = 0.0;
  std::size_t robots = 0;             ///< 0: every robot of the scenario; else the first N
  double start_time_of_day_s = -1.0;  ///< >= 0: the clock starts at this local time, seconds
  double deadline_offset_min_s = 0.0; ///< DL = TAT + U[min, max], seconds
  double deadline_offset_max_s = 0.0; ///< seconds
  /// Obstacles absent until this many tasks have started, by obstacle name (overrides the
  /// scenario file, so that quick runs keep the experiment's shape).
  std::map<std::string, std::size_t> obstacles_after_tasks;
  /// Take the `redraw: goal_reached` obstacles away at every task start (they are then only
  /// there from a goal to the end of its task, as the paper put its extra obstacles).
  bool clear_return_obstacles = false;
  /// Local time of day at which that redraw is made, seconds; must lie outside the
  /// obstacles' appear window (so the draw always comes out absent).
  double clear_time_of_day_s = 4 * 3600.0 + 59 * 60.0 + 30.0;
  std::size_t limit_branches = 0;     ///< re-simulated return legs per prediction; 0: none
  /// Over the full stack: the agents publish over DDS to punctual-service (PostgreSQL
  /// behind it), whose predictions make the `paper` column (see run_job).
  bool full_stack = false;
  double risk_level = 0.5;            ///< P(miss) at or above this is a MISS verdict
  /// Early warning: P(miss) at or above this on the way out raises the warning; in (0, 1).
  /// The service's default (EarlyWarningConfig::risk_threshold).
  double early_risk_level = EarlyWarningConfig{}.risk_threshold;
  /// Drive-noise preset every robot of the scenario gets ("legacy", "calibrated"); "" keeps
  /// the scenario's own noise.
  std::string noise_preset;
  /// When set, every robot gets exactly this noise (after the preset): the calibration's base runs.
  std::optional<sim::DriveNoise> noise;
  /// > 0: the scenario's (single) robot stands for a fleet of this many robots sharing its
  /// route: each task is run by one of them, drawn at random, with that robot's own persistent
  /// factor (DriveNoise::robot_speed_sd); the rows' robot column names it ("pioneer-1#3").
  std::size_t fleet_robots = 0;
};

/// Throws std::invalid_argument naming the job and field when a spec is malformed.
void validate_job(const JobSpec& job);

/// Sizes of the evaluation.
struct PlanSizes {
  std::vector<std::size_t> static_sizes;  ///< history sizes of the static experiment
  std::size_t static_predictions = 100;   ///< predictions per static configuration and size
  std::size_t corridor_learning = 100;    ///< corridor: clean learning runs (history size)
  std::size_t corridor_predictions = 100; ///< corridor: predictions
  std::size_t aux_phase_a = 50;           ///< aux-return: before the return obstacles
  std::size_t aux_phase_b = 50;           ///< aux-return: return obstacles, mechanism off
  std::size_t aux_phase_c = 100;          ///< aux-return: return obstacles, mechanism on
  std::size_t warehouse_robots = 20;      ///< warehouse robots
  double warehouse_start_tod_s = 7 * 3600.0;  ///< local time the warehouse run starts
  double warehouse_run_s = 10 * 3600.0;   ///< simulated time of the warehouse run
  std::size_t limit_branches = 15;        ///< re-simulated return legs per prediction (corridor)
  /// Re-simulated return legs per prediction of the static runs, at the largest history
  /// size only (the static return leg is pure drive noise; the limit is the same at every
  /// size and costs most there).
  std::size_t static_limit_branches = 11;
  /// Re-simulated return legs of the corridor and aux-return runs under the calibrated
  /// preset (the static ones get static_limit_branches under both presets).
  std::size_t calibrated_limit_branches = 0;
  /// Shared route (the calibrated robot as a fleet of `shared_route_robots` on paper_c1):
  /// learning runs (the history's capacity) and predictions.
  std::size_t shared_route_robots = 5;
  std::size_t shared_route_learning = 200;
  std::size_t shared_route_predictions = 300;
};

/// The full-size evaluation (the paper's sizes).
PlanSizes full_sizes();
/// Small sizes for the test (the same experiments, seconds of run time).
PlanSizes quick_sizes();

/// Every job of the evaluation, longest first (so a pool finishes early).
std::vector<JobSpec> make_plan(const PlanSizes& sizes, std::uint64_t seed);

/// Folder of the experiments' own scenario files.
std::string experiments_scenario_dir();

}  // namespace punctual::experiments
