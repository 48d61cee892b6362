// punctual-bench-prediction: the service's prediction latency end to end, against the
// floor of the middleware, in one run.
//
// Engine variants: an agent-side DdsAgentEventWriter publishes TaskStarted (the bench waits
// until the engine has applied it), then GoalReached; an in-process PredictionEngine over a
// MemoryHistoryStore pre-filled with the route's history, fed by a DdsAgentEventReader and
// publishing through a DdsServiceOutputWriter, predicts; a DdsServiceOutputReader on a third
// participant (a dashboard's place) receives the Prediction. Measured: GoalReached publish
// -> Prediction received, the whole round trip (not halved). After each sample the task
// finishes (TaskFinished, applied before the next sample), as in service.
//
// Baseline: a bare Fast DDS ping-pong of the same messages over the same topology and QoS:
// a GoalReached sample goes out, a listener answers with a Prediction sample at once.
//
// Each is run without and with DDS Security (identities agent-1, service, dashboard of a
// PKI made by deploy/security/make-pki.sh). Every variant has its own three participants,
// partition and domain (D .. D+5: no participant discovers, or must authenticate, those of
// the other variants); variants are interleaved in blocks of 50.
//
// Usage: punctual-bench-prediction [--samples N] [--warmup N] [--history N] [--domain D]
//                                  [--profiles FILE] [--pki DIR | --no-secure]
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <spdlog/sinks/null_sink.h>
#include <spdlog/spdlog.h>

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

#include <punctual/core/Matching.hpp>
#include <punctual/dds/Converters.hpp>
#include <punctual/dds/DdsAgentEvents.hpp>
#include <punctual/dds/DdsServiceOutput.hpp>
#include <punctual/dds/Names.hpp>
#include <punctual/engine/PredictionEngine.hpp>
#include <punctual/idl/PunctualPubSubTypes.h>
#include <punctual/store/MemoryHistoryStore.hpp>

#include "BenchSupport.hpp"

namespace {

namespace fdds = eprosima::fastdds::dds;
using punctual::bench::Clock;
using punctual::bench::Counter;
using punctual::bench::EchoLatch;
using std::chrono::milliseconds;

constexpr const char* kTaskPrefix = "bench-task-";
constexpr const char* kRobot = "robot-0042";
constexpr const char* kEnvironment = "warehouse-a";
constexpr milliseconds kTimeout{2000};

struct Options {
  int samples = 3000;
  int warmup = 200;
  int history = 200;
  int domain = 145;
  std::string profiles = PUNCTUAL_QOS_FILE;
  std::string pki;
  bool secure = true;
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
    else if (arg == "--history") o.history = std::stoi(value());
    else if (arg == "--domain") o.domain = std::stoi(value());
    else if (arg == "--profiles") o.profiles = value();
    else if (arg == "--pki") o.pki = value();
    else if (arg == "--no-secure") o.secure = false;
    else throw std::invalid_argument("unknown argument " + arg);
  }
  if (o.samples < 10) throw std::invalid_argument("--samples: must be >= 10");
  if (o.warmup < 0) throw std::invalid_argument("--warmup: must be >= 0");
  if (o.history < 10) throw std::invalid_argument("--history: must be >= 10 (prediction mode)");
  if (o.domain < 0 || o.domain > 227) throw std::invalid_argument("--domain: must be 0..227");
  return o;
}

// ---- the route, its history and the task's events ---------------------------------------

const std::vector<punctual::Point>& known_obstacles() {
  static const std::vector<punctual::Point> obstacles{{10.0, 4.0}, {18.5, 7.25}};
  return obstacles;
}

punctual::RouteKey route() {
  punctual::RouteKey r;
  r.environment = kEnvironment;
  r.home = punctual::Station{"dock-1", punctual::Point{0.0, 0.0}};
  r.goal = punctual::Station{"shelf-17", punctual::Point{30.0, 12.0}};
  r.obstacle_signature = punctual::obstacle_signature(known_obstacles());
  return r;
}

std::string task_id(std::uint64_t seq) { return kTaskPrefix + std::to_string(seq); }

std::uint64_t seq_of(const char* id) {
  return std::strtoull(id + std::char_traits<char>::length(kTaskPrefix), nullptr, 10);
}

double started_at(std::uint64_t seq) { return 1.75e9 + static_cast<double>(seq) * 600.0; }

