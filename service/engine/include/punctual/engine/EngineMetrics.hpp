#pragma once
/// What the engine tells a metrics exporter: a seam, so that the engine stays free of any
/// metrics library and clock. The app gives it a Prometheus implementation
/// (punctual::metrics); tests give it CountingEngineMetrics; by default it gets
/// NoEngineMetrics. Every call is made under the engine's mutex, so an implementation must
/// be quick and must not call back into the engine.
///
/// Labels: an environment (one the engine knows, else kUnattributed, so that malformed input
/// cannot create label values), a RejectReason, a verdict, a predictor. Never a robot or a
/// task id: the task id passed to goal_received() and prediction_published() only pairs the
/// two calls (for the latency from one to the other).

#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <tuple>

#include <punctual/core/Messages.hpp>
#include <punctual/core/Predictors.hpp>

namespace punctual {

/// Environment id under which rejections (and events) that name no known environment are
/// counted.
inline constexpr const char* kUnattributed = "*";

/// Why an input was rejected: a small fixed set, usable as a metric label.
enum class RejectReason : std::uint8_t {
  InvalidField = 0,    ///< a field failed its check (NaN, negative, implausible, over-long)
  UnknownTask,         ///< names no task this service has seen (held: applied if it comes)
  OutOfOrder,          ///< came before what it follows (held), or after its task ended
  UnknownEnvironment,  ///< an environment not configured
  ReusedTaskId,        ///< a task id already used by another task
  WrongRobot,          ///< the task belongs to another robot
  ConflictingGoal,     ///< a second goal_reached with other values
  CommandsOff,         ///< an AuxiliaryCommand while commands.enabled is false
  Undecodable,         ///< a sample the middleware could not turn into a message
};

/// "invalid_field", "unknown_task", "out_of_order", "unknown_environment",
/// "reused_task_id", "wrong_robot", "conflicting_goal", "commands_off", "undecodable".
const char* to_string(RejectReason reason);

/// The engine's metrics sink. See the file comment.
class EngineMetrics {
 public:
  virtual ~EngineMetrics() = default;
  /// An event or command was received (counted once, whatever became of it).
  virtual void event_received(const std::string& environment) = 0;
  /// An input was rejected.
  virtual void event_rejected(const std::string& environment, RejectReason reason) = 0;
  /// A held event was applied after all (its earlier rejection was only for its order).
  virtual void held_event_applied(const std::string& environment) = 0;
  /// A GoalReached for `task_id` arrived (before any check).
  virtual void goal_received(const std::string& task_id) = 0;
  /// A prediction was published (resumed tasks' republications excluded).
  virtual void prediction_published(const std::string& environment, const std::string& task_id,
                                    Verdict verdict, PredictorKind predictor) = 0;
  /// A task was booked as ended. `correct`: the judgement of its prediction, nullopt when
  /// not judged (LEARNING, no prediction, or not completed).
  virtual void outcome_booked(const std::string& environment, EndReason end, bool deadline_met,
                              std::optional<bool> correct) = 0;
  /// An environment's summary was published (running figures from the store).
  virtual void summary_published(const EnvironmentSummary& summary) = 0;
  // Unlabelled counts (store errors, duplicates, tasks in flight) are read from
  // PredictionEngine::stats() and tasks_in_flight_by_environment() when scraped.
};

/// Counts nothing.
class NoEngineMetrics final : public EngineMetrics {
 public:
  void event_received(const std::string&) override {}
  void event_rejected(const std::string&, RejectReason) override {}
  void held_event_applied(const std::string&) override {}
  void goal_received(const std::string&) override {}
  void prediction_published(const std::string&, const std::string&, Verdict,
                            PredictorKind) override {}
  void outcome_booked(const std::string&, EndReason, bool, std::optional<bool>) override {}
  void summary_published(const EnvironmentSummary&) override {}
};

/// Keeps every count in memory, for tests. Thread-safe.
class CountingEngineMetrics final : public EngineMetrics {
 public:
  void event_received(const std::string& environment) override;
  void event_rejected(const std::string& environment, RejectReason reason) override;
  void held_event_applied(const std::string& environment) override;
  void goal_received(const std::string& task_id) override;
  void prediction_published(const std::string& environment, const std::string& task_id,
                            Verdict verdict, PredictorKind predictor) override;
  void outcome_booked(const std::string& environment, EndReason end, bool deadline_met,
                      std::optional<bool> correct) override;
  void summary_published(const EnvironmentSummary& summary) override;

  /// Events received under `environment`.
  std::uint64_t received(const std::string& environment) const;
  /// Rejections of `reason` under `environment`.
  std::uint64_t rejected(const std::string& environment, RejectReason reason) const;
  /// Held events applied under `environment`.
  std::uint64_t applied(const std::string& environment) const;
  /// GoalReached events seen.
  std::uint64_t goals() const;
  /// Predictions published under `environment` with that verdict and predictor.
  std::uint64_t predictions(const std::string& environment, Verdict verdict,
                            PredictorKind predictor) const;
  /// Predictions published whose goal_received() came first (latency measurable).
  std::uint64_t paired_predictions() const;
  /// Outcomes booked (abandoned included), judged, judged right, and completed tasks that
  /// missed their deadline, under `environment`.
  std::uint64_t outcomes(const std::string& environment) const;
  std::uint64_t judged(const std::string& environment) const;
  std::uint64_t correct(const std::string& environment) const;
  std::uint64_t missed(const std::string& environment) const;
  /// The last summary published for `environment`, if any.
  std::optional<EnvironmentSummary> last_summary(const std::string& environment) const;

 private:
  mutable std::mutex mutex_;
  std::map<std::string, std::uint64_t> received_;
  std::map<std::pair<std::string, RejectReason>, std::uint64_t> rejected_;
  std::map<std::string, std::uint64_t> applied_;
  std::map<std::string, std::uint64_t> waiting_goals_;
  std::uint64_t goals_ = 0;
  std::map<std::tuple<std::string, Verdict, PredictorKind>, std::uint64_t> predictions_;
  std::uint64_t paired_ = 0;
  std::map<std::string, std::uint64_t> outcomes_;
  std::map<std::string, std::uint64_t> judged_;
  std::map<std::string, std::uint64_t> correct_;
  std::map<std::string, std::uint64_t> missed_;
  std::map<std::string, EnvironmentSummary> summaries_;
};

}  // namespace punctual
