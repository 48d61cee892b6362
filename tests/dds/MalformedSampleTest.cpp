// A sample whose bytes the generated type support cannot decode (an unknown encapsulation,
// a boolean byte other than 0 or 1, a truncated payload), sent by a raw writer with our type
// name, as a foreign or hostile participant on the domain could: the reader drops it and
// goes on; the process does not die, nothing half decoded is delivered, and the next sample
// arrives.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <cstring>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>

#include <punctual/dds/DdsAgentEvents.hpp>
#include <punctual/dds/DdsDispatcher.hpp>
#include <punctual/dds/DdsServiceOutput.hpp>
#include <punctual/dds/Names.hpp>

#include "ParticipantImpl.hpp"
#include "Equality.hpp"
#include "Samples.hpp"
#include "TestSupport.hpp"

namespace punctual {
namespace {

using namespace punctual::test;
using std::chrono::milliseconds;
namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::InstanceHandle_t;
using eprosima::fastrtps::rtps::SerializedPayload_t;

constexpr milliseconds kMatch{10000};
constexpr milliseconds kDeliver{10000};

// Sends a byte vector as the serialized payload of a keyed type named `name`.
class RawType : public fdds::TopicDataType {
 public:
  explicit RawType(const char* name) {
    setName(name);
    m_typeSize = 4096;
    m_isGetKeyDefined = true;
  }
  bool serialize(void* data, SerializedPayload_t* payload) override {
    const auto* bytes = static_cast<const std::vector<std::uint8_t>*>(data);
    std::memcpy(payload->data, bytes->data(), bytes->size());
    payload->length = static_cast<std::uint32_t>(bytes->size());
    return true;
  }
  bool deserialize(SerializedPayload_t* /*payload*/, void* /*data*/) override { return false; }
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data] {
      return static_cast<std::uint32_t>(static_cast<std::vector<std::uint8_t>*>(data)->size());
    };
  }
  void* createData() override { return new std::vector<std::uint8_t>(); }
  void deleteData(void* data) override { delete static_cast<std::vector<std::uint8_t>*>(data); }
  bool getKey(void* /*data*/, InstanceHandle_t* handle, bool /*force_md5*/) override {
    for (std::uint8_t i = 0; i < 16; ++i) handle->value[i] = static_cast<std::uint8_t>(i + 1);
    return true;
  }
};

class RawWriter {
 public:
  RawWriter(DdsParticipant& participant, const char* topic, const char* type,
            const char* profile)
      : impl_(participant.impl()) {
    fdds::Topic& t = impl_.topic(topic, fdds::TypeSupport(new RawType(type)));
    writer_ = impl_.publisher->create_datawriter(&t, impl_.writer_qos(profile));
  }
  ~RawWriter() {
    if (writer_ != nullptr) impl_.publisher->delete_datawriter(writer_);
  }
  bool ok() const { return writer_ != nullptr; }
  bool write(std::vector<std::uint8_t> bytes) { return writer_->write(&bytes); }
  bool wait_matched(milliseconds timeout) const {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    fdds::PublicationMatchedStatus status;
    while (std::chrono::steady_clock::now() < deadline) {
      writer_->get_publication_matched_status(status);
      if (status.current_count > 0) return true;
      std::this_thread::sleep_for(milliseconds(5));
    }
    return false;
  }

 private:
  DdsParticipant::Impl& impl_;
  fdds::DataWriter* writer_ = nullptr;
};

class RecordingSink : public AgentEventSink {
 public:
  void on_task_started(const TaskStarted&) override {}
  void on_progress(const TaskProgress&) override {}
  void on_goal_reached(const GoalReached&) override {}
  void on_task_finished(const TaskFinished& e) override { finished.add(e); }
  Collector<TaskFinished> finished;
};

// CDR of a little-endian payload: encapsulation, then a string.
std::vector<std::uint8_t> header(std::uint8_t kind) { return {0x00, kind, 0x00, 0x00}; }
void put_string(std::vector<std::uint8_t>& out, const std::string& s) {
  while (out.size() % 4 != 0) out.push_back(0);
  const auto n = static_cast<std::uint32_t>(s.size() + 1);
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(n >> (8 * i)));
  out.insert(out.end(), s.begin(), s.end());
  out.push_back(0);
}

