#include <punctual/metrics/PrometheusMetrics.hpp>

#include <cmath>
#include <malloc.h>
#include <limits>
#include <utility>
#include <vector>

#include <prometheus/counter.h>
#include <prometheus/family.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>
#include <prometheus/text_serializer.h>

namespace punctual {

namespace pm = prometheus;

namespace {

// Goals whose prediction never came (rejected, replays) are forgotten past this many.
constexpr std::size_t kMaxWaitingGoals = 100000;

const pm::Histogram::BucketBoundaries kPredictionBuckets = {
    0.0001, 0.00025, 0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5};
const pm::Histogram::BucketBoundaries kStoreBuckets = {
    0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0};

// Advances `counter` by how much `total` grew since `last` (a total that went back, e.g. a
// store replaced, only resets the baseline).
void advance(pm::Counter& counter, std::uint64_t total, std::uint64_t last) {
  if (total > last) counter.Increment(static_cast<double>(total - last));
}

}  // namespace

struct PrometheusMetrics::Families {
  explicit Families(pm::Registry& r)
      : received(pm::BuildCounter()
                     .Name("punctual_events_received_total")
                     .Help("Agent events and commands received, by environment (* when the "
                           "event names none that is known)")
                     .Register(r)),
        rejected(pm::BuildCounter()
                     .Name("punctual_events_rejected_total")
                     .Help("Events rejected, by environment and reason")
                     .Register(r)),
        applied(pm::BuildCounter()
                    .Name("punctual_held_events_applied_total")
                    .Help("Events rejected for their order only, applied when what they "
                          "follow came")
                    .Register(r)),
        predictions(pm::BuildCounter()
                        .Name("punctual_predictions_total")
                        .Help("Predictions published, by environment, verdict (meet, miss; "
                              "unknown in LEARNING mode) and the predictor that decided")
                        .Register(r)),
        latency(pm::BuildHistogram()
                    .Name("punctual_prediction_latency_seconds")
                    .Help("From the goal_reached event reaching the engine to its prediction "
                          "published, seconds")
                    .Register(r)),
        ended(pm::BuildCounter()
                  .Name("punctual_tasks_ended_total")
                  .Help("Tasks booked as ended, by environment and end (completed, cancelled, "
                        "aborted, abandoned)")
                  .Register(r)),
        missed(pm::BuildCounter()
                   .Name("punctual_deadlines_missed_total")
                   .Help("Completed tasks that missed their deadline")
                   .Register(r)),
        judged(pm::BuildCounter()
                   .Name("punctual_predictions_judged_total")
                   .Help("Predictions in PREDICTION mode judged against a completed task")
                   .Register(r)),
        correct(pm::BuildCounter()
                    .Name("punctual_predictions_correct_total")
                    .Help("Judged predictions that were right")
                    .Register(r)),
        correct_rate(pm::BuildGauge()
                         .Name("punctual_correct_rate")
                         .Help("Correct / judged predictions over the environment's whole "
                               "history (its summary); NaN before anything is judged")
                         .Register(r)),
        in_flight(pm::BuildGauge()
                      .Name("punctual_tasks_in_flight")
                      .Help("Tasks started and not ended, by environment")
                      .Register(r)),
        store_errors(pm::BuildCounter()
                         .Name("punctual_engine_store_errors_total")
                         .Help("Store calls of the engine that failed")
                         .Register(r)
                         .Add({})),
        duplicates(pm::BuildCounter()
                       .Name("punctual_events_duplicate_total")
                       .Help("Replayed events recognised and ignored")
                       .Register(r)
                       .Add({})),
        early_warnings(pm::BuildCounter()
                           .Name("punctual_early_warnings_total")
                           .Help("Early warnings published")
                           .Register(r)
                           .Add({})),
        queue_depth(pm::BuildGauge()
                        .Name("punctual_store_queue_depth")
                        .Help("Writes journaled and not yet taken by PostgreSQL")
                        .Register(r)
                        .Add({})),
        retries(pm::BuildCounter()
                    .Name("punctual_store_retries_total")
                    .Help("Failed attempts to write to PostgreSQL that are retried")
                    .Register(r)
                    .Add({})),
        written(pm::BuildCounter()
                    .Name("punctual_store_written_total")
                    .Help("Writes PostgreSQL has taken")
                    .Register(r)
                    .Add({})),
        refused(pm::BuildCounter()
                    .Name("punctual_store_refused_total")
                    .Help("Writes PostgreSQL refused as malformed (kept in rejected.jsonl)")
                    .Register(r)
                    .Add({})),
        store_up(pm::BuildGauge()
                     .Name("punctual_store_up")
                     .Help("1 when the writer's last attempt on PostgreSQL succeeded")
                     .Register(r)
                     .Add({})),
        samples(pm::BuildCounter()
                    .Name("punctual_agent_samples_received_total")
                    .Help("Agent samples the DDS readers received, by the environment of "
                          "their writer's partition (empty when it names none)")
                    .Register(r)),
        foreign(pm::BuildCounter()
                    .Name("punctual_foreign_environment_samples_total")
                    .Help("Agent samples received of an environment this sharded instance "
                          "does not own (0 unless another shard's traffic reaches it)")
                    .Register(r)
                    .Add({})),
        memory_tasks(pm::BuildGauge()
                         .Name("punctual_store_memory_tasks")
                         .Help("Task rows the write-behind store holds in memory (open ones "
                               "and the latest ended ones)")
                         .Register(r)
                         .Add({})),
        memory_history(pm::BuildGauge()
                           .Name("punctual_store_memory_history_records")
                           .Help("Main-history records the write-behind store holds in memory")
                           .Register(r)
                           .Add({})),
        memory_auxiliary(pm::BuildGauge()
                             .Name("punctual_store_memory_auxiliary_records")
                             .Help("Auxiliary records the write-behind store holds in memory")
                             .Register(r)
                             .Add({})),
        heap_in_use(pm::BuildGauge()
                        .Name("punctual_heap_in_use_bytes")
                        .Help("Bytes malloc has handed out and not had back (every arena)")
                        .Register(r)
                        .Add({})),
        heap_free(pm::BuildGauge()
                      .Name("punctual_heap_free_bytes")
                      .Help("Bytes free inside malloc's heap, not given back to the system")
                      .Register(r)
                      .Add({})),
        store_write(pm::BuildHistogram()
                        .Name("punctual_store_write_seconds")
                        .Help("One write taken by PostgreSQL, seconds")
                        .Register(r)
                        .Add({}, kStoreBuckets)),
        auxiliary_removed(pm::BuildCounter()
                              .Name("punctual_auxiliary_records_removed_total")
                              .Help("Auxiliary records the retention removed "
                                    "(store.auxiliary_retention_days, "
                                    "store.auxiliary_max_per_trip)")
                              .Register(r)
                              .Add({})) {}

