#include <punctual/sim/Runner.hpp>

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <punctual/app/ServiceConfig.hpp>
#include <punctual/sim/Output.hpp>
#include <punctual/sim/Simulation.hpp>

namespace punctual::sim {
namespace {

std::string clock_text(double s) {
  const auto total = static_cast<long>(s);
  std::ostringstream o;
  o << std::setfill('0') << std::setw(2) << total / 3600 << ':' << std::setw(2) << (total / 60) % 60
    << ':' << std::setw(2) << total % 60;
  return o.str();
}

std::chrono::milliseconds millis(double s) {
  return std::chrono::milliseconds(static_cast<long long>(std::llround(s * 1000.0)));
}

/// "r20240304T080000-1234": UTC now and the process id.
std::string wall_clock_stamp() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[40];
  std::strftime(text, sizeof text, "r%Y%m%dT%H%M%S", &utc);
  return std::string(text) + "-" + std::to_string(::getpid() % 100000);
}

ServiceConfig service_settings(const RunConfig& c) {
  ServiceConfig sc = c.service_config.empty() ? parse_service_config("")
                                              : load_service_config(c.service_config);
  ConfigOverrides o;
  o.domain_id = c.domain;
  o.partition = c.partition;
  o.qos_profiles = c.qos_profiles;
  o.participant_profile = c.participant_profile;
  o.min_history = c.min_history;
  apply_overrides(sc, o);
  return sc;
}

}  // namespace

const char* to_string(ServiceMode mode) {
  switch (mode) {
    case ServiceMode::FullStack: return "full-stack";
    case ServiceMode::InProcess: return "in-process";
    case ServiceMode::None: return "none";
  }
  return "full-stack";
}

void validate_run_config(const RunConfig& c) {
  if (c.scenario.empty()) {
    throw std::invalid_argument("scenario: must be given");
  }
  if (c.tasks == 0) {
    throw std::invalid_argument("tasks: must be > 0");
  }
  if (c.format != "auto" && c.format != "csv" && c.format != "jsonl" && c.format != "text") {
    throw std::invalid_argument("format: must be auto, csv, jsonl or text, got '" + c.format + "'");
  }
  if (c.tasks > kMaxTasks) {
    throw std::invalid_argument("tasks: at most " + std::to_string(kMaxTasks) + ", got " +
                                std::to_string(c.tasks));
  }
  if (c.stuck_after_s && (!(*c.stuck_after_s >= 1.0) || !std::isfinite(*c.stuck_after_s))) {
    throw std::invalid_argument("stuck_after: must be a finite number of seconds >= 1");
  }
  if (!(c.pace >= 0.0) || !std::isfinite(c.pace)) {
    throw std::invalid_argument("pace: must be a finite number >= 0 (simulated seconds per second)");
  }
  if (!(c.max_sim_hours > 0.0) || !std::isfinite(c.max_sim_hours)) {
    throw std::invalid_argument("max_sim_hours: must be finite and > 0");
  }
  (void)parse_corrective_action(c.action);
  if (!c.deadline.empty()) {
    (void)parse_deadline_policy(c.deadline, "deadline");
  }
  if (!(c.service_timeout_s > 0.0) || !std::isfinite(c.service_timeout_s)) {
    throw std::invalid_argument("service_timeout: must be finite and > 0");
  }
  if (!(c.connect_timeout_s > 0.0) || !std::isfinite(c.connect_timeout_s)) {
    throw std::invalid_argument("connect_timeout: must be finite and > 0");
  }
  if (c.run_id) {
    const bool ok = c.run_id->size() <= 24 &&
                    std::all_of(c.run_id->begin(), c.run_id->end(), [](char ch) {
                      return std::isalnum(static_cast<unsigned char>(ch)) != 0 || ch == '-' ||
                             ch == '_' || ch == '.';
                    });
    if (!ok) {
      throw std::invalid_argument("run_id: at most 24 letters, digits, '-', '_' or '.', got '" +
                                  *c.run_id + "'");
    }
  }
  if (c.service == ServiceMode::FullStack && c.min_history) {
    throw std::invalid_argument(
        "min_history: over the full stack the service's configuration decides (punctual-service "
        "--min-history); it applies to --in-process only");
  }
  if (c.service == ServiceMode::None &&
      (c.action != "log" || !c.deadline.empty() || c.min_history)) {
    throw std::invalid_argument("service: action, deadline and min_history need a service "
                                "(full stack or in-process)");
  }
}

