#pragma once
/// The evaluation report: report.md (Markdown tables of every rate, computed from the task
/// rows with the core's Confusion, wilson_interval and score_probabilities), the task
/// table tasks.csv, and PNG plots drawn with gnuplot.

#include <cstdint>
#include <iosfwd>
#include <string>
#include <utility>
#include <vector>

#include <punctual/experiments/ExperimentRow.hpp>
#include <punctual/experiments/Harness.hpp>
#include <punctual/experiments/Plan.hpp>

namespace punctual::experiments {

/// How the run was made, for the report's header.
struct RunInfo {
  std::uint64_t seed = 1;       ///< --seed
  bool quick = false;           ///< --quick
  double wall_s = 0.0;          ///< wall time of the whole run, seconds
  std::size_t parallel = 2;     ///< processes run at once
  std::string command;          ///< the command that regenerates the report
  std::vector<std::pair<JobSpec, JobSummary>> jobs;  ///< every job and its figures
  /// Rows of the runs made over the full stack (kept out of every rate table; compared
  /// with the in-process run of the same job, task for task).
  std::vector<ExperimentRow> full_stack_rows;
};

/// The fields of `row` that do not depend on the limit (the re-simulated return legs, which
/// a full-stack run does not make), as one CSV line.
std::string comparable_fields(const ExperimentRow& row);

/// A rate over a subset of rows, as the report prints it.
struct RateCell {
  std::size_t judged = 0;   ///< tasks with a verdict and a known outcome
  std::size_t correct = 0;  ///< of which the verdict was right
};

/// True when `row` belongs to the report's selection: `config` / `size` "all" match any;
/// `subset` "all" matches every prediction phase (not "learning"), otherwise a '+'-separated
/// list of phase names.
bool selects(const ExperimentRow& row, const std::string& experiment, const std::string& config,
             const std::string& size, const std::string& subset);

/// Judged and correct tasks of `predictor` (a predictor_columns() name) over the rows that
/// `selects` picks.
RateCell rate_of(const std::vector<ExperimentRow>& rows, const std::string& experiment,
                 const std::string& config, const std::string& size, const std::string& subset,
                 const std::string& predictor);

/// A rate as the report prints it: "57.0 %" (one decimal); "n/a" with no judged task.
std::string format_rate(std::size_t correct, std::size_t judged);

/// Writes tasks.csv, report.md and the plots into `dir` (created if missing). Progress and
/// gnuplot problems go to `log`.
void write_report(const std::string& dir, const std::vector<ExperimentRow>& rows, const RunInfo& info,
                  std::ostream& log);

}  // namespace punctual::experiments