// `count` earlier runs of the route: PT about 140 s, TT about 290 s.
void fill_history(punctual::HistoryStore& store, int count, const punctual::MatchingRule& rule) {
  punctual::Environment env;
  env.id = kEnvironment;
  env.history_capacity = 100000;
  store.put_environment(env);
  for (int i = 0; i < count; ++i) {
    punctual::HistoryRecord r;
    r.task_id = "history-" + std::to_string(i);
    r.route = route();
    r.partial_time_s = 135.0 + static_cast<double>(i % 11);
    r.total_time_s = 280.0 + static_cast<double>((i * 7) % 21);
    r.known_obstacle_count = static_cast<int>(known_obstacles().size());
    r.known_obstacles = known_obstacles();
    r.mean_velocity_mps = 0.8;
    r.started_at_s = 1.6e9 + static_cast<double>(i) * 600.0;
    store.add_history(r, rule);
  }
}

punctual::TaskStarted started_event(std::uint64_t seq) {
  punctual::TaskStarted e;
  e.task_id = task_id(seq);
  e.robot_id = kRobot;
  e.route = route();
  e.known_obstacles = known_obstacles();
  e.deadline_s = 312.5;
  e.started_at_s = started_at(seq);
  return e;
}

punctual::GoalReached goal_event(std::uint64_t seq) {
  punctual::GoalReached e;
  e.task_id = task_id(seq);
  e.robot_id = kRobot;
  e.cet_s = 141.5;
  e.fixed_unknown_outbound = 1;
  e.moving_unknown_outbound = 2;
  e.fixed_avoidance_outbound_s = 3.25;
  e.moving_avoidance_outbound_s = 4.5;
  e.mean_velocity_outbound_mps = 0.82;
  return e;
}

punctual::TaskFinished finished_event(std::uint64_t seq) {
  punctual::TaskFinished e;
  e.task_id = task_id(seq);
  e.robot_id = kRobot;
  e.partial_time_s = 141.5;
  e.total_time_s = 289.0 + static_cast<double>(seq % 5);
  e.fixed_unknown_outbound = 1;
  e.mean_velocity_mps = 0.81;
  e.end = punctual::EndReason::Completed;
  return e;
}

// Where a variant's participants live: a domain of its own (so that the participants of
// other variants are not discovered, nor authenticated, at all), secure with the PKI.
struct Space {
  int domain = 0;
  std::string profiles;
  std::string pki;

  Space with_domain(int d) const { return Space{d, profiles, pki}; }

  punctual::DdsConfig config(const std::string& name, const std::string& partition,
                             const std::string& identity) const {
    return punctual::bench::participant_config(domain, profiles, name, partition, pki, identity);
  }
};

// ---- the service in process ------------------------------------------------------------

using punctual::bench::CountingSink;

class EnginePath {
 public:
  EnginePath(const Space& space, const std::string& tag, punctual::DeliveryMode service_mode,
             int history)
      : agent_(space.config("bench_agent", "bench_pred_" + tag, "agent-1")),
        service_(space.config("bench_service", "bench_pred_" + tag, "service")),
        observer_(space.config("bench_observer", "bench_pred_" + tag, "dashboard")),
        output_(service_),
        logger_(std::make_shared<spdlog::logger>(
            "bench-engine", std::make_shared<spdlog::sinks::null_sink_mt>())),
        service_dispatch_(service_mode),
        observer_dispatch_(punctual::DeliveryMode::Inline),
        agent_writer_(agent_) {
    // The engine logs as in service (info: one line per event), into a null sink.
    logger_->set_level(spdlog::level::info);
    fill_history(store_, history, config_.matching);
    config_.environments = {kEnvironment};
    engine_ = std::make_unique<punctual::PredictionEngine>(store_, output_, config_, logger_);
    sink_ = std::make_unique<CountingSink>(*engine_);
    events_ = std::make_unique<punctual::DdsAgentEventReader>(service_, *sink_, service_dispatch_);
    punctual::ServiceOutputCallbacks callbacks;
    callbacks.on_prediction = [this](const punctual::PredictionMessage& m) {
      if (m.prediction.mode != punctual::Mode::Prediction) ++learning_;
      latch_.arrived(seq_of(m.task_id.c_str()));
    };
    predictions_ = std::make_unique<punctual::DdsServiceOutputReader>(observer_, callbacks,
                                                                      observer_dispatch_);
    if (!agent_writer_.wait_for_readers(1, punctual::bench::kMatchTimeout)) {
      throw punctual::bench::NoMatch("engine path " + tag + ": the agent's writers matched "
                                     "no service reader within 30 s");
    }
    if (!output_.wait_for_prediction_readers(1, punctual::bench::kMatchTimeout)) {
      throw punctual::bench::NoMatch("engine path " + tag + ": the prediction writer matched "
                                     "no reader within 30 s");
    }
  }
  ~EnginePath() {
    // Readers, then dispatchers (no callback into the engine after this), then the rest.
    predictions_.reset();
    events_.reset();
    observer_dispatch_.stop();
    service_dispatch_.stop();
  }

