// punctual-history: seeds, inspects and exports the fleet's histories in PostgreSQL, and
// applies the retention of the tasks table and of the auxiliary history.
#include <chrono>
#include <fstream>
#include <iostream>
#include <limits>
#include <stdexcept>

#include <CLI/CLI.hpp>

#include <punctual/store/PgHistoryStore.hpp>

#include "HistoryInspect.hpp"
#include "HistoryTool.hpp"

namespace {

// Not CLI::PositiveNumber: its message prints the largest double in full (309 digits).
const CLI::Range kCount(1, std::numeric_limits<int>::max());

/// The route filter options shared by inspect and export.
struct RouteOptions {
  std::string environment;
  std::string home;
  std::string goal;
  std::string signature;
  double tolerance_m = 0.25;

  void add_to(CLI::App& cmd) {
    cmd.add_option("-e,--environment", environment, "environment id")->required();
    cmd.add_option("--home", home, "only routes from this home: NAME, X,Y (metres) or NAME@X,Y");
    cmd.add_option("--goal", goal, "only routes to this goal: NAME, X,Y (metres) or NAME@X,Y");
    cmd.add_option("--signature", signature, "only routes of this known-obstacle signature");
    cmd.add_option("--tolerance", tolerance_m, "station matching by coordinates, metres")
        ->check(CLI::Range(0.001, 1000.0))
        ->capture_default_str();
  }

  punctual::RouteQuery query() const {
    punctual::RouteQuery q;
    q.environment = environment;
    if (!home.empty()) q.home = punctual::parse_station_spec(home, "--home");
    if (!goal.empty()) q.goal = punctual::parse_station_spec(goal, "--goal");
    q.obstacle_signature = signature;
    q.tolerance_m = tolerance_m;
    return q;
  }
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"punctual-history: seed, inspect and export Punctual's histories in PostgreSQL"};
  punctual::PgStoreConfig db;
  app.add_option("--db", db.conninfo, "libpq connection string (default: PG* variables)");
  app.require_subcommand(1);

  punctual::HistoryDemoOptions demo;
  CLI::App* demo_cmd = app.add_subcommand(
      "demo", "load a generated history of three routes and print predictions with every term");
  demo_cmd->add_option("--environment", demo.environment, "environment id")->capture_default_str();
  demo_cmd->add_option("--time-zone", demo.time_zone, "the environment's IANA time zone")
      ->capture_default_str();
  demo_cmd->add_option("--records", demo.records_per_route, "records per route")
      ->check(kCount)
      ->capture_default_str();
  demo_cmd->add_option("--min-history", demo.min_history, "records needed to predict")
      ->check(kCount)
      ->capture_default_str();
  demo_cmd->add_option("--seed", demo.seed, "random seed")->capture_default_str();

  RouteOptions inspect;
  std::size_t latest = 10;
  CLI::App* inspect_cmd = app.add_subcommand(
      "inspect", "an environment's settings, task figures and routes with their statistics; "
                 "with --home/--goal also the routes' latest records");
  inspect.add_to(*inspect_cmd);
  inspect_cmd->add_option("--latest", latest, "records shown per route")->capture_default_str();

