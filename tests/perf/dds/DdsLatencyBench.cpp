// punctual-bench-dds: one-way latency (round trip / 2) of a Prediction-sized sample,
// (1) through bare Fast DDS DataWriter/DataReader listeners and (2) through our
// DdsServiceOutputWriter / DdsServiceOutputReader (both delivery modes), each without and
// with DDS Security, in one run, on the loopback-only participant profile with the same
// reliable QoS. Prints median, p99 and ratios.
//
// Every variant has the same topology: four participants (ping writer, echo reader, echo
// writer, pong reader), the ping in one partition and the pong in another, on topic
// punctual_prediction, so that the secure variants run under the real permissions: the
// writers hold the "service" identity, the readers the "dashboard" one. Each variant has a
// domain of its own (D .. D+5), so that no participant discovers, or must authenticate, the
// participants of the other variants.
//
// Usage: punctual-bench-dds [--samples N] [--warmup N] [--domain D] [--profiles FILE]
//                           [--pki DIR | --no-secure]
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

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
#include <punctual/dds/DdsServiceOutput.hpp>
#include <punctual/dds/Names.hpp>
#include <punctual/idl/PunctualPubSubTypes.h>

#include "BarePing.hpp"
#include "BenchSupport.hpp"

namespace {

namespace fdds = eprosima::fastdds::dds;
using punctual::bench::Clock;
using punctual::bench::EchoLatch;

struct Options {
  int samples = 5000;
  int warmup = 300;
  int domain = 143;
  std::string profiles = PUNCTUAL_QOS_FILE;
  std::string pki;     // empty: a PKI is made for the run
  bool secure = true;  // false: --no-secure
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
    else if (arg == "--pki") o.pki = value();
    else if (arg == "--no-secure") o.secure = false;
    else throw std::invalid_argument("unknown argument " + arg);
  }
  if (o.samples < 10) throw std::invalid_argument("--samples: must be >= 10");
  if (o.warmup < 0) throw std::invalid_argument("--warmup: must be >= 0");
  if (o.domain < 0 || o.domain > 227) throw std::invalid_argument("--domain: must be 0..227");
  return o;
}

using punctual::bench::Bare;
using punctual::bench::one_way;
using punctual::bench::prediction_sample;
using punctual::bench::Space;

// ---- through our classes ---------------------------------------------------------------

// Ping in one partition, pong in another, so each reader hears only its peer.
class Ours {
 public:
  Ours(const Space& space, const std::string& tag, punctual::DeliveryMode mode, EchoLatch& latch)
      : a_tx_(space.config("bench_a_tx", "bench_ping_" + tag, "service")),
        b_rx_(space.config("bench_b_rx", "bench_ping_" + tag, "dashboard")),
        b_tx_(space.config("bench_b_tx", "bench_pong_" + tag, "service")),
        a_rx_(space.config("bench_a_rx", "bench_pong_" + tag, "dashboard")),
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
      latch.arrived(static_cast<std::uint64_t>(m.made_at_s));
    };
    pong_reader_ = std::make_unique<punctual::DdsServiceOutputReader>(a_rx_, pong, a_dispatch_);
    if (!ping_writer_.wait_for_prediction_readers(1, punctual::bench::kMatchTimeout) ||
        !pong_writer_.wait_for_prediction_readers(1, punctual::bench::kMatchTimeout)) {
      throw punctual::bench::NoMatch("punctual::dds " + tag + ": no match within 30 s");
    }
  }
  ~Ours() {
    // Readers, then dispatchers, before the writers and participants (members, reversed).
    pong_reader_.reset();
    echo_reader_.reset();
    a_dispatch_.stop();
    b_dispatch_.stop();
  }

  void ping(std::uint64_t seq) {
    sample_.made_at_s = static_cast<double>(seq);
    ping_writer_.publish_prediction(sample_);
  }

 private:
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

// The three paths of one security mode, and their latches, on domains base .. base+2.
struct Paths {
  Paths(const Space& space, const std::string& tag) {
    using punctual::bench::build_with_retry;
    bare_ = build_with_retry<Bare>("bare " + tag,
                                   [&] { return std::make_unique<Bare>(space, tag, bare_latch); });
    inline_ = build_with_retry<Ours>(tag + "_inline", [&] {
      return std::make_unique<Ours>(space.with_domain(space.domain + 1), tag + "_inline",
                                    punctual::DeliveryMode::Inline, inline_latch);
    });
    thread_ = build_with_retry<Ours>(tag + "_thread", [&] {
      return std::make_unique<Ours>(space.with_domain(space.domain + 2), tag + "_thread",
                                    punctual::DeliveryMode::DispatchThread, thread_latch);
    });
  }

