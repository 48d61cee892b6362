// Lifecycle events over a lossy wire: Fast DDS's test transport (UDPv4 on loopback) drops a
// share of the DATA, HEARTBEAT, ACKNACK and GAP messages each participant sends. Agents
// that publish a burst without waiting for any answer must still lose nothing: the
// lifecycle topics are KEEP_ALL, so no sample is overwritten before it is acknowledged.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/rtps/transport/test_UDPv4TransportDescriptor.h>

#include <punctual/dds/DdsAgentEvents.hpp>
#include <punctual/dds/DdsDispatcher.hpp>
#include <punctual/dds/DdsParticipant.hpp>

#include "Samples.hpp"
#include "TestSupport.hpp"

namespace punctual {
namespace {

using namespace std::chrono_literals;
using namespace punctual::test;

namespace fdds = eprosima::fastdds::dds;
namespace frtps = eprosima::fastdds::rtps;

// What the participant's transport drops of what it sends (discovery excepted, as Fast
// DDS's test transport does): a share of its RTPS packets at random, whatever they carry
// (data, heartbeats, acknowledgements, gaps), like `iptables -m statistic --mode random`;
// or every acknowledgement.
struct Loss {
  double packets = 0.0;     ///< share of packets dropped at random, 0..1
  unsigned seed = 1;        ///< of the drop sequence: a run is reproducible from it
  bool every_ack = false;   ///< drop every ACKNACK (a reader that never acknowledges)
};

// 20 % unless PUNCTUAL_TEST_LOSS_PERCENT says otherwise (to measure other rates by hand).
double loss_share() {
  const char* v = std::getenv("PUNCTUAL_TEST_LOSS_PERCENT");
  return (v != nullptr && *v != '\0' ? std::atof(v) : 20.0) / 100.0;
}

// A loopback participant whose only transport is the lossy test transport (no shared
// memory; the profiles turn data sharing and intra-process delivery off).
DdsConfig lossy_config(const std::string& partition, const std::string& name, Loss loss) {
  DdsConfig c = local_config(partition, name);
  c.adjust_participant_qos = [loss](fdds::DomainParticipantQos& qos) {
    auto lossy = std::make_shared<frtps::test_UDPv4TransportDescriptor>();
    lossy->interfaceWhiteList.push_back("127.0.0.1");
    if (loss.every_ack) lossy->dropAckNackMessagesPercentage = 100;
    if (loss.packets > 0.0) {
      // The transport's own percentages count submessages and drop a whole packet on every
      // n-th one, so a repair packet of five or more samples would always be dropped at
      // 20 %: per-packet random drops are the honest model of a lossy link.
      struct Dice {
        std::mutex mutex;
        std::mt19937 engine;
        std::bernoulli_distribution drop;
        Dice(unsigned seed, double p) : engine(seed), drop(p) {}
      };
      auto dice = std::make_shared<Dice>(loss.seed, loss.packets);
      lossy->messages_filter_ = [dice](eprosima::fastrtps::rtps::CDRMessage_t&) {
        std::lock_guard<std::mutex> lock(dice->mutex);
        return dice->drop(dice->engine);
      };
    }
    qos.transport().user_transports.clear();
    qos.transport().user_transports.push_back(lossy);
    qos.transport().use_builtin_transports = false;
  };
  return c;
}

class RecordingSink : public AgentEventSink {
 public:
  void on_task_started(const TaskStarted& e) override { events.add("started/" + e.task_id); }
  void on_progress(const TaskProgress&) override {}
  void on_goal_reached(const GoalReached& e) override { events.add("goal/" + e.task_id); }
  void on_task_finished(const TaskFinished& e) override { events.add("finished/" + e.task_id); }

