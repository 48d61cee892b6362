#pragma once
// The tasks in flight: started, not ended, with what the engine keeps of each between its
// events (state, goal, prediction, snapshot, early-warning pacing).

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include <punctual/core/Messages.hpp>
#include <punctual/core/Predictors.hpp>
#include <punctual/core/Snapshot.hpp>
#include <punctual/store/HistoryStore.hpp>

namespace punctual::engine_detail {

/// One task in flight.
struct InFlight {
  TaskStarted started;
  TaskState state = TaskState::Started;
  std::optional<GoalReached> goal;
  std::optional<Prediction> prediction;
  std::string cache_key;  ///< its route's entry in the RouteCache
  /// The history as read when the task started (what it is predicted from with
  /// HistoryRead::TaskStart); nullopt when the route could not be read then.
  std::optional<HistorySnapshot> snapshot;
  bool resumed_before_goal = false;  ///< taken over from the store before its goal
  /// A resumed task's completed finish that came before its goal, waiting for it
  /// (EngineConfig::resumed_goal_grace_s).
  std::optional<TaskFinished> finish_before_goal;
  double finish_waiting_since_s = 0.0;  ///< service-clock seconds the finish came at
  bool goal_wait_over = false;          ///< the wait ran out: the next finish is booked
  /// Automatic mode: the verdict "off" and each candidate criterion gave at the goal.
  std::vector<std::pair<AuxiliaryCriterion, Verdict>> replay;
  std::optional<double> last_warning_s;  ///< elapsed_s of the last early warning sent
  bool warned = false;                   ///< an early warning said `warning` already
  PaceReference pace;                    ///< where the early warning measures the pace from
  /// Robot-clock epoch seconds at which a later task of the same robot started: from then
  /// on this one only waits for its finish, which may still be on its way (the topics are
  /// separate), for EngineConfig::replaced_grace_s of robot time.
  std::optional<double> replaced_at_s;
  /// Service-clock seconds (EngineConfig::clock_s) at which the engine learnt that this
  /// task was replaced: it also waits replaced_grace_s of the service's own time, as a
  /// robot's clock can run far ahead of the wire (events replayed from a file, a burst).
  std::optional<double> replaced_seen_s;
};

/// The tasks in flight by id, indexed by robot (a robot has one or two tasks in flight, so
/// per-robot queries cost O(1) whatever the fleet). Not thread-safe: the engine's mutex
/// guards it. A task's robot_id must not be changed through find().
class TasksInFlight {
 public:
  /// The task; nullptr when it is not in flight.
  InFlight* find(const std::string& task_id);
  /// The task; nullptr when it is not in flight.
  const InFlight* find(const std::string& task_id) const;
  /// Adds (or replaces) a task; returns it.
  InFlight& put(const std::string& task_id, InFlight task);
  /// Removes a task (no-op when absent); the robot's clock is forgotten with its last task.
  void erase(const std::string& task_id);
  /// Ids of the robot's tasks in flight.
  std::vector<std::string> of_robot(const std::string& robot_id) const;
  /// Marks every task of the robot but `current_id` that started no later than `at_s` as
  /// replaced at `at_s` (an earlier mark is kept).
  /// @param at_s robot-clock epoch seconds, the start of the task that replaced them
  /// @param seen_s service-clock seconds now (kept from the first mark)
  void mark_replaced(const std::string& robot_id, double at_s, const std::string& current_id,
                     double seen_s);
  /// Notes robot-clock time `at_s` (epoch seconds) seen on one of the robot's events; the
  /// robot's clock is the latest time noted.
  void note_robot_time(const std::string& robot_id, double at_s);
  /// note_robot_time(robot_id, at_s), then robot_time(robot_id), in one lookup; epoch seconds.
  double advance_robot_time(const std::string& robot_id, double at_s);
  /// The latest robot-clock time noted for the robot (epoch seconds); nullopt when none.
  std::optional<double> robot_time(const std::string& robot_id) const;
  /// Robots with at least one replaced task in flight.
  std::vector<std::string> robots_with_replaced() const;
  /// The latest start among the robot's tasks in flight, robot-clock epoch seconds;
  /// nullopt when it has none.
  std::optional<double> latest_start(const std::string& robot_id) const;
  /// Ids of the robot's replaced tasks whose grace has run out on both clocks: robot-clock
  /// time `now_s` (epoch seconds) and service-clock time `seen_now_s` (seconds), each at
  /// least `grace_s` after the replacement; `except_id` excluded.
  std::vector<std::string> replaced_due(const std::string& robot_id, double now_s,
                                        double seen_now_s, double grace_s,
                                        const std::string& except_id) const;
  /// Ids of the robot's replaced tasks that started before `started_at_s` (epoch seconds).
  std::vector<std::string> replaced_before(const std::string& robot_id,
                                           double started_at_s) const;
  /// Tasks in flight.
  std::size_t size() const { return tasks_.size(); }
  /// Tasks in flight per environment.
  std::map<std::string, std::size_t> per_environment() const {
    std::map<std::string, std::size_t> counts;
    for (const auto& [id, task] : tasks_) ++counts[task.started.route.environment];
    return counts;
  }

 private:
  /// One robot: its tasks in flight (id and node, stable in tasks_ until erased) in the
  /// order put, and its clock. Each per-sample query costs one lookup of the robot and no
  /// lookup of its tasks.
  struct Robot {
    std::vector<std::pair<std::string, InFlight*>> tasks;
    std::optional<double> clock;  ///< latest robot time noted, epoch seconds
  };
  // The robot's entry when it has tasks in flight; nullptr otherwise.
  const Robot* robot_with_tasks(const std::string& robot_id) const;
  // Removes the task from its robot's entry; `forget_clock`: drop the entry when it was the
  // robot's last task (else an entry with no task keeps its clock).
  void unindex(const std::string& robot_id, const std::string& task_id, bool forget_clock);

  std::unordered_map<std::string, InFlight> tasks_;
  std::unordered_map<std::string, Robot> robots_;  ///< robot -> its tasks and clock
};

}  // namespace punctual::engine_detail
