#pragma once
// Test seams for the engine: a recording ServiceOutputSink and a HistoryStore wrapper that
// counts calls, plus builders of events.

#include <atomic>
#include <condition_variable>
#include <chrono>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include <punctual/core/Messages.hpp>
#include <punctual/store/HistoryStore.hpp>

namespace punctual::test {

// Keeps everything the engine publishes. Thread-safe; wait_for() waits on a condition.
class RecordingOutputSink : public ServiceOutputSink {
 public:
  void publish_prediction(const PredictionMessage& m) override {
    if (on_prediction) on_prediction(m);
    push([&] { predictions.push_back(m); });
  }
  void publish_outcome(const OutcomeMessage& m) override {
    if (on_outcome) on_outcome(m);  // may throw: the outcome is then not recorded
    push([&] { outcomes.push_back(m); });
  }
  void publish_summary(const EnvironmentSummary& s) override {
    push([&] { summaries.push_back(s); });
  }
  void publish_estimate(const EstimateReply& r) override {
    push([&] { estimates.push_back(r); });
  }
  void publish_early_warning(const EarlyWarningMessage& m) override {
    push([&] { early_warnings.push_back(m); });
  }
  void publish_task_accepted(const TaskAcceptedMessage& m) override {
    push([&] { accepted.push_back(m); });
  }

  // Waits until `condition` (called under the lock) holds; false on timeout.
  bool wait_for(const std::function<bool()>& condition,
                std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
    std::unique_lock<std::mutex> lock(mutex);
    return changed.wait_for(lock, timeout, condition);
  }

  // The last summary published for `environment`; a default one when none was.
  EnvironmentSummary last_summary(const std::string& environment) {
    std::lock_guard<std::mutex> lock(mutex);
    for (auto it = summaries.rbegin(); it != summaries.rend(); ++it) {
      if (it->environment == environment) return *it;
    }
    return EnvironmentSummary{};
  }

  std::vector<PredictionMessage> predictions_copy() {
    std::lock_guard<std::mutex> lock(mutex);
    return predictions;
  }

  std::function<void(const PredictionMessage&)> on_prediction;  // called before recording
  std::function<void(const OutcomeMessage&)> on_outcome;        // called before recording
  std::mutex mutex;
  std::condition_variable changed;
  std::vector<PredictionMessage> predictions;
  std::vector<OutcomeMessage> outcomes;
  std::vector<EnvironmentSummary> summaries;
  std::vector<EstimateReply> estimates;
  std::vector<EarlyWarningMessage> early_warnings;
  std::vector<TaskAcceptedMessage> accepted;

 private:
  template <typename F>
  void push(F f) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      f();
    }
    changed.notify_all();
  }
};

// Forwards to a real store and counts every call (the seam that proves the goal path
// never touches the store).
class CountingStore : public HistoryStore {
 public:
  explicit CountingStore(HistoryStore& inner) : inner_(inner) {}

  std::uint64_t calls() const { return calls_.load(); }
  std::vector<std::string> log() {
    std::lock_guard<std::mutex> lock(mutex_);
    return log_;
  }

  void put_environment(const Environment& e) override { count("put_environment"); inner_.put_environment(e); }
  std::vector<RouteSummary> routes(const std::string& e) override {
    count("routes");
    return inner_.routes(e);
  }
  std::optional<Environment> environment(const std::string& id) override {
    count("environment");
    return inner_.environment(id);
  }
  void set_route_capacity(const RouteKey& r, const MatchingRule& m,
                          std::optional<std::int64_t> c) override {
    count("set_route_capacity");
    inner_.set_route_capacity(r, m, c);
  }
  std::optional<RouteStatistics> route_statistics(const RouteKey& r, const MatchingRule& m) override {
    count("route_statistics");
    return inner_.route_statistics(r, m);
  }
  std::vector<HistoryRecord> route_records(const RouteKey& r, const MatchingRule& m) override {
    count("route_records");
    return inner_.route_records(r, m);
  }
  std::int64_t history_size(const std::string& e) override {
    count("history_size");
    return inner_.history_size(e);
  }
  std::vector<AuxiliaryRecord> auxiliary_records(const RouteKey& r, const MatchingRule& m,
                                                 const AuxiliaryCriterion& c) override {
    count("auxiliary_records");
    return inner_.auxiliary_records(r, m, c);
  }
  bool add_history(const HistoryRecord& r, const MatchingRule& m) override {
    count("add_history");
    return inner_.add_history(r, m);
  }
  bool add_auxiliary(const AuxiliaryRecord& r, const MatchingRule& m) override {
    count("add_auxiliary");
    return inner_.add_auxiliary(r, m);
  }
  std::int64_t apply_auxiliary_retention(const AuxiliaryRetention& r) override {
    count("apply_auxiliary_retention");
    return inner_.apply_auxiliary_retention(r);
  }
  using HistoryStore::start_task;
  bool start_task(const TaskStarted& s,
                  const std::optional<HistorySnapshot>& snapshot) override {
    count("start_task");
    return inner_.start_task(s, snapshot);
  }
  bool records_goals_locally() const override {
    return remote_ ? false : inner_.records_goals_locally();
  }
  /// Says its goals are not recorded locally (as a synchronous PostgreSQL store).
  void act_remote(bool remote) { remote_ = remote; }
  bool record_goal(const GoalReached& g, const Prediction& p) override {
    count("record_goal");
    return inner_.record_goal(g, p);
  }
  bool finish_task(const TaskResult& r, const Bookkeeping& b, const MatchingRule& m) override {
    count("finish_task");
    return inner_.finish_task(r, b, m);
  }
  FinishReport finish_task_reporting(const TaskResult& r, const Bookkeeping& b,
                                     const MatchingRule& m) override {
    count("finish_task");
    return inner_.finish_task_reporting(r, b, m);
  }
  bool abandon_task(const std::string& id) override {
    count("abandon_task");
    return inner_.abandon_task(id);
  }
  std::optional<TaskRow> task(const std::string& id) override {
    count("task");
    return inner_.task(id);
  }
  std::vector<TaskRow> open_tasks() override {
    count("open_tasks");
    return inner_.open_tasks();
  }
  EnvironmentSummary summary(const std::string& e) override {
    count("summary");
    return inner_.summary(e);
  }
  StoreImage image(std::size_t recent_ended) override {
    count("image");
    return inner_.image(recent_ended);
  }

 private:
  void count(const char* name) {
    ++calls_;
    std::lock_guard<std::mutex> lock(mutex_);
    log_.emplace_back(name);
  }

  bool remote_ = false;
  HistoryStore& inner_;
  std::atomic<std::uint64_t> calls_{0};
  std::mutex mutex_;
  std::vector<std::string> log_;
};

}  // namespace punctual::test