  Bare& bare() { return *bare_; }
  Ours& inline_path() { return *inline_; }
  Ours& thread_path() { return *thread_; }

  EchoLatch bare_latch;
  EchoLatch inline_latch;
  EchoLatch thread_latch;

 private:
  std::unique_ptr<Bare> bare_;
  std::unique_ptr<Ours> inline_;
  std::unique_ptr<Ours> thread_;
};

// Adds the three paths of `paths`, compared with variant `bare_index`.
void add_variants(std::vector<punctual::bench::Variant>& variants, Paths& paths,
                  const std::string& suffix, int bare_index) {
  auto add = [&](const std::string& name, std::function<void(std::uint64_t)> ping,
                 EchoLatch& latch) {
    punctual::bench::Variant v;
    v.name = name + suffix;
    v.baseline = bare_index;
    v.once = [ping = std::move(ping), &latch](std::uint64_t seq) { return one_way(ping, latch, seq); };
    variants.push_back(std::move(v));
  };
  add("bare Fast DDS (listener echo)", [&paths](std::uint64_t s) { paths.bare().ping(s); },
      paths.bare_latch);
  add("punctual::dds (Inline)", [&paths](std::uint64_t s) { paths.inline_path().ping(s); },
      paths.inline_latch);
  add("punctual::dds (DispatchThread)", [&paths](std::uint64_t s) { paths.thread_path().ping(s); },
      paths.thread_latch);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Options o = parse(argc, argv);
    std::unique_ptr<punctual::bench::BenchPki> pki;
    if (o.secure) pki = std::make_unique<punctual::bench::BenchPki>(o.pki);
    std::printf("punctual-bench-dds: one-way latency = round trip / 2, Prediction sample "
                "(%zu bytes max), UDPv4 loopback (no intra-process shortcut), reliable, %d samples "
                "per variant after %d\nwarm-up, variants interleaved in blocks of 50",
                static_cast<std::size_t>(punctual::msg::Prediction::getMaxCdrSerializedSize()),
                o.samples, o.warmup);
    if (pki) {
      std::printf("; secure variants: DDS Security (PKI-DH, Access-Permissions, AES-GCM-GMAC; "
                  "discovery, liveliness, metadata and data ENCRYPT) with the PKI in %s%s",
                  pki->dir().c_str(), pki->generated() ? " (made for this run)" : "");
    }
    std::printf("\n");

    const Space plain_space{o.domain, o.profiles, ""};
    const Space secure_space{o.domain + 3, o.profiles, pki ? pki->dir() : ""};
    Paths plain(plain_space, "plain");
    std::unique_ptr<Paths> secure;
    if (pki) secure = std::make_unique<Paths>(secure_space, "secure");

    // x_base: against the bare path of the same security mode.
    std::vector<punctual::bench::Variant> variants;
    add_variants(variants, plain, "", 0);
    if (secure) add_variants(variants, *secure, " + Security", 3);
    variants[0].baseline = -1;
    if (secure) variants[3].baseline = 0;  // bare secure against bare plain
    punctual::bench::measure_interleaved(variants, o.samples, o.warmup);

    punctual::bench::print_table(variants);
    if (secure) {
      std::printf("x_first: against bare plain; x_base: against the bare path of the same "
                  "security mode (bare + Security: against bare plain)\n");
      std::printf("security cost, secure median / plain median:");
      const char* names[] = {"bare", "Inline", "DispatchThread"};
      for (std::size_t i = 0; i < 3; ++i) {
        std::printf(" %s %.2f%s", names[i],
                    punctual::bench::percentile(variants[i + 3].us, 0.5) /
                        punctual::bench::percentile(variants[i].us, 0.5),
                    i < 2 ? "," : "\n");
      }
    } else {
      std::printf("x_first and x_base: against bare plain\n");
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "punctual-bench-dds: %s\n", e.what());
    return 1;
  }
}