  std::optional<double> once(std::uint64_t seq) {
    agent_writer_.on_task_started(started_event(seq));
    if (!sink_->started.wait_at_least(seq, kTimeout)) return std::nullopt;
    const auto t0 = Clock::now();
    agent_writer_.on_goal_reached(goal_event(seq));
    const bool arrived = latch_.wait(seq, kTimeout);
    const auto t1 = Clock::now();
    agent_writer_.on_task_finished(finished_event(seq));
    if (!sink_->finished.wait_at_least(seq, kTimeout) || !arrived) return std::nullopt;
    return std::chrono::duration<double, std::micro>(t1 - t0).count();
  }

  std::uint64_t learning() const { return learning_.load(); }
  punctual::EngineStats stats() const { return engine_->stats(); }

 private:
  punctual::DdsParticipant agent_;
  punctual::DdsParticipant service_;
  punctual::DdsParticipant observer_;
  punctual::MemoryHistoryStore store_;
  punctual::EngineConfig config_;
  punctual::DdsServiceOutputWriter output_;
  std::shared_ptr<spdlog::logger> logger_;
  punctual::DdsDispatcher service_dispatch_;
  punctual::DdsDispatcher observer_dispatch_;
  punctual::DdsAgentEventWriter agent_writer_;
  std::unique_ptr<punctual::PredictionEngine> engine_;
  std::unique_ptr<CountingSink> sink_;
  std::unique_ptr<punctual::DdsAgentEventReader> events_;
  std::unique_ptr<punctual::DdsServiceOutputReader> predictions_;
  EchoLatch latch_;
  std::atomic<std::uint64_t> learning_{0};  // predictions in learning mode
};

// ---- bare Fast DDS ping-pong of the same messages ---------------------------------------

template <typename Wire>
class BareListener : public fdds::DataReaderListener {
 public:
  explicit BareListener(std::function<void(const Wire&)> f) : f_(std::move(f)) {}
  void on_data_available(fdds::DataReader* reader) override {
    fdds::SampleInfo info;
    while (reader->take_next_sample(&sample_, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) f_(sample_);
    }
  }

 private:
  std::function<void(const Wire&)> f_;
  Wire sample_;
};

class BarePath {
 public:
  BarePath(const Space& space, const std::string& tag)
      : echo_([this](const punctual::msg::GoalReached& g) {
          answer_.task_id(g.task_id());
          answer_.robot_id(g.robot_id());
          answer_.cet_s(g.cet_s());
          prediction_writer_->write(&answer_);
        }),
        pong_([this](const punctual::msg::Prediction& p) {
          latch_.arrived(seq_of(p.task_id().c_str()));
        }),
        agent_(space.config("bench_bare_agent", "bench_bare_pred_" + tag, "agent-1")),
        service_(space.config("bench_bare_service", "bench_bare_pred_" + tag, "service")),
        observer_(space.config("bench_bare_observer", "bench_bare_pred_" + tag, "dashboard")) {
    const std::string partition = "bench_bare_pred_" + tag;
    goal_writer_ = writer<punctual::msg::GoalReachedPubSubType>(
        agent_, partition, punctual::dds::kTopicGoalReached, punctual::dds::kTypeGoalReached,
        punctual::dds::kProfileLifecycleWriter);
    prediction_writer_ = writer<punctual::msg::PredictionPubSubType>(
        service_, partition, punctual::dds::kTopicPrediction, punctual::dds::kTypePrediction,
        punctual::dds::kProfileStateWriter);
    reader<punctual::msg::GoalReachedPubSubType>(service_, partition,
                                                 punctual::dds::kTopicGoalReached,
                                                 punctual::dds::kTypeGoalReached,
                                                 punctual::dds::kProfileLifecycleReader, &echo_);
    reader<punctual::msg::PredictionPubSubType>(observer_, partition,
                                                punctual::dds::kTopicPrediction,
                                                punctual::dds::kTypePrediction,
                                                punctual::dds::kProfileStateReader, &pong_);
    wait_matched(goal_writer_, "bare " + tag + " goal");
    wait_matched(prediction_writer_, "bare " + tag + " prediction");
    // A prediction as the engine makes it (every field set), converted once.
    punctual::PredictionMessage m;
    m.task_id = task_id(0);
    m.robot_id = kRobot;
    m.environment = kEnvironment;
    m.prediction.mode = punctual::Mode::Prediction;
    m.prediction.verdict = punctual::Verdict::Meet;
    m.prediction.history_count = 200;
    m.prediction.min_history = 10;
    m.prediction.deadline_s = 312.5;
    m.prediction.cet_s = 141.5;
    m.prediction.pat_s = 140.0;
    m.prediction.tat_s = 290.0;
    m.prediction.tafo_s = 3.25;
    m.prediction.tafo_formula_s = 3.25;
    m.prediction.tmo_s = 4.0;
    m.prediction.remaining_s = 171.0;
    m.prediction.estimated_return_s = 157.25;
    m.prediction.estimated_return_base_s = 157.25;
    m.prediction.slack_s = 13.75;
    m.made_at_s = 1.75e9;
    answer_ = punctual::dds::to_idl(m);
  }
  ~BarePath() {
    for (auto* p : {&agent_, &service_, &observer_}) p->native().delete_contained_entities();
  }

