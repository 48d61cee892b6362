// punctual-bench-finish: store calls, PostgreSQL round trips and latency of one task's
// finish in the engine, once the environment's history is full and R routes are cached
// (a task in flight on each), with the engine's refresh as it is (the store reports the
// routes a finish changed) and as it was (a full reload: every cached route read again
// whenever the capacity replaced a record).
//
//   pg_virtualenv -v 15 -- build/bin/punctual-bench-finish --routes 20 --finishes 500
//
// Each refresh mode runs on a database of its own (punctual_bench_finish_<pid>_<mode>, made
// through libpq's PG* variables and dropped afterwards), over PgHistoryStore (writes
// synchronous: store.write_behind false) and over WriteBehindStore (the service's default:
// reads from memory, writes behind).

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <libpq-fe.h>
#include <spdlog/sinks/null_sink.h>
#include <spdlog/spdlog.h>

#include <punctual/engine/PredictionEngine.hpp>
#include <punctual/store/PgHistoryStore.hpp>
#include <punctual/store/WriteBehindStore.hpp>

#include "EngineTestSupport.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using namespace punctual;

struct Options {
  int routes = 20;
  int capacity = 1000;
  int finishes = 500;
};

// The engine's refresh before the store reported changes: the interface's default.
class FullReloadStore : public test::CountingStore {
 public:
  using CountingStore::CountingStore;
  FinishReport finish_task_reporting(const TaskResult& r, const Bookkeeping& b,
                                     const MatchingRule& m) override {
    return HistoryStore::finish_task_reporting(r, b, m);
  }
};

// Publishes nothing anywhere.
class NullOutput : public ServiceOutputSink {
 public:
  void publish_prediction(const PredictionMessage&) override {}
  void publish_outcome(const OutcomeMessage&) override {}
  void publish_summary(const EnvironmentSummary&) override {}
  void publish_estimate(const EstimateReply&) override {}
  void publish_early_warning(const EarlyWarningMessage&) override {}
  void publish_task_accepted(const TaskAcceptedMessage&) override {}
};

void admin(const std::string& sql) {
  const char* keys[] = {"dbname", nullptr};
  const char* values[] = {"postgres", nullptr};
  PGconn* c = PQconnectdbParams(keys, values, 0);
  if (PQstatus(c) != CONNECTION_OK) {
    const std::string why = PQerrorMessage(c);
    PQfinish(c);
    throw std::runtime_error("cannot connect to postgres: " + why);
  }
  PGresult* r = PQexec(c, sql.c_str());
  const bool ok = PQresultStatus(r) == PGRES_COMMAND_OK;
  const std::string why = PQresultErrorMessage(r);
  PQclear(r);
  PQfinish(c);
  if (!ok) throw std::runtime_error(sql + ": " + why);
}

RouteKey bench_route(int j) {
  RouteKey key;
  key.environment = "bench";
  key.home = Station{"dock", Point{0.0, 0.0}};
  key.goal = Station{"shelf-" + std::to_string(j), Point{4.0 * j, 30.0}};
  key.obstacle_signature = "0123456789abcdef";
  return key;
}

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5)];
}

struct Result {
  double store_calls = 0;      ///< HistoryStore calls per finish
  double route_reads = 0;      ///< route_statistics calls per finish
  double statements = 0;       ///< PostgreSQL statements per finish (synchronous store only)
  std::vector<double> micros;  ///< on_task_finished, per finish
};

