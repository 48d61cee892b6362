#pragma once
/// Runs one job: a Simulation whose tasks come from the experiment's task source and whose
/// robots report to the prediction engine in-process (PredictionEngine over a
/// MemoryHistoryStore), with every other predictor computed beside it from the same store
/// through the core functions. At each goal of a judged task the process may fork() M
/// times: each child re-seeds the simulation's noise (Simulation::reseed_noise) and runs
/// until that task ends, and reports its TT through a pipe (the "limit").

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <punctual/experiments/ExperimentRow.hpp>
#include <punctual/experiments/Plan.hpp>
#include <punctual/sim/ServiceLink.hpp>

namespace punctual::sim {
class Simulation;
}  // namespace punctual::sim

namespace punctual::experiments {

/// Figures of a finished job.
struct JobSummary {
  std::size_t tasks = 0;            ///< tasks finished
  double simulated_s = 0.0;         ///< simulated time, seconds
  double wall_s = 0.0;              ///< wall time, seconds
  double cpu_s = 0.0;               ///< CPU time of the run and its re-simulations, seconds
  std::size_t branches = 0;         ///< re-simulated return legs run
  std::size_t branch_failures = 0;  ///< branches that did not report
  std::size_t engine_predictions = 0;  ///< predictions the engine published
  std::size_t engine_rejected = 0;  ///< events the engine rejected
  double classifier_accuracy = 0.0; ///< perception: share of counted obstacles classed right
  bool full_stack = false;          ///< the verdicts came from punctual-service over DDS
  std::size_t service_predictions = 0;  ///< full stack: predictions received from the service
  /// Full stack: of those, how many equal the in-process engine's run beside it (mode,
  /// verdict, history count, slack within 1e-6 s).
  std::size_t service_agree = 0;
  /// > 0: the run ended early at this simulated time, seconds, because a robot got stuck
  /// (sim::StuckRobot); the rows are those of the tasks finished by then.
  double stuck_at_s = 0.0;
};

/// Called with (tasks finished, tasks expected) now and then; expected may be an estimate.
using JobProgress = std::function<void(std::size_t, std::size_t)>;
/// Called with the job's simulation once its run has ended (what it did, for pictures and
/// tests); not in a re-simulation.
using JobEnd = std::function<void(const sim::Simulation&)>;

/// Runs `job` in this process and returns its rows (every task, learning included).
/// Must be called from a single-threaded process when `job.limit_branches` > 0 (fork).
///
/// With `full_stack`, the robots' agents also publish over DDS to the punctual-service it
/// names (PostgreSQL behind it), and the rows' `paper` and `engine_correct` are what that
/// service published; the in-process engine still runs beside it, as the store the other
/// predictors and the deadlines read, and as the reference the service's predictions are
/// compared with (JobSummary::service_agree). A full-stack job may not fork
/// (limit_branches must be 0) nor switch the engine's auxiliary mechanism.
/// Throws std::invalid_argument for a malformed job or scenario, sim::ServiceTimeout when
/// the service is not found or stops answering. `at_end`, when set, sees the simulation when
/// the run has ended.
std::vector<ExperimentRow> run_job(const JobSpec& job, JobSummary& summary,
                                   const JobProgress& progress = {},
                                   const std::optional<sim::DdsLinkConfig>& full_stack = std::nullopt,
                                   const JobEnd& at_end = {});

}  // namespace punctual::experiments
