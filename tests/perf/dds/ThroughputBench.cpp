// punctual-bench-throughput: what the service takes in when a whole fleet reports at once,
// with its histories in PostgreSQL against in memory, side by side in one run.
//
// Each path is the service as deployed, minus the process: a DdsAgentEventReader on its
// own participant feeding a PredictionEngine (dispatch thread, logging at info into a null
// sink) that publishes through a DdsServiceOutputWriter; an agent participant with one
// DdsAgentEventWriter for every robot; a dashboard participant that receives the
// predictions. The three paths differ only in the engine's HistoryStore: MemoryHistoryStore,
// PgHistoryStore (each write waits for PostgreSQL) or WriteBehindStore over a PgHistoryStore
// (the service's default: writes journaled and written behind), on a database made for the
// run (through the PG* variables; dropped at the end). After the waves the write-behind
// path's queue is drained and the time that takes is printed with its rows in PostgreSQL.
//
// A wave: every robot starts a task (TaskStarted for all, then wait until the engine has
// applied them: each start reads the route's statistics and auxiliary records from the
// store into the cache), every robot reaches its goal (GoalReached for all, then wait for
// every Prediction at the dashboard), every robot finishes (TaskFinished for all, then wait
// until the engine has applied them: each writes its history row, auxiliary row and outcome
// in one transaction). Each phase's rate is robots / its wall time; the prediction latency
// is, per task, GoalReached publish -> Prediction received during that burst. The first
// wave is learning mode and a warm-up; the figures are medians over the other waves, the
// two paths' waves interleaved.
//
// Usage: punctual-bench-throughput [--robots N] [--routes R] [--waves W] [--domain D]
//                                  [--profiles FILE]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <exception>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <spdlog/sinks/null_sink.h>
#include <spdlog/spdlog.h>

#include <punctual/dds/DdsAgentEvents.hpp>
#include <punctual/dds/DdsDispatcher.hpp>
#include <punctual/dds/DdsServiceOutput.hpp>
#include <punctual/engine/PredictionEngine.hpp>
#include <punctual/store/MemoryHistoryStore.hpp>
#include <punctual/store/PgHistoryStore.hpp>
#include <punctual/store/WriteBehindStore.hpp>

#include "BenchDatabase.hpp"
#include "BenchSupport.hpp"

