#pragma once
// Ended task ids kept in memory, so that a replayed event of an ended task is recognised
// without a store lookup. Bounded: the oldest are forgotten first (the store still knows).

#include <cstddef>
#include <deque>
#include <optional>
#include <string>
#include <unordered_map>

namespace punctual::engine_detail {

/// What is remembered of an ended task.
struct Ended {
  std::string environment;
  bool had_goal = false;
  /// This engine published the task's outcome; false when it learnt of the end from the
  /// store, or the publication failed (a replayed finish then publishes it again).
  bool outcome_published = false;
};

/// The remembered ended tasks. Not thread-safe: the engine's mutex guards it.
class EndedTasks {
 public:
  /// @param capacity tasks remembered at most (>= 1)
  explicit EndedTasks(std::size_t capacity) : capacity_(capacity) {}

  /// The task, when it is remembered.
  std::optional<Ended> find(const std::string& task_id) const;
  /// True when the task is remembered.
  bool contains(const std::string& task_id) const { return ended_.count(task_id) != 0; }
  /// Remembers (or updates) an ended task, forgetting the oldest beyond the capacity.
  void remember(const std::string& task_id, Ended ended);
  /// Records that the task's outcome was published (no-op when it is not remembered).
  void mark_published(const std::string& task_id);

 private:
  std::size_t capacity_;
  std::unordered_map<std::string, Ended> ended_;
  std::deque<std::string> order_;
};

}  // namespace punctual::engine_detail
