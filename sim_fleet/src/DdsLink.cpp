// The full-stack service link: DDS to a separately running punctual-service.
#include <unistd.h>

#include <algorithm>
#include <condition_variable>
#include <map>
#include <mutex>
#include <set>
#include <sstream>

#include <punctual/dds/DdsAgentEvents.hpp>
#include <punctual/dds/DdsCommands.hpp>
#include <punctual/dds/DdsDispatcher.hpp>
#include <punctual/dds/DdsServiceOutput.hpp>
#include <punctual/dds/Names.hpp>
#include <punctual/sim/ServiceLink.hpp>

namespace punctual::sim {
namespace {

using Clock = std::chrono::steady_clock;

std::string seconds(std::chrono::milliseconds ms) {
  std::ostringstream s;
  s << static_cast<double>(ms.count()) / 1000.0 << " s";
  return s.str();
}

class DdsLink : public ServiceLink, private AgentEventSink {
 public:
  DdsLink(const DdsLinkConfig& config, const std::vector<std::string>& robots,
          const RouteKey& probe, ServiceOutputSink& observer)
      : config_(config), observer_(observer), participant_(config.dds) {
    for (const std::string& r : robots) {
      writers_.emplace(r, std::make_unique<DdsAgentEventWriter>(participant_));
      last_progress_[r] = Clock::time_point{};
    }
    ServiceOutputCallbacks callbacks;
    callbacks.on_prediction = [this](const PredictionMessage& m) { received_prediction(m); };
    callbacks.on_outcome = [this](const OutcomeMessage& m) { received_outcome(m); };
    callbacks.on_summary = [this](const EnvironmentSummary& s) { observer_.publish_summary(s); };
    callbacks.on_estimate = [this](const EstimateReply& r) { received_estimate(r); };
    reader_ = std::make_unique<DdsServiceOutputReader>(participant_, callbacks, dispatcher_);
    commands_ = std::make_unique<DdsCommandWriter>(participant_);

    const auto until = Clock::now() + config_.connect_timeout;
    auto left = [&] {
      return std::chrono::duration_cast<std::chrono::milliseconds>(
          std::max(Clock::duration::zero(), until - Clock::now()));
    };
    bool found = commands_->wait_for_readers(1, left()) && reader_->wait_for_writers(1, left());
    for (auto& w : writers_) {
      found = found && w.second->wait_for_readers(1, left());
    }
    if (!found) {
      throw ServiceTimeout("punctual-service not found within " + seconds(config_.connect_timeout) +
                           " on " + describe() + " (is it running with the same DDS settings?)");
    }
    // One round trip: the service is up and answering before the first task starts.
    if (!ask(probe, std::max(left(), std::chrono::milliseconds(1)))) {
      throw ServiceTimeout("punctual-service did not answer an estimate request within " +
                           seconds(config_.connect_timeout) + " on " + describe());
    }
  }

  ~DdsLink() override {
    dispatcher_.stop();  // no callback runs into this object from now on
    reader_.reset();
    commands_.reset();
    writers_.clear();
  }

  DdsLink(const DdsLink&) = delete;
  DdsLink& operator=(const DdsLink&) = delete;

  AgentEventSink& agent_sink() override { return *this; }

  std::string describe() const override {
    return "full stack (DDS domain " + std::to_string(config_.dds.domain_id) + ", partition '" +
           config_.dds.partition + "')";
  }

  std::optional<RouteStatistics> estimate(const RouteKey& route) override {
    auto reply = ask(route, config_.reply_timeout);
    if (!reply) {
      throw ServiceTimeout("no estimate reply from punctual-service within " +
                           seconds(config_.reply_timeout) + " for route " + route.home.name +
                           " -> " + route.goal.name);
    }
    return reply->statistics;
  }

 private:
  // AgentEventSink: publish, then (lifecycle) wait for the service's answer.
  void on_task_started(const TaskStarted& event) override {
    writer(event.robot_id).on_task_started(event);
  }

  void on_progress(const TaskProgress& event) override {
    const auto now = Clock::now();
    auto& last = last_progress_[event.robot_id];
    if (config_.progress_period.count() > 0 && now - last < config_.progress_period) {
      return;
    }
    last = now;
    if (event.obstacles.size() > dds::kMaxUnknownObstacles) {
      TaskProgress trimmed = event;  // best effort: the newest obstacles are dropped
      trimmed.obstacles.resize(dds::kMaxUnknownObstacles);
      writer(event.robot_id).on_progress(trimmed);
      return;
    }
    writer(event.robot_id).on_progress(event);
  }

  void on_goal_reached(const GoalReached& event) override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      awaiting_prediction_.insert(event.task_id);
    }
    writer(event.robot_id).on_goal_reached(event);
    wait_for(awaiting_prediction_, event.task_id, "prediction");
  }

