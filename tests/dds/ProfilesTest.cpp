// The QoS profiles file: loaded explicitly, fails loudly when missing or incomplete, and
// the values the design relies on are really in effect.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>

#include <unistd.h>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastrtps/xmlparser/XMLProfileManager.h>

#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/common/Locator.h>
#include <fastrtps/utils/IPLocator.h>

#include <punctual/dds/DdsParticipant.hpp>
#include <punctual/idl/PunctualPubSubTypes.h>
#include <punctual/dds/Names.hpp>

#include "TestSupport.hpp"

namespace punctual {
namespace {

using namespace punctual::test;
namespace fdds = eprosima::fastdds::dds;

// Expects constructing a participant with `config` to throw std::runtime_error whose
// message contains `needle`.
void expect_fails(const DdsConfig& config, const std::string& needle) {
  try {
    DdsParticipant participant(config);
    ADD_FAILURE() << "participant created; expected an error mentioning " << needle;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

std::string temp_file(const std::string& stem, const std::string& content) {
  const std::string path = "/tmp/" + stem + "_" + std::to_string(::getpid()) + ".xml";
  std::ofstream(path) << content;
  return path;
}

TEST(Profiles, MissingFileFailsLoudly) {
  DdsConfig config = local_config(unique_partition());
  config.profiles_file = "/nonexistent/punctual_profiles.xml";
  expect_fails(config, "/nonexistent/punctual_profiles.xml");
}

TEST(Profiles, MalformedFileFailsLoudly) {
  DdsConfig config = local_config(unique_partition());
  config.profiles_file = temp_file("punctual_malformed", "<dds><profiles><participant");
  expect_fails(config, config.profiles_file);
  std::remove(config.profiles_file.c_str());
}

TEST(Profiles, FileWithoutAnEndpointProfileFailsLoudly) {
  const std::string xml = R"(<?xml version="1.0" encoding="UTF-8" ?>
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="punctual_incomplete_participant">
      <rtps><name>incomplete</name></rtps>
    </participant>
  </profiles>
</dds>
)";
  DdsConfig config = local_config(unique_partition());
  config.profiles_file = temp_file("punctual_incomplete", xml);
  config.participant_profile = "punctual_incomplete_participant";
  expect_fails(config, dds::kEndpointProfiles[0]);
  std::remove(config.profiles_file.c_str());
}

TEST(Profiles, UnknownParticipantProfileFailsLoudly) {
  DdsConfig config = local_config(unique_partition());
  config.participant_profile = "no_such_participant_profile";
  expect_fails(config, "no_such_participant_profile");
}

TEST(Profiles, BadDomainIsRejectedWithTheFieldName) {
  DdsConfig config = local_config(unique_partition());
  config.domain_id = 300;
  EXPECT_THROW(validate_config(config), std::invalid_argument);
  try {
    DdsParticipant participant(config);
    ADD_FAILURE() << "participant created on domain 300";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("dds.domain_id"), std::string::npos) << e.what();
  }
}

TEST(Profiles, DefaultFileIsTheSourceTreeOneOrTheEnvironmentOne) {
  const std::string path = default_profiles_file();
  EXPECT_NE(path.find("punctual_profiles.xml"), std::string::npos);
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
}

TEST(Profiles, EnvironmentVariableNamesTheDefaultFile) {
  ::setenv("FASTRTPS_DEFAULT_PROFILES_FILE", PUNCTUAL_QOS_FILE, 1);
  EXPECT_EQ(default_profiles_file(), PUNCTUAL_QOS_FILE);
  DdsConfig config = local_config(unique_partition());
  config.profiles_file.clear();
  {
    DdsParticipant participant(config);
    EXPECT_EQ(participant.config().profiles_file, PUNCTUAL_QOS_FILE);
  }
  ::unsetenv("FASTRTPS_DEFAULT_PROFILES_FILE");
}

TEST(Profiles, SecondFileRedefiningAProfileFailsLoudly) {
  // The process already holds the project's profiles; a copy under another name would be
  // ignored by Fast DDS, profile by profile, without a word.
  DdsParticipant first(local_config(unique_partition()));
  const std::string copy = temp_file("punctual_copy_profiles", [] {
    std::ifstream in(PUNCTUAL_QOS_FILE);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }());
  DdsConfig config = local_config(unique_partition());
  config.profiles_file = copy;
  expect_fails(config, "already defined");
  std::remove(copy.c_str());
}

class ProfileValues : public ::testing::Test {
 protected:
  ProfileValues() : participant_(local_config(unique_partition())) {}

