// punctual-history: seeds and inspects the fleet's histories in PostgreSQL.
#include <iostream>
#include <limits>
#include <stdexcept>

#include <CLI/CLI.hpp>

#include <punctual/store/PgHistoryStore.hpp>

#include "HistoryTool.hpp"

// Not CLI::PositiveNumber: its message prints the largest double in full (309 digits).
const CLI::Range kCount(1, std::numeric_limits<int>::max());

int main(int argc, char** argv) {
  CLI::App app{"punctual-history: seed and inspect Punctual's histories in PostgreSQL"};
  punctual::PgStoreConfig db;
  app.add_option("--db", db.conninfo, "libpq connection string (default: PG* variables)");
  app.require_subcommand(1);
  punctual::HistoryDemoOptions demo;
  CLI::App* demo_cmd = app.add_subcommand(
      "demo", "load a generated history of three routes and print predictions with every term");
  demo_cmd->add_option("--environment", demo.environment, "environment id");
  demo_cmd->add_option("--time-zone", demo.time_zone, "the environment's IANA time zone");
  demo_cmd->add_option("--records", demo.records_per_route, "records per route")->check(kCount);
  demo_cmd->add_option("--min-history", demo.min_history, "records needed to predict")->check(kCount);
  demo_cmd->add_option("--seed", demo.seed, "random seed");
  CLI11_PARSE(app, argc, argv);
  try {
    punctual::validate_config(db);
    punctual::PgHistoryStore store(db);
    if (*demo_cmd) punctual::run_history_demo(store, demo, std::cout);
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "punctual-history: " << e.what() << '\n';
    return 1;
  }
}
