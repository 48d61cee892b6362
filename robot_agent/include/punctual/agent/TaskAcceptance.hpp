#pragma once
/// The agent's view of the service's acknowledgements (TaskAccepted): which of the tasks this
/// agent started the service has taken, and what it expects of each.
///
/// An AcceptanceWatch sits between a TaskAgent and the sink that carries its events (the
/// DDS writer): it notes each task the agent starts and passes every event on unchanged.
/// Acknowledgements come from the service's output (any robot's, and, the topic being
/// TRANSIENT_LOCAL, possibly one of a task from before this agent started); only the first
/// acknowledgement of a task this agent started, for this robot, counts.
///
/// Thread-safe: events come from the robot's loop, acknowledgements from a DDS thread.

#include <cstddef>
#include <mutex>
#include <optional>
#include <set>
#include <string>

#include <punctual/core/Messages.hpp>

namespace punctual {

/// Notes started tasks on their way to `next` and matches acknowledgements to them.
class AcceptanceWatch : public AgentEventSink {
 public:
  /// @param robot_id this agent's robot; acknowledgements for other robots are ignored
  /// @param next where the events go on; must outlive this object
  AcceptanceWatch(std::string robot_id, AgentEventSink& next);

  /// Notes the task, then passes the event on.
  void on_task_started(const TaskStarted& event) override;
  /// Passes the event on.
  void on_progress(const TaskProgress& event) override;
  /// Passes the event on.
  void on_goal_reached(const GoalReached& event) override;
  /// Passes the event on.
  void on_task_finished(const TaskFinished& event) override;

  /// An acknowledgement from the service. Returns the line to log when it is the first one
  /// of a task this agent started; nullopt for another robot's, an unknown task's, or a
  /// repeated one.
  std::optional<std::string> on_task_accepted(const TaskAcceptedMessage& message);

  /// Tasks this agent started.
  std::size_t started() const;
  /// Of those, tasks the service acknowledged.
  std::size_t accepted() const;
  /// Whether the service acknowledged `task_id`.
  bool is_accepted(const std::string& task_id) const;

 private:
  std::string robot_id_;
  AgentEventSink& next_;
  mutable std::mutex mutex_;
  std::set<std::string> started_;
  std::set<std::string> accepted_;
};

/// The log line of an acknowledgement: task, mode, records (and those needed), PAT, TAT,
/// the expected total time and the deadline, in seconds ("unknown" for a time the route's
/// history cannot give), e.g. "accepted task=t-1 mode=learning records=0 needed=10
/// PAT=unknown TAT=unknown expected_total=unknown DL=95.00s".
std::string describe_acceptance(const TaskAcceptedMessage& message);

}  // namespace punctual
