#pragma once
// The bare Fast DDS ping of the DDS benches: a Prediction-sized sample through plain
// DataWriter/DataReader listeners (ping, echo, pong; four participants, the ping in one
// partition and the pong in another), as the baseline our paths are compared with.

#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/PublisherQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/SubscriberQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>

#include <punctual/dds/Converters.hpp>
#include <punctual/dds/DdsParticipant.hpp>
#include <punctual/dds/Names.hpp>
#include <punctual/idl/PunctualPubSubTypes.h>

#include "BenchSupport.hpp"

namespace punctual::bench {

namespace fdds = eprosima::fastdds::dds;

/// A Prediction as the service publishes it, every term set.
inline punctual::PredictionMessage prediction_sample() {
  punctual::PredictionMessage m;
  m.task_id = "task-000000000123";
  m.robot_id = "robot-0042";
  m.environment = "warehouse-a";
  punctual::Prediction& p = m.prediction;
  p.mode = punctual::Mode::Prediction;
  p.verdict = punctual::Verdict::Meet;
  p.history_count = 37;
  p.min_history = 10;
  p.deadline_s = 312.5;
  p.cet_s = 151.5;
  p.pat_s = 140.25;
  p.tat_s = 290.5;
  p.tafo_s = 11.25;
  p.tafo_formula_s = 11.25;
  p.tmo_s = 6.0;
  p.remaining_s = 161.0;
  p.estimated_return_s = 167.5;
  p.estimated_return_base_s = 167.5;
  p.slack_s = -6.5;
  return m;
}

// Where a variant's participants live: a domain of its own (so that the participants of
// other variants are not discovered, nor authenticated, at all), secure with the PKI.
struct Space {
  int domain = 0;
  std::string profiles;
  std::string pki;  // empty: security off
  std::string participant_profile = dds::kProfileParticipantLocal;

  Space with_domain(int d) const { return Space{d, profiles, pki, participant_profile}; }
  punctual::DdsConfig config(const std::string& name, const std::string& partition,
                             const std::string& identity) const {
    punctual::DdsConfig c =
        punctual::bench::participant_config(domain, profiles, name, partition, pki, identity);
    c.participant_profile = participant_profile;
    return c;
  }
};

// One round trip through `ping`, echoed back to `latch`; one way = round trip / 2.
inline std::optional<double> one_way(const std::function<void(std::uint64_t)>& ping, EchoLatch& latch,
                              std::uint64_t seq) {
  const auto t0 = Clock::now();
  ping(seq);
  if (!latch.wait(seq, std::chrono::milliseconds(1000))) return std::nullopt;
  const auto t1 = Clock::now();
  return std::chrono::duration<double, std::micro>(t1 - t0).count() / 2.0;
}

/// Ping -> echo -> pong through plain Fast DDS on the state writer/reader profiles.
class Bare {
 public:
  class Listener : public fdds::DataReaderListener {
   public:
    explicit Listener(std::function<void(punctual::msg::Prediction&)> f) : f_(std::move(f)) {}
    void on_data_available(fdds::DataReader* reader) override {
      punctual::msg::Prediction sample;
      fdds::SampleInfo info;
      while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
        if (info.valid_data) f_(sample);
      }
    }

   private:
    std::function<void(punctual::msg::Prediction&)> f_;
  };

