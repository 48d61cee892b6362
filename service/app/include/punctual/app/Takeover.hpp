#pragma once
/// A standby taking over from a leader that died: what the leader was seen publishing, and
/// the new leader's output that does not publish it a second time.
///
/// While it stands by, the standby reads the leader's outputs like any client; at takeover
/// its engine resumes the tasks in flight from the store and replays the robots' latest
/// events, which republishes predictions, acceptances and outcomes. A reader must see one
/// prediction and one outcome per task: what the leader published already is dropped, what
/// it had not published yet (it died between its write and its publication) goes out.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>
#include <unordered_set>

#include <punctual/core/Messages.hpp>

namespace punctual {

/// Tasks of which the leader published a prediction, an outcome, an acceptance, as the
/// standby's reader received them; the latest `capacity` of each kind. Thread-safe.
class PublishedByLeader {
 public:
  /// @param capacity task ids remembered per kind; >= 1
  explicit PublishedByLeader(std::size_t capacity = 100000);

  void saw_prediction(const std::string& task_id);  ///< a prediction of this task was read
  /// A prediction was read: kept whole, for the new leader's engine to keep it for the task.
  void saw_prediction(const PredictionMessage& message);
  /// The prediction read for a task, while remembered and kept whole; none otherwise.
  std::optional<PredictionMessage> prediction(const std::string& task_id) const;
  void saw_outcome(const std::string& task_id);     ///< an outcome of this task was read
  void saw_accepted(const std::string& task_id);    ///< an acceptance of this task was read

  bool has_prediction(const std::string& task_id) const;
  bool has_outcome(const std::string& task_id) const;
  bool has_accepted(const std::string& task_id) const;
  /// Task ids remembered: predictions, outcomes.
  std::size_t predictions() const;
  std::size_t outcomes() const;

 private:
  struct Seen {
    std::deque<std::string> order;
    std::unordered_set<std::string> ids;
  };
  void add(Seen& seen, const std::string& task_id);
  bool has(const Seen& seen, const std::string& task_id) const;
  std::size_t capacity_;
  mutable std::mutex mutex_;
  Seen predictions_, outcomes_, accepted_;
  std::unordered_map<std::string, PredictionMessage> messages_;  // of ids in predictions_
};

/// Forwards to `next`, except a prediction, outcome or acceptance of a task in
/// `published` (those are counted as skipped). Thread-safe when `next` is.
class TakeoverOutput final : public ServiceOutputSink {
 public:
  /// @param next must outlive this object
  TakeoverOutput(ServiceOutputSink& next, std::shared_ptr<const PublishedByLeader> published);

  void publish_prediction(const PredictionMessage& message) override;
  void publish_outcome(const OutcomeMessage& message) override;
  void publish_summary(const EnvironmentSummary& summary) override;
  void publish_estimate(const EstimateReply& reply) override;
  void publish_early_warning(const EarlyWarningMessage& message) override;
  void publish_task_accepted(const TaskAcceptedMessage& message) override;

  /// Messages not forwarded because the old leader had published them.
  std::uint64_t skipped() const;

 private:
  ServiceOutputSink& next_;
  std::shared_ptr<const PublishedByLeader> published_;
  mutable std::mutex mutex_;
  std::uint64_t skipped_ = 0;
};

}  // namespace punctual
