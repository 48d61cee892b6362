// punctual-bench-dds: one-way latency (round trip / 2) of a Prediction-sized sample,
// (1) through bare Fast DDS DataWriter/DataReader listeners and (2) through our
// DdsServiceOutputWriter / DdsServiceOutputReader (both delivery modes), in one run, on the
// loopback-only participant profile with the same reliable QoS. Prints median, p99, ratio.
//
// Usage: punctual-bench-dds [--samples N] [--warmup N] [--domain D] [--profiles FILE]
#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>

#include <punctual/dds/Converters.hpp>
#include <punctual/dds/DdsServiceOutput.hpp>
#include <punctual/dds/Names.hpp>
#include <punctual/idl/PunctualPubSubTypes.h>

namespace {

namespace fdds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

struct Options {
  int samples = 5000;
  int warmup = 300;
  int domain = 143;
  std::string profiles = PUNCTUAL_QOS_FILE;
};

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(arg + ": missing value");
      return argv[++i];
    };
    if (arg == "--samples") o.samples = std::stoi(value());
    else if (arg == "--warmup") o.warmup = std::stoi(value());
    else if (arg == "--domain") o.domain = std::stoi(value());
    else if (arg == "--profiles") o.profiles = value();
    else throw std::invalid_argument("unknown argument " + arg);
  }
  if (o.samples < 10) throw std::invalid_argument("--samples: must be >= 10");
  if (o.warmup < 0) throw std::invalid_argument("--warmup: must be >= 0");
  return o;
}

punctual::PredictionMessage prediction_sample() {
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

// Waits for the pong carrying sequence number `seq`.
class PongLatch {
 public:
  void arrived(double seq) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      last_ = seq;
    }
    cv_.notify_one();
  }
  bool wait(double seq, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return last_ >= seq; });
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  double last_ = -1.0;
};

struct Result {
  std::string name;
  std::vector<double> one_way_us;
  int lost = 0;
};

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const auto idx = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
  return v[std::min(idx, v.size() - 1)];
}

// One variant under test: `ping(seq)` sends, `latch` sees the echo come back.
struct Variant {
  std::string name;
  PongLatch* latch = nullptr;
  std::function<void(double)> ping;
  Result result;
  double next_seq = 0.0;
};

// One round trip of `v`; records it unless warming up.
void round_trip(Variant& v, bool record) {
  const double seq = v.next_seq;
  v.next_seq += 1.0;
  const auto t0 = Clock::now();
  v.ping(seq);
  if (!v.latch->wait(seq, std::chrono::milliseconds(1000))) {
    ++v.result.lost;
    return;
  }
  const auto t1 = Clock::now();
  if (record) {
    v.result.one_way_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count() / 2.0);
  }
}

// Warm-up, then blocks of 50 round trips per variant in turn, so that drifts of the
// machine (other load, frequency) hit every variant alike.
void measure_interleaved(std::vector<Variant>& variants, const Options& o) {
  for (Variant& v : variants) {
    v.result.name = v.name;
    for (int i = 0; i < o.warmup; ++i) round_trip(v, false);
  }
  constexpr int kBlock = 50;
  for (int done = 0; done < o.samples; done += kBlock) {
    const int n = std::min(kBlock, o.samples - done);
    for (Variant& v : variants) {
      for (int i = 0; i < n; ++i) round_trip(v, true);
    }
  }
}

punctual::DdsConfig local_config(const Options& o, const std::string& name,
                                 const std::string& partition = "") {
  punctual::DdsConfig c;
  c.domain_id = o.domain;
  c.profiles_file = o.profiles;
  c.participant_profile = punctual::dds::kProfileParticipantLocal;
  c.partition = partition;
  c.name = name;
  return c;
}