  void on_task_finished(const TaskFinished& event) override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      awaiting_outcome_.insert(event.task_id);
    }
    writer(event.robot_id).on_task_finished(event);
    wait_for(awaiting_outcome_, event.task_id, "outcome");
  }

  DdsAgentEventWriter& writer(const std::string& robot) {
    auto it = writers_.find(robot);
    if (it == writers_.end()) {
      throw std::invalid_argument("robot_id: '" + robot + "' has no DDS writer in this link");
    }
    return *it->second;
  }

  void wait_for(std::set<std::string>& awaiting, const std::string& task, const char* what) {
    std::unique_lock<std::mutex> lock(mutex_);
    const bool came = changed_.wait_for(lock, config_.reply_timeout,
                                        [&] { return awaiting.count(task) == 0; });
    if (!came) {
      awaiting.erase(task);
      throw ServiceTimeout(std::string("no ") + what + " for task " + task +
                           " from punctual-service within " + seconds(config_.reply_timeout) +
                           " on " + describe());
    }
  }

  // Sends the request, and again with the same id every request_retry until answered or
  // `timeout`: the service answers each copy, the first reply wins, later ones are ignored.
  std::optional<EstimateReply> ask(const RouteKey& route, std::chrono::milliseconds timeout) {
    EstimateRequest request;
    request.request_id = "sim-" + std::to_string(::getpid()) + "-" + std::to_string(++requests_);
    request.route = route;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      awaiting_estimate_.insert(request.request_id);
    }
    const auto deadline = Clock::now() + timeout;
    std::unique_lock<std::mutex> lock(mutex_);
    bool came = false;
    while (!came && Clock::now() < deadline) {
      lock.unlock();
      commands_->request_estimate(request);
      lock.lock();
      const auto next = std::min(deadline, Clock::now() + config_.request_retry);
      came = changed_.wait_until(lock, next, [&] {
        return replies_.count(request.request_id) > 0;
      });
    }
    awaiting_estimate_.erase(request.request_id);
    if (!came) {
      return std::nullopt;
    }
    EstimateReply reply = replies_.at(request.request_id);
    replies_.erase(request.request_id);
    return reply;
  }

  // Dispatcher thread.
  void received_prediction(const PredictionMessage& m) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (awaiting_prediction_.count(m.task_id) == 0) {
        return;  // not a task of this run, or a republished one
      }
    }
    observer_.publish_prediction(m);  // before the waiting step goes on
    {
      std::lock_guard<std::mutex> lock(mutex_);
      awaiting_prediction_.erase(m.task_id);
    }
    changed_.notify_all();
  }

  void received_outcome(const OutcomeMessage& m) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (awaiting_outcome_.count(m.task_id) == 0) {
        return;
      }
    }
    observer_.publish_outcome(m);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      awaiting_outcome_.erase(m.task_id);
    }
    changed_.notify_all();
  }

  void received_estimate(const EstimateReply& r) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (awaiting_estimate_.count(r.request_id) == 0) {
        return;
      }
      replies_[r.request_id] = r;
    }
    changed_.notify_all();
  }

  DdsLinkConfig config_;
  ServiceOutputSink& observer_;
  // State the callbacks use: declared first, so destroyed after every DDS entity.
  std::mutex mutex_;
  std::condition_variable changed_;
  std::set<std::string> awaiting_prediction_;
  std::set<std::string> awaiting_outcome_;
  std::set<std::string> awaiting_estimate_;
  std::map<std::string, EstimateReply> replies_;
  std::uint64_t requests_ = 0;
  std::map<std::string, Clock::time_point> last_progress_;
  // DDS entities: the participant first (destroyed last), the dispatcher before the reader.
  DdsParticipant participant_;
  DdsDispatcher dispatcher_;
  std::map<std::string, std::unique_ptr<DdsAgentEventWriter>> writers_;
  std::unique_ptr<DdsServiceOutputReader> reader_;
  std::unique_ptr<DdsCommandWriter> commands_;
};

}  // namespace

std::unique_ptr<ServiceLink> make_dds_link(const DdsLinkConfig& config,
                                           const std::vector<std::string>& robots,
                                           const RouteKey& probe_route,
                                           ServiceOutputSink& observer) {
  validate_config(config.dds);
  if (config.reply_timeout.count() <= 0) {
    throw std::invalid_argument("service_timeout: must be > 0");
  }
  if (config.request_retry.count() <= 0) {
    throw std::invalid_argument("request_retry: must be > 0");
  }
  return std::make_unique<DdsLink>(config, robots, probe_route, observer);
}

}  // namespace punctual::sim
