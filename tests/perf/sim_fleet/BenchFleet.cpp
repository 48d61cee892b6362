// punctual-bench-fleet: real-time factor of the simulated fleet with the prediction service,
// in-process (engine over a memory store) and, when a running punctual-service is named,
// over the full stack (DDS, PostgreSQL), against the simulation alone.
//
// Usage: punctual-bench-fleet [SERVICE_CONFIG]
//   SERVICE_CONFIG: the YAML the running punctual-service was started with (its dds section
//   says where it is); without it the full-stack rows are skipped.
#include <chrono>
#include <cstdio>
#include <string>

#include <punctual/sim/Runner.hpp>

namespace {

using punctual::sim::FleetRun;
using punctual::sim::RunConfig;
using punctual::sim::ServiceMode;
using Clock = std::chrono::steady_clock;

void measure(const char* label, RunConfig config) {
  FleetRun run(config);
  punctual::sim::Simulation& sim = run.simulation();
  const auto t0 = Clock::now();
  while (!sim.done() && sim.time_s() < 200000.0) {
    run.step();
  }
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  std::printf("%-46s %-11s %7.0fx real time  (%zu tasks, %.0f s simulated in %.2f s",
              label, to_string(config.service), sim.time_s() / wall, sim.results().size(),
              sim.time_s(), wall);
  if (run.fleet() != nullptr) {
    const auto fs = run.fleet()->stats();
    std::printf("; %zu in PREDICTION mode, correct %zu/%zu", fs.prediction_mode, fs.correct,
                fs.judged);
  }
  std::printf(")\n");
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  const std::string service_config = argc > 1 ? argv[1] : "";
  try {
    struct Case {
      const char* label;
      const char* scenario;
      std::size_t tasks;
      bool fleet_known;
      const char* deadline;
    };
    const Case cases[] = {
        {"1 robot, paper_c1", "paper_c1", 100, false, "tat:-10:10:3:110"},
        {"20 robots, warehouse (fleet-known)", "warehouse", 300, true, "tat:-20:40:3:240"},
    };
    for (const Case& c : cases) {
      for (ServiceMode mode : {ServiceMode::None, ServiceMode::InProcess, ServiceMode::FullStack}) {
        if (mode == ServiceMode::FullStack && service_config.empty()) {
          std::printf("%-46s %-11s skipped (no SERVICE_CONFIG given)\n", c.label, to_string(mode));
          continue;
        }
        RunConfig rc;
        rc.scenario = c.scenario;
        rc.tasks = c.tasks;
        rc.seed = 5;
        rc.fleet_known = c.fleet_known;
        rc.service = mode;
        if (mode != ServiceMode::None) {
          rc.deadline = c.deadline;
          rc.service_config = service_config;
        }
        if (mode == ServiceMode::InProcess) {
          rc.min_history = 3;
        }
        measure(c.label, rc);
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "punctual-bench-fleet: %s\n", e.what());
    return 1;
  }
  return 0;
}
