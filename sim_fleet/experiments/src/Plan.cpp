#include <punctual/experiments/Plan.hpp>

#include <algorithm>
#include <stdexcept>

#include <punctual/sim/Random.hpp>
#include <punctual/sim/Scenario.hpp>

namespace punctual::experiments {
namespace {

AuxiliarySetting latest_five() {
  AuxiliarySetting s;
  s.enabled = true;
  s.criterion.kind = CriterionKind::LatestN;
  s.criterion.latest_n = 5;
  return s;
}

/// The same job under the calibrated drive noise: experiment and name get "-cal".
JobSpec calibrated(JobSpec j, std::size_t limit_branches) {
  const std::string suffix = "-cal";
  j.experiment += suffix;
  j.name = j.name.rfind("static-", 0) == 0 ? "static-cal-" + j.name.substr(7) : j.name + suffix;
  j.noise_preset = "calibrated";
  j.limit_branches = limit_branches;
  return j;
}

std::string short_config(const std::string& scenario) {
  return scenario.rfind("paper_", 0) == 0 ? scenario.substr(6) : scenario;
}

}  // namespace

void validate_job(const JobSpec& j) {
  const std::string where = "job " + (j.name.empty() ? std::string("?") : j.name) + ": ";
  if (j.name.empty()) throw std::invalid_argument(where + "name: must not be empty");
  if (j.experiment.empty()) throw std::invalid_argument(where + "experiment: must not be empty");
  if (j.scenario.empty()) throw std::invalid_argument(where + "scenario: must not be empty");
  if (j.history_capacity < 1) throw std::invalid_argument(where + "history_capacity: must be >= 1");
  if (j.min_history < 1) throw std::invalid_argument(where + "min_history: must be >= 1");
  if (j.run_for_s <= 0.0 && j.phases.empty()) {
    throw std::invalid_argument(where + "phases: a task-count run needs at least one phase");
  }
  for (const PhaseSpec& p : j.phases) {
    if (p.name.empty() || p.name == "learning") {
      throw std::invalid_argument(where + "phases.name: must be set and not 'learning'");
    }
    if (p.tasks == 0) throw std::invalid_argument(where + "phases." + p.name + ".tasks: must be > 0");
    if (p.engine_auxiliary) validate_setting(*p.engine_auxiliary, where + "phases." + p.name);
  }
  if (j.deadline_offset_max_s < j.deadline_offset_min_s) {
    throw std::invalid_argument(where + "deadline_offset_max_s: must be >= deadline_offset_min_s");
  }
  if (!(j.risk_level > 0.0 && j.risk_level < 1.0)) {
    throw std::invalid_argument(where + "risk_level: must be in (0, 1)");
  }
  if (!(j.early_risk_level > 0.0 && j.early_risk_level < 1.0)) {
    throw std::invalid_argument(where + "early_risk_level: must be in (0, 1)");
  }
  if (!j.noise_preset.empty() && !sim::noise_preset(j.noise_preset)) {
    throw std::invalid_argument(where + "noise_preset: unknown preset '" + j.noise_preset + "'");
  }
  if (j.fleet_robots > 1000) throw std::invalid_argument(where + "fleet_robots: must be <= 1000");
  if (j.run_for_s > 0.0 && j.limit_branches > 0) {
    throw std::invalid_argument(where + "limit_branches: not supported for time-based (fleet) runs");
  }
}

PlanSizes full_sizes() {
  PlanSizes s;
  s.static_sizes = {50, 200, 600, 1000};
  return s;
}

PlanSizes quick_sizes() {
  PlanSizes s;
  s.static_sizes = {10, 20};
  s.static_predictions = 12;
  s.corridor_learning = 12;
  s.corridor_predictions = 12;
  s.aux_phase_a = 4;
  s.aux_phase_b = 8;
  s.aux_phase_c = 12;
  s.warehouse_robots = 4;
  s.warehouse_start_tod_s = 9 * 3600.0 + 35 * 60.0;
  s.warehouse_run_s = 2700.0;
  s.limit_branches = 5;
  s.static_limit_branches = 5;
  s.calibrated_limit_branches = 0;
  s.shared_route_robots = 3;
  s.shared_route_learning = 15;
  s.shared_route_predictions = 12;
  return s;
}

std::string experiments_scenario_dir() { return PUNCTUAL_EXPERIMENTS_SCENARIO_DIR; }

std::vector<JobSpec> make_plan(const PlanSizes& sizes, std::uint64_t seed) {
  std::vector<JobSpec> jobs;
  auto seeded = [seed](JobSpec j) {
    j.seed = sim::mix_seed(seed, sim::hash_name(j.name));
    return j;
  };

  // Fleet run: the time-window criterion against the peak hours (longest job: first).
  {
    const sim::Scenario wh = sim::load_scenario("warehouse");
    JobSpec j;
    j.name = "warehouse";
    j.experiment = "warehouse";
    j.config = "warehouse";
    j.scenario = "warehouse";
    j.history_capacity = 100000;
    j.min_history = 10;
    j.run_for_s = sizes.warehouse_run_s;
    j.robots = sizes.warehouse_robots;
    j.start_time_of_day_s = sizes.warehouse_start_tod_s;
    j.deadline_offset_min_s = wh.tasks.deadline.offset_min_s;
    j.deadline_offset_max_s = wh.tasks.deadline.offset_max_s;
    // Robots with distinct persistent factors, so that per-robot learning is measurable.
    j.noise_preset = "calibrated-fleet";
    jobs.push_back(seeded(j));
  }
  // Return-leg obstacles: off, then the auxiliary mechanism with the latest 5.
  {
    JobSpec j;
    j.name = "aux-return";
    j.experiment = "aux-return";
    j.config = "corridor_return";
    j.scenario = experiments_scenario_dir() + "/corridor_return.yaml";
    j.history_capacity = static_cast<std::int64_t>(sizes.corridor_learning);
    j.min_history = 10;
    j.learn_tasks = sizes.corridor_learning;
    j.phases = {{"A", sizes.aux_phase_a, std::nullopt},
                {"B", sizes.aux_phase_b, std::nullopt},
                {"C", sizes.aux_phase_c, latest_five()}};
    j.deadline_offset_min_s = -30.0;
    j.deadline_offset_max_s = 30.0;
    for (const char* o : {"chair-1", "chair-2", "student"}) j.obstacles_after_tasks[o] = sizes.corridor_learning;
    for (const char* o : {"return-box-1", "return-box-2"}) {
      j.obstacles_after_tasks[o] = sizes.corridor_learning + sizes.aux_phase_a;
    }
    j.clear_return_obstacles = true;
    j.limit_branches = sizes.limit_branches;
    jobs.push_back(seeded(j));
    jobs.push_back(seeded(calibrated(j, sizes.calibrated_limit_branches)));
  }
  // The real environment (paper V-B).
  {
    JobSpec j;
    j.name = "corridor";
    j.experiment = "corridor";
    j.config = "corridor";
    j.scenario = "corridor";
    j.history_capacity = static_cast<std::int64_t>(sizes.corridor_learning);
    j.min_history = 10;
    j.learn_tasks = sizes.corridor_learning;
    j.phases = {{"predict", sizes.corridor_predictions, std::nullopt}};
    j.deadline_offset_min_s = -30.0;
    j.deadline_offset_max_s = 30.0;
    for (const char* o : {"chair-1", "chair-2", "box-on-return", "student"}) {
      j.obstacles_after_tasks[o] = sizes.corridor_learning;
    }
    j.limit_branches = sizes.limit_branches;
    jobs.push_back(seeded(j));
    jobs.push_back(seeded(calibrated(j, sizes.calibrated_limit_branches)));
  }
  // The static environment (paper V-A), largest histories first, under both presets.
  std::vector<std::size_t> order = sizes.static_sizes;
  std::sort(order.rbegin(), order.rend());
  for (std::size_t size : order) {
    for (const char* scenario : {"paper_c1", "paper_c2", "paper_c3"}) {
      JobSpec j;
      j.name = "static-" + short_config(scenario) + "-" + std::to_string(size);
      j.experiment = "static";
      j.config = scenario;
      j.scenario = scenario;
      j.history_capacity = static_cast<std::int64_t>(size);
      j.min_history = size;
      j.learn_until_history = size;
      j.phases = {{"predict", sizes.static_predictions, std::nullopt}};
      j.limit_branches = size == order.front() ? sizes.static_limit_branches : 0;
      jobs.push_back(seeded(j));
      jobs.push_back(seeded(calibrated(j, j.limit_branches)));
    }
  }
  // One route shared by a fleet of calibrated robots (distinct persistent factors), the
  // paper's protocol otherwise (DL = TAT): the fleet-shared history against the per-robot one.
  {
    JobSpec j;
    j.name = "shared-route";
    j.experiment = "shared-route";
    j.config = "paper_c1";
    j.scenario = "paper_c1";
    j.history_capacity = static_cast<std::int64_t>(sizes.shared_route_learning);
    j.min_history = sizes.shared_route_learning;
    j.learn_until_history = sizes.shared_route_learning;
    j.phases = {{"predict", sizes.shared_route_predictions, std::nullopt}};
    j.noise_preset = "calibrated-fleet";
    j.fleet_robots = sizes.shared_route_robots;
    jobs.push_back(seeded(j));
  }
  for (const JobSpec& j : jobs) validate_job(j);
  return jobs;
}

}  // namespace punctual::experiments
