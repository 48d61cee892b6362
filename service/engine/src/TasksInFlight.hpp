#pragma once
// The tasks in flight: started, not ended, with what the engine keeps of each between its
// events (state, goal, prediction, snapshot, early-warning pacing).

#include <cstddef>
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
  /// Automatic mode: the verdict "off" and each candidate criterion gave at the goal.
  std::vector<std::pair<AuxiliaryCriterion, Verdict>> replay;
  std::optional<double> last_warning_s;  ///< elapsed_s of the last early warning sent
  bool warned = false;                   ///< an early warning said `warning` already
  PaceReference pace;                    ///< where the early warning measures the pace from
};

/// The tasks in flight by id. Not thread-safe: the engine's mutex guards it.
class TasksInFlight {
 public:
  /// The task; nullptr when it is not in flight.
  InFlight* find(const std::string& task_id);
  /// The task; nullptr when it is not in flight.
  const InFlight* find(const std::string& task_id) const;
  /// Adds (or replaces) a task; returns it.
  InFlight& put(const std::string& task_id, InFlight task);
  /// Removes a task (no-op when absent).
  void erase(const std::string& task_id);
  /// Ids of the robot's tasks in flight.
  std::vector<std::string> of_robot(const std::string& robot_id) const;
  /// Tasks in flight.
  std::size_t size() const { return tasks_.size(); }

 private:
  std::unordered_map<std::string, InFlight> tasks_;
};

}  // namespace punctual::engine_detail
