#pragma once
// Internals of DdsParticipant shared by the writers and readers of this library.

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <fastdds/dds/domain/DomainParticipantListener.hpp>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <punctual/dds/DdsParticipant.hpp>

namespace punctual {

namespace detail {

/// The partitions of the remote writers this participant discovered, by writer GUID. Fast
/// DDS 2.9 reports a writer here before it matches any local reader to it
/// (PDP::addWriterProxyData), so a sample's writer is always known when the sample comes.
///
/// It also tells of remote participants that left: `watch_departures` callbacks run on the
/// discovery thread with the participant's GUID prefix and whether it was dropped (its
/// lease ran out: gone without a goodbye, e.g. killed or cut off) or removed (it said
/// goodbye).
class WriterDirectory : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  using WriterKey = std::array<unsigned char, 16>;
  using ParticipantKey = std::array<unsigned char, 12>;
  /// Called with a departed participant and true when it was dropped (lease expired).
  using DepartureCallback = std::function<void(const ParticipantKey& participant, bool dropped)>;

  void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant* participant,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override;
  void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant* participant,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override;
  /// The partitions of writer `writer` (its instance handle, which is its GUID); nullopt
  /// when it is not known.
  std::optional<std::vector<std::string>> partitions_of(const WriterKey& writer) const;
  /// Registers `callback` for departures; returns the token for unwatch_departures.
  std::uint64_t watch_departures(DepartureCallback callback);
  /// Unregisters; when it returns, the callback is not running and will not run again.
  void unwatch_departures(std::uint64_t token);
  /// Reports a departure to the watchers (what on_participant_discovery does).
  void departed(const ParticipantKey& participant, bool dropped);

 private:
  mutable std::mutex mutex_;
  std::map<WriterKey, std::vector<std::string>> partitions_;
  std::mutex watchers_mutex_;  // held while a callback runs
  std::uint64_t next_watcher_ = 1;
  std::map<std::uint64_t, DepartureCallback> watchers_;
};

}  // namespace detail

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

  /// The one environment an agent of this participant publishes in ("" when unsharded);
  /// throws std::invalid_argument naming dds.environments when there are several or "*".
  std::string own_environment() const;
  /// A publisher in robot_partition(config.partition, own_environment(), robot_id), created
  /// on first use.
  eprosima::fastdds::dds::Publisher* robot_publisher(const std::string& robot_id);
  /// A subscriber in config.partition and every robot partition under it, created on first
  /// use (the agent events' readers).
  eprosima::fastdds::dds::Subscriber* robots_subscriber();
  /// What discovery said of the remote writers.
  detail::WriterDirectory directory;
  SocketBufferSizes socket_buffers;  ///< what the profile asks for

 private:

  std::mutex mutex_;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
  std::map<std::string, eprosima::fastdds::dds::Publisher*> robot_publishers_;
  eprosima::fastdds::dds::Subscriber* robots_subscriber_ = nullptr;
};

}  // namespace punctual