  pm::Family<pm::Counter>& received;
  pm::Family<pm::Counter>& rejected;
  pm::Family<pm::Counter>& applied;
  pm::Family<pm::Counter>& predictions;
  pm::Family<pm::Histogram>& latency;
  pm::Family<pm::Counter>& ended;
  pm::Family<pm::Counter>& missed;
  pm::Family<pm::Counter>& judged;
  pm::Family<pm::Counter>& correct;
  pm::Family<pm::Gauge>& correct_rate;
  pm::Family<pm::Gauge>& in_flight;
  pm::Counter& store_errors;
  pm::Counter& duplicates;
  pm::Counter& early_warnings;
  pm::Gauge& queue_depth;
  pm::Counter& retries;
  pm::Counter& written;
  pm::Counter& refused;
  pm::Gauge& store_up;
  pm::Family<pm::Counter>& samples;
  pm::Counter& foreign;
  pm::Gauge& memory_tasks;
  pm::Gauge& memory_history;
  pm::Gauge& memory_auxiliary;
  pm::Gauge& heap_in_use;
  pm::Gauge& heap_free;
  pm::Histogram& store_write;
  pm::Counter& auxiliary_removed;
};

PrometheusMetrics::PrometheusMetrics(Clock clock)
    : clock_(clock ? std::move(clock) : Clock([] { return std::chrono::steady_clock::now(); })),
      registry_(std::make_shared<pm::Registry>()),
      f_(std::make_unique<Families>(*registry_)) {}

PrometheusMetrics::~PrometheusMetrics() = default;

void PrometheusMetrics::event_received(const std::string& environment) {
  f_->received.Add({{"environment", environment}}).Increment();
}

void PrometheusMetrics::event_rejected(const std::string& environment, RejectReason reason) {
  f_->rejected.Add({{"environment", environment}, {"reason", to_string(reason)}}).Increment();
}

void PrometheusMetrics::held_event_applied(const std::string& environment) {
  f_->applied.Add({{"environment", environment}}).Increment();
}

void PrometheusMetrics::goal_received(const std::string& task_id) {
  const auto now = clock_();
  std::lock_guard<std::mutex> lock(mutex_);
  if (goals_.size() >= kMaxWaitingGoals) goals_.clear();
  goals_.emplace(task_id, now);  // a replay keeps the first arrival
}

void PrometheusMetrics::prediction_published(const std::string& environment,
                                             const std::string& task_id, Verdict verdict,
                                             PredictorKind predictor) {
  const auto now = clock_();
  f_->predictions
      .Add({{"environment", environment},
            {"verdict", to_string(verdict)},
            {"predictor", to_string(predictor)}})
      .Increment();
  std::optional<double> seconds;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = goals_.find(task_id);
    if (it != goals_.end()) {
      seconds = std::chrono::duration<double>(now - it->second).count();
      goals_.erase(it);
    }
  }
  if (seconds) {
    f_->latency.Add({{"environment", environment}}, kPredictionBuckets).Observe(*seconds);
  }
}