  // The participants come from DdsParticipant (same profile and security as ours);
  // everything on the data path is plain Fast DDS.
  Bare(const Space& space, const std::string& tag, EchoLatch& latch)
      : echo_listener_([this](punctual::msg::Prediction& s) { pong_writer_->write(&s); }),
        pong_listener_([&latch](punctual::msg::Prediction& s) {
          latch.arrived(static_cast<std::uint64_t>(s.made_at_s()));
        }),
        a_tx_(space.config("bench_bare_a_tx", "bench_bare_ping_" + tag, "service")),
        b_rx_(space.config("bench_bare_b_rx", "bench_bare_ping_" + tag, "dashboard")),
        b_tx_(space.config("bench_bare_b_tx", "bench_bare_pong_" + tag, "service")),
        a_rx_(space.config("bench_bare_a_rx", "bench_bare_pong_" + tag, "dashboard")) {
    ping_writer_ = writer(a_tx_, "bench_bare_ping_" + tag);
    pong_writer_ = writer(b_tx_, "bench_bare_pong_" + tag);
    reader(b_rx_, "bench_bare_ping_" + tag, &echo_listener_);
    reader(a_rx_, "bench_bare_pong_" + tag, &pong_listener_);
    wait_matched(ping_writer_, "bare " + tag + " ping");
    wait_matched(pong_writer_, "bare " + tag + " pong");
  }
  ~Bare() {
    // Entities first (their listeners are members), then the participants go with the holders.
    for (auto* p : {&a_tx_, &b_rx_, &b_tx_, &a_rx_}) p->native().delete_contained_entities();
  }

  void ping(std::uint64_t seq) {
    sample_.made_at_s(static_cast<double>(seq));
    ping_writer_->write(&sample_);
  }

 private:
  static fdds::Topic* topic(fdds::DomainParticipant& p) {
    fdds::TypeSupport type(new punctual::msg::PredictionPubSubType());
    type.register_type(&p);
    fdds::Topic* t = p.create_topic(punctual::dds::kTopicPrediction, punctual::dds::kTypePrediction,
                                    fdds::TOPIC_QOS_DEFAULT);
    if (t == nullptr) throw std::runtime_error("bare: topic failed");
    return t;
  }
  static fdds::DataWriter* writer(punctual::DdsParticipant& holder, const std::string& partition) {
    fdds::DomainParticipant& p = holder.native();
    fdds::PublisherQos qos = fdds::PUBLISHER_QOS_DEFAULT;
    qos.partition().push_back(partition.c_str());
    fdds::Publisher* pub = p.create_publisher(qos);
    fdds::DataWriterQos wqos;
    if (pub == nullptr ||
        pub->get_datawriter_qos_from_profile(punctual::dds::kProfileStateWriter, wqos) !=
            ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("bare: publisher or state writer profile missing");
    }
    fdds::DataWriter* w = pub->create_datawriter(topic(p), wqos);
    if (w == nullptr) throw std::runtime_error("bare: writer failed");
    return w;
  }
  static void reader(punctual::DdsParticipant& holder, const std::string& partition,
                     Listener* listener) {
    fdds::DomainParticipant& p = holder.native();
    fdds::SubscriberQos qos = fdds::SUBSCRIBER_QOS_DEFAULT;
    qos.partition().push_back(partition.c_str());
    fdds::Subscriber* sub = p.create_subscriber(qos);
    fdds::DataReaderQos rqos;
    if (sub == nullptr ||
        sub->get_datareader_qos_from_profile(punctual::dds::kProfileStateReader, rqos) !=
            ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("bare: subscriber or state reader profile missing");
    }
    if (sub->create_datareader(topic(p), rqos, listener) == nullptr) {
      throw std::runtime_error("bare: reader failed");
    }
  }
  static void wait_matched(fdds::DataWriter* w, const std::string& what) {
    const auto deadline = Clock::now() + punctual::bench::kMatchTimeout;
    fdds::PublicationMatchedStatus s;
    do {
      w->get_publication_matched_status(s);
      if (s.current_count > 0) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    } while (Clock::now() < deadline);
    throw punctual::bench::NoMatch(what + ": no match within 30 s");
  }

  // Listeners before the participants: destroyed after every reader that points to them.
  Listener echo_listener_;
  Listener pong_listener_;
  punctual::DdsParticipant a_tx_;
  punctual::DdsParticipant b_rx_;
  punctual::DdsParticipant b_tx_;
  punctual::DdsParticipant a_rx_;
  fdds::DataWriter* ping_writer_ = nullptr;
  fdds::DataWriter* pong_writer_ = nullptr;
  punctual::msg::Prediction sample_ = punctual::dds::to_idl(prediction_sample());
};

}  // namespace punctual::bench
