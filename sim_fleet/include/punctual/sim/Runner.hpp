#pragma once
/// The punctual-sim application: runs a scenario for N tasks with a seed, writes one row
/// per task and a picture, and shows progress.

#include <atomic>
#include <cstdint>
#include <iosfwd>
#include <string>

namespace punctual::sim {

/// What to run, filled from the command line.
struct RunConfig {
  std::string scenario;           ///< scenario path or shipped name
  std::size_t tasks = 10;         ///< tasks to run in total; > 0
  std::uint64_t seed = 1;         ///< random seed
  std::string output;             ///< results file ("-" or empty: standard output)
  std::string format = "csv";     ///< "csv" or "jsonl"
  std::string svg;                ///< SVG picture path (empty: none)
  double max_sim_hours = 1000.0;  ///< stop after this much simulated time, hours; > 0
  bool progress = true;           ///< progress line on the terminal
};

/// Throws std::invalid_argument naming the field when the config is malformed.
void validate_run_config(const RunConfig& config);

/// Runs the simulation; returns the process exit code. Progress and a summary go to `log`.
/// `stop` (may be nullptr) ends the run early when set; results so far are written.
int run_simulation(const RunConfig& config, std::ostream& log, const std::atomic<bool>* stop);

}  // namespace punctual::sim
