#pragma once
/// The fleet manager of the simulated warehouse: it assigns tasks with deadlines, reads the
/// service's predictions and outcomes, and takes a corrective action on a predicted MISS.
///
/// Tasks: the routes come from the scenario's task generator (Simulation::next_task());
/// the deadline from the fleet's DeadlinePolicy (the scenario's unless overridden):
/// - fixed: `value_s`;
/// - uniform: drawn from [min_s, max_s) (the manager's own seeded stream);
/// - relative_to_tat: TAT *as the service knows it* (EstimateRequest/EstimateReply through
///   the ServiceLink: the engine's estimate in-process, the service's over DDS) plus an
///   offset drawn from [offset_min_s, offset_max_s]; `fallback_s` while the service has
///   fewer than `min_history` records of the route (or gives no answer).
///
/// Corrective actions, applied after the step in which the MISS was predicted (never from
/// inside a sink call: see Simulation):
/// - `log`: recorded only; the robot carries on.
/// - `cancel`: the robot abandons the task (TaskAgent cancel: TaskFinished Cancelled), drives
///   home unloaded and is free for the next task once docked.
/// - `reassign`: the goal's load is handed to another robot. The idle robot (docked, no task,
///   none promised) nearest to the goal in straight line takes it over: it is given, before
///   any other task, a *takeover task* from its own home to the same goal and back, with a
///   deadline from the fleet's policy for that route (a new task, a new prediction). The
///   original task is cancelled as for `cancel` and its robot freed. With no idle robot the
///   action is `reassign-none` and the robot carries on (as for `log`).
///
/// Per task the manager records the prediction, the outcome and the action (TaskFleetInfo):
/// "" (no MISS, or not in PREDICTION mode), "log", "cancel", "reassign:<robot>" (the
/// original task; <robot> took it over), "reassign-none", and "takeover:<task id>" on a
/// takeover task.
///
/// Threads: the TaskSource side and after_step() run on the simulation's thread; the
/// ServiceOutputSink side may be called from any thread (a DDS dispatcher) and only records
/// what it is given under a mutex.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <punctual/core/Messages.hpp>
#include <punctual/sim/Random.hpp>
#include <punctual/sim/Simulation.hpp>