  std::optional<double> once(std::uint64_t seq) {
    punctual::GoalReached g = goal_event(seq);
    goal_ = punctual::dds::to_idl(g);
    const auto t0 = Clock::now();
    goal_writer_->write(&goal_);
    if (!latch_.wait(seq, kTimeout)) return std::nullopt;
    const auto t1 = Clock::now();
    return std::chrono::duration<double, std::micro>(t1 - t0).count();
  }

 private:
  template <typename Support>
  static fdds::Topic* topic(fdds::DomainParticipant& p, const char* name, const char* type_name) {
    fdds::TypeSupport type(new Support());
    type.register_type(&p);
    fdds::Topic* t = p.create_topic(name, type_name, fdds::TOPIC_QOS_DEFAULT);
    if (t == nullptr) throw std::runtime_error(std::string("bare: topic failed: ") + name);
    return t;
  }
  template <typename Support>
  static fdds::DataWriter* writer(punctual::DdsParticipant& holder, const std::string& partition,
                                  const char* name, const char* type_name, const char* profile) {
    fdds::DomainParticipant& p = holder.native();
    fdds::PublisherQos qos = fdds::PUBLISHER_QOS_DEFAULT;
    qos.partition().push_back(partition.c_str());
    fdds::Publisher* pub = p.create_publisher(qos);
    fdds::DataWriterQos wqos;
    if (pub == nullptr ||
        pub->get_datawriter_qos_from_profile(profile, wqos) != ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error(std::string("bare: no writer profile ") + profile);
    }
    fdds::DataWriter* w = pub->create_datawriter(topic<Support>(p, name, type_name), wqos);
    if (w == nullptr) throw std::runtime_error(std::string("bare: writer failed: ") + name);
    return w;
  }
  template <typename Support>
  static void reader(punctual::DdsParticipant& holder, const std::string& partition,
                     const char* name, const char* type_name, const char* profile,
                     fdds::DataReaderListener* listener) {
    fdds::DomainParticipant& p = holder.native();
    fdds::SubscriberQos qos = fdds::SUBSCRIBER_QOS_DEFAULT;
    qos.partition().push_back(partition.c_str());
    fdds::Subscriber* sub = p.create_subscriber(qos);
    fdds::DataReaderQos rqos;
    if (sub == nullptr ||
        sub->get_datareader_qos_from_profile(profile, rqos) != ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error(std::string("bare: no reader profile ") + profile);
    }
    if (sub->create_datareader(topic<Support>(p, name, type_name), rqos, listener) == nullptr) {
      throw std::runtime_error(std::string("bare: reader failed: ") + name);
    }
  }
  static void wait_matched(fdds::DataWriter* w, const std::string& what) {
    const auto deadline = Clock::now() + punctual::bench::kMatchTimeout;
    fdds::PublicationMatchedStatus s;
    do {
      w->get_publication_matched_status(s);
      if (s.current_count > 0) return;
      std::this_thread::sleep_for(milliseconds(5));
    } while (Clock::now() < deadline);
    throw punctual::bench::NoMatch(what + ": no match within 30 s");
  }

  // Listeners before the participants: destroyed after every reader that points to them.
  BareListener<punctual::msg::GoalReached> echo_;
  BareListener<punctual::msg::Prediction> pong_;
  punctual::DdsParticipant agent_;
  punctual::DdsParticipant service_;
  punctual::DdsParticipant observer_;
  fdds::DataWriter* goal_writer_ = nullptr;
  fdds::DataWriter* prediction_writer_ = nullptr;
  punctual::msg::GoalReached goal_;
  punctual::msg::Prediction answer_;  // used by the echo listener only
  EchoLatch latch_;
};

