#include <punctual/agent/TaskAcceptance.hpp>

#include <cmath>
#include <cstdio>
#include <utility>

#include <punctual/core/Formula.hpp>
#include <punctual/core/Printable.hpp>

namespace punctual {
namespace {

std::string seconds_or_unknown(double s) {
  if (!std::isfinite(s)) return "unknown";
  char text[32];
  std::snprintf(text, sizeof text, "%.2fs", s);
  return text;
}

}  // namespace

AcceptanceWatch::AcceptanceWatch(std::string robot_id, AgentEventSink& next)
    : robot_id_(std::move(robot_id)), next_(next) {}

void AcceptanceWatch::on_task_started(const TaskStarted& event) {
  {
    // Before the event leaves: the acknowledgement may come back before next_ returns.
    std::lock_guard<std::mutex> lock(mutex_);
    started_.insert(event.task_id);
  }
  next_.on_task_started(event);
}

void AcceptanceWatch::on_progress(const TaskProgress& event) { next_.on_progress(event); }

void AcceptanceWatch::on_goal_reached(const GoalReached& event) { next_.on_goal_reached(event); }

void AcceptanceWatch::on_task_finished(const TaskFinished& event) {
  next_.on_task_finished(event);
}

std::optional<std::string> AcceptanceWatch::on_task_accepted(const TaskAcceptedMessage& message) {
  if (message.robot_id != robot_id_) return std::nullopt;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (started_.count(message.task_id) == 0) return std::nullopt;
    if (!accepted_.insert(message.task_id).second) return std::nullopt;
  }
  return describe_acceptance(message);
}

std::size_t AcceptanceWatch::started() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return started_.size();
}

std::size_t AcceptanceWatch::accepted() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return accepted_.size();
}

bool AcceptanceWatch::is_accepted(const std::string& task_id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return accepted_.count(task_id) != 0;
}

std::string describe_acceptance(const TaskAcceptedMessage& m) {
  char line[1024];  // the id escaped: up to 4 bytes each
  std::snprintf(line, sizeof line,
                "accepted task=%s mode=%s records=%zu needed=%zu PAT=%s TAT=%s "
                "expected_total=%s DL=%.2fs",
                printable(m.task_id).c_str(), to_string(m.mode), m.history_count, m.min_history,
                seconds_or_unknown(m.pat_s).c_str(), seconds_or_unknown(m.tat_s).c_str(),
                seconds_or_unknown(m.expected_total_s).c_str(), m.deadline_s);
  return line;
}

}  // namespace punctual
