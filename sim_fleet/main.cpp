// punctual-sim: runs a scenario of the simulated warehouse for N tasks.
#include <atomic>
#include <csignal>
#include <exception>
#include <iostream>

#include <CLI/CLI.hpp>

#include <punctual/sim/MapExport.hpp>
#include <punctual/sim/Runner.hpp>

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int /*sig*/) { g_stop.store(true); }
}  // namespace

int main(int argc, char** argv) {
  punctual::sim::RunConfig config;
  CLI::App app{"punctual-sim: the simulated warehouse (Box2D) for Punctual"};
  app.add_option("scenario", config.scenario, "scenario file, or a shipped name (paper_c1, ...)")->required();
  // A signed type: CLI11 would wrap "-n -5" into an unsigned count of 2^64 - 5.
  long long tasks = static_cast<long long>(config.tasks);
  app.add_option("-n,--tasks", tasks, "tasks to run in total")
      ->check(CLI::Range(1LL, static_cast<long long>(punctual::sim::kMaxTasks)))
      ->capture_default_str();
  app.add_option("-s,--seed", config.seed, "random seed (0 to 2^64 - 1)")->capture_default_str();
  app.add_option("-o,--output", config.output, "results file (default: standard output)");
  app.add_option("-f,--format", config.format,
                 "auto (text lines on a terminal, CSV into a file or a pipe), csv, jsonl or text")
      ->check(CLI::IsMember({"auto", "csv", "jsonl", "text"}))
      ->capture_default_str();
  app.add_option("--svg", config.svg, "write an SVG picture of the world here");
  app.add_option("--max-sim-hours", config.max_sim_hours, "stop after this much simulated time")
      ->check(CLI::Range(1e-6, 1e6))
      ->capture_default_str();
  app.add_option("--stuck-after", config.stuck_after_s,
                 "stop the run when a robot comes no closer to its goal or home for this many "
                 "simulated seconds (default: the scenario's tasks.stuck_after_s, twice its abort_after_s)")
      ->check(CLI::Range(1.0, 864000.0));
  app.add_flag("!--no-progress", config.progress, "no progress line");
  app.add_flag("--fleet-known", config.fleet_known,
               "robots share their poses: fleet-mates are not counted as unknown obstacles");
  bool in_process = false;
  bool no_service = false;
  auto* f_in = app.add_flag("--in-process", in_process,
                            "the engine in-process over a memory store (no DDS, no PostgreSQL)");
  app.add_flag("--no-service", no_service, "no service and no fleet manager (simulation only)")
      ->excludes(f_in);
  app.add_option("--service-config", config.service_config,
                 "punctual-service YAML: where the service is (dds), the in-process engine's settings");
  app.add_option("--domain", config.domain, "DDS domain id of the service (default: the service config's, 0)")
      ->check(CLI::Range(0, 232));
  app.add_option("--partition", config.partition, "DDS partition of the service");
  app.add_option("--environment,--environments", config.environments,
                 "sharded by environment: publish in <partition>/env/<the scenario's "
                 "environment> (default: the service config's dds.environments, else unsharded)");
  app.add_option("--discovery", config.discovery,
                 "Fast DDS discovery servers, comma-separated udp://IPv4:PORT or "
                 "udp://[IPv6]:PORT (default: the "
                 "service config's dds.discovery, else multicast)");
  app.add_option("--qos-profiles", config.qos_profiles, "Fast DDS QoS profiles XML file");
  app.add_option("--participant-profile", config.participant_profile, "DDS participant profile");
  app.add_option("--security-dir", config.security_dir, "DDS Security: a deploy/security/make-pki.sh directory");
  app.add_option("--security-identity", config.security_identity, "DDS Security: this participant's name in it")
      ->capture_default_str();
  app.add_option("--min-history", config.min_history, "in-process engine: records before PREDICTION mode");
  app.add_option("--action", config.action, "on a predicted MISS: log, cancel or reassign")
      ->check(CLI::IsMember({"log", "cancel", "reassign"}))
      ->capture_default_str();
  app.add_option("--deadline", config.deadline,
                 "deadline policy: fixed:S, uniform:MIN:MAX or tat:OFF_MIN:OFF_MAX[:MIN_HISTORY[:FALLBACK]] "
                 "(default: the scenario's)");
  app.add_option("--run-id", config.run_id,
                 "prefix of every task id (default over the full stack: a wall-clock stamp)");
  app.add_option("--service-timeout", config.service_timeout_s,
                 "longest wait for one answer of the service, seconds")
      ->check(CLI::Range(0.001, 86400.0))
      ->capture_default_str();
  app.add_option("--connect-timeout", config.connect_timeout_s,
                 "longest wait to find the service at start, seconds")
      ->check(CLI::Range(0.001, 86400.0))
      ->capture_default_str();
  app.add_option("--pace", config.pace,
                 "simulated seconds per second (1: real time, to watch on punctual-dashboard); 0: as fast as it runs")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  std::string export_map;
  app.add_option("--export-map", export_map,
                 "write the scenario's map for punctual-dashboard (ROS map_server PGM + YAML, "
                 "DIR/<environment>.yaml) into DIR and exit without running");
  CLI11_PARSE(app, argc, argv);
  if (!export_map.empty()) {
    try {
      for (const std::string& f : punctual::sim::export_map(punctual::sim::load_scenario(config.scenario), export_map)) {
        std::cerr << "punctual-sim: wrote " << f << '\n';
      }
      return 0;
    } catch (const std::exception& e) {
      std::cerr << "punctual-sim: " << e.what() << '\n';
      return 1;
    }
  }
  config.tasks = static_cast<std::size_t>(tasks);
  config.service = no_service   ? punctual::sim::ServiceMode::None
                   : in_process ? punctual::sim::ServiceMode::InProcess
                                : punctual::sim::ServiceMode::FullStack;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    return punctual::sim::run_simulation(config, std::cerr, &g_stop);
  } catch (const std::exception& e) {
    std::cerr << "punctual-sim: " << e.what() << '\n';
    return 1;
  }
}
