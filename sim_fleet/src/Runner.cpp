#include <punctual/sim/Runner.hpp>

#include <chrono>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <stdexcept>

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

}  // namespace

void validate_run_config(const RunConfig& c) {
  if (c.scenario.empty()) {
    throw std::invalid_argument("scenario: must be given");
  }
  if (c.tasks == 0) {
    throw std::invalid_argument("tasks: must be > 0");
  }
  if (c.format != "csv" && c.format != "jsonl") {
    throw std::invalid_argument("format: must be csv or jsonl, got '" + c.format + "'");
  }
  if (!(c.max_sim_hours > 0.0) || !std::isfinite(c.max_sim_hours)) {
    throw std::invalid_argument("max_sim_hours: must be finite and > 0");
  }
}

int run_simulation(const RunConfig& config, std::ostream& log, const std::atomic<bool>* stop) {
  validate_run_config(config);
  Scenario scenario = load_scenario(config.scenario);
  SimulationOptions options;
  options.seed = config.seed;
  options.max_tasks = config.tasks;
  Simulation sim(std::move(scenario), options);

  std::ofstream file;
  std::ostream* out = &std::cout;
  if (!config.output.empty() && config.output != "-") {
    file.open(config.output);
    if (!file) {
      throw std::invalid_argument("output: cannot write '" + config.output + "'");
    }
    out = &file;
  }
  if (config.format == "csv") {
    write_csv_header(*out);
  }
  std::size_t written = 0;
  auto flush_rows = [&]() {
    for (; written < sim.results().size(); ++written) {
      if (config.format == "csv") {
        write_csv_row(*out, sim.results()[written]);
      } else {
        write_json_line(*out, sim.results()[written]);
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
        << std::fixed << std::setprecision(0) << rtf << "x real time  ETA " << clock_text(eta)
        << "   " << (final ? "\n" : "") << std::flush;
  };
  const double max_sim_s = config.max_sim_hours * 3600.0;
  while (!sim.done() && sim.time_s() < max_sim_s && (stop == nullptr || !stop->load())) {
    for (int i = 0; i < 200 && !sim.done(); ++i) {
      sim.step();
    }
    flush_rows();
    show(false);
  }
  flush_rows();
  show(true);

  if (!config.svg.empty()) {
    std::ofstream svg(config.svg);
    if (!svg) {
      throw std::invalid_argument("svg: cannot write '" + config.svg + "'");
    }
    write_svg(svg, sim);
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
  return sim.results().size() >= config.tasks ? 0 : 2;
}

}  // namespace punctual::sim