FleetRun::FleetRun(const RunConfig& config)
    : FleetRun(config, (validate_run_config(config), load_scenario(config.scenario))) {}

FleetRun::FleetRun(const RunConfig& config, Scenario scenario) {
  {
    RunConfig check = config;
    check.scenario = scenario.name.empty() ? "<scenario>" : scenario.name;
    validate_run_config(check);
  }
  if (config.fleet_known) {
    scenario.perception.fleet_known = true;
  }
  if (config.stuck_after_s) {
    scenario.tasks.stuck_after_s = *config.stuck_after_s;
  }
  SimulationOptions options;
  options.seed = config.seed;
  options.max_tasks = config.tasks;
  if (config.service != ServiceMode::None) {
    FleetConfig fc;
    fc.action = parse_corrective_action(config.action);
    if (!config.deadline.empty()) {
      fc.deadline = parse_deadline_policy(config.deadline, "deadline");
    }
    fc.seed = config.seed;
    if (config.run_id) {
      fc.run_id = *config.run_id;
    } else if (config.service == ServiceMode::FullStack) {
      fc.run_id = wall_clock_stamp();
    }
    const ServiceConfig sc = service_settings(config);
    // The link is built before the fleet manager knows it, so the manager asks it through
    // this forwarding source.
    struct Estimates : EstimateSource {
      ServiceLink* link = nullptr;
      std::optional<RouteStatistics> estimate(const RouteKey& route) override {
        return link != nullptr ? link->estimate(route) : std::nullopt;
      }
    };
    estimates_ = std::make_unique<Estimates>();
    fleet_ = std::make_unique<FleetManager>(fc, estimates_.get());
    if (config.service == ServiceMode::InProcess) {
      InProcessConfig ic;
      ic.engine = sc.engine;
      ic.environments = sc.environments;
      ic.engine.environments.insert(scenario.environment);  // the simulation's own
      link_ = make_in_process_link(ic, *fleet_);
    } else {
      DdsLinkConfig dc;
      dc.dds = sc.dds;
      dc.dds.name = "punctual-sim";
      dc.dds.security.reset();  // the service's identity is not ours
      // Sharded: the simulation's robots are in the scenario's environment only, and their
      // events go to that environment's partition (the instance owning it reads them).
      if (config.environments) dc.dds.environments = split_list(*config.environments);
      if (config.discovery) dc.dds.discovery = split_list(*config.discovery);
      if (!dc.dds.environments.empty()) {
        const auto& owned = dc.dds.environments;
        if (std::find(owned.begin(), owned.end(), scenario.environment) == owned.end()) {
          std::string list;
          for (const std::string& e : owned) list += (list.empty() ? "" : ",") + e;
          throw std::invalid_argument("dds.environments: the scenario's environment '" +
                                      scenario.environment + "' is not among '" + list + "'");
        }
        dc.dds.environments = {scenario.environment};
      }
      if (!config.security_dir.empty()) {
        dc.dds.security = security_from_directory(config.security_dir, config.security_identity);
      }
      dc.reply_timeout = millis(config.service_timeout_s);
      dc.connect_timeout = millis(config.connect_timeout_s);
      std::vector<std::string> robots;
      for (const RobotDef& r : scenario.robots) {
        robots.push_back(r.name);
      }
      if (scenario.tasks.routes.empty()) {
        throw std::invalid_argument("tasks.routes: a scenario needs a route to run with a service");
      }
      const RouteKey probe =
          scenario.route_key(scenario.tasks.routes[0].home, scenario.tasks.routes[0].goal);
      link_ = make_dds_link(dc, robots, probe, *fleet_);
    }
    static_cast<Estimates*>(estimates_.get())->link = link_.get();
    options.sink = &link_->agent_sink();
    options.task_source = fleet_.get();
  }
  sim_ = std::make_unique<Simulation>(std::move(scenario), options);
  if (fleet_) {
    fleet_->attach(sim_.get());
  }
}