namespace {

using punctual::bench::BenchDatabase;
using punctual::bench::Clock;
using punctual::bench::CountingSink;

constexpr const char* kEnvironment = "bench-throughput";
constexpr std::chrono::seconds kTimeout{60};

punctual::RouteKey route(int r) {
  punctual::RouteKey k;
  k.environment = kEnvironment;
  k.home = punctual::Station{"dock-" + std::to_string(r), punctual::Point{0.0, 3.0 * r}};
  k.goal = punctual::Station{"shelf-" + std::to_string(r), punctual::Point{30.0, 3.0 * r}};
  return k;
}

std::string task_id(int wave, int robot) {
  return "w" + std::to_string(wave) + "-r" + std::to_string(robot);
}

std::string robot_id(int robot) { return "robot-" + std::to_string(robot); }

/// What one wave measured on one path.
struct Wave {
  double start_per_s = 0.0;
  double predict_per_s = 0.0;
  double finish_per_s = 0.0;
  std::vector<double> latency_ms;  ///< GoalReached publish -> Prediction received, per task
  std::size_t learning = 0;        ///< predictions in LEARNING mode
};

double rate(int n, Clock::time_point t0, Clock::time_point t1) {
  return static_cast<double>(n) / std::chrono::duration<double>(t1 - t0).count();
}

class Path {
 public:
  Path(punctual::HistoryStore& store, int domain, const std::string& profiles,
       const std::string& tag, int routes)
      : agent_(punctual::bench::participant_config(domain, profiles, "bench_tp_agent", tag)),
        service_(punctual::bench::participant_config(domain, profiles, "bench_tp_service", tag)),
        observer_(punctual::bench::participant_config(domain, profiles, "bench_tp_observer", tag)),
        store_(store),
        output_(service_),
        logger_(std::make_shared<spdlog::logger>("bench-engine",
                                                 std::make_shared<spdlog::sinks::null_sink_mt>())),
        service_dispatch_(punctual::DeliveryMode::DispatchThread),
        observer_dispatch_(punctual::DeliveryMode::Inline),
        writer_(agent_),
        routes_(routes) {
    logger_->set_level(spdlog::level::info);
    punctual::Environment env;
    env.id = kEnvironment;
    env.history_capacity = 100000;
    store_.put_environment(env);
    config_.prediction.min_history = 5;
    config_.environments = {kEnvironment};
    engine_ = std::make_unique<punctual::PredictionEngine>(store_, output_, config_, logger_);
    sink_ = std::make_unique<CountingSink>(*engine_);
    events_ = std::make_unique<punctual::DdsAgentEventReader>(service_, *sink_, service_dispatch_);
    punctual::ServiceOutputCallbacks callbacks;
    callbacks.on_prediction = [this](const punctual::PredictionMessage& m) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        arrived_[m.task_id] = Clock::now();
        if (m.prediction.mode != punctual::Mode::Prediction) ++learning_;
      }
      predictions_.increment();
    };
    reader_ = std::make_unique<punctual::DdsServiceOutputReader>(observer_, callbacks,
                                                                 observer_dispatch_);
    if (!writer_.wait_for_readers(1, punctual::bench::kMatchTimeout) ||
        !output_.wait_for_prediction_readers(1, punctual::bench::kMatchTimeout)) {
      throw punctual::bench::NoMatch(tag + ": the endpoints did not match within 30 s");
    }
  }

  ~Path() {
    reader_.reset();
    events_.reset();
    observer_dispatch_.stop();
    service_dispatch_.stop();
  }

  Path(const Path&) = delete;
  Path& operator=(const Path&) = delete;

  Wave wave(int w, int robots) {
    Wave out;
    const std::uint64_t base = static_cast<std::uint64_t>(w) * static_cast<std::uint64_t>(robots);
    std::size_t learning_before = 0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      arrived_.clear();
      learning_before = learning_;
    }
    auto t0 = Clock::now();
    for (int r = 0; r < robots; ++r) {
      punctual::TaskStarted e;
      e.task_id = task_id(w, r);
      e.robot_id = robot_id(r);
      e.route = route(r % routes_);
      e.deadline_s = 100.0;
      e.started_at_s = 1.7e9 + 1000.0 * w;
      writer_.on_task_started(e);
    }
    require(sink_->started.wait_at_least(base + robots, kTimeout), "TaskStarted applied");
    auto t1 = Clock::now();
    out.start_per_s = rate(robots, t0, t1);

    std::vector<Clock::time_point> sent(static_cast<std::size_t>(robots));
    t0 = Clock::now();
    for (int r = 0; r < robots; ++r) {
      punctual::GoalReached g;
      g.task_id = task_id(w, r);
      g.robot_id = robot_id(r);
      g.cet_s = 40.0 + (r % 7);
      g.mean_velocity_outbound_mps = 0.8;
      sent[static_cast<std::size_t>(r)] = Clock::now();
      writer_.on_goal_reached(g);
    }
    require(predictions_.wait_at_least(base + robots, kTimeout), "predictions received");
    t1 = Clock::now();
    out.predict_per_s = rate(robots, t0, t1);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (int r = 0; r < robots; ++r) {
        auto it = arrived_.find(task_id(w, r));
        if (it == arrived_.end()) continue;
        out.latency_ms.push_back(
            std::chrono::duration<double, std::milli>(it->second - sent[static_cast<std::size_t>(r)]).count());
      }
      out.learning = learning_ - learning_before;
    }

    t0 = Clock::now();
    for (int r = 0; r < robots; ++r) {
      punctual::TaskFinished f;
      f.task_id = task_id(w, r);
      f.robot_id = robot_id(r);
      f.partial_time_s = 40.0 + (r % 7);
      f.total_time_s = 95.0 + (r % 11);
      f.mean_velocity_mps = 0.8;
      f.end = punctual::EndReason::Completed;
      writer_.on_task_finished(f);
    }
    require(sink_->finished.wait_at_least(base + robots, kTimeout), "TaskFinished applied");
    t1 = Clock::now();
    out.finish_per_s = rate(robots, t0, t1);
    return out;
  }

  punctual::EngineStats stats() const { return engine_->stats(); }

 private:
  static void require(bool ok, const char* what) {
    if (!ok) throw std::runtime_error(std::string("timed out waiting for: ") + what);
  }

  punctual::DdsParticipant agent_;
  punctual::DdsParticipant service_;
  punctual::DdsParticipant observer_;
  punctual::HistoryStore& store_;
  punctual::EngineConfig config_;
  punctual::DdsServiceOutputWriter output_;
  std::shared_ptr<spdlog::logger> logger_;
  punctual::DdsDispatcher service_dispatch_;
  punctual::DdsDispatcher observer_dispatch_;
  punctual::DdsAgentEventWriter writer_;
  int routes_;
  std::unique_ptr<punctual::PredictionEngine> engine_;
  std::unique_ptr<CountingSink> sink_;
  std::unique_ptr<punctual::DdsAgentEventReader> events_;
  std::unique_ptr<punctual::DdsServiceOutputReader> reader_;
  punctual::bench::Counter predictions_;
  std::mutex mutex_;
  std::map<std::string, Clock::time_point> arrived_;
  std::size_t learning_ = 0;
};

