#pragma once
/// The robot agent's events over DDS: a writer used by each agent and a reader used by the
/// service. Topics kTopicTaskStarted, kTopicTaskProgress, kTopicGoalReached,
/// kTopicTaskFinished (Names.hpp), all keyed by robot id.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <punctual/core/Messages.hpp>
#include <punctual/dds/DdsDispatcher.hpp>
#include <punctual/dds/DdsParticipant.hpp>

namespace punctual {

/// How a DdsAgentEventWriter meets back-pressure on the lifecycle topics (KEEP_ALL: a write
/// blocks while the robot's history is full of samples a reader has not acknowledged).
struct AgentWriterOptions {
  /// Longest time one lifecycle event is retried while DDS refuses it; then it is counted
  /// undelivered and the call throws. Milliseconds, > 0.
  std::chrono::milliseconds back_pressure_limit{30000};
  /// Before a lifecycle event, wait (at most order_wait) until the events written on the
  /// other lifecycle topics are acknowledged, so that a reader receives a robot's events in
  /// the order written even though they travel on three topics.
  bool ordered = true;
  /// Longest such wait per event, milliseconds; then the event is written anyway. Bounds the
  /// stall while a reader that died is still matched (until its participant's lease ends).
  std::chrono::milliseconds order_wait{1000};
  /// The wait on a topic whose events no reader has acknowledged yet, milliseconds: at the
  /// start the service's reader of that topic may not have discovered this writer (each
  /// topic is discovered on its own, slowly under packet loss), and the events written
  /// there would reach it only after the ones written on the other topics.
  std::chrono::milliseconds first_order_wait{10000};
  /// Called on the writing thread when a lifecycle write is refused and retried, with the
  /// topic and the time waited so far for that event.
  std::function<void(const std::string& topic, std::chrono::milliseconds waited)>
      on_back_pressure;
  /// The one robot this writer publishes for, in that robot's own partition
  /// (robot_partition(); a DDS Security grant can then bind the robot id to the agent's
  /// identity, and the service refuses samples of another robot from it); an event of
  /// another robot throws std::invalid_argument. Empty: any robot, in the participant's
  /// partition (a simulator, a gateway).
  std::string robot_id;
};

/// What a DdsAgentEventWriter did with the lifecycle events (started, goal, finished).
struct AgentDelivery {
  std::size_t written = 0;      ///< lifecycle events DDS accepted
  std::size_t undelivered = 0;  ///< lifecycle events still refused after back_pressure_limit
  std::size_t retries = 0;      ///< refused writes that were retried (back-pressure)
};

/// Publishes an agent's events. Each call throws std::invalid_argument when a field exceeds
/// its IDL bound and std::runtime_error when DDS refuses the sample (a lifecycle event:
/// refused for longer than AgentWriterOptions::back_pressure_limit). Thread-safe.
class DdsAgentEventWriter : public AgentEventSink {
 public:
  /// Creates the four writers on `participant` (which must outlive this object).
  explicit DdsAgentEventWriter(DdsParticipant& participant, AgentWriterOptions options = {});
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
  /// Readers matched now: the fewest over the four topics (a service that died stays
  /// matched until its participant's lease ends).
  std::size_t matched_readers() const;

  /// Waits, at most `timeout` in all, until every matched reader has acknowledged every
  /// lifecycle sample written; returns the lifecycle topics where that was not reached, or
  /// where samples were written and no reader is matched (empty: all delivered).
  std::vector<std::string> unacknowledged(std::chrono::milliseconds timeout) const;

  /// Counts of the lifecycle events so far.
  AgentDelivery delivery() const;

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

/// The environment a received agent sample is counted under (see sample_environment()).
struct SampleEnvironment {
  std::string environment;  ///< of its writer's partitions; "" when they name none
  bool foreign = false;     ///< of an environment the reader does not own (sharded reader only)
};

/// Where a sample that partition matching let through belongs: the environment of its
/// writer's partitions (`writer`, environment_of_partitions()). Foreign when the reader is
/// sharded (`owned`: its DdsConfig::environments, neither empty nor "*") and that
/// environment is not one of `owned`, or, from a writer whose partitions name none, when the
/// environment the sample names itself (`named`, a TaskStarted's route; "" for the other
/// events) is not. Pure.
SampleEnvironment sample_environment(const std::vector<std::string>& owned,
                                     const std::optional<std::string>& writer,
                                     const std::string& named);

/// Agent samples a DdsAgentEventReader received, counted as they arrive (before any check).
struct ReceivedSamples {
  /// Samples by environment (SampleEnvironment::environment; "" for those naming none).
  std::map<std::string, std::uint64_t> by_environment;
  /// Of those, samples of an environment the reader does not own: 0 unless another shard's
  /// traffic reaches this one.
  std::uint64_t foreign = 0;
};

/// Receives agents' events and delivers them to an AgentEventSink through a DdsDispatcher
/// (so every sink call is serialised; see DdsDispatcher.hpp).
///
/// Agent loss: the reader remembers which robot ids each remote participant has written.
/// When any of that participant's writers loses liveliness (lease in the QoS profile, a few
/// seconds), on_agent_lost is called once per robot id of that participant. It is called
/// again only after the participant has reasserted liveliness and been lost anew. The
/// lifecycle readers watch that lease (progress asks for none); a participant that
/// discovery drops because its own lease ran out (gone without a goodbye) is lost then, if
/// no writer's liveliness told first (a publisher of progress alone). A writer deleted
/// normally, or a participant that says goodbye (clean agent shutdown), is not a loss.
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

  /// The samples received so far, by environment (thread-safe; a few atomic loads).
  ReceivedSamples received() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

/// Receives only the agents' progress (kTopicTaskProgress: poses, legs, elapsed times) for
/// clients that show where the robots are (dashboards) and whose DDS Security permissions
/// grant that topic alone. Delivers through a DdsDispatcher's progress lane, keyed by robot:
/// while the dispatcher is busy a robot's newer sample replaces its queued one, so a slow
/// client runs at most one job per robot, never a backlog of stale poses.
class DdsProgressReader {
 public:
  /// Creates the progress reader. `participant` and `dispatcher` must outlive this.
  DdsProgressReader(DdsParticipant& participant, std::function<void(const TaskProgress&)> on_progress,
                    DdsDispatcher& dispatcher, RejectedCallback on_rejected = {});
  /// Detaches the listener and deletes the reader.
  ~DdsProgressReader();
  DdsProgressReader(const DdsProgressReader&) = delete;
  DdsProgressReader& operator=(const DdsProgressReader&) = delete;

  /// Blocks until the topic has at least `writers` matched writers, at most `timeout`; true
  /// when reached.
  bool wait_for_writers(std::size_t writers, std::chrono::milliseconds timeout) const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace punctual