FleetRun::~FleetRun() {
  sim_.reset();
  link_.reset();
  fleet_.reset();
}

void FleetRun::step() {
  sim_->step();
  if (fleet_) {
    fleet_->after_step();
  }
}

std::optional<TaskFleetInfo> FleetRun::info(const std::string& task_id) const {
  if (!fleet_) {
    return std::nullopt;
  }
  return fleet_->info(task_id);
}

void check_writable(const std::string& path, const std::string& field) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    throw std::invalid_argument(field + ": '" + path + "' is a folder, not a file");
  }
  const fs::path parent = fs::path(path).parent_path();
  const fs::path folder = parent.empty() ? fs::path(".") : parent;
  if (!fs::is_directory(folder, ec)) {
    throw std::invalid_argument(field + ": folder '" + folder.string() + "' of '" + path +
                                "' does not exist");
  }
  if (::access(folder.c_str(), W_OK) != 0 || (fs::exists(path, ec) && ::access(path.c_str(), W_OK) != 0)) {
    throw std::invalid_argument(field + ": cannot write '" + path + "'");
  }
}

int run_simulation(const RunConfig& config, std::ostream& log, const std::atomic<bool>* stop) {
  const bool to_stdout = config.output.empty() || config.output == "-";
  // Files are checked before the run (which may take hours), not after it.
  if (!to_stdout) {
    check_writable(config.output, "output");
  }
  if (!config.svg.empty()) {
    check_writable(config.svg, "svg");
  }
  if (config.service == ServiceMode::FullStack) {
    validate_run_config(config);
    const ServiceConfig sc = service_settings(config);
    log << "punctual-sim: waiting up to " << config.connect_timeout_s
        << " s for punctual-service on DDS domain " << sc.dds.domain_id << ", partition '"
        << sc.dds.partition << "' (start one, e.g. build/bin/punctual-service --config "
           "deploy/service.yaml, or run without a service: --in-process)" << std::endl;
  }
  FleetRun run(config);
  Simulation& sim = run.simulation();
  if (sim.robots().size() > kWarnRobots) {
    log << "punctual-sim: " << sim.robots().size() << " robots: expect the run near or below real time (100 "
           "robots ran at about 1.5x real time, 300 at 0.3x; sim_fleet/README.md, Limits)\n";
  }
  if (run.link() != nullptr) {
    log << "service: " << run.link()->describe() << ", action on MISS: " << config.action << '\n';
  }

  std::ofstream file;
  std::ostream* out = &std::cout;
  if (!to_stdout) {
    file.open(config.output);
    if (!file) {
      throw std::invalid_argument("output: cannot write '" + config.output + "'");
    }
    out = &file;
  }
  const std::string format = resolve_format(config.format, to_stdout && ::isatty(STDOUT_FILENO) == 1);
  // Text lines share the terminal with the progress line: clear it before each.
  const bool clear_progress = format == "text" && config.progress && ::isatty(STDERR_FILENO) == 1;
  if (format == "csv") {
    write_csv_header(*out);
  }
  std::size_t written = 0;
  auto flush_rows = [&]() {
    for (; written < sim.results().size(); ++written) {
      const TaskRecord& r = sim.results()[written];
      const std::optional<TaskFleetInfo> info = run.info(r.task_id);
      if (format == "csv") {
        write_csv_row(*out, r, info ? &*info : nullptr);
      } else if (format == "text") {
        if (clear_progress) {
          log << "\r\033[K" << std::flush;
        }
        write_text_line(*out, r, info ? &*info : nullptr);
      } else {
        write_json_line(*out, r, info ? &*info : nullptr);
      }
    }
    out->flush();
  };

  const auto wall0 = std::chrono::steady_clock::now();
  auto wall = [&]() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  };
  double next_print = 0.0;
  auto show = [&](bool final) {
    const double w = wall();
    if (!config.progress || (!final && w < next_print)) {
      return;
    }
    next_print = w + 0.5;
    const double rtf = w > 0.0 ? sim.time_s() / w : 0.0;
    const std::size_t done = sim.results().size();
    double eta = 0.0;
    if (done > 0 && done < config.tasks) {
      eta = w / static_cast<double>(done) * static_cast<double>(config.tasks - done);
    }
    log << "\r[" << done << '/' << config.tasks << "] sim " << clock_text(sim.time_s()) << "  "
        << std::fixed << std::setprecision(0) << rtf << "x real time  ETA " << clock_text(eta);
    if (run.fleet() != nullptr) {
      const FleetStats fs = run.fleet()->stats();
      log << "  predictions " << fs.prediction_mode << "  correct ";
      if (fs.judged > 0) {
        log << fs.correct << '/' << fs.judged << " (" << std::setprecision(1)
            << 100.0 * fs.correct_rate() << " %)";
      } else {
        log << "-";
      }
    }
    log << "   " << (final ? "\n" : "") << std::flush;
  };
  const double max_sim_s = config.max_sim_hours * 3600.0;
  int stuck_code = 0;
  try {
    while (!sim.done() && sim.time_s() < max_sim_s && (stop == nullptr || !stop->load())) {
      // Paced: one step at a time, never ahead of the wall clock times the pace.
      const int steps = config.pace > 0.0 ? 1 : 200;
      for (int i = 0; i < steps && !sim.done(); ++i) {
        run.step();
      }
      if (config.pace > 0.0) {
        const double ahead_s = sim.time_s() / config.pace - wall();
        if (ahead_s > 0.0) std::this_thread::sleep_for(std::chrono::duration<double>(ahead_s));
      }
      flush_rows();
      show(false);
    }
  } catch (const StuckRobot& e) {
    flush_rows();
    show(true);
    log << "punctual-sim: stopped: " << e.what() << '\n';
    stuck_code = 3;
  } catch (...) {
    flush_rows();  // keep what finished before the failure
    log << '\n';
    throw;
  }
  flush_rows();
  show(true);

  if (!config.svg.empty()) {
    std::ofstream svg(config.svg);
    if (!svg) {
      throw std::invalid_argument("svg: cannot write '" + config.svg + "'");
    }
    FleetLookup fleet;
    if (run.fleet() != nullptr) fleet = [&run](const std::string& id) { return run.info(id); };
    write_svg(svg, sim, fleet);
  }
  const double w = wall();
  const ClassifierStats cs = sim.classifier();
  log << std::fixed << "tasks " << sim.results().size() << '/' << config.tasks << ", simulated "
      << std::setprecision(1) << sim.time_s() << " s in " << std::setprecision(2) << w << " s ("
      << std::setprecision(0) << (w > 0 ? sim.time_s() / w : 0.0) << "x real time)\n";
  if (cs.judged() > 0) {
    log << "classifier accuracy " << std::setprecision(3) << cs.accuracy() << " over "
        << cs.judged() << " obstacles (moving as moving " << cs.moving_as_moving
        << ", moving as fixed " << cs.moving_as_fixed << ", fixed as fixed " << cs.fixed_as_fixed
        << ", fixed as moving " << cs.fixed_as_moving << ", map geometry " << cs.known_as_unknown
        << ")\n";
  }
  if (run.fleet() != nullptr) {
    const FleetStats fs = run.fleet()->stats();
    log << "predictions " << fs.predictions << " (" << fs.prediction_mode
        << " in PREDICTION mode, " << fs.predicted_miss << " MISS); correct " << fs.correct
        << " of " << fs.judged << " judged";
    if (fs.judged > 0) {
      log << " (correct rate " << std::setprecision(3) << fs.correct_rate() << ")";
    }
    log << "; cancelled " << fs.cancelled << ", reassigned " << fs.reassigned << '\n';
    if (fs.prediction_mode == 0 && fs.predictions > 0) {
      log << "no prediction reached PREDICTION mode: each route needs min_history clean records "
             "(tasks that met no unknown obstacle) first; see sim_fleet/README.md, \"First run\"\n";
    }
  }
  const auto [stall_robot, stall_s] = sim.longest_stall();
  if (!stall_robot.empty()) {
    log << "longest drive without progress " << std::setprecision(1) << stall_s << " s (" << stall_robot
        << "; a robot is stuck past " << sim.scenario().tasks.stuck_after_s << " s)\n";
  }
  if (stuck_code != 0) {
    return stuck_code;
  }
  return sim.results().size() >= config.tasks ? 0 : 2;
}

}  // namespace punctual::sim
