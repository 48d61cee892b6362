#pragma once
// Events rejected only for their order (a goal or a finish before its task's start, a
// completed finish before its goal), kept in case the missing predecessor still arrives.
// The topics are separate: their readers may match an agent at different moments.

#include <cstddef>
#include <deque>
#include <string>
#include <variant>
#include <vector>

#include <punctual/core/Messages.hpp>

namespace punctual::engine_detail {

/// An event that may be held.
using HeldEvent = std::variant<GoalReached, TaskFinished>;

/// One held event.
struct Held {
  std::string task_id;
  HeldEvent event;
  std::string counted_in;  ///< summary whose rejected count it is in
};

/// The held events, oldest first, at most `capacity` (the oldest go first). Not
/// thread-safe: the engine's mutex guards it.
class HeldEvents {
 public:
  /// @param capacity events kept at most; 0 holds none
  explicit HeldEvents(std::size_t capacity) : capacity_(capacity) {}

  /// Keeps an event that came before the one it follows; `counted_in` is the summary it
  /// was counted as rejected in, to be taken back when it is recovered.
  void hold(const std::string& task_id, HeldEvent event, const std::string& counted_in);
  /// Removes and returns the events held for a task, goals before finishes (the order the
  /// held ones missed), otherwise in the order they came.
  std::vector<Held> take(const std::string& task_id);
  /// True when a finish of the task is held.
  bool holds_finish(const std::string& task_id) const;
  /// Events held.
  std::size_t size() const { return held_.size(); }

 private:
  std::size_t capacity_;
  std::deque<Held> held_;
};

}  // namespace punctual::engine_detail
