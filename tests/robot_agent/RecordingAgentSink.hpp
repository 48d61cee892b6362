#pragma once
// An AgentEventSink that keeps every event, in order, for assertions.

#include <string>
#include <variant>
#include <vector>

#include <punctual/core/Messages.hpp>

namespace punctual::test {

class RecordingAgentSink : public AgentEventSink {
 public:
  using Event = std::variant<TaskStarted, TaskProgress, GoalReached, TaskFinished>;

  void on_task_started(const TaskStarted& e) override { events.emplace_back(e); }
  void on_progress(const TaskProgress& e) override { events.emplace_back(e); }
  void on_goal_reached(const GoalReached& e) override { events.emplace_back(e); }
  void on_task_finished(const TaskFinished& e) override { events.emplace_back(e); }

  template <typename T>
  std::vector<T> all() const {
    std::vector<T> out;
    for (const Event& e : events) {
      if (const T* t = std::get_if<T>(&e)) out.push_back(*t);
    }
    return out;
  }

  std::vector<Event> events;
};

}  // namespace punctual::test