  RouteOptions exported;
  bool auxiliary = false;
  std::string format = "csv";
  std::string output;
  CLI::App* export_cmd = app.add_subcommand(
      "export", "every main-history (or auxiliary) record of the matching routes, oldest first");
  exported.add_to(*export_cmd);
  export_cmd->add_flag("--auxiliary", auxiliary, "the auxiliary records instead");
  export_cmd->add_option("-f,--format", format, "csv or jsonl")
      ->check(CLI::IsMember({"csv", "jsonl"}))
      ->capture_default_str();
  export_cmd->add_option("-o,--output", output, "file to write (default: standard output)");
  int retention_days = 0;
  int ahead_days = 2;
  bool detach = false;
  int auxiliary_days = 0;
  long long auxiliary_per_trip = 0;
  std::vector<std::string> auxiliary_environments;
  CLI::App* retention_cmd = app.add_subcommand(
      "retention", "remove the tasks recorded more than --days days ago from the tasks table "
                   "(whole daily partitions; the histories are kept) and make the partitions "
                   "of the days ahead; with --auxiliary-days / --auxiliary-max-per-trip, "
                   "bound the auxiliary history (schema/README.md)");
  CLI::Option* days_opt = retention_cmd->add_option("--days", retention_days, "days of tasks kept")
      ->check(kCount);
  CLI::Option* aux_days_opt = retention_cmd->add_option(
      "--auxiliary-days", auxiliary_days,
      "auxiliary records whose started_at is older than this many days are removed")
      ->check(kCount);
  CLI::Option* aux_cap_opt = retention_cmd->add_option(
      "--auxiliary-max-per-trip", auxiliary_per_trip,
      "each trip keeps only its latest this many auxiliary records")
      ->check(CLI::Range(1LL, 2147483647LL));
  retention_cmd->add_option("--auxiliary-environment", auxiliary_environments,
                            "bound only these environments' auxiliary records (repeatable; "
                            "default: every environment)");
  retention_cmd->add_option("--ahead", ahead_days, "daily partitions made ahead of today")
      ->check(CLI::Range(0, 366))
      ->capture_default_str();
  retention_cmd->add_flag("--detach", detach,
                          "detach old partitions (kept as tables tasks_YYYYMMDD, to archive) "
                          "instead of dropping them");
  CLI11_PARSE(app, argc, argv);
  try {
    punctual::validate_config(db);
    if (*demo_cmd) {
      punctual::PgHistoryStore store(db);
      punctual::run_history_demo(store, demo, std::cout);
    } else if (*inspect_cmd) {
      const punctual::RouteQuery q = inspect.query();
      punctual::PgHistoryStore store(db);
      punctual::run_history_inspect(store, q, latest, std::cout);
    } else if (*retention_cmd) {
      const bool auxiliary_bounds = aux_days_opt->count() > 0 || aux_cap_opt->count() > 0;
      if (days_opt->count() == 0 && !auxiliary_bounds) {
        throw std::invalid_argument(
            "retention: give --days (tasks), --auxiliary-days or --auxiliary-max-per-trip");
      }
      punctual::PgHistoryStore store(db);
      if (days_opt->count() > 0) {
        const punctual::TaskRetention r =
            store.apply_task_retention(retention_days, detach, ahead_days);
        std::cout << "tasks kept for " << retention_days << " days: " << r.partitions_made
                  << " partitions made, " << r.partitions_removed
                  << (detach ? " detached, " : " dropped, ") << r.tasks_removed
                  << " tasks removed (" << r.open_removed << " of them never ended)\n";
      }
      if (auxiliary_bounds) {
        punctual::AuxiliaryRetentionOptions a;
        if (aux_days_opt->count() > 0) a.days = auxiliary_days;
        if (aux_cap_opt->count() > 0) a.max_per_trip = auxiliary_per_trip;
        a.environments = auxiliary_environments;
        const double now_s = std::chrono::duration<double>(
                                 std::chrono::system_clock::now().time_since_epoch())
                                 .count();
        punctual::run_auxiliary_retention(store, a, now_s, std::cout);
      }
    } else if (*export_cmd) {
      const punctual::RouteQuery q = exported.query();
      const punctual::ExportFormat f = punctual::parse_export_format(format);
      std::ofstream file;
      if (!output.empty()) {
        file.open(output);
        if (!file) throw std::invalid_argument("--output: cannot write '" + output + "'");
      }
      punctual::PgHistoryStore store(db);
      const std::size_t n = punctual::run_history_export(store, q, auxiliary, f,
                                                         output.empty() ? std::cout : file);
      file.close();
      if (!output.empty() && !file) throw std::runtime_error("--output: writing '" + output + "' failed");
      std::cerr << "punctual-history: exported " << n << (auxiliary ? " auxiliary" : "")
                << " records\n";
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "punctual-history: " << e.what() << '\n';
    return 1;
  }
}
