// A robot agent reduced to its DDS writer, for the liveliness tests: it publishes one
// TaskStarted for the robot id it is given, prints "started" and waits. SIGKILL is a crash;
// SIGTERM is a clean shutdown (destructors run, the participant leaves the domain).
// With "progress-only" it is a bare Fast DDS participant with a 3 s participant lease and
// a progress writer alone (a gateway of another make that publishes poses only), which
// publishes TaskProgress at 10 Hz instead.
// Usage: punctual-dds-test-agent <domain> <partition> <robot_id> <profiles_file> [progress-only]
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <thread>

#include <unistd.h>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/PublisherQos.hpp>

#include <punctual/dds/DdsAgentEvents.hpp>
#include <punctual/dds/DdsParticipant.hpp>
#include <punctual/dds/Converters.hpp>
#include <punctual/dds/Names.hpp>
#include <punctual/idl/PunctualPubSubTypes.h>

namespace {
volatile std::sig_atomic_t g_stop = 0;
void on_term(int /*signal*/) { g_stop = 1; }
}  // namespace

namespace fdds = eprosima::fastdds::dds;

// The progress-only agent: returns when stopped, or 1 on failure.
int progress_only(int domain, const std::string& partition, const std::string& robot,
                  const std::string& profiles) {
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  if (factory->load_XML_profiles_file(profiles) != ReturnCode_t::RETCODE_OK) return 1;
  fdds::DomainParticipantQos pqos;
  if (factory->get_participant_qos_from_profile(punctual::dds::kProfileParticipantLocal, pqos) !=
      ReturnCode_t::RETCODE_OK) {
    return 1;
  }
  pqos.wire_protocol().builtin.discovery_config.leaseDuration = eprosima::fastrtps::Duration_t(3, 0);
  pqos.wire_protocol().builtin.discovery_config.leaseDuration_announcementperiod =
      eprosima::fastrtps::Duration_t(1, 0);
  fdds::DomainParticipant* participant = factory->create_participant(domain, pqos);
  if (participant == nullptr) return 1;
  fdds::TypeSupport type(new punctual::msg::TaskProgressPubSubType());
  type.register_type(participant);
  fdds::Topic* topic = participant->create_topic(punctual::dds::kTopicTaskProgress,
                                                 type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  fdds::PublisherQos pub_qos;
  pub_qos.partition().push_back(partition.c_str());
  fdds::Publisher* publisher = participant->create_publisher(pub_qos);
  fdds::DataWriterQos wqos;
  if (topic == nullptr || publisher == nullptr ||
      publisher->get_datawriter_qos_from_profile(punctual::dds::kProfileProgressWriter, wqos) !=
          ReturnCode_t::RETCODE_OK) {
    return 1;
  }
  fdds::DataWriter* writer = publisher->create_datawriter(topic, wqos);
  if (writer == nullptr) return 1;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  fdds::PublicationMatchedStatus matched;
  while (writer->get_publication_matched_status(matched) == ReturnCode_t::RETCODE_OK &&
         matched.current_count < 1) {
    if (std::chrono::steady_clock::now() > deadline) {
      std::fprintf(stderr, "no reader matched\n");
      return 1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  punctual::TaskProgress progress;
  progress.robot_id = robot;
  progress.task_id = "task-of-" + robot;
  progress.leg = punctual::Leg::Outbound;
  progress.elapsed_s = 1.0;
  // At 10 Hz, as an agent reports: best effort, a sample sent before the reader has matched
  // this writer (discovery is not symmetric) is lost.
  std::printf("started\n");
  std::fflush(stdout);
  while (g_stop == 0) {
    progress.elapsed_s += 0.1;
    punctual::msg::TaskProgress wire = punctual::dds::to_idl(progress);
    writer->write(&wire);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  participant->delete_contained_entities();
  factory->delete_participant(participant);
  return 0;
}

int main(int argc, char** argv) {
  const bool bare = argc == 6 && std::string(argv[5]) == "progress-only";
  if (argc != 5 && !bare) {
    std::fprintf(stderr, "usage: %s <domain> <partition> <robot_id> <profiles_file> [progress-only]\n",
                 argv[0]);
    return 2;
  }
  std::signal(SIGTERM, on_term);
  if (bare) return progress_only(std::atoi(argv[1]), argv[2], argv[3], argv[4]);
  try {
    punctual::DdsConfig config;
    config.domain_id = std::atoi(argv[1]);
    config.partition = argv[2];
    config.profiles_file = argv[4];
    config.participant_profile = punctual::dds::kProfileParticipantLocal;
    config.name = "punctual_test_agent";
    punctual::DdsParticipant participant(config);
    punctual::DdsAgentEventWriter writer(participant);
    if (!writer.wait_for_readers(1, std::chrono::seconds(10))) {
      std::fprintf(stderr, "no reader matched\n");
      return 1;
    }
    punctual::TaskStarted started;
    started.robot_id = argv[3];
    started.task_id = std::string("task-of-") + argv[3];
    started.route.environment = "warehouse-a";
    started.deadline_s = 100.0;
    writer.on_task_started(started);
    std::printf("started\n");
    std::fflush(stdout);
    while (g_stop == 0) ::pause();
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "test agent: %s\n", e.what());
    return 1;
  }
}