// ---- bare Fast DDS ---------------------------------------------------------------------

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

  // The participants come from DdsParticipant (same profile as ours); everything on the
  // data path is plain Fast DDS.
  Bare(const Options& o, PongLatch& latch)
      : a_holder_(local_config(o, "bench_bare_a")),
        b_holder_(local_config(o, "bench_bare_b")),
        echo_listener_([this](punctual::msg::Prediction& s) { pong_writer_->write(&s); }),
        pong_listener_([&latch](punctual::msg::Prediction& s) { latch.arrived(s.made_at_s()); }) {
    a_ = &a_holder_.native();
    b_ = &b_holder_.native();
    for (auto* p : {a_, b_}) {
      fdds::TypeSupport type(new punctual::msg::PredictionPubSubType());
      type.register_type(p);
    }
    const std::string type_name = punctual::dds::kTypePrediction;
    auto* a_pub = a_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    auto* a_sub = a_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    auto* b_pub = b_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    auto* b_sub = b_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    fdds::DataWriterQos wqos;
    fdds::DataReaderQos rqos;
    if (a_pub->get_datawriter_qos_from_profile(punctual::dds::kProfileStateWriter, wqos) !=
            ReturnCode_t::RETCODE_OK ||
        a_sub->get_datareader_qos_from_profile(punctual::dds::kProfileStateReader, rqos) !=
            ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("bare: state profiles missing");
    }
    auto* a_ping = a_->create_topic("bench_bare_ping", type_name, fdds::TOPIC_QOS_DEFAULT);
    auto* a_pong = a_->create_topic("bench_bare_pong", type_name, fdds::TOPIC_QOS_DEFAULT);
    auto* b_ping = b_->create_topic("bench_bare_ping", type_name, fdds::TOPIC_QOS_DEFAULT);
    auto* b_pong = b_->create_topic("bench_bare_pong", type_name, fdds::TOPIC_QOS_DEFAULT);
    ping_writer_ = a_pub->create_datawriter(a_ping, wqos);
    pong_writer_ = b_pub->create_datawriter(b_pong, wqos);
    b_sub->create_datareader(b_ping, rqos, &echo_listener_);
    a_sub->create_datareader(a_pong, rqos, &pong_listener_);
    if (ping_writer_ == nullptr || pong_writer_ == nullptr) {
      throw std::runtime_error("bare: writer failed");
    }
    wait_matched(ping_writer_);
    wait_matched(pong_writer_);
  }
  ~Bare() {
    // Entities first (their listeners are members), then the participants go with the holders.
    a_->delete_contained_entities();
    b_->delete_contained_entities();
  }

  void ping(punctual::msg::Prediction& sample, double seq) {
    sample.made_at_s(seq);
    ping_writer_->write(&sample);
  }

 private:
  static void wait_matched(fdds::DataWriter* w) {
    const auto deadline = Clock::now() + std::chrono::seconds(10);
    fdds::PublicationMatchedStatus s;
    do {
      w->get_publication_matched_status(s);
      if (s.current_count > 0) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    } while (Clock::now() < deadline);
    throw std::runtime_error("bare: no match within 10 s");
  }

  punctual::DdsParticipant a_holder_;
  punctual::DdsParticipant b_holder_;
  Listener echo_listener_;
  Listener pong_listener_;
  fdds::DomainParticipant* a_ = nullptr;
  fdds::DomainParticipant* b_ = nullptr;
  fdds::DataWriter* ping_writer_ = nullptr;
  fdds::DataWriter* pong_writer_ = nullptr;
};

// ---- through our classes ---------------------------------------------------------------

// Ping in one partition, pong in another, so each reader hears only its peer.
class Ours {
 public:
  Ours(const Options& o, punctual::DeliveryMode mode, PongLatch& latch)
      : tag_(std::to_string(static_cast<int>(mode))),
        a_tx_(local_config(o, "bench_a_tx", "bench_ping_" + tag_)),
        b_rx_(local_config(o, "bench_b_rx", "bench_ping_" + tag_)),
        b_tx_(local_config(o, "bench_b_tx", "bench_pong_" + tag_)),
        a_rx_(local_config(o, "bench_a_rx", "bench_pong_" + tag_)),
        a_dispatch_(mode),
        b_dispatch_(mode),
        ping_writer_(a_tx_),
        pong_writer_(b_tx_) {
    punctual::ServiceOutputCallbacks echo;
    echo.on_prediction = [this](const punctual::PredictionMessage& m) {
      pong_writer_.publish_prediction(m);
    };
    echo_reader_ = std::make_unique<punctual::DdsServiceOutputReader>(b_rx_, echo, b_dispatch_);
    punctual::ServiceOutputCallbacks pong;
    pong.on_prediction = [&latch](const punctual::PredictionMessage& m) {
      latch.arrived(m.made_at_s);
    };
    pong_reader_ = std::make_unique<punctual::DdsServiceOutputReader>(a_rx_, pong, a_dispatch_);
    if (!ping_writer_.wait_for_prediction_readers(1, std::chrono::seconds(10)) ||
        !pong_writer_.wait_for_prediction_readers(1, std::chrono::seconds(10))) {
      throw std::runtime_error("punctual::dds: no match within 10 s");
    }
  }
  ~Ours() {
    // Readers, then dispatchers, before the writers and participants (members, reversed).
    pong_reader_.reset();
    echo_reader_.reset();
    a_dispatch_.stop();
    b_dispatch_.stop();
  }

