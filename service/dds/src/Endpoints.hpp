#pragma once
// Typed DataWriter / DataReader wrappers shared by the adapters of this library.

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <exception>
#include <functional>
#include <list>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

#include <fastdds/dds/core/status/LivelinessChangedStatus.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "ParticipantImpl.hpp"

namespace punctual::detail {

namespace fdds = eprosima::fastdds::dds;

/// Polls `done` every millisecond until true or `timeout`; matching status has no waitset
/// hook that covers every case we need, and these waits happen only at start.
inline bool poll_until(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (done()) return true;
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

/// With DDS Security on, the likely cause of a refused endpoint: the grant of this
/// participant's identity does not allow `action` on `topic` in our partition.
inline std::string permission_hint(const DdsParticipant::Impl& participant, const char* action,
                                   const char* topic, const std::string& partition) {
  if (!participant.config.security) return "";
  const DdsSecurityConfig& sec = *participant.config.security;
  const std::string who = sec.identity.empty() ? sec.identity_certificate : sec.identity;
  return std::string(" (DDS Security: the permissions of '") + who + "' in '" + sec.permissions +
         "' must allow it to " + action + " '" + topic + "' in partition '" + partition + "')";
}

/// The partitions of a publisher's or subscriber's QoS, comma-separated.
template <typename Qos>
std::string partitions_of(const Qos& qos) {
  std::string names;
  for (const std::string& name : qos.partition().names()) {
    names += (names.empty() ? "" : "', '") + name;
  }
  return names;
}

/// The generated type support `Support`, safe for bytes from the wire: fastcdr throws
/// BadParamException for a boolean byte other than 0 or 1 or an unknown encapsulation, which
/// the generated deserialize() does not catch, and an exception there ends the process
/// (it is thrown on a middleware thread). Here any failure makes deserialize() return false
/// and is noted for the taking thread (undecodable()), since Fast DDS may still hand out
/// such a sample, half decoded, from take.
template <typename Support>
class CheckedSupport : public Support {
 public:
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    bool ok = false;
    try {
      ok = Support::deserialize(payload, data);
    } catch (const std::exception&) {
      ok = false;
    }
    if (!ok) undecodable() = true;
    return ok;
  }
  /// Set when a deserialize() on this thread failed; the reader clears it before a take.
  static bool& undecodable() {
    thread_local bool failed = false;
    return failed;
  }
};

/// A DataWriter of IDL type `Wire` (PubSubType `Support`) on one topic.
template <typename Wire, typename Support>
class TypedWriter {
 public:
  /// @param publisher where the writer goes; nullptr: the participant's publisher
  TypedWriter(DdsParticipant::Impl& participant, const char* topic, const char* profile,
              fdds::Publisher* publisher = nullptr)
      : participant_(participant),
        topic_name_(topic),
        publisher_(publisher != nullptr ? publisher : participant.publisher) {
    // The checked support: a reader of this topic in this participant shares the type.
    fdds::Topic& t = participant.topic(topic, fdds::TypeSupport(new CheckedSupport<Support>()));
    writer_ = publisher_->create_datawriter(&t, participant.writer_qos(profile));
    if (writer_ == nullptr) {
      throw std::runtime_error(std::string("dds: could not create a writer on '") + topic +
                               "' with profile '" + profile + "'" +
                               permission_hint(participant, "publish", topic,
                                               partitions_of(publisher_->get_qos())));
    }
  }
  ~TypedWriter() {
    // The participant's publisher is reset once the participant destroyed everything.
    if (participant_.publisher != nullptr) publisher_->delete_datawriter(writer_);
  }
  TypedWriter(const TypedWriter&) = delete;
  TypedWriter& operator=(const TypedWriter&) = delete;

  /// Sets the writer's ownership strength (for OWNERSHIP EXCLUSIVE topics); throws
  /// std::runtime_error when DDS refuses the change.
  void set_ownership_strength(std::int32_t strength) {
    fdds::DataWriterQos qos = writer_->get_qos();
    qos.ownership_strength().value = static_cast<std::uint32_t>(strength);
    if (writer_->set_qos(qos) != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("dds: could not set the ownership strength of the writer on '" +
                               topic_name_ + "'");
    }
  }

  /// Writes `sample`; throws std::runtime_error when DDS refuses it.
  void write(Wire& sample) {
    if (!writer_->write(&sample)) {
      throw std::runtime_error("dds: write on '" + topic_name_ + "' refused (resource limits "
                               "or a blocked reliable writer)");
    }
  }

