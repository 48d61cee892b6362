// A secure dashboard in its own process, for the exit tests of DDS Security: it joins with
// the given identity, waits for one prediction, prints "received <robot_id>" and ends the
// way it is told to, with its participant matched to the test's writer:
//   return    destructors run (participant, reader, dispatcher): the normal path
//   exit      std::exit(0) with everything still alive (the exit handler of punctual::dds)
//   leak      the participant and reader are heap objects never deleted, main returns
//   raw-leak  a Fast DDS participant created directly with the same QoS and never deleted,
//             main returns: what Fast DDS 2.9.1 does without our clean-up (prints
//             "matched <count>" instead of "received")
// Usage: punctual-dds-secure-peer <domain> <partition> <profiles_file> <pki_dir> <identity>
//        <return|exit|leak|raw-leak>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/SubscriberQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>

#include <punctual/dds/DdsParticipant.hpp>
#include <punctual/dds/DdsServiceOutput.hpp>
#include <punctual/dds/Names.hpp>
#include <punctual/idl/PunctualPubSubTypes.h>

namespace {

namespace fdds = eprosima::fastdds::dds;

// The first prediction's robot id, with a bounded wait.
class First {
 public:
  void set(const std::string& robot) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (robot_.empty()) robot_ = robot;
    }
    cv_.notify_all();
  }
  bool wait(std::string& robot, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!cv_.wait_for(lock, timeout, [&] { return !robot_.empty(); })) return false;
    robot = robot_;
    return true;
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::string robot_;
};

void say(const std::string& line) {
  std::printf("%s\n", line.c_str());
  std::fflush(stdout);
}

// A raw Fast DDS participant with a prediction reader, never deleted. Returns the number of
// writers its reader matched within the timeout.
int raw_leak(const punctual::DdsConfig& config) {
  fdds::DomainParticipantQos qos;
  {
    punctual::DdsParticipant holder(config);  // resolves the files, applies the properties
    qos = holder.native().get_qos();
  }
  fdds::DataReaderQos reader_qos = fdds::DATAREADER_QOS_DEFAULT;
  reader_qos.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
  reader_qos.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  reader_qos.ownership().kind = fdds::EXCLUSIVE_OWNERSHIP_QOS;  // as punctual_output_reader
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipant* p =
      factory->create_participant(static_cast<fdds::DomainId_t>(config.domain_id), qos);
  if (p == nullptr) throw std::runtime_error("raw participant refused");
  fdds::TypeSupport type(new punctual::msg::PredictionPubSubType());
  type.register_type(p);
  fdds::Topic* topic = p->create_topic(punctual::dds::kTopicPrediction,
                                       punctual::dds::kTypePrediction, fdds::TOPIC_QOS_DEFAULT);
  fdds::SubscriberQos sub_qos = fdds::SUBSCRIBER_QOS_DEFAULT;
  sub_qos.partition().push_back(config.partition.c_str());
  fdds::Subscriber* sub = p->create_subscriber(sub_qos);
  fdds::DataReader* reader = sub->create_datareader(topic, reader_qos);
  if (reader == nullptr) throw std::runtime_error("raw reader refused");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  fdds::SubscriptionMatchedStatus status;
  do {
    reader->get_subscription_matched_status(status);
    if (status.current_count > 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  } while (std::chrono::steady_clock::now() < deadline);
  return status.current_count;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 7) {
    std::fprintf(stderr,
                 "usage: %s <domain> <partition> <profiles_file> <pki_dir> <identity> "
                 "<return|exit|leak|raw-leak>\n",
                 argv[0]);
    return 2;
  }
  const std::string mode = argv[6];
  if (mode != "return" && mode != "exit" && mode != "leak" && mode != "raw-leak") {
    std::fprintf(stderr, "unknown exit mode %s\n", mode.c_str());
    return 2;
  }
  try {
    punctual::DdsConfig config;
    config.domain_id = std::atoi(argv[1]);
    config.partition = argv[2];
    config.profiles_file = argv[3];
    config.participant_profile = punctual::dds::kProfileParticipantLocal;
    config.name = std::string("punctual_test_") + argv[5];
    config.security = punctual::security_from_directory(argv[4], argv[5]);

    if (mode == "raw-leak") {
      say("matched " + std::to_string(raw_leak(config)));
      return 0;
    }

    First first;
    punctual::ServiceOutputCallbacks callbacks;
    callbacks.on_prediction = [&first](const punctual::PredictionMessage& m) {
      first.set(m.robot_id);
    };
    auto report = [&first]() {
      std::string robot;
      if (!first.wait(robot, std::chrono::seconds(10))) {
        std::fprintf(stderr, "secure peer: no prediction within 10 s\n");
        return false;
      }
      say("received " + robot);
      return true;
    };
    if (mode == "leak") {
      auto* dispatcher = new punctual::DdsDispatcher(punctual::DeliveryMode::Inline);
      auto* participant = new punctual::DdsParticipant(config);
      auto* reader = new punctual::DdsServiceOutputReader(*participant, callbacks, *dispatcher);
      (void)reader;
      return report() ? 0 : 1;
    }
    punctual::DdsParticipant participant(config);
    punctual::DdsDispatcher dispatcher(punctual::DeliveryMode::Inline);
    punctual::DdsServiceOutputReader reader(participant, callbacks, dispatcher);
    if (!report()) return 1;
    if (mode == "exit") std::exit(0);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "secure peer: %s\n", e.what());
    return 1;
  }
}