  fdds::DataWriterQos writer(const char* name) {
    fdds::DataWriterQos qos;
    fdds::Publisher* publisher = participant_.native().create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    EXPECT_EQ(publisher->get_datawriter_qos_from_profile(name, qos), ReturnCode_t::RETCODE_OK);
    participant_.native().delete_publisher(publisher);
    return qos;
  }
  fdds::DataReaderQos reader(const char* name) {
    fdds::DataReaderQos qos;
    fdds::Subscriber* subscriber =
        participant_.native().create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    EXPECT_EQ(subscriber->get_datareader_qos_from_profile(name, qos), ReturnCode_t::RETCODE_OK);
    participant_.native().delete_subscriber(subscriber);
    return qos;
  }

  DdsParticipant participant_;
};

TEST_F(ProfileValues, LifecycleIsReliableWithFastHeartbeatsLivelinessAndRoom) {
  const fdds::DataWriterQos w = writer(dds::kProfileLifecycleWriter);
  EXPECT_EQ(w.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(w.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_EQ(w.liveliness().kind, fdds::AUTOMATIC_LIVELINESS_QOS);
  EXPECT_EQ(w.liveliness().lease_duration.seconds, 2);
  EXPECT_GE(w.resource_limits().max_instances, 1000);
  EXPECT_EQ(w.reliable_writer_qos().times.heartbeatPeriod.seconds, 0);
  EXPECT_EQ(w.reliable_writer_qos().times.heartbeatPeriod.nanosec, 10000000u);
  // Nothing overwritten before it is acknowledged; bounded per robot.
  EXPECT_EQ(w.history().kind, fdds::KEEP_ALL_HISTORY_QOS);
  EXPECT_EQ(w.resource_limits().max_samples_per_instance, 64);
  const fdds::DataReaderQos r = reader(dds::kProfileLifecycleReader);
  EXPECT_EQ(r.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(r.history().kind, fdds::KEEP_ALL_HISTORY_QOS);
  EXPECT_GE(r.resource_limits().max_instances, 1000);
  EXPECT_EQ(r.reliable_reader_qos().times.heartbeatResponseDelay.nanosec, 0u);
}

// Progress asks for no liveliness lease: with one, Fast DDS asserts the writer's liveliness
// and restarts the lease timer for each of the 30,000 samples a second a 3,000-robot fleet
// sends. Agent loss rests on the lifecycle readers' 2 s lease, on the same writers'
// participant.
TEST_F(ProfileValues, ProgressAsksNoLivelinessLeaseTheLifecycleReadersDo) {
  const fdds::DataReaderQos progress = reader(dds::kProfileProgressReader);
  EXPECT_EQ(progress.liveliness().lease_duration, eprosima::fastrtps::c_TimeInfinite);
  const fdds::DataReaderQos lifecycle = reader(dds::kProfileLifecycleReader);
  EXPECT_EQ(lifecycle.liveliness().kind, fdds::AUTOMATIC_LIVELINESS_QOS);
  EXPECT_EQ(lifecycle.liveliness().lease_duration.seconds, 2);
  // The writer still offers a lease (a reader asking for one matches it).
  EXPECT_EQ(writer(dds::kProfileProgressWriter).liveliness().lease_duration.seconds, 2);
}

// The ports a reader made with `profile` on `topic_name` listens on (unicast).
std::set<std::uint32_t> listening_ports(fdds::DomainParticipant& participant,
                                        const char* topic_name, const char* profile) {
  fdds::TypeSupport type(new msg::TaskProgressPubSubType());
  type.register_type(&participant, "punctual_ports_probe");
  fdds::Topic* topic =
      participant.create_topic(topic_name, "punctual_ports_probe", fdds::TOPIC_QOS_DEFAULT);
  fdds::Subscriber* subscriber = participant.create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  fdds::DataReader* reader = subscriber->create_datareader_with_profile(topic, profile);
  std::set<std::uint32_t> ports;
  if (reader == nullptr) {
    ADD_FAILURE() << "no reader with profile " << profile;
  } else {
    eprosima::fastdds::rtps::LocatorList locators;
    EXPECT_EQ(reader->get_listening_locators(locators), ReturnCode_t::RETCODE_OK);
    for (const auto& l : locators) {
      if (!eprosima::fastrtps::rtps::IPLocator::isMulticast(l)) ports.insert(l.port);
    }
    subscriber->delete_datareader(reader);
  }
  participant.delete_subscriber(subscriber);
  participant.delete_topic(topic);
  return ports;
}

// Progress arrives on a socket (and a Fast DDS receive thread) of its own: at 30,000
// samples a second, the goals and other lifecycle events must not queue behind it in the
// socket or the thread they arrive on.
TEST_F(ProfileValues, ProgressListensOnAPortOfItsOwnApartFromTheLifecycleReaders) {
  const std::set<std::uint32_t> progress =
      listening_ports(participant_.native(), "punctual_ports_progress", dds::kProfileProgressReader);
  const std::set<std::uint32_t> lifecycle = listening_ports(
      participant_.native(), "punctual_ports_lifecycle", dds::kProfileLifecycleReader);
  const std::set<std::uint32_t> state =
      listening_ports(participant_.native(), "punctual_ports_state", dds::kProfileStateReader);
  ASSERT_FALSE(progress.empty());
  ASSERT_FALSE(lifecycle.empty());
  for (std::uint32_t port : progress) {
    EXPECT_EQ(lifecycle.count(port), 0u) << "progress and lifecycle share port " << port;
    EXPECT_EQ(state.count(port), 0u) << "progress and state share port " << port;
  }
}

// The service's outputs: as the state and lifecycle profiles, plus OWNERSHIP EXCLUSIVE on
// both sides (a hot standby's writers must never reach a reader beside the leader's); the
// agents' and fleet managers' topics stay SHARED.
TEST_F(ProfileValues, TheOutputsAreExclusiveAndOtherwiseAsStateAndLifecycle) {
  const std::pair<const char*, const char*> outputs[] = {
      {dds::kProfileOutputWriter, dds::kProfileStateWriter},
      {dds::kProfileOutcomeWriter, dds::kProfileLifecycleWriter}};
  for (const auto& [output, base] : outputs) {
    SCOPED_TRACE(output);
    const fdds::DataWriterQos w = writer(output);
    const fdds::DataWriterQos b = writer(base);
    EXPECT_EQ(w.ownership().kind, fdds::EXCLUSIVE_OWNERSHIP_QOS);
    EXPECT_EQ(b.ownership().kind, fdds::SHARED_OWNERSHIP_QOS);
    EXPECT_EQ(w.reliability().kind, b.reliability().kind);
    EXPECT_EQ(w.durability().kind, b.durability().kind);
    EXPECT_EQ(w.history().kind, b.history().kind);
    EXPECT_EQ(w.history().depth, b.history().depth);
    if (std::string(output) == dds::kProfileOutcomeWriter) {
      // Its acknowledged outcomes stay for late joiners: 8 per robot, not 64 (the profile).
      EXPECT_EQ(w.resource_limits().max_samples_per_instance, 8);
    } else {
      EXPECT_EQ(w.resource_limits().max_samples_per_instance,
                b.resource_limits().max_samples_per_instance);
    }
    EXPECT_EQ(w.liveliness().lease_duration.seconds, b.liveliness().lease_duration.seconds);
    EXPECT_EQ(w.reliable_writer_qos().times.heartbeatPeriod.nanosec,
              b.reliable_writer_qos().times.heartbeatPeriod.nanosec);
  }
  const std::pair<const char*, const char*> readers[] = {
      {dds::kProfileOutputReader, dds::kProfileStateReader},
      {dds::kProfileOutcomeReader, dds::kProfileLifecycleReader}};
  for (const auto& [output, base] : readers) {
    SCOPED_TRACE(output);
    const fdds::DataReaderQos r = reader(output);
    const fdds::DataReaderQos b = reader(base);
    EXPECT_EQ(r.ownership().kind, fdds::EXCLUSIVE_OWNERSHIP_QOS);
    EXPECT_EQ(b.ownership().kind, fdds::SHARED_OWNERSHIP_QOS);
    EXPECT_EQ(r.durability().kind, b.durability().kind);
    EXPECT_EQ(r.history().kind, b.history().kind);
    EXPECT_EQ(r.resource_limits().max_instances, b.resource_limits().max_instances);
  }
}

TEST_F(ProfileValues, StateIsTransientLocalKeepLastOnBothSides) {
  const fdds::DataWriterQos w = writer(dds::kProfileStateWriter);
  EXPECT_EQ(w.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_EQ(w.history().kind, fdds::KEEP_LAST_HISTORY_QOS);
  EXPECT_EQ(w.history().depth, 1);
  EXPECT_GE(w.resource_limits().max_instances, 1000);
  EXPECT_EQ(w.reliable_writer_qos().times.heartbeatPeriod.nanosec, 100000000u);
  const fdds::DataReaderQos r = reader(dds::kProfileStateReader);
  EXPECT_EQ(r.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_EQ(r.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(r.history().kind, fdds::KEEP_LAST_HISTORY_QOS);
  EXPECT_EQ(r.history().depth, 1);
  EXPECT_GE(r.resource_limits().max_instances, 1000);
}

TEST_F(ProfileValues, IntraProcessShortcutIsOff) {
  // Participants of one process (tests, benches) use the transport like separate ones.
  EXPECT_EQ(eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings()
                .intraprocess_delivery,
            eprosima::fastrtps::INTRAPROCESS_OFF);
}

TEST_F(ProfileValues, ProgressIsBestEffortKeepLastOne) {
  const fdds::DataWriterQos w = writer(dds::kProfileProgressWriter);
  EXPECT_EQ(w.reliability().kind, fdds::BEST_EFFORT_RELIABILITY_QOS);
  EXPECT_EQ(w.history().kind, fdds::KEEP_LAST_HISTORY_QOS);
  EXPECT_EQ(w.history().depth, 1);
  EXPECT_GE(w.resource_limits().max_instances, 1000);
  const fdds::DataReaderQos r = reader(dds::kProfileProgressReader);
  EXPECT_EQ(r.reliability().kind, fdds::BEST_EFFORT_RELIABILITY_QOS);
}

// The profiles size the UDP socket buffers (4 MiB to receive, 1 MiB to send), for the
// builtin transports and the declared ones alike; a kernel cap below that is reported.
TEST(Profiles, SocketBuffersAreSizedInEveryProfile) {
  for (const char* profile : {"punctual_participant", "punctual_participant_udp",
                              "punctual_participant_local", "punctual_participant_container",
                              "punctual_participant_udp6", "punctual_participant_local6"}) {
    DdsConfig c = local_config(unique_partition());
    c.participant_profile = profile;
    DdsParticipant p(c);
    EXPECT_EQ(p.socket_buffers().receive, 4194304u) << profile;
    EXPECT_EQ(p.socket_buffers().send, 1048576u) << profile;
  }
}

TEST(Profiles, KernelCapBelowTheProfileIsReported) {
  const SocketBufferSizes asked{4194304, 1048576};
  EXPECT_FALSE(socket_buffer_warning(asked, SocketBufferSizes{4194304, 1048576}).has_value());
  const auto receive = socket_buffer_warning(asked, SocketBufferSizes{212992, 4194304});
  ASSERT_TRUE(receive.has_value());
  EXPECT_NE(receive->find("net.core.rmem_max=4194304"), std::string::npos) << *receive;
  EXPECT_EQ(receive->find("wmem_max"), std::string::npos) << *receive;
  const auto both = socket_buffer_warning(asked, SocketBufferSizes{1, 1});
  ASSERT_TRUE(both.has_value());
  EXPECT_NE(both->find("net.core.wmem_max=1048576"), std::string::npos) << *both;
  EXPECT_TRUE(kernel_socket_buffer_caps().has_value());  // Linux: /proc/sys/net/core
}

}  // namespace
}  // namespace punctual
