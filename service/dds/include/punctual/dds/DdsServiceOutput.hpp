#pragma once
/// The service's output over DDS: a writer used by the service and a reader used by
/// dashboards, the fleet manager and tests. Topics kTopicPrediction (keyed by robot id,
/// TRANSIENT_LOCAL: a late joiner gets each robot's latest prediction), kTopicOutcome
/// (keyed by robot id), kTopicEnvironmentSummary (keyed by environment, TRANSIENT_LOCAL),
/// kTopicEstimateReply (not keyed), kTopicTaskAccepted (keyed by robot id, TRANSIENT_LOCAL:
/// an agent that joins late gets its robot's latest acceptance) and, when asked for,
/// kTopicEarlyWarning (keyed by robot id, TRANSIENT_LOCAL: a late joiner gets each robot's
/// latest early warning).

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>

#include <punctual/core/Messages.hpp>
#include <punctual/dds/DdsAgentEvents.hpp>
#include <punctual/dds/DdsDispatcher.hpp>
#include <punctual/dds/DdsParticipant.hpp>

namespace punctual {

/// Which optional topics a DdsServiceOutputWriter publishes.
struct DdsServiceOutputOptions {
  /// Create the kTopicEarlyWarning writer (with DDS Security, the permissions must then
  /// allow publishing it). Without it, publish_early_warning() ignores its message.
  bool early_warning = false;
  /// OWNERSHIP strength of the keyed output writers (their topics are EXCLUSIVE: a reader
  /// takes a key's samples from the strongest live writer): the leader's, see LeaderLock.
  std::int32_t ownership_strength = 0;
};

/// Publishes what the service computes. Each call throws std::invalid_argument when a field
/// exceeds its IDL bound and std::runtime_error when DDS refuses the sample. Thread-safe.
class DdsServiceOutputWriter : public ServiceOutputSink {
 public:
  /// Creates the five writers on `participant` (which must outlive this object), and the
  /// early-warning writer when `options` ask for it.
  explicit DdsServiceOutputWriter(DdsParticipant& participant,
                                  DdsServiceOutputOptions options = {});
  ~DdsServiceOutputWriter() override;
  DdsServiceOutputWriter(const DdsServiceOutputWriter&) = delete;
  DdsServiceOutputWriter& operator=(const DdsServiceOutputWriter&) = delete;

  /// Changes the ownership strength of the keyed output writers (a standby's writers, made
  /// ahead, at its takeover); throws std::runtime_error when DDS refuses.
  void set_ownership_strength(std::int32_t strength);

  /// Publishes on kTopicPrediction.
  void publish_prediction(const PredictionMessage& message) override;
  /// Publishes on kTopicOutcome.
  void publish_outcome(const OutcomeMessage& message) override;
  /// Publishes on kTopicEnvironmentSummary.
  void publish_summary(const EnvironmentSummary& summary) override;
  /// Publishes on kTopicEstimateReply.
  void publish_estimate(const EstimateReply& reply) override;
  /// Publishes on kTopicEarlyWarning; ignored when the writer was not asked for.
  void publish_early_warning(const EarlyWarningMessage& message) override;
  /// Publishes on kTopicTaskAccepted.
  void publish_task_accepted(const TaskAcceptedMessage& message) override;

  /// Blocks until each of the prediction, outcome, summary and estimate topics has at least
  /// `readers` matched readers, at most `timeout`; true when reached. The acceptance topic
  /// is not waited for: clients that do not read it (the simulator) are clients all the same.
  bool wait_for_readers(std::size_t readers, std::chrono::milliseconds timeout) const;
  /// Blocks until the prediction topic has at least `readers` matched readers, at most
  /// `timeout`; true when reached.
  bool wait_for_prediction_readers(std::size_t readers, std::chrono::milliseconds timeout) const;
  /// Blocks until the early-warning topic has at least `readers` matched readers, at most
  /// `timeout`; true when reached (false at once without the early-warning writer).
  bool wait_for_early_warning_readers(std::size_t readers,
                                      std::chrono::milliseconds timeout) const;
  /// Blocks until the task-accepted topic has at least `readers` matched readers, at most
  /// `timeout`; true when reached.
  bool wait_for_task_accepted_readers(std::size_t readers,
                                      std::chrono::milliseconds timeout) const;
  /// Blocks until every sample written so far is acknowledged by all matched reliable
  /// readers, at most `timeout`; true when acknowledged.
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout) const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

/// What a DdsServiceOutputReader delivers. A reader is created only for the callbacks set.
struct ServiceOutputCallbacks {
  std::function<void(const PredictionMessage&)> on_prediction;  ///< kTopicPrediction
  std::function<void(const OutcomeMessage&)> on_outcome;        ///< kTopicOutcome
  std::function<void(const EnvironmentSummary&)> on_summary;    ///< kTopicEnvironmentSummary
  std::function<void(const EstimateReply&)> on_estimate;        ///< kTopicEstimateReply
  std::function<void(const EarlyWarningMessage&)> on_early_warning;  ///< kTopicEarlyWarning
  std::function<void(const TaskAcceptedMessage&)> on_task_accepted;  ///< kTopicTaskAccepted
};

/// Receives the service's output and delivers it through a DdsDispatcher (serialised).
class DdsServiceOutputReader {
 public:
  /// Creates one reader per callback set. `participant` and `dispatcher` must outlive this.
  DdsServiceOutputReader(DdsParticipant& participant, ServiceOutputCallbacks callbacks,
                         DdsDispatcher& dispatcher, RejectedCallback on_rejected = {});
  /// Detaches the listeners and deletes the readers.
  ~DdsServiceOutputReader();
  DdsServiceOutputReader(const DdsServiceOutputReader&) = delete;
  DdsServiceOutputReader& operator=(const DdsServiceOutputReader&) = delete;

  /// Blocks until each created reader has at least `writers` matched writers, at most
  /// `timeout`; true when reached.
  bool wait_for_writers(std::size_t writers, std::chrono::milliseconds timeout) const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace punctual
