#pragma once
/// The punctual-experiments application: runs every job of the evaluation in parallel
/// processes (one b2World each), shows progress, and writes the report.

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

namespace punctual::experiments {

/// What to run, filled from the command line.
struct ExperimentsConfig {
  std::string out_dir;            ///< where the report goes; required
  std::uint64_t seed = 1;         ///< seeds every run
  bool quick = false;             ///< small sizes (seconds), for the test
  std::size_t parallel = 2;       ///< processes at once; >= 1
  std::vector<std::string> only;  ///< run only these jobs (names); empty = all
  bool progress = true;           ///< progress on the terminal
  /// Also run the corridor over the full stack: a punctual-service child process on
  /// `database`, the agents talking DDS to it; compared with the in-process run task for task.
  bool full_stack = false;
  std::string database;           ///< full stack: libpq conninfo of an empty database ("" = PG* env)
  int domain_id = 0;              ///< full stack: DDS domain, 0..232 (loopback participants)
  std::string service_bin;        ///< full stack: punctual-service; "" = next to this executable
  bool report_only = false;       ///< rewrite the report from the runs already in out_dir
  /// Fit the drive noise to the paper's Table III instead (calibration.md, calibration.csv).
  bool calibrate = false;
  std::size_t calibrate_tasks = 300;  ///< --calibrate: base tasks per configuration; >= 10
  std::string command;            ///< the command line, printed as the way to regenerate
};

/// The names of the runs of the plan (what --only takes), full or quick size.
std::vector<std::string> run_names(bool quick);
/// The same, comma-separated.
std::string run_names_text(bool quick);

/// Throws std::invalid_argument naming the field when the config is malformed.
void validate_config(const ExperimentsConfig& config);

/// Runs the evaluation and writes the report; returns the process exit code. Must be called
/// from a single-threaded process (it forks).
int run_experiments(const ExperimentsConfig& config, std::ostream& log);

/// punctual-experiments --calibrate: base runs of the three paper rooms, the fit of the noise
/// sizes to Table III (Calibration.hpp), written to out_dir/calibration.md and .csv; returns
/// the process exit code.
int run_calibration(const ExperimentsConfig& config, std::ostream& log);

}  // namespace punctual::experiments
