// punctual-bench-writer: how fast the write-behind writer empties its queue into
// PostgreSQL, against the time the engine's side took to queue the same writes.
//
// Each round makes a database (through the PG* variables; dropped at the end), queues N
// whole tasks at once in a WriteBehindStore over a PgHistoryStore (start, goal, finish: three
// journal entries each, the finish writing its task, history and auxiliary rows in one
// call), then times until the durable store has taken them all (WriteBehindStore::flush).
// Each round runs every batch size (store.batch_max) in turn, side by side; the figures are
// medians over the rounds, with each size's ratio against the first.
//
// Usage: punctual-bench-writer [--tasks N] [--rounds R] [--batch 1,64]
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <spdlog/sinks/null_sink.h>
#include <spdlog/spdlog.h>

#include <punctual/core/Outcome.hpp>
#include <punctual/store/PgHistoryStore.hpp>
#include <punctual/store/WriteBehindStore.hpp>

#include "BenchDatabase.hpp"

namespace {

// Seconds until `tasks` whole tasks queued at once are all in PostgreSQL; `queued_s`: the
// seconds the queueing itself took.
double drain_seconds(int round, int tasks, std::size_t batch, double& queued_s) {
  punctual::bench::BenchDatabase db(
      "punctual_bench_writer_" + std::to_string(::getpid()) + "_" + std::to_string(round),
      "punctual-bench-writer");
  punctual::PgStoreConfig pg;
  pg.conninfo = db.conninfo();
  pg.application_name = "punctual-bench-writer";
  punctual::PgHistoryStore durable(pg);
  const std::string dir = (std::filesystem::temp_directory_path() /
                           ("punctual-bench-writer-" + std::to_string(::getpid()) + "-" +
                            std::to_string(round)))
                              .string();
  std::filesystem::remove_all(dir);
  punctual::WriteBehindConfig config;
  config.journal_dir = dir;
  config.batch_max = batch;
  auto quiet = std::make_shared<spdlog::logger>(
      "bench", std::make_shared<spdlog::sinks::null_sink_mt>());
  punctual::MatchingRule rule;
  double seconds = 0.0;
  {
    punctual::WriteBehindStore store(durable, rule, config, quiet);
    punctual::RouteKey route;
    route.environment = "bench";
    route.home = punctual::Station{"dock", punctual::Point{0.0, 0.0}};
    route.goal = punctual::Station{"shelf", punctual::Point{20.0, 0.0}};
    route.obstacle_signature = "";
    const auto start = std::chrono::steady_clock::now();
    for (int i = 0; i < tasks; ++i) {
      punctual::TaskStarted s;
      s.task_id = "t-" + std::to_string(i);
      s.robot_id = "robot-" + std::to_string(i % 200);
      s.route = route;
      s.deadline_s = 120.0;
      s.started_at_s = 1.7e9 + 100.0 * i;
      store.start_task(s, std::nullopt);
      punctual::GoalReached g;
      g.task_id = s.task_id;
      g.robot_id = s.robot_id;
      g.cet_s = 40.0 + (i % 7);
      g.mean_velocity_outbound_mps = 0.8;
      punctual::Prediction p;
      store.record_goal(g, p);
      punctual::TaskResult r;
      r.task_id = s.task_id;
      r.route = route;
      r.started_at_s = s.started_at_s;
      r.deadline_s = s.deadline_s;
      r.partial_time_s = g.cet_s;
      r.total_time_s = 2 * g.cet_s + 5.0;
      r.mean_velocity_mps = 0.8;
      store.finish_task(r, punctual::book_outcome(r, p), rule);
    }
    queued_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (!store.flush(std::chrono::seconds(600))) throw std::runtime_error("not drained");
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const punctual::WriteBehindStats st = store.stats();
    if (st.failed != 0 || st.written != static_cast<std::uint64_t>(3 * tasks)) {
      throw std::runtime_error("the writer did not take every entry: written=" +
                               std::to_string(st.written) + " failed=" + std::to_string(st.failed));
    }
  }
  if (durable.history_size("bench") < 1) throw std::runtime_error("no history row written");
  std::filesystem::remove_all(dir);
  return seconds;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 == 1 ? v[v.size() / 2] : (v[v.size() / 2 - 1] + v[v.size() / 2]) / 2;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"How fast the write-behind writer empties its queue into PostgreSQL"};
  int tasks = 2000;
  int rounds = 3;
  std::vector<std::size_t> batches = {1, 64};
  cli.add_option("--tasks", tasks, "whole tasks queued at once per round")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  cli.add_option("--rounds", rounds, "rounds (medians)")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  cli.add_option("--batch", batches, "batch sizes (store.batch_max) compared side by side")
      ->delimiter(',')
      ->check(CLI::Range(1, 4096))
      ->capture_default_str();
  CLI11_PARSE(cli, argc, argv);
  try {
    std::vector<std::vector<double>> seconds(batches.size());
    std::vector<std::vector<double>> queued(batches.size());
    int round = 0;
    for (int r = 0; r < rounds; ++r) {
      for (std::size_t b = 0; b < batches.size(); ++b) {
        double q = 0.0;
        seconds[b].push_back(drain_seconds(round++, tasks, batches[b], q));
        queued[b].push_back(q);
      }
    }
    std::printf("punctual-bench-writer: %d whole tasks (%d journal entries) queued at once, "
                "%d rounds, medians\n",
                tasks, 3 * tasks, rounds);
    const double first = median(seconds[0]);
    for (std::size_t b = 0; b < batches.size(); ++b) {
      const double s = median(seconds[b]);
      const double q = median(queued[b]);
      std::printf("batch %4zu: queued in %.3f s (%.0f tasks/s); all in PostgreSQL after %.3f s: "
                  "%.0f entries/s, %.0f finishes/s; x%.2f the speed of batch %zu\n",
                  batches[b], q, tasks / q, s, 3 * tasks / s, tasks / s, first / s, batches[0]);
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "punctual-bench-writer: %s\n", e.what());
    return 1;
  }
}
