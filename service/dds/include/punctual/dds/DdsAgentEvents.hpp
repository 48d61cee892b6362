#pragma once
/// The robot agent's events over DDS: a writer used by each agent and a reader used by the
/// service. Topics kTopicTaskStarted, kTopicTaskProgress, kTopicGoalReached,
/// kTopicTaskFinished (Names.hpp), all keyed by robot id.

#include <chrono>
#include <cstddef>
#include <functional>
#include <memory>
#include <string>

#include <punctual/core/Messages.hpp>
#include <punctual/dds/DdsDispatcher.hpp>
#include <punctual/dds/DdsParticipant.hpp>

namespace punctual {

/// Publishes an agent's events. Each call throws std::invalid_argument when a field exceeds
/// its IDL bound and std::runtime_error when DDS refuses the sample. Thread-safe.
class DdsAgentEventWriter : public AgentEventSink {
 public:
  /// Creates the four writers on `participant` (which must outlive this object).
  explicit DdsAgentEventWriter(DdsParticipant& participant);
  ~DdsAgentEventWriter() override;
  DdsAgentEventWriter(const DdsAgentEventWriter&) = delete;
  DdsAgentEventWriter& operator=(const DdsAgentEventWriter&) = delete;

  /// Publishes on kTopicTaskStarted.
  void on_task_started(const TaskStarted& event) override;
  /// Publishes on kTopicTaskProgress (best effort).
  void on_progress(const TaskProgress& event) override;
  /// Publishes on kTopicGoalReached.
  void on_goal_reached(const GoalReached& event) override;
  /// Publishes on kTopicTaskFinished.
  void on_task_finished(const TaskFinished& event) override;

  /// Blocks until each of the four topics has at least `readers` matched readers, at most
  /// `timeout`; true when reached.
  bool wait_for_readers(std::size_t readers, std::chrono::milliseconds timeout) const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

/// Called with a robot id whose agent stopped asserting liveliness (crashed, hung or cut
/// off). Delivered through the dispatcher like the events.
using AgentLostCallback = std::function<void(const std::string& robot_id)>;

/// Called with a description of a received sample that could not be converted (e.g. an
/// unknown enumerator from a foreign writer). Delivered through the dispatcher.
using RejectedCallback = std::function<void(const std::string& reason)>;

/// Receives agents' events and delivers them to an AgentEventSink through a DdsDispatcher
/// (so every sink call is serialised; see DdsDispatcher.hpp).
///
/// Agent loss: the reader remembers which robot ids each remote participant has written.
/// When any of that participant's writers loses liveliness (lease in the QoS profile, a few
/// seconds), on_agent_lost is called once per robot id of that participant. It is called
/// again only after the participant has reasserted liveliness and been lost anew. A writer
/// deleted normally (clean agent shutdown) is not a loss.
class DdsAgentEventReader {
 public:
  /// Creates the four readers. `participant`, `sink` and `dispatcher` must outlive this.
  DdsAgentEventReader(DdsParticipant& participant, AgentEventSink& sink,
                      DdsDispatcher& dispatcher, AgentLostCallback on_agent_lost = {},
                      RejectedCallback on_rejected = {});
  /// Detaches the listeners and deletes the readers (callbacks already queued on the
  /// dispatcher may still run: stop the dispatcher first if the sink is going away).
  ~DdsAgentEventReader();
  DdsAgentEventReader(const DdsAgentEventReader&) = delete;
  DdsAgentEventReader& operator=(const DdsAgentEventReader&) = delete;

  /// Blocks until each of the four topics has at least `writers` matched writers, at most
  /// `timeout`; true when reached.
  bool wait_for_writers(std::size_t writers, std::chrono::milliseconds timeout) const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace punctual
