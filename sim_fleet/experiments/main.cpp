// punctual-experiments: the paper's evaluation on the simulated warehouse, and beyond it.
#include <exception>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include <punctual/experiments/App.hpp>

int main(int argc, char** argv) {
  punctual::experiments::ExperimentsConfig config;
  CLI::App app{"punctual-experiments: reproduces the paper's evaluation on the simulator and compares predictors"};
  app.add_option("--out", config.out_dir, "folder for report.md, tasks.csv and the plots")->required();
  app.add_option("--seed", config.seed, "seed of every simulation run")->capture_default_str();
  app.add_flag("--quick", config.quick, "small sizes (for the test)");
  app.add_option("-j,--jobs", config.parallel, "simulation processes at once")
      ->check(CLI::Range(std::size_t{1}, std::size_t{64}))
      ->capture_default_str();
  std::string names;
  std::string quick_names;
  try {
    names = punctual::experiments::run_names_text(false);
    quick_names = punctual::experiments::run_names_text(true);
  } catch (const std::exception& e) {
    names = quick_names = std::string("(unavailable: ") + e.what() + ")";
  }
  app.add_option("--only", config.only,
                 "run only these runs: " + names + " (with --quick: " + quick_names + ")");
  app.add_flag("!--no-progress", config.progress, "no progress on the terminal");
  app.add_flag("--report-only", config.report_only, "rewrite the report from the runs already in --out");
  app.add_flag("--calibrate", config.calibrate,
               "fit the drive noise to the paper's Table III (writes calibration.md and calibration.csv in --out)");
  app.add_option("--calibrate-tasks", config.calibrate_tasks, "--calibrate: base tasks per configuration")
      ->check(CLI::Range(std::size_t{10}, std::size_t{100000}))
      ->capture_default_str();
  app.add_flag("--full-stack", config.full_stack,
               "also run the corridor over DDS to a punctual-service child with PostgreSQL behind it");
  app.add_option("--database", config.database, "--full-stack: libpq conninfo of an empty database (default: PG* variables)");
  app.add_option("--domain", config.domain_id, "--full-stack: DDS domain id (loopback)")
      ->check(CLI::Range(0, 232))
      ->capture_default_str();
  app.add_option("--service-bin", config.service_bin, "--full-stack: punctual-service executable (default: next to this one)");
  CLI11_PARSE(app, argc, argv);
  config.command = "punctual-experiments --out " + config.out_dir + " --seed " + std::to_string(config.seed) +
                   (config.quick ? " --quick" : "") +
                   (config.full_stack ? " --full-stack" : "");
  if (!config.only.empty()) {
    config.command += " --only";
    for (const std::string& name : config.only) config.command += " " + name;
  }
  try {
    if (config.calibrate) return punctual::experiments::run_calibration(config, std::cerr);
    return punctual::experiments::run_experiments(config, std::cerr);
  } catch (const std::exception& e) {
    std::cerr << "punctual-experiments: " << e.what() << '\n';
    return 1;
  }
}