TEST(MalformedSample, AnUndecodableLifecycleSampleIsRejectedAndTheReaderGoesOn) {
  const std::string partition = unique_partition();
  DdsParticipant hostile(local_config(partition, "punctual_test_raw"));
  DdsParticipant agent(local_config(partition, "punctual_test_agent"));
  DdsParticipant service(local_config(partition, "punctual_test_service"));
  RecordingSink sink;
  Collector<std::string> rejected;
  DdsDispatcher dispatcher;
  DdsAgentEventReader reader(service, sink, dispatcher, {}, rejected.sink());
  RawWriter raw(hostile, dds::kTopicTaskFinished, dds::kTypeTaskFinished,
                dds::kProfileLifecycleWriter);
  ASSERT_TRUE(raw.ok());
  DdsAgentEventWriter writer(agent);
  ASSERT_TRUE(raw.wait_matched(kMatch));
  ASSERT_TRUE(writer.wait_for_readers(1, kMatch));

  // An encapsulation kind fastcdr refuses (it throws BadParamException).
  std::vector<std::uint8_t> bad_kind = header(0x04);
  put_string(bad_kind, "robot-7");
  ASSERT_TRUE(raw.write(bad_kind));
  // A truncated sample: the ids, then nothing.
  std::vector<std::uint8_t> truncated = header(0x01);
  put_string(truncated, "robot-7");
  put_string(truncated, "t-ghost");
  ASSERT_TRUE(raw.write(truncated));

  writer.on_task_finished(sample_finished());
  ASSERT_TRUE(sink.finished.wait_count(1, kDeliver));
  // Only the good sample was delivered, never a half-decoded one. (Fast DDS 2.9 decodes a
  // keyed sample for its key on arrival and drops it there when that fails; one that
  // reaches take undecoded is reported as rejected, naming the topic.)
  ASSERT_EQ(sink.finished.values().size(), 1u);
  expect_eq(sample_finished(), sink.finished.values().at(0));
  for (const std::string& reason : rejected.values()) {
    EXPECT_NE(reason.find(dds::kTopicTaskFinished), std::string::npos) << reason;
  }
  dispatcher.stop();
}

TEST(MalformedSample, ABooleanByteOtherThanZeroOrOneIsRejectedByAServiceOutputReader) {
  const std::string partition = unique_partition();
  DdsParticipant hostile(local_config(partition, "punctual_test_raw"));
  DdsParticipant service(local_config(partition, "punctual_test_service"));
  DdsParticipant dashboard(local_config(partition, "punctual_test_dashboard"));
  Collector<OutcomeMessage> outcomes;
  Collector<std::string> rejected;
  DdsDispatcher dispatcher;
  ServiceOutputCallbacks callbacks;
  callbacks.on_outcome = outcomes.sink();
  DdsServiceOutputReader reader(dashboard, callbacks, dispatcher, rejected.sink());
  RawWriter raw(hostile, dds::kTopicOutcome, dds::kTypeOutcome, dds::kProfileOutcomeWriter);
  ASSERT_TRUE(raw.ok());
  // Outcomes are OWNERSHIP EXCLUSIVE: the service (a leader's strength is > 0) owns the
  // robot's samples over the raw writer's strength 0, whose sample, arriving first, would
  // otherwise keep the instance on a tie.
  DdsServiceOutputOptions leader;
  leader.ownership_strength = 1;
  DdsServiceOutputWriter writer(service, leader);
  ASSERT_TRUE(raw.wait_matched(kMatch));
  ASSERT_TRUE(reader.wait_for_writers(1, kMatch));

  // An outcome whose deadline_met byte is 2 (what the outcome fuzz target found).
  std::vector<std::uint8_t> bad = header(0x01);
  put_string(bad, "robot-7");
  put_string(bad, "t-1");
  put_string(bad, "warehouse-a");
  while (bad.size() % 4 != 0) bad.push_back(0);
  const std::uint8_t mode_verdict[] = {1, 0, 0, 0, 1, 0, 0, 0};
  bad.insert(bad.end(), std::begin(mode_verdict), std::end(mode_verdict));
  bad.push_back(2);                                                 // deadline_met
  bad.resize(bad.size() + 40, 0);
  ASSERT_TRUE(raw.write(bad));

  writer.publish_outcome(sample_outcome());
  ASSERT_TRUE(outcomes.wait_count(1, kDeliver));
  EXPECT_EQ(outcomes.values().size(), 1u);
  expect_eq(sample_outcome(), outcomes.values().at(0));
  dispatcher.stop();
}

}  // namespace
}  // namespace punctual