  /// Writes `sample` of instance `key` (the sample's key field, e.g. its robot id); throws
  /// std::runtime_error when DDS refuses it. Fast DDS 2.9 never gives back a writer's
  /// instance unless it is unregistered, so that ids seen once (a fleet larger than
  /// max_instances over time, or a flood of fake ids) would make every later new id
  /// refused: the instances least recently written are unregistered to keep room for new
  /// ones (a late-joining reader then no longer receives their last sample).
  void write_keyed(Wire& sample, const std::string& key) {
    std::lock_guard<std::mutex> lock(keys_mutex_);
    auto it = keys_.find(key);
    if (it != keys_.end()) {
      order_.splice(order_.end(), order_, it->second.second);
      it->second.first = sample;
    } else {
      while (!order_.empty() && keys_.size() >= instance_budget()) {
        auto oldest = keys_.find(order_.front());
        writer_->unregister_instance(&oldest->second.first, fdds::HANDLE_NIL);
        keys_.erase(oldest);
        order_.pop_front();
        ++unregistered_;
      }
      order_.push_back(key);
      keys_.emplace(key, std::make_pair(sample, std::prev(order_.end())));
    }
    // An unregistered instance comes back only once every reader acknowledged its
    // unregistration: under packet loss that can lag, and the write of a new key is refused
    // meanwhile. Give the acknowledgements a moment (bounded) rather than drop the sample.
    for (int attempt = 0; attempt < 10; ++attempt) {
      if (writer_->write(&sample)) return;
      wait_acked(std::chrono::milliseconds(50));
    }
    write(sample);
  }

  /// Unregisters the instance of `key_sample` (only its key fields are read): the writer
  /// gives the instance back once every reader has acknowledged, and readers may reuse it.
  void unregister(Wire& key_sample) { writer_->unregister_instance(&key_sample, fdds::HANDLE_NIL); }

  /// Instances unregistered by write_keyed() to make room.
  std::size_t unregistered() const {
    std::lock_guard<std::mutex> lock(keys_mutex_);
    return unregistered_;
  }

  /// Writes `sample`; false when DDS refuses it (for a KEEP_ALL writer: its history is full
  /// of unacknowledged samples for longer than max_blocking_time).
  bool try_write(Wire& sample) { return writer_->write(&sample); }

  /// Readers currently matched.
  std::size_t matched() const {
    fdds::PublicationMatchedStatus status;
    writer_->get_publication_matched_status(status);
    return static_cast<std::size_t>(std::max(0, status.current_count));
  }

  /// True when everything written is acknowledged within `timeout`.
  bool wait_acked(std::chrono::milliseconds timeout) const {
    const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(timeout).count();
    eprosima::fastrtps::Duration_t d(static_cast<int32_t>(ns / 1000000000),
                                     static_cast<uint32_t>(ns % 1000000000));
    return writer_->wait_for_acknowledgments(d) == ReturnCode_t::RETCODE_OK;
  }

  /// Instances to keep registered at the most: max_instances less a tenth (at least 1), so
  /// that unregistered instances still waiting for acknowledgements leave room.
  std::size_t instance_budget() const {
    const auto max = writer_->get_qos().resource_limits().max_instances;
    if (max <= 0) return static_cast<std::size_t>(-1);
    const auto m = static_cast<std::size_t>(max);
    return std::max<std::size_t>(1, m - std::max<std::size_t>(1, m / 10));
  }

 private:

  DdsParticipant::Impl& participant_;
  std::string topic_name_;
  fdds::Publisher* publisher_ = nullptr;
  fdds::DataWriter* writer_ = nullptr;
  mutable std::mutex keys_mutex_;
  std::list<std::string> order_;  // least recently written first
  std::map<std::string, std::pair<Wire, std::list<std::string>::iterator>> keys_;
  std::size_t unregistered_ = 0;
};

/// A DataReader of IDL type `Wire` whose listener hands each valid sample (with its info)
/// to `on_sample` and each liveliness change to `on_liveliness`, on the DDS thread.
template <typename Wire, typename Support>
class TypedReader : public fdds::DataReaderListener {
 public:
  using SampleHandler = std::function<void(const Wire&, const fdds::SampleInfo&)>;
  using LivelinessHandler = std::function<void(const fdds::LivelinessChangedStatus&)>;
  /// Told why a sample was refused by the reader's resource limits, or could not be decoded
  /// (it is dropped); one call per sample.
  using RefusedHandler = std::function<void(const std::string& reason)>;

