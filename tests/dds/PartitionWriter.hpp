#pragma once
// A GoalReached writer in a partition of the test's choosing that writes whatever robot id
// it is given, as a hacked agent would (DdsAgentEventWriter refuses another robot's event).

#include <chrono>
#include <string>
#include <thread>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/PublisherQos.hpp>

#include <punctual/dds/Converters.hpp>
#include <punctual/dds/DdsParticipant.hpp>
#include <punctual/dds/Names.hpp>
#include <punctual/idl/PunctualPubSubTypes.h>

#include "ParticipantImpl.hpp"

namespace punctual::test {

class PartitionGoalWriter {
 public:
  PartitionGoalWriter(DdsParticipant& participant, const std::string& partition)
      : impl_(participant.impl()) {
    namespace fdds = eprosima::fastdds::dds;
    fdds::PublisherQos qos = fdds::PUBLISHER_QOS_DEFAULT;
    qos.partition().push_back(partition.c_str());
    publisher_ = impl_.participant->create_publisher(qos);
    if (publisher_ == nullptr) return;
    fdds::Topic& topic =
        impl_.topic(dds::kTopicGoalReached, fdds::TypeSupport(new msg::GoalReachedPubSubType()));
    writer_ = publisher_->create_datawriter(&topic,
                                            impl_.writer_qos(dds::kProfileLifecycleWriter));
  }
  ~PartitionGoalWriter() {
    if (impl_.participant == nullptr || publisher_ == nullptr) return;
    if (writer_ != nullptr) publisher_->delete_datawriter(writer_);
    impl_.participant->delete_publisher(publisher_);
  }
  PartitionGoalWriter(const PartitionGoalWriter&) = delete;
  PartitionGoalWriter& operator=(const PartitionGoalWriter&) = delete;

  /// False when the publisher or the writer could not be created (e.g. DDS Security refused).
  bool ok() const { return writer_ != nullptr; }
  bool write(const GoalReached& event) {
    msg::GoalReached wire = dds::to_idl(event);
    return writer_->write(&wire);
  }
  bool wait_matched(std::chrono::milliseconds timeout) const {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    eprosima::fastdds::dds::PublicationMatchedStatus status;
    while (std::chrono::steady_clock::now() < deadline) {
      writer_->get_publication_matched_status(status);
      if (status.current_count > 0) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }

 private:
  DdsParticipant::Impl& impl_;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
};

}  // namespace punctual::test
