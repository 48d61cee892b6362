// punctual-bench-sim: how fast the simulated warehouse runs on one core.
// Prints the real-time factor (simulated seconds per wall-clock second), median of several
// repetitions, for one robot with laser, perception and planner, and for the 20-robot
// warehouse; then the cost of the parts (laser scan, perception update, A* plan).
//
// Usage: punctual-bench-sim [repetitions] [scenario-dir]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <punctual/sim/Laser.hpp>
#include <punctual/sim/Perception.hpp>
#include <punctual/sim/Planner.hpp>
#include <punctual/sim/Random.hpp>
#include <punctual/sim/Simulation.hpp>

namespace {

using punctual::sim::Scenario;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// Real-time factor of `sim_s` simulated seconds of a scenario, median of `reps` runs.
void rtf(const char* label, const Scenario& sc, double sim_s, int reps, double target) {
  std::vector<double> factors;
  std::size_t tasks = 0;
  for (int r = 0; r < reps; ++r) {
    punctual::sim::SimulationOptions opt;
    opt.seed = static_cast<std::uint64_t>(100 + r);
    punctual::sim::Simulation sim(sc, opt);
    const auto t0 = Clock::now();
    sim.run_for(sim_s);
    const double wall = seconds_since(t0);
    factors.push_back(sim.time_s() / wall);
    tasks += sim.results().size();
  }
  std::printf("%-44s %9.0fx real time (median of %d; min %.0fx, max %.0fx; %zu tasks)  target >= %.0fx %s\n",
              label, median(factors), reps, *std::min_element(factors.begin(), factors.end()),
              *std::max_element(factors.begin(), factors.end()), tasks, target,
              median(factors) >= target ? "OK" : "BELOW TARGET");
}

void laser_cost(const Scenario& sc) {
  using namespace punctual::sim;
  World world(sc);
  for (bool reference : {false, true}) {
    LaserConfig cfg = sc.robots[0].laser;
    cfg.use_world_raycast = reference;
    Laser laser(cfg, 1);
    Scan scan;
    Rng rng(3);
    std::vector<Pose> poses;
    while (poses.size() < 2000) {
      Pose p{Vec2(rng.uniform(sc.bounds_min.x(), sc.bounds_max.x()), rng.uniform(sc.bounds_min.y(), sc.bounds_max.y())),
             rng.uniform(-M_PI, M_PI)};
      if (world.known_map().distance(p.position) > 0.4) {
        poses.push_back(p);
      }
    }
    const int rounds = reference ? 1 : 5;
    const auto t0 = Clock::now();
    for (int r = 0; r < rounds; ++r) {
      for (const Pose& p : poses) {
        laser.scan(world, p, 0, 0.0, scan);
      }
    }
    const double us = seconds_since(t0) / (rounds * static_cast<double>(poses.size())) * 1e6;
    std::printf("  %-42s %9.1f us per %d-beam scan (%s)\n", reference ? "laser, b2World::RayCast per beam" : "laser, fast path",
                us, cfg.beams, sc.name.c_str());
  }
}

void planner_cost(const Scenario& sc) {
  using namespace punctual::sim;
  World world(sc);
  PlannerConfig pc;
  pc.resolution_m = sc.navigation.planner_resolution_m;
  pc.radius_m = sc.robots[0].radius_m + sc.navigation.inflation_margin_m;
  GridPlanner planner(world.known_map(), sc.bounds_min, sc.bounds_max, pc);
  std::vector<double> ms;
  std::size_t expanded = 0;
  for (const auto& r : sc.tasks.routes) {
    const auto t0 = Clock::now();
    const auto path = planner.plan(sc.station(r.home).position, sc.station(r.goal).position);
    ms.push_back(seconds_since(t0) * 1e3);
    expanded += planner.last_expansions();
    (void)path;
  }
  std::printf("  %-42s %9.2f ms median per plan (%zu routes, %.0f cells expanded on average; %s)\n",
              "A* plan on the known map", median(ms), ms.size(),
              static_cast<double>(expanded) / static_cast<double>(ms.size()), sc.name.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  const int reps = argc > 1 ? std::max(1, std::atoi(argv[1])) : 5;
  const std::string dir = argc > 2 ? argv[2] : punctual::sim::shipped_scenario_dir();
  try {
    const Scenario c1 = punctual::sim::load_scenario(dir + "/paper_c1.yaml");
    const Scenario corridor = punctual::sim::load_scenario(dir + "/corridor.yaml");
    Scenario corridor_busy = corridor;
    for (auto& f : corridor_busy.fixed_obstacles) {
      f.after_tasks = 0;
    }
    for (auto& m : corridor_busy.moving_obstacles) {
      m.after_tasks = 0;
    }
    const Scenario warehouse = punctual::sim::load_scenario(dir + "/warehouse.yaml");
    std::printf("punctual-bench-sim: one core, fixed step %.3f s, laser %d beams at %.0f Hz\n",
                c1.time_step_s, c1.robots[0].laser.beams, c1.robots[0].laser.rate_hz);
    rtf("1 robot, paper_c1 (laser, perception, A*)", c1, 2000.0, reps, 2000.0);
    rtf("1 robot, corridor with chairs and people", corridor_busy, 2000.0, reps, 2000.0);
    rtf("20 robots, warehouse", warehouse, 600.0, reps, 100.0);
    std::printf("parts:\n");
    laser_cost(c1);
    laser_cost(warehouse);
    planner_cost(c1);
    planner_cost(warehouse);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "punctual-bench-sim: %s\n", e.what());
    return 1;
  }
  return 0;
}