  /// @param subscriber where the reader goes; nullptr: the participant's subscriber
  TypedReader(DdsParticipant::Impl& participant, const char* topic, const char* profile,
              SampleHandler on_sample, LivelinessHandler on_liveliness = {},
              RefusedHandler on_refused = {}, fdds::Subscriber* subscriber = nullptr)
      : participant_(participant),
        topic_name_(topic),
        subscriber_(subscriber != nullptr ? subscriber : participant.subscriber),
        on_sample_(std::move(on_sample)),
        on_liveliness_(std::move(on_liveliness)),
        on_refused_(std::move(on_refused)) {
    fdds::Topic& t = participant.topic(topic, fdds::TypeSupport(new CheckedSupport<Support>()));
    reader_ = subscriber_->create_datareader(&t, participant.reader_qos(profile), this,
                                             fdds::StatusMask::all());
    if (reader_ == nullptr) {
      throw std::runtime_error(std::string("dds: could not create a reader on '") + topic +
                               "' with profile '" + profile + "'" +
                               permission_hint(participant, "subscribe to", topic,
                                               partitions_of(subscriber_->get_qos())));
    }
  }
  ~TypedReader() override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      detached_ = true;
    }
    if (participant_.subscriber != nullptr) {
      reader_->set_listener(nullptr);
      subscriber_->delete_datareader(reader_);
    }
  }
  TypedReader(const TypedReader&) = delete;
  TypedReader& operator=(const TypedReader&) = delete;

  /// Writers currently matched.
  std::size_t matched() const {
    fdds::SubscriptionMatchedStatus status;
    reader_->get_subscription_matched_status(status);
    return static_cast<std::size_t>(std::max(0, status.current_count));
  }

  void on_data_available(fdds::DataReader* reader) override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (detached_) return;
    Wire sample;
    fdds::SampleInfo info;
    CheckedSupport<Support>::undecodable() = false;
    while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (CheckedSupport<Support>::undecodable()) {
        CheckedSupport<Support>::undecodable() = false;
        if (on_refused_) {
          on_refused_(topic_name_ + ": a sample that cannot be decoded (malformed CDR)");
        }
        continue;
      }
      if (info.valid_data) on_sample_(sample, info);
    }
  }

  void on_liveliness_changed(fdds::DataReader* /*reader*/,
                             const fdds::LivelinessChangedStatus& status) override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (detached_ || !on_liveliness_) return;
    on_liveliness_(status);
  }

  // A sample the reader's history refused (KEEP_ALL with max_instances reached, or
  // max_samples_per_instance): reported, since the writer may never repair it.
  void on_sample_rejected(fdds::DataReader* /*reader*/,
                          const fdds::SampleRejectedStatus& status) override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (detached_ || !on_refused_ || status.total_count_change == 0) return;
    const char* why = status.last_reason == fdds::REJECTED_BY_INSTANCES_LIMIT
                          ? "REJECTED_BY_INSTANCES_LIMIT (max_instances reached)"
                      : status.last_reason == fdds::REJECTED_BY_SAMPLES_PER_INSTANCE_LIMIT
                          ? "REJECTED_BY_SAMPLES_PER_INSTANCE_LIMIT"
                      : status.last_reason == fdds::REJECTED_BY_SAMPLES_LIMIT
                          ? "REJECTED_BY_SAMPLES_LIMIT"
                          : "not rejected";
    for (std::uint32_t i = 0; i < status.total_count_change; ++i) {
      on_refused_("dds: a sample on '" + topic_name_ + "' was refused by the reader: " + why);
    }
  }

  /// Samples refused by the reader's resource limits so far.
  std::size_t refused() const {
    fdds::SampleRejectedStatus status;
    reader_->get_sample_rejected_status(status);
    return static_cast<std::size_t>(status.total_count);
  }

 private:
  DdsParticipant::Impl& participant_;
  std::string topic_name_;
  fdds::Subscriber* subscriber_ = nullptr;
  SampleHandler on_sample_;
  LivelinessHandler on_liveliness_;
  RefusedHandler on_refused_;
  std::mutex mutex_;
  bool detached_ = false;
  fdds::DataReader* reader_ = nullptr;
};

}  // namespace punctual::detail