// The three paths of one security mode, on domains base .. base+2.
struct Paths {
  Paths(const Space& space, const std::string& tag, int history) {
    using punctual::bench::build_with_retry;
    bare_ = build_with_retry<BarePath>("bare " + tag,
                                       [&] { return std::make_unique<BarePath>(space, tag); });
    thread_ = build_with_retry<EnginePath>(tag + "_thread", [&] {
      return std::make_unique<EnginePath>(space.with_domain(space.domain + 1), tag + "_thread",
                                          punctual::DeliveryMode::DispatchThread, history);
    });
    inline_ = build_with_retry<EnginePath>(tag + "_inline", [&] {
      return std::make_unique<EnginePath>(space.with_domain(space.domain + 2), tag + "_inline",
                                          punctual::DeliveryMode::Inline, history);
    });
  }
  BarePath& bare() { return *bare_; }
  EnginePath& engine_thread() { return *thread_; }
  EnginePath& engine_inline() { return *inline_; }

 private:
  std::unique_ptr<BarePath> bare_;
  std::unique_ptr<EnginePath> thread_;
  std::unique_ptr<EnginePath> inline_;
};

void add_variants(std::vector<punctual::bench::Variant>& variants, Paths& paths,
                  const std::string& suffix, int bare_index) {
  auto add = [&](const std::string& name, std::function<std::optional<double>(std::uint64_t)> f) {
    punctual::bench::Variant v;
    v.name = name + suffix;
    v.baseline = bare_index;
    v.once = std::move(f);
    variants.push_back(std::move(v));
  };
  add("bare ping-pong GoalReached->Prediction", [&paths](std::uint64_t s) { return paths.bare().once(s); });
  add("engine, service DispatchThread", [&paths](std::uint64_t s) {
    return paths.engine_thread().once(s);
  });
  add("engine, service Inline", [&paths](std::uint64_t s) { return paths.engine_inline().once(s); });
}

void print_engine_check(const char* name, const EnginePath& path) {
  const punctual::EngineStats s = path.stats();
  std::printf("  %-34s predictions=%llu learning_mode=%llu finished=%llu rejected=%llu "
              "cache_misses=%llu\n",
              name, static_cast<unsigned long long>(s.predictions),
              static_cast<unsigned long long>(path.learning()),
              static_cast<unsigned long long>(s.finished),
              static_cast<unsigned long long>(s.rejected),
              static_cast<unsigned long long>(s.cache_misses));
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Options o = parse(argc, argv);
    std::unique_ptr<punctual::bench::BenchPki> pki;
    if (o.secure) pki = std::make_unique<punctual::bench::BenchPki>(o.pki);
    std::printf("punctual-bench-prediction: GoalReached publish -> Prediction received (full "
                "round trip), GoalReached %zu / Prediction %zu bytes max, UDPv4 loopback, "
                "reliable,\n%d samples per variant after %d warm-up, interleaved in blocks of "
                "50; route history %d records, MemoryHistoryStore, engine logging at info into a "
                "null sink",
                static_cast<std::size_t>(punctual::msg::GoalReached::getMaxCdrSerializedSize()),
                static_cast<std::size_t>(punctual::msg::Prediction::getMaxCdrSerializedSize()),
                o.samples, o.warmup, o.history);
    if (pki) {
      std::printf("; secure variants: DDS Security with the PKI in %s%s", pki->dir().c_str(),
                  pki->generated() ? " (made for this run)" : "");
    }
    std::printf("\n");

    const Space plain_space{o.domain, o.profiles, ""};
    const Space secure_space{o.domain + 3, o.profiles, pki ? pki->dir() : ""};
    Paths plain(plain_space, "plain", o.history);
    std::unique_ptr<Paths> secure;
    if (pki) secure = std::make_unique<Paths>(secure_space, "secure", o.history);

    std::vector<punctual::bench::Variant> variants;
    add_variants(variants, plain, "", 0);
    if (secure) add_variants(variants, *secure, " + Security", 3);
    variants[0].baseline = -1;
    if (secure) variants[3].baseline = 0;
    punctual::bench::measure_interleaved(variants, o.samples, o.warmup);

    punctual::bench::print_table(variants);
    std::printf("x_first: against bare plain; x_base: against the bare ping-pong of the same "
                "security mode\n");
    std::printf("engine check (every sample must be a prediction-mode prediction):\n");
    print_engine_check("plain, DispatchThread", plain.engine_thread());
    print_engine_check("plain, Inline", plain.engine_inline());
    if (secure) {
      print_engine_check("secure, DispatchThread", secure->engine_thread());
      print_engine_check("secure, Inline", secure->engine_inline());
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "punctual-bench-prediction: %s\n", e.what());
    return 1;
  }
}