// One run: a fresh database, the history filled to capacity, one task in flight per route,
// then `finishes` tasks each started, at goal and finished on a random route.
Result run_one(const Options& o, bool full_reload, bool write_behind) {
  const std::string dbname = "punctual_bench_finish_" + std::to_string(::getpid()) + "_" +
                             (full_reload ? "full" : "incr") + (write_behind ? "_wb" : "");
  admin("CREATE DATABASE " + dbname);
  Result result;
  try {
    PgStoreConfig pg;
    pg.conninfo = "dbname=" + dbname;
    pg.application_name = "punctual-bench-finish";
    PgHistoryStore database(pg);
    database.put_environment(Environment{"bench", "UTC", o.capacity});
    const MatchingRule rule;
    std::mt19937 gen(7);
    std::uniform_int_distribution<int> pick(0, o.routes - 1);
    std::normal_distribution<double> noise(0.0, 2.0);
    for (int i = 0; i < o.capacity; ++i) {
      HistoryRecord h;
      h.task_id = "fill-" + std::to_string(i);
      h.route = bench_route(i % o.routes);
      h.partial_time_s = 40.0 + noise(gen);
      h.total_time_s = 100.0 + noise(gen);
      h.mean_velocity_mps = 0.8;
      h.started_at_s = 1.6e9 + i;
      database.add_history(h, rule);
    }

    std::unique_ptr<WriteBehindStore> behind;
    HistoryStore* inner = &database;
    std::string journal;
    if (write_behind) {
      journal = (std::filesystem::temp_directory_path() / (dbname + "-journal")).string();
      WriteBehindConfig c;
      c.journal_dir = journal;
      behind = std::make_unique<WriteBehindStore>(database, rule, c);
      inner = behind.get();
    }
    std::unique_ptr<test::CountingStore> store;
    if (full_reload) {
      store = std::make_unique<FullReloadStore>(*inner);
    } else {
      store = std::make_unique<test::CountingStore>(*inner);
    }
    NullOutput out;
    EngineConfig config;
    config.prediction.min_history = 3;
    config.environments = {"bench"};
    config.summary_min_interval_s = 1e9;
    auto logger =
        std::make_shared<spdlog::logger>("bench", std::make_shared<spdlog::sinks::null_sink_mt>());
    PredictionEngine engine(*store, out, config, logger);

    double at_s = 1.7e9;
    int n = 0;
    auto start = [&](int route) {
      TaskStarted e;
      e.task_id = "task-" + std::to_string(n);
      e.robot_id = "robot-" + std::to_string(n);
      ++n;
      e.route = bench_route(route);
      e.deadline_s = 110.0;
      e.started_at_s = (at_s += 1.0);
      engine.on_task_started(e);
      return e;
    };
    for (int j = 0; j < o.routes; ++j) start(j);  // parked: every route stays cached

    std::uint64_t calls = 0;
    std::uint64_t reads = 0;
    std::uint64_t statements = 0;
    for (int i = 0; i < o.finishes; ++i) {
      const TaskStarted e = start(pick(gen));
      GoalReached g;
      g.task_id = e.task_id;
      g.robot_id = e.robot_id;
      g.cet_s = 40.0 + noise(gen);
      g.mean_velocity_outbound_mps = 0.8;
      engine.on_goal_reached(g);
      TaskFinished f;
      f.task_id = e.task_id;
      f.robot_id = e.robot_id;
      f.partial_time_s = g.cet_s;
      f.total_time_s = 100.0 + noise(gen);
      f.mean_velocity_mps = 0.8;
      const std::size_t log_before = store->log().size();
      const std::uint64_t statements_before = database.statement_count();
      const auto t0 = Clock::now();
      engine.on_task_finished(f);
      result.micros.push_back(
          std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
      const std::vector<std::string> log = store->log();
      calls += log.size() - log_before;
      reads += static_cast<std::uint64_t>(
          std::count(log.begin() + static_cast<std::ptrdiff_t>(log_before), log.end(),
                     "route_statistics"));
      if (!write_behind) statements += database.statement_count() - statements_before;
    }
    if (behind && !behind->flush(std::chrono::seconds(60))) {
      throw std::runtime_error("the write-behind queue did not drain in 60 s");
    }
    const double finishes = static_cast<double>(o.finishes);
    result.store_calls = static_cast<double>(calls) / finishes;
    result.route_reads = static_cast<double>(reads) / finishes;
    result.statements = static_cast<double>(statements) / finishes;
    if (database.history_size("bench") != o.capacity) {
      throw std::runtime_error("the history is not at capacity after the run");
    }
    behind.reset();
    if (!journal.empty()) std::filesystem::remove_all(journal);
  } catch (...) {
    admin("DROP DATABASE " + dbname + " WITH (FORCE)");
    throw;
  }
  admin("DROP DATABASE " + dbname + " WITH (FORCE)");
  return result;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"Times a task's finish in the engine with the history full"};
  app.add_option("--routes", o.routes, "routes cached (a task in flight on each)")
      ->check(CLI::Range(1, 10000));
  app.add_option("--capacity", o.capacity, "the environment's history capacity (filled)")
      ->check(CLI::Range(1, 1000000));
  app.add_option("--finishes", o.finishes, "timed finishes per run")->check(CLI::Range(10, 1000000));
  CLI11_PARSE(app, argc, argv);
  try {
    std::printf("%d routes cached, history full at %d records, %d finishes per run\n",
                o.routes, o.capacity, o.finishes);
    std::printf("%-14s %-12s %12s %12s %14s %9s %9s %9s\n", "store", "refresh", "calls/finish",
                "reads/finish", "round trips", "p50 us", "p90 us", "p99 us");
    for (bool write_behind : {false, true}) {
      for (bool full_reload : {true, false}) {
        const Result r = run_one(o, full_reload, write_behind);
        char trips[32] = "-";
        if (!write_behind) std::snprintf(trips, sizeof trips, "%.1f", r.statements);
        std::printf("%-14s %-12s %12.1f %12.1f %14s %9.0f %9.0f %9.0f\n",
                    write_behind ? "write-behind" : "synchronous",
                    full_reload ? "full reload" : "changed", r.store_calls, r.route_reads, trips,
                    percentile(r.micros, 0.5), percentile(r.micros, 0.9),
                    percentile(r.micros, 0.99));
        std::fflush(stdout);
      }
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "punctual-bench-finish: %s\n", e.what());
    return 1;
  }
}