  void ping(double seq) {
    sample_.made_at_s = seq;
    ping_writer_.publish_prediction(sample_);
  }

 private:
  std::string tag_;
  punctual::DdsParticipant a_tx_;
  punctual::DdsParticipant b_rx_;
  punctual::DdsParticipant b_tx_;
  punctual::DdsParticipant a_rx_;
  punctual::DdsDispatcher a_dispatch_;
  punctual::DdsDispatcher b_dispatch_;
  punctual::DdsServiceOutputWriter ping_writer_;
  punctual::DdsServiceOutputWriter pong_writer_;
  std::unique_ptr<punctual::DdsServiceOutputReader> echo_reader_;
  std::unique_ptr<punctual::DdsServiceOutputReader> pong_reader_;
  punctual::PredictionMessage sample_ = prediction_sample();
};

void print(const Result& r, double baseline_median) {
  if (r.one_way_us.empty()) {
    std::printf("%-36s no samples (lost %d)\n", r.name.c_str(), r.lost);
    return;
  }
  const double median = percentile(r.one_way_us, 0.5);
  const double p99 = percentile(r.one_way_us, 0.99);
  std::printf("%-36s %8zu %10.1f %10.1f %8.2f %6d\n", r.name.c_str(), r.one_way_us.size(), median,
              p99, baseline_median > 0 ? median / baseline_median : 1.0, r.lost);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Options o = parse(argc, argv);
    std::printf("punctual-bench-dds: one-way latency = round trip / 2, Prediction sample "
                "(%zu bytes max), UDPv4 loopback (no intra-process shortcut), reliable, %d samples per variant after %d\n"
                "warm-up, variants interleaved in blocks of 50\n",
                static_cast<std::size_t>(punctual::msg::Prediction::getMaxCdrSerializedSize()),
                o.samples, o.warmup);
    PongLatch bare_latch;
    PongLatch inline_latch;
    PongLatch thread_latch;
    Bare bare(o, bare_latch);
    Ours inline_path(o, punctual::DeliveryMode::Inline, inline_latch);
    Ours thread_path(o, punctual::DeliveryMode::DispatchThread, thread_latch);
    punctual::msg::Prediction bare_sample = punctual::dds::to_idl(prediction_sample());
    std::vector<Variant> variants(3);
    variants[0].name = "bare Fast DDS (listener echo)";
    variants[0].latch = &bare_latch;
    variants[0].ping = [&](double seq) { bare.ping(bare_sample, seq); };
    variants[1].name = "punctual::dds (Inline)";
    variants[1].latch = &inline_latch;
    variants[1].ping = [&](double seq) { inline_path.ping(seq); };
    variants[2].name = "punctual::dds (DispatchThread)";
    variants[2].latch = &thread_latch;
    variants[2].ping = [&](double seq) { thread_path.ping(seq); };
    measure_interleaved(variants, o);
    std::vector<Result> results;
    for (const Variant& v : variants) results.push_back(v.result);

    std::printf("%-36s %8s %10s %10s %8s %6s\n", "variant", "samples", "median_us", "p99_us",
                "ratio", "lost");
    const double base = results[0].one_way_us.empty() ? 0.0 : percentile(results[0].one_way_us, 0.5);
    for (const Result& r : results) print(r, base);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "punctual-bench-dds: %s\n", e.what());
    return 1;
  }
}
