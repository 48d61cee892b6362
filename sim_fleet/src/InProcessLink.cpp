// The in-process service: a PredictionEngine over a MemoryHistoryStore.
#include <map>
#include <mutex>

#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <punctual/engine/PredictionEngine.hpp>
#include <punctual/sim/ServiceLink.hpp>
#include <punctual/store/MemoryHistoryStore.hpp>

namespace punctual::sim {
namespace {

/// Passes the engine's output on to the observer and keeps the estimate replies.
class Output : public ServiceOutputSink {
 public:
  explicit Output(ServiceOutputSink& observer) : observer_(observer) {}
  void publish_prediction(const PredictionMessage& m) override { observer_.publish_prediction(m); }
  void publish_outcome(const OutcomeMessage& m) override { observer_.publish_outcome(m); }
  void publish_summary(const EnvironmentSummary& s) override { observer_.publish_summary(s); }
  void publish_estimate(const EstimateReply& r) override {
    std::lock_guard<std::mutex> lock(mutex_);
    replies_[r.request_id] = r;
  }
  std::optional<EstimateReply> take(const std::string& id) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = replies_.find(id);
    if (it == replies_.end()) {
      return std::nullopt;
    }
    EstimateReply r = it->second;
    replies_.erase(it);
    return r;
  }

 private:
  ServiceOutputSink& observer_;
  std::mutex mutex_;
  std::map<std::string, EstimateReply> replies_;
};

class InProcessLink : public ServiceLink {
 public:
  InProcessLink(const InProcessConfig& config, ServiceOutputSink& observer) : output_(observer) {
    for (const Environment& e : config.environments) {
      store_.put_environment(e);
    }
    // Warnings and errors only: a line per prediction would drown the progress line.
    auto sink = std::make_shared<spdlog::sinks::stderr_sink_mt>();
    auto log = std::make_shared<spdlog::logger>("punctual-sim-engine", sink);
    log->set_level(spdlog::level::warn);
    EngineConfig engine = config.engine;
    for (const Environment& e : config.environments) engine.environments.insert(e.id);
    engine_ = std::make_unique<PredictionEngine>(store_, output_, engine, log);
  }

  AgentEventSink& agent_sink() override { return *engine_; }
  std::string describe() const override { return "in-process (engine over a memory store)"; }

  std::optional<RouteStatistics> estimate(const RouteKey& route) override {
    EstimateRequest request;
    request.request_id = "in-process-" + std::to_string(++requests_);
    request.route = route;
    engine_->on_estimate_request(request);
    auto reply = output_.take(request.request_id);
    if (!reply) {
      return std::nullopt;
    }
    return reply->statistics;
  }

 private:
  MemoryHistoryStore store_;
  Output output_;
  std::unique_ptr<PredictionEngine> engine_;
  std::uint64_t requests_ = 0;
};

}  // namespace

std::unique_ptr<ServiceLink> make_in_process_link(const InProcessConfig& config,
                                                  ServiceOutputSink& observer) {
  return std::make_unique<InProcessLink>(config, observer);
}

}  // namespace punctual::sim
