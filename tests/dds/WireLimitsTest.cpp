// Values over the wire limits (idl/README.md) sent by a bare Fast DDS writer, as another
// vendor's or a hand-written one would: the service sees their real length and rejects
// them with a reason, one log line each, counted; two long ids never collide.
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/PublisherQos.hpp>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>

#include <punctual/dds/Converters.hpp>
#include <punctual/dds/DdsAgentEvents.hpp>
#include <punctual/dds/Names.hpp>
#include <punctual/engine/PredictionEngine.hpp>
#include <punctual/idl/PunctualPubSubTypes.h>
#include <punctual/store/MemoryHistoryStore.hpp>

#include "TestSupport.hpp"

namespace punctual {
namespace {

using namespace punctual::test;
using std::chrono::milliseconds;
namespace fdds = eprosima::fastdds::dds;

class NullOutput : public ServiceOutputSink {
 public:
  void publish_prediction(const PredictionMessage&) override {}
  void publish_outcome(const OutcomeMessage&) override {}
  void publish_summary(const EnvironmentSummary&) override {}
  void publish_estimate(const EstimateReply&) override {}
};

TaskStarted plain_start(const std::string& id) {
  TaskStarted s;
  s.task_id = id;
  s.robot_id = "robot-1";
  s.route.environment = "wh";
  s.route.home = Station{"dock", Point{0.0, 0.0}};
  s.route.goal = Station{"shelf", Point{10.0, 0.0}};
  s.route.obstacle_signature = "sig";
  s.deadline_s = 100.0;
  s.started_at_s = 1.7e9;
  return s;
}

template <typename Condition>
bool wait_for(Condition condition, milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (condition()) return true;
    std::this_thread::sleep_for(milliseconds(5));
  }
  return condition();
}

TEST(WireLimits, OverLongIdsAndOversizedSequencesFromABareWriterAreRejectedAndCounted) {
  const std::string partition = unique_partition();
  DdsParticipant service_side(local_config(partition, "punctual_test_service"));
  DdsParticipant foreign(local_config(partition, "punctual_test_foreign"));

  auto ring = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(64);
  ring->set_pattern("%v");
  auto logger = std::make_shared<spdlog::logger>("wire-limits", ring);
  MemoryHistoryStore store;
  NullOutput output;
  EngineConfig config;
  config.environments = {"wh"};
  PredictionEngine engine(store, output, config, logger);
  DdsDispatcher dispatcher;
  DdsAgentEventReader reader(service_side, engine, dispatcher, {},
                             [&](const std::string& reason) { engine.on_undecodable(reason); });

  fdds::DomainParticipant& native = foreign.native();
  fdds::TypeSupport type(new msg::TaskStartedPubSubType());
  ASSERT_EQ(type.register_type(&native), ReturnCode_t::RETCODE_OK);
  fdds::Topic* topic = native.create_topic(dds::kTopicTaskStarted, type.get_type_name(),
                                           fdds::TOPIC_QOS_DEFAULT);
  ASSERT_NE(topic, nullptr);
  fdds::PublisherQos pub_qos;
  pub_qos.partition().push_back(partition.c_str());
  fdds::Publisher* publisher = native.create_publisher(pub_qos);
  ASSERT_NE(publisher, nullptr);
  fdds::DataWriterQos wqos;
  ASSERT_EQ(publisher->get_datawriter_qos_from_profile(dds::kProfileLifecycleWriter, wqos),
            ReturnCode_t::RETCODE_OK);
  fdds::DataWriter* writer = publisher->create_datawriter(topic, wqos);
  ASSERT_NE(writer, nullptr);
  ASSERT_TRUE(wait_for(
      [&] {
        fdds::PublicationMatchedStatus matched;
        writer->get_publication_matched_status(matched);
        return matched.current_count >= 1;
      },
      milliseconds(10000)));

  // Two 100-character ids that share their first 64 characters, 300 known obstacles (the
  // wire carries 256), then a plausible task.
  const std::string long_a = std::string(99, 'a') + "1";
  const std::string long_b = std::string(99, 'a') + "2";
  msg::TaskStarted a = dds::to_idl(plain_start("placeholder-a"));
  a.task_id(long_a);
  msg::TaskStarted b = dds::to_idl(plain_start("placeholder-b"));
  b.task_id(long_b);
  msg::TaskStarted many = dds::to_idl(plain_start("many"));
  many.known_obstacles().assign(300, msg::Point{});
  msg::TaskStarted ok = dds::to_idl(plain_start("ok"));
  ASSERT_TRUE(writer->write(&a));
  ASSERT_TRUE(writer->write(&b));
  EXPECT_TRUE(writer->write(&many));
  ASSERT_TRUE(writer->write(&ok));

  // One writer's samples arrive in order, and the dispatcher applies them in order: once
  // the plausible task is in, everything before it has been handled.
  ASSERT_TRUE(wait_for([&] { return store.task("ok").has_value(); }, milliseconds(10000)));
  const EngineStats stats = engine.stats();
  EXPECT_EQ(stats.rejected, 3u);
  EXPECT_EQ(stats.started, 1u);
  EXPECT_TRUE(store.task("ok").has_value());
  EXPECT_FALSE(store.task(long_a.substr(0, 64)).has_value()) << "a long id was cut to 64";
  EXPECT_FALSE(store.task(long_a).has_value());
  EXPECT_FALSE(store.task(long_b).has_value());
  EXPECT_FALSE(store.task("many").has_value());

  std::vector<std::string> rejections;
  for (const std::string& line : ring->last_formatted(64)) {
    if (line.find("event=rejected") != std::string::npos) rejections.push_back(line);
  }
  ASSERT_EQ(rejections.size(), 3u);
  EXPECT_NE(rejections[0].find("TaskStarted.task_id: 100 characters, the wire limit is 64"),
            std::string::npos)
      << rejections[0];
  EXPECT_NE(rejections[1].find("TaskStarted.task_id: 100 characters"), std::string::npos)
      << rejections[1];
  EXPECT_NE(rejections[2].find("TaskStarted.known_obstacles: 300 elements, the wire limit is 256"),
            std::string::npos)
      << rejections[2];

  dispatcher.stop();
  publisher->delete_datawriter(writer);
  native.delete_publisher(publisher);
  native.delete_topic(topic);
}

}  // namespace
}  // namespace punctual
