#pragma once
// Internals of DdsParticipant shared by the writers and readers of this library.

#include <map>
#include <mutex>
#include <string>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <punctual/dds/DdsParticipant.hpp>

namespace punctual {

class DdsParticipant::Impl {
 public:
  explicit Impl(const DdsConfig& config);
  ~Impl();
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  /// The topic `name` of `type` (registered and created on first use). Thread-safe.
  eprosima::fastdds::dds::Topic& topic(const char* name, eprosima::fastdds::dds::TypeSupport type);
  /// Writer QoS from a profile; throws std::runtime_error when it is missing.
  eprosima::fastdds::dds::DataWriterQos writer_qos(const char* profile) const;
  /// Reader QoS from a profile; throws std::runtime_error when it is missing.
  eprosima::fastdds::dds::DataReaderQos reader_qos(const char* profile) const;

  DdsConfig config;
  eprosima::fastdds::dds::DomainParticipant* participant = nullptr;
  eprosima::fastdds::dds::Publisher* publisher = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber = nullptr;

  /// Deletes every contained entity, then the participant (idempotent).
  void destroy();

 private:

  std::mutex mutex_;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
};

}  // namespace punctual