double median(std::vector<double> v) { return punctual::bench::percentile(std::move(v), 0.5); }

struct Totals {
  std::vector<double> start, predict, finish, latency;
  std::size_t learning = 0;
  void add(const Wave& w) {
    start.push_back(w.start_per_s);
    predict.push_back(w.predict_per_s);
    finish.push_back(w.finish_per_s);
    latency.insert(latency.end(), w.latency_ms.begin(), w.latency_ms.end());
    learning += w.learning;
  }
};

int arg_int(int argc, char** argv, const char* name, int fallback) {
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::string(argv[i]) == name) return std::atoi(argv[i + 1]);
  }
  return fallback;
}

std::string arg_string(int argc, char** argv, const char* name, const std::string& fallback) {
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::string(argv[i]) == name) return argv[i + 1];
  }
  return fallback;
}

}  // namespace

int main(int argc, char** argv) {
  const int robots = arg_int(argc, argv, "--robots", 200);
  const int routes = arg_int(argc, argv, "--routes", 10);
  const int waves = arg_int(argc, argv, "--waves", 6);
  const int domain = arg_int(argc, argv, "--domain", 91);
  const std::string profiles = arg_string(argc, argv, "--profiles", PUNCTUAL_QOS_FILE);
  if (robots < 1 || routes < 1 || routes > robots || waves < 2 || domain < 0 || domain > 231) {
    std::fprintf(stderr, "usage: punctual-bench-throughput [--robots N>=1] [--routes 1..N] "
                         "[--waves W>=2] [--domain 0..231] [--profiles FILE]\n");
    return 2;
  }
  try {
    BenchDatabase db("punctual_bench_tp_" + std::to_string(::getpid()), "punctual-bench-throughput");
    punctual::MemoryHistoryStore memory;
    punctual::PgStoreConfig pg_config;
    pg_config.conninfo = db.conninfo();
    pg_config.application_name = "punctual-bench-throughput";
    punctual::PgHistoryStore postgres(pg_config);
    BenchDatabase behind_db("punctual_bench_tp_" + std::to_string(::getpid()) + "_wb",
                            "punctual-bench-throughput");
    punctual::PgStoreConfig behind_config = pg_config;
    behind_config.conninfo = behind_db.conninfo();
    punctual::PgHistoryStore behind_durable(behind_config);
    char journal_dir[] = "/tmp/punctual-bench-journal-XXXXXX";
    if (::mkdtemp(journal_dir) == nullptr) throw std::runtime_error("mkdtemp");
    punctual::WriteBehindConfig journal;
    journal.journal_dir = journal_dir;
    auto quiet = std::make_shared<spdlog::logger>("bench", std::make_shared<spdlog::sinks::null_sink_mt>());
    punctual::WriteBehindStore behind(behind_durable, punctual::MatchingRule{}, journal, quiet);
    {
      const std::string tag = "bench_tp_" + std::to_string(::getpid());
      Path in_memory(memory, domain, profiles, tag + "_mem", routes);
      Path in_postgres(postgres, domain + 1, profiles, tag + "_pg", routes);
      Path in_behind(behind, domain + 2, profiles, tag + "_wb", routes);
      Totals m, p, wb;
      for (int w = 0; w < waves; ++w) {
        const Wave a = in_memory.wave(w, robots);
        const Wave b = in_postgres.wave(w, robots);
        const Wave c = in_behind.wave(w, robots);
        if (w == 0) continue;  // learning mode, warm-up
        m.add(a);
        p.add(b);
        wb.add(c);
      }
      const auto drain_start = std::chrono::steady_clock::now();
      const bool drained = behind.flush(std::chrono::seconds(120));
      const double drain_s = std::chrono::duration<double>(std::chrono::steady_clock::now() -
                                                           drain_start)
                                 .count();
      std::printf("punctual-bench-throughput: %d robots on %d routes report at once, %d waves "
                  "(the first is a warm-up), medians; UDPv4 loopback, dispatch thread\n",
                  robots, routes, waves);
      std::printf("%-10s %12s %12s %12s %14s %14s %9s\n", "store", "starts/s", "predictions/s",
                  "finishes/s", "latency_p50_ms", "latency_p99_ms", "learning");
      auto row = [](const char* name, const Totals& t) {
        std::printf("%-10s %12.0f %12.0f %12.0f %14.2f %14.2f %9zu\n", name, median(t.start),
                    median(t.predict), median(t.finish), median(t.latency),
                    punctual::bench::percentile(t.latency, 0.99), t.learning);
      };
      row("memory", m);
      row("postgres", p);
      row("behind", wb);
      std::printf("postgres / memory: starts x%.2f, predictions x%.2f, finishes x%.2f "
                  "(rates: below 1 is slower)\n",
                  median(p.start) / median(m.start), median(p.predict) / median(m.predict),
                  median(p.finish) / median(m.finish));
      std::printf("behind / memory: starts x%.2f, predictions x%.2f, finishes x%.2f; "
                  "latency p99 x%.2f\n",
                  median(wb.start) / median(m.start), median(wb.predict) / median(m.predict),
                  median(wb.finish) / median(m.finish),
                  punctual::bench::percentile(wb.latency, 0.99) /
                      punctual::bench::percentile(m.latency, 0.99));
      std::printf("behind / postgres: finishes x%.2f; latency p99 x%.2f\n",
                  median(wb.finish) / median(p.finish),
                  punctual::bench::percentile(wb.latency, 0.99) /
                      punctual::bench::percentile(p.latency, 0.99));
      const punctual::WriteBehindStats ws = behind.stats();
      std::printf("write-behind: drained=%s in %.2f s after the last wave; written=%llu "
                  "retries=%llu failed=%llu pending=%llu\n",
                  drained ? "yes" : "no", drain_s,
                  static_cast<unsigned long long>(ws.written),
                  static_cast<unsigned long long>(ws.retries),
                  static_cast<unsigned long long>(ws.failed),
                  static_cast<unsigned long long>(ws.pending));
      const punctual::EngineStats sm = in_memory.stats();
      const punctual::EngineStats sp = in_postgres.stats();
      std::printf("engine check: memory predictions=%llu rejected=%llu store_errors=%llu; "
                  "postgres predictions=%llu rejected=%llu store_errors=%llu cache_misses=%llu\n",
                  static_cast<unsigned long long>(sm.predictions),
                  static_cast<unsigned long long>(sm.rejected),
                  static_cast<unsigned long long>(sm.store_errors),
                  static_cast<unsigned long long>(sp.predictions),
                  static_cast<unsigned long long>(sp.rejected),
                  static_cast<unsigned long long>(sp.store_errors),
                  static_cast<unsigned long long>(sp.cache_misses));
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "punctual-bench-throughput: %s\n", e.what());
    return 1;
  }
}
