// The full-stack link's estimate requests over DDS, against a stand-in for the service that
// loses the first copy of every request (as a reply sent before the service matched the
// link's reader would be lost): the link asks again with the same request id until answered.
#include <chrono>
#include <map>
#include <mutex>
#include <string>

#include <gtest/gtest.h>

#include <punctual/dds/DdsAgentEvents.hpp>
#include <punctual/dds/DdsCommands.hpp>
#include <punctual/dds/DdsDispatcher.hpp>
#include <punctual/dds/DdsParticipant.hpp>
#include <punctual/dds/DdsServiceOutput.hpp>
#include <punctual/sim/ServiceLink.hpp>

#include "AppTestSupport.hpp"

namespace punctual {
namespace {

using namespace std::chrono_literals;

class IgnoringSink : public AgentEventSink {
 public:
  void on_task_started(const TaskStarted&) override {}
  void on_progress(const TaskProgress&) override {}
  void on_goal_reached(const GoalReached&) override {}
  void on_task_finished(const TaskFinished&) override {}
};

class NullObserver : public ServiceOutputSink {
 public:
  void publish_prediction(const PredictionMessage&) override {}
  void publish_outcome(const OutcomeMessage&) override {}
  void publish_summary(const EnvironmentSummary&) override {}
  void publish_estimate(const EstimateReply&) override {}
};

// Answers a request only from its second copy on.
class ForgetfulService {
 public:
  explicit ForgetfulService(const std::string& partition)
      : participant_(test::local_dds(partition, "forgetful-service")),
        output_(participant_),
        events_(participant_, sink_, dispatcher_),
        commands_(participant_, callbacks(), dispatcher_) {}
  ~ForgetfulService() { dispatcher_.stop(); }

  std::map<std::string, int> copies() {
    std::lock_guard<std::mutex> lock(mutex_);
    return copies_;
  }

 private:
  CommandCallbacks callbacks() {
    CommandCallbacks c;
    c.on_auxiliary = [](const AuxiliaryCommand&) {};
    c.on_estimate_request = [this](const EstimateRequest& r) {
      int n = 0;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        n = ++copies_[r.request_id];
      }
      if (n < 2) return;
      EstimateReply reply;
      reply.request_id = r.request_id;
      reply.route = r.route;
      reply.statistics.count = 7;
      output_.publish_estimate(reply);
    };
    return c;
  }

  DdsParticipant participant_;
  DdsServiceOutputWriter output_;
  DdsDispatcher dispatcher_;
  IgnoringSink sink_;
  DdsAgentEventReader events_;
  std::mutex mutex_;
  std::map<std::string, int> copies_;
  DdsCommandReader commands_;
};

RouteKey probe_route() {
  RouteKey r;
  r.environment = "wh-retry";
  r.home = Station{"dock-1", Point{0.0, 0.0}};
  r.goal = Station{"shelf-1", Point{10.0, 0.0}};
  return r;
}

TEST(DdsLinkRetry, ALostEstimateRequestIsAskedAgainWithTheSameId) {
  const std::string partition = test::unique_partition();
  ForgetfulService service(partition);
  NullObserver observer;
  sim::DdsLinkConfig config;
  config.dds = test::local_dds(partition, "sim-link");
  config.reply_timeout = 10s;
  config.connect_timeout = 20s;
  auto link = sim::make_dds_link(config, {"robot-retry"}, probe_route(), observer);
  const auto stats = link->estimate(probe_route());
  ASSERT_TRUE(stats);
  EXPECT_EQ(stats->count, 7u);
  const auto copies = service.copies();
  ASSERT_EQ(copies.size(), 2u) << "the probe and the estimate, one id each";
  for (const auto& [id, n] : copies) EXPECT_GE(n, 2) << id;
  link.reset();
}

}  // namespace
}  // namespace punctual