void PrometheusMetrics::outcome_booked(const std::string& environment, EndReason end,
                                       bool deadline_met, std::optional<bool> correct) {
  f_->ended.Add({{"environment", environment}, {"reason", to_string(end)}}).Increment();
  // Every environment's series exist from its first outcome on, so that rates are 0, not
  // absent.
  pm::Counter& missed = f_->missed.Add({{"environment", environment}});
  pm::Counter& judged = f_->judged.Add({{"environment", environment}});
  pm::Counter& right = f_->correct.Add({{"environment", environment}});
  if (end == EndReason::Completed && !deadline_met) missed.Increment();
  if (correct) {
    judged.Increment();
    if (*correct) right.Increment();
  }
}

void PrometheusMetrics::summary_published(const EnvironmentSummary& summary) {
  if (summary.environment == kUnattributed) return;
  f_->correct_rate.Add({{"environment", summary.environment}})
      .Set(summary.judged == 0 ? std::numeric_limits<double>::quiet_NaN() : summary.correct_rate);
}

void PrometheusMetrics::auxiliary_records_removed(std::int64_t count) {
  if (count > 0) f_->auxiliary_removed.Increment(static_cast<double>(count));
}

void PrometheusMetrics::store_write(std::chrono::duration<double> took) {
  f_->store_write.Observe(took.count());
}

void PrometheusMetrics::update(const ServiceFigures& figures) {
  std::lock_guard<std::mutex> lock(mutex_);
  advance(f_->store_errors, figures.store_errors, last_.store_errors);
  advance(f_->duplicates, figures.duplicates, last_.duplicates);
  advance(f_->early_warnings, figures.early_warnings, last_.early_warnings);
  // An environment whose last task ended shows 0, not its last count.
  for (const auto& [env, n] : last_.tasks_in_flight) {
    if (figures.tasks_in_flight.count(env) == 0) f_->in_flight.Add({{"environment", env}}).Set(0);
  }
  for (const auto& [env, n] : figures.tasks_in_flight) {
    f_->in_flight.Add({{"environment", env}}).Set(static_cast<double>(n));
  }
  if (figures.store) {
    const WriteBehindStats& s = *figures.store;
    const WriteBehindStats before = last_.store.value_or(WriteBehindStats{});
    f_->queue_depth.Set(static_cast<double>(s.pending));
    advance(f_->retries, s.retries, before.retries);
    advance(f_->written, s.written, before.written);
    advance(f_->refused, s.failed, before.failed);
    f_->store_up.Set(s.durable_up ? 1.0 : 0.0);
    f_->memory_tasks.Set(static_cast<double>(s.memory_tasks));
    f_->memory_history.Set(static_cast<double>(s.memory_history));
    f_->memory_auxiliary.Set(static_cast<double>(s.memory_auxiliary));
  }
  for (const auto& [env, n] : figures.samples_received) {
    const auto before = last_.samples_received.find(env);
    // "" (a writer whose partitions name none) as "*", like events_received_total.
    advance(f_->samples.Add({{"environment", env.empty() ? std::string("*") : env}}), n,
            before == last_.samples_received.end() ? 0 : before->second);
  }
  advance(f_->foreign, figures.foreign_samples, last_.foreign_samples);
  const struct mallinfo2 heap = ::mallinfo2();
  f_->heap_in_use.Set(static_cast<double>(heap.uordblks + heap.hblkhd));
  f_->heap_free.Set(static_cast<double>(heap.fordblks));
  ServiceFigures kept = figures;
  // Environments seen once stay listed (at 0) so that they keep being reset.
  for (const auto& [env, n] : last_.tasks_in_flight) kept.tasks_in_flight.emplace(env, 0);
  last_ = std::move(kept);
}

std::string PrometheusMetrics::exposition() const {
  return pm::TextSerializer().Serialize(registry_->Collect());
}

}  // namespace punctual
