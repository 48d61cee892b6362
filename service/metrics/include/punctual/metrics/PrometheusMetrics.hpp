#pragma once
/// The service's metrics in the Prometheus text format (prometheus-cpp): an EngineMetrics
/// for the engine's counts, plus the store's write latency and the figures read when
/// scraped. Labels: environment, reason, verdict, predictor; never a robot or task id.
///
/// Families (all prefixed punctual_):
/// - events_received_total{environment}, events_rejected_total{environment,reason},
///   held_events_applied_total{environment}
/// - predictions_total{environment,verdict,predictor}, prediction_latency_seconds
///   (histogram, goal received by the engine to prediction published){environment}
/// - tasks_ended_total{environment,reason} (reason: completed, cancelled, aborted,
///   abandoned), deadlines_missed_total{environment} (completed late),
///   predictions_judged_total{environment}, predictions_correct_total{environment},
///   correct_rate{environment} (correct / judged over the environment's whole history, as
///   its latest summary says, at most engine.summary_min_interval_s late; NaN before
///   anything is judged)
/// - tasks_in_flight{environment}, engine_store_errors_total, events_duplicate_total,
///   early_warnings_total
/// - store_queue_depth, store_retries_total, store_written_total, store_refused_total,
///   store_up (the write-behind writer's last attempt succeeded), store_write_seconds
///   (histogram, one write to PostgreSQL)
/// - agent_samples_received_total{environment} (every agent sample the DDS readers took in,
///   by the environment of its writer's partition; * for none),
///   foreign_environment_samples_total (of those, samples of an environment a sharded
///   instance does not own: 0 unless another shard's traffic reaches it)
/// - store_memory_tasks, store_memory_history_records, store_memory_auxiliary_records (what
///   the write-behind store's copy in memory holds)
/// - auxiliary_records_removed_total (what the auxiliary history's retention removed)
/// - heap_in_use_bytes, heap_free_bytes (glibc malloc, every arena: bytes handed out, and
///   bytes free inside the heap, not given back to the system; read when scraped)

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>

#include <punctual/engine/EngineMetrics.hpp>
#include <punctual/store/WriteBehindStore.hpp>

namespace prometheus {
class Registry;
}

namespace punctual {

/// Running figures read when scraped.
struct ServiceFigures {
  std::uint64_t store_errors = 0;    ///< engine's failed store calls
  std::uint64_t duplicates = 0;      ///< replayed events ignored
  std::uint64_t early_warnings = 0;  ///< early warnings published
  std::map<std::string, std::size_t> tasks_in_flight;  ///< per environment
  std::optional<WriteBehindStats> store;  ///< nullopt: writes are synchronous
  /// Agent samples received, by environment (DdsAgentEventReader::received()).
  std::map<std::string, std::uint64_t> samples_received;
  std::uint64_t foreign_samples = 0;  ///< of those, of environments not owned
};

/// See the file comment. Thread-safe.
class PrometheusMetrics final : public EngineMetrics {
 public:
  using Clock = std::function<std::chrono::steady_clock::time_point()>;
  /// @param clock for the prediction latency; default std::chrono::steady_clock::now
  explicit PrometheusMetrics(Clock clock = {});
  ~PrometheusMetrics() override;
  PrometheusMetrics(const PrometheusMetrics&) = delete;
  PrometheusMetrics& operator=(const PrometheusMetrics&) = delete;

  // EngineMetrics, documented in EngineMetrics.hpp.
  void event_received(const std::string& environment) override;
  void event_rejected(const std::string& environment, RejectReason reason) override;
  void held_event_applied(const std::string& environment) override;
  void goal_received(const std::string& task_id) override;
  void prediction_published(const std::string& environment, const std::string& task_id,
                            Verdict verdict, PredictorKind predictor) override;
  void outcome_booked(const std::string& environment, EndReason end, bool deadline_met,
                      std::optional<bool> correct) override;
  void summary_published(const EnvironmentSummary& summary) override;

  /// `count` auxiliary records one retention pass removed (counted when > 0).
  void auxiliary_records_removed(std::int64_t count);
  /// One write the durable store took, `took` long.
  void store_write(std::chrono::duration<double> took);
  /// Sets the scraped figures (counters advance by what the totals grew since last time).
  void update(const ServiceFigures& figures);
  /// The text exposition (format 0.0.4) of every family.
  std::string exposition() const;

 private:
  struct Families;
  Clock clock_;
  std::shared_ptr<prometheus::Registry> registry_;
  std::unique_ptr<Families> f_;
  std::mutex mutex_;  ///< goals_ and the last totals
  /// Goals waiting for their prediction: arrival time by task id (bounded).
  std::unordered_map<std::string, std::chrono::steady_clock::time_point> goals_;
  ServiceFigures last_;
};

}  // namespace punctual