  Collector<std::string> events;
};

// `tasks` complete tasks of `robot`, published back to back: no wait for any answer.
std::set<std::string> publish_burst(DdsAgentEventWriter& writer, const std::string& robot,
                                    int tasks) {
  std::set<std::string> sent;
  for (int i = 0; i < tasks; ++i) {
    const std::string task = robot + "-task-" + std::to_string(i);
    TaskStarted started = sample_task_started(robot, task);
    writer.on_task_started(started);
    TaskProgress progress = sample_progress(robot);
    progress.task_id = task;
    writer.on_progress(progress);
    GoalReached goal = sample_goal(robot);
    goal.task_id = task;
    writer.on_goal_reached(goal);
    TaskFinished finished = sample_finished(robot);
    finished.task_id = task;
    writer.on_task_finished(finished);
    sent.insert({"started/" + task, "goal/" + task, "finished/" + task});
  }
  return sent;
}

TEST(LossyWire, NoLifecycleEventIsLostAt20PercentLossWithAgentsThatDoNotWait) {
  const std::string partition = unique_partition();
  const double share = loss_share();
  DdsParticipant service(lossy_config(partition, "lossy_service", Loss{share, 11, false}));
  RecordingSink sink;
  DdsDispatcher dispatcher;
  DdsAgentEventReader reader(service, sink, dispatcher);

  const std::vector<std::string> robots = {"robot-lossy-1", "robot-lossy-2"};
  std::vector<std::unique_ptr<DdsParticipant>> agents;
  std::vector<std::unique_ptr<DdsAgentEventWriter>> writers;
  unsigned seed = 12;
  for (const std::string& robot : robots) {
    agents.push_back(std::make_unique<DdsParticipant>(
        lossy_config(partition, robot, Loss{share, seed++, false})));
    writers.push_back(std::make_unique<DdsAgentEventWriter>(*agents.back()));
  }
  for (auto& w : writers) ASSERT_TRUE(w->wait_for_readers(1, 20s));
  ASSERT_TRUE(reader.wait_for_writers(robots.size(), 20s));

  constexpr int kTasks = 60;  // per robot: 180 lifecycle events in one burst
  std::set<std::string> sent;
  for (std::size_t i = 0; i < robots.size(); ++i) {
    const std::set<std::string> s = publish_burst(*writers[i], robots[i], kTasks);
    sent.insert(s.begin(), s.end());
  }
  ASSERT_EQ(sent.size(), robots.size() * kTasks * 3);

  for (auto& w : writers) {
    EXPECT_TRUE(w->unacknowledged(20s).empty()) << "not every event acknowledged";
    EXPECT_EQ(w->delivery().undelivered, 0u);
  }
  sink.events.wait_count(sent.size(), 10s);
  ASSERT_TRUE(dispatcher.wait_idle(5s));
  const std::vector<std::string> got = sink.events.values();
  const std::set<std::string> received(got.begin(), got.end());
  std::size_t lost = 0;
  for (const std::string& e : sent) lost += received.count(e) == 0 ? 1 : 0;
  std::printf("lossy wire (%.0f %% of packets): %zu lifecycle events sent, %zu lost, %zu received\n",
              share * 100.0, sent.size(), lost, got.size());
  EXPECT_EQ(lost, 0u);
  EXPECT_EQ(got.size(), sent.size()) << "no event twice";
  dispatcher.stop();
}

TEST(LossyWire, EventsAReaderNeverAcknowledgesAreReportedUnacknowledged) {
  const std::string partition = unique_partition();
  Loss deaf;
  deaf.every_ack = true;  // the service receives but never acknowledges
  DdsParticipant service(lossy_config(partition, "deaf_service", deaf));
  RecordingSink sink;
  DdsDispatcher dispatcher;
  DdsAgentEventReader reader(service, sink, dispatcher);
  DdsParticipant agent(local_config(partition, "agent"));
  DdsAgentEventWriter writer(agent);
  ASSERT_TRUE(writer.wait_for_readers(1, 20s));
  // Whether or not the sample reached the reader (it cannot ask for a repair: it sends no
  // ACKNACK at all, and under load its own discovery of the writer may lag), the writer
  // must not take it for delivered.
  writer.on_task_started(sample_task_started("robot-unheard", "task-unheard"));
  const std::vector<std::string> pending = writer.unacknowledged(1500ms);
  ASSERT_EQ(pending.size(), 1u);
  EXPECT_EQ(pending.at(0), "punctual_task_started");
  EXPECT_EQ(writer.delivery().written, 1u);
  dispatcher.stop();
}

TEST(LossyWire, EventsWrittenWithNoReaderAreReportedUnacknowledged) {
  const std::string partition = unique_partition();
  DdsParticipant agent(local_config(partition, "agent_alone"));
  DdsAgentEventWriter writer(agent);
  EXPECT_TRUE(writer.unacknowledged(100ms).empty()) << "nothing written, nothing pending";
  writer.on_task_finished(sample_finished("robot-alone"));
  const std::vector<std::string> pending = writer.unacknowledged(100ms);
  ASSERT_EQ(pending.size(), 1u);
  EXPECT_EQ(pending.at(0), "punctual_task_finished");
}

}  // namespace
}  // namespace punctual
