// punctual-sim: runs a scenario of the simulated warehouse for N tasks.
#include <atomic>
#include <csignal>
#include <exception>
#include <iostream>

#include <CLI/CLI.hpp>

#include <punctual/sim/Runner.hpp>

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int /*sig*/) { g_stop.store(true); }
}  // namespace

int main(int argc, char** argv) {
  punctual::sim::RunConfig config;
  CLI::App app{"punctual-sim: the simulated warehouse (Box2D) for Punctual"};
  app.add_option("scenario", config.scenario, "scenario file, or a shipped name (paper_c1, ...)")->required();
  app.add_option("-n,--tasks", config.tasks, "tasks to run in total");
  app.add_option("-s,--seed", config.seed, "random seed");
  app.add_option("-o,--output", config.output, "results file (default: standard output)");
  app.add_option("-f,--format", config.format, "csv or jsonl");
  app.add_option("--svg", config.svg, "write an SVG picture of the world here");
  app.add_option("--max-sim-hours", config.max_sim_hours, "stop after this much simulated time");
  app.add_flag("!--no-progress", config.progress, "no progress line");
  CLI11_PARSE(app, argc, argv);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    return punctual::sim::run_simulation(config, std::cerr, &g_stop);
  } catch (const std::exception& e) {
    std::cerr << "punctual-sim: " << e.what() << '\n';
    return 1;
  }
}