namespace punctual::sim {

/// What the fleet manager does on a predicted MISS.
enum class CorrectiveAction : std::uint8_t {
  Log = 0,       ///< record it only
  Cancel = 1,    ///< the robot abandons the task and returns home, free
  Reassign = 2,  ///< the nearest idle robot takes the goal's load over; the robot is freed
};

/// "log" / "cancel" / "reassign".
const char* to_string(CorrectiveAction action);
/// Parses "log", "cancel" or "reassign"; throws std::invalid_argument otherwise.
CorrectiveAction parse_corrective_action(const std::string& name);

/// Parses a deadline policy given as text: "fixed:VALUE", "uniform:MIN:MAX" or
/// "tat:OFFSET_MIN:OFFSET_MAX[:MIN_HISTORY[:FALLBACK]]" (seconds; MIN_HISTORY records).
/// Throws std::invalid_argument naming `field` for anything else.
DeadlinePolicy parse_deadline_policy(const std::string& text, const std::string& field = "deadline");

/// The service as the fleet manager sees it: estimates of a route before assigning a task.
class EstimateSource {
 public:
  virtual ~EstimateSource() = default;
  /// The route's statistics as the service knows them (count 0 when it has no record);
  /// nullopt when there is no answer.
  virtual std::optional<RouteStatistics> estimate(const RouteKey& route) = 0;
};

/// Settings of the fleet manager.
struct FleetConfig {
  CorrectiveAction action = CorrectiveAction::Log;  ///< on a predicted MISS
  /// Deadline policy; nullopt: the scenario's (tasks.deadline).
  std::optional<DeadlinePolicy> deadline;
  std::uint64_t seed = 1;  ///< seeds the manager's draws (uniform deadlines, offsets)
  /// Prefixed to every task id ("<run_id>-<id>") so that runs against one service's store
  /// do not reuse ids (the service ignores a task id it has already finished); empty: none.
  std::string run_id;
};

/// What the fleet knows of one task.
struct TaskFleetInfo {
  std::string task_id;
  std::string robot;
  double deadline_s = 0.0;                 ///< DL given, seconds
  std::string deadline_source;             ///< "fixed", "uniform", "tat", "fallback"
  std::optional<Prediction> prediction;    ///< the service's prediction at goal
  std::optional<OutcomeMessage> outcome;   ///< the service's outcome
  std::string action;                      ///< see the file comment
};

/// Running figures of the fleet, from the service's outcomes.
struct FleetStats {
  std::size_t assigned = 0;     ///< tasks given out (takeovers included)
  std::size_t predictions = 0;  ///< predictions received
  std::size_t prediction_mode = 0;  ///< of them in PREDICTION mode
  std::size_t predicted_miss = 0;   ///< of them MISS
  std::size_t outcomes = 0;     ///< outcomes received
  std::size_t judged = 0;       ///< outcomes with a known correctness
  std::size_t correct = 0;      ///< judged and right
  std::size_t cancelled = 0;    ///< tasks cancelled by a corrective action
  std::size_t reassigned = 0;   ///< tasks handed to another robot
  /// correct / judged; 0 when nothing was judged.
  double correct_rate() const {
    return judged > 0 ? static_cast<double>(correct) / static_cast<double>(judged) : 0.0;
  }
};

/// The fleet manager. See the file comment.
class FleetManager : public TaskSource, public ServiceOutputSink {
 public:
  /// @param estimates where TATs come from for relative_to_tat deadlines (nullptr: none,
  ///        the fallback is used); must outlive the manager
  FleetManager(FleetConfig config, EstimateSource* estimates);
  ~FleetManager() override;
  FleetManager(const FleetManager&) = delete;
  FleetManager& operator=(const FleetManager&) = delete;

  /// Uses `sim`'s task generator for the routes and passes redraw events on to it. Call
  /// once, before the first step; `sim` must outlive the manager (or be detached with
  /// attach(nullptr)).
  void attach(Simulation* sim);
  /// Applies the corrective actions decided during the last step (call after each step).
  void after_step();

  // TaskSource (the simulation's thread).
  std::optional<TaskOrder> next_task(const std::string& robot, double t_s) override;
  void on_event(Redraw event, double t_s) override;

  // ServiceOutputSink (any thread).
  void publish_prediction(const PredictionMessage& message) override;
  void publish_outcome(const OutcomeMessage& message) override;
  void publish_summary(const EnvironmentSummary& summary) override;
  void publish_estimate(const EstimateReply& reply) override;

  /// What is known of a task; nullopt when the manager did not assign it.
  std::optional<TaskFleetInfo> info(const std::string& task_id) const;
  /// Every task assigned, in order of assignment.
  std::vector<TaskFleetInfo> tasks() const;
  /// Running figures.
  FleetStats stats() const;
  /// The settings.
  const FleetConfig& config() const { return config_; }

 private:
  struct Pending {
    std::string task_id;
    std::string robot;
  };
  double deadline_for(const RouteKey& route, std::string& source);
  void reassign(const Pending& p);

  FleetConfig config_;
  EstimateSource* estimates_;
  Simulation* sim_ = nullptr;
  Rng rng_;
  std::map<std::string, std::deque<TaskOrder>> takeovers_;  // robot -> promised tasks
  std::size_t takeover_seq_ = 0;

  mutable std::mutex mutex_;  // what follows
  std::map<std::string, TaskFleetInfo> tasks_;
  std::vector<std::string> order_;
  std::vector<Pending> pending_;  // predicted MISS, in the order the predictions came
  FleetStats stats_;
};

}  // namespace punctual::sim
