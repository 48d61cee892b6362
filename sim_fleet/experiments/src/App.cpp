#include <punctual/experiments/App.hpp>

#include <poll.h>
#include <sys/resource.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <fcntl.h>
#include <signal.h>

#include <libpq-fe.h>

#include <punctual/dds/DdsParticipant.hpp>
#include <punctual/dds/Names.hpp>
#include <punctual/experiments/Calibration.hpp>
#include <punctual/experiments/Harness.hpp>
#include <punctual/experiments/Plan.hpp>
#include <punctual/experiments/Report.hpp>
#include <punctual/sim/Random.hpp>
#include <punctual/sim/Scenario.hpp>

namespace punctual::experiments {
namespace {

namespace fs = std::filesystem;

void write_summary(const fs::path& path, const JobSummary& s) {
  std::ofstream f(path);
  f << "tasks " << s.tasks << "\nsimulated_s " << s.simulated_s << "\nwall_s " << s.wall_s << "\nbranches "
    << s.branches << "\nbranch_failures " << s.branch_failures << "\nengine_predictions " << s.engine_predictions
    << "\nengine_rejected " << s.engine_rejected << "\ncpu_s " << s.cpu_s << "\nclassifier_accuracy " << s.classifier_accuracy
    << "\nfull_stack " << (s.full_stack ? 1 : 0) << "\nservice_predictions " << s.service_predictions
    << "\nservice_agree " << s.service_agree << "\nstuck_at_s " << s.stuck_at_s << "\n";
}

JobSummary read_summary(const fs::path& path) {
  JobSummary s;
  std::ifstream f(path);
  std::string key;
  double value = 0.0;
  while (f >> key >> value) {
    if (key == "tasks") s.tasks = static_cast<std::size_t>(value);
    if (key == "simulated_s") s.simulated_s = value;
    if (key == "wall_s") s.wall_s = value;
    if (key == "branches") s.branches = static_cast<std::size_t>(value);
    if (key == "branch_failures") s.branch_failures = static_cast<std::size_t>(value);
    if (key == "engine_predictions") s.engine_predictions = static_cast<std::size_t>(value);
    if (key == "engine_rejected") s.engine_rejected = static_cast<std::size_t>(value);
    if (key == "classifier_accuracy") s.classifier_accuracy = value;
    if (key == "cpu_s") s.cpu_s = value;
    if (key == "full_stack") s.full_stack = value != 0.0;
    if (key == "service_predictions") s.service_predictions = static_cast<std::size_t>(value);
    if (key == "service_agree") s.service_agree = static_cast<std::size_t>(value);
    if (key == "stuck_at_s") s.stuck_at_s = value;
  }
  return s;
}

/// File name of a job's rows and figures in the runs folder, without extension.
std::string stem(const JobSpec& job) { return job.full_stack ? job.name + "@full-stack" : job.name; }

/// In a forked worker: runs one job, writes its rows and figures, never returns.
[[noreturn]] void worker(const JobSpec& job, const fs::path& runs, int progress_fd,
                         const std::optional<sim::DdsLinkConfig>& link) {
  int code = 0;
  try {
    JobSummary summary;
    auto report = [progress_fd](std::size_t done, std::size_t total) {
      char line[64];
      const int n = std::snprintf(line, sizeof line, "%zu %zu\n", done, total);
      if (n > 0 && ::write(progress_fd, line, static_cast<std::size_t>(n)) < 0) {
        // The parent went away: nothing to report to.
      }
    };
    const std::vector<ExperimentRow> rows =
        run_job(job, summary, report, job.full_stack ? link : std::optional<sim::DdsLinkConfig>{});
    rusage self{}, children{};
    ::getrusage(RUSAGE_SELF, &self);
    ::getrusage(RUSAGE_CHILDREN, &children);
    auto secs = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
    summary.cpu_s = secs(self.ru_utime) + secs(self.ru_stime) + secs(children.ru_utime) + secs(children.ru_stime);
    {
      std::ofstream csv(runs / (stem(job) + ".csv"));
      write_csv_header(csv);
      for (const ExperimentRow& r : rows) write_csv_row(csv, r);
      csv.close();
      if (!csv) throw std::runtime_error("cannot write " + (runs / (stem(job) + ".csv")).string());
    }
    write_summary(runs / (stem(job) + ".summary"), summary);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "\npunctual-experiments: job %s: %s\n", job.name.c_str(), e.what());
    code = 1;
  }
  std::fflush(stderr);
  ::_exit(code);
}

/// Refuses a database that cannot be reached or already holds tasks (the service would take
/// this run's events for replays of those and ignore them).
void check_empty_database(const std::string& conninfo) {
  PGconn* conn = PQconnectdb(conninfo.c_str());
  auto fail = [&](const std::string& what) {
    const std::string message = what + (conn != nullptr ? std::string(": ") + PQerrorMessage(conn) : std::string());
    PQfinish(conn);
    throw std::invalid_argument("database: " + message);
  };
  // The conninfo is not printed: it may hold a password.
  if (conn == nullptr || PQstatus(conn) != CONNECTION_OK) fail("cannot connect");
  PGresult* r = PQexec(conn, "SELECT to_regclass('public.tasks') IS NOT NULL");
  if (PQresultStatus(r) != PGRES_TUPLES_OK) {
    PQclear(r);
    fail("cannot query");
  }
  const bool has_table = std::string(PQgetvalue(r, 0, 0)) == "t";
  PQclear(r);
  if (has_table) {
    r = PQexec(conn, "SELECT count(*) FROM tasks");
    const bool ok = PQresultStatus(r) == PGRES_TUPLES_OK;
    const std::string count = ok ? PQgetvalue(r, 0, 0) : "?";
    PQclear(r);
    if (!ok) fail("cannot count the tasks");
    if (count != "0") {
      PQfinish(conn);
      throw std::invalid_argument("database: already holds " + count +
                                  " tasks; --full-stack needs an empty database");
    }
  }
  PQfinish(conn);
}

/// punctual-service as a child process for the full-stack runs; stopped (SIGTERM, then
/// SIGKILL after 15 s) when this goes away.
class ServiceProcess {
 public:
  ServiceProcess(const std::vector<std::string>& argv, const fs::path& log_file) {
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    std::cout.flush();
    std::cerr.flush();
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork() failed for punctual-service");
    if (pid_ == 0) {
      const int fd = ::open(log_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd >= 0) {
        ::dup2(fd, STDOUT_FILENO);
        ::dup2(fd, STDERR_FILENO);
        ::close(fd);
      }
      ::execv(args[0], args.data());
      std::fprintf(stderr, "punctual-experiments: cannot run %s\n", args[0]);
      ::_exit(127);
    }
  }
  ~ServiceProcess() { stop(); }
  ServiceProcess(const ServiceProcess&) = delete;
  ServiceProcess& operator=(const ServiceProcess&) = delete;

  /// True while the child runs.
  bool running() {
    if (pid_ <= 0) return false;
    int status = 0;
    const pid_t r = ::waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      pid_ = -1;
      return false;
    }
    return true;
  }

  /// Stops the child; returns its exit code (128 + signal when killed by one).
  int stop() {
    if (!running()) return exit_code_;
    ::kill(pid_, SIGTERM);
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(15);
    while (running() && std::chrono::steady_clock::now() < until) ::usleep(20000);
    if (running()) {
      ::kill(pid_, SIGKILL);
      int status = 0;
      while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
      }
      exit_code_ = 128 + SIGKILL;
      pid_ = -1;
    }
    return exit_code_;
  }

 private:
  pid_t pid_ = -1;
  int exit_code_ = 0;
};

std::string default_service_bin() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return "punctual-service";
  return (self.parent_path() / "punctual-service").string();
}

struct Running {
  pid_t pid = -1;
  int fd = -1;
  std::size_t job = 0;
  std::string buffer;
  std::size_t done = 0;
  std::size_t total = 0;
};

std::string clock_text(double s) {
  char buf[32];
  const long t = static_cast<long>(s);
  std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
  return buf;
}

}  // namespace

int write_from_runs(const ExperimentsConfig& config, const std::vector<JobSpec>& plan, const fs::path& runs,
                    const std::vector<bool>& ok, double wall_s, std::size_t parallel, std::ostream& log);

std::vector<std::string> run_names(bool quick) {
  std::vector<std::string> names;
  for (const JobSpec& j : make_plan(quick ? quick_sizes() : full_sizes(), 1)) names.push_back(j.name);
  return names;
}

std::string run_names_text(bool quick) {
  std::string text;
  for (const std::string& n : run_names(quick)) text += (text.empty() ? "" : ", ") + n;
  return text;
}

void validate_config(const ExperimentsConfig& c) {
  if (c.out_dir.empty()) throw std::invalid_argument("out: must be given");
  if (c.parallel < 1 || c.parallel > 64) throw std::invalid_argument("jobs: must be in 1..64");
  if (c.domain_id < 0 || c.domain_id > 232) throw std::invalid_argument("domain: must be in 0..232");
}

int run_experiments(const ExperimentsConfig& config, std::ostream& log) {
  validate_config(config);
  const auto started = std::chrono::steady_clock::now();
  std::vector<JobSpec> plan = make_plan(config.quick ? quick_sizes() : full_sizes(), config.seed);
  if (!config.only.empty()) {
    std::vector<JobSpec> kept;
    for (const JobSpec& j : plan) {
      for (const std::string& name : config.only) {
        if (j.name == name) kept.push_back(j);
      }
    }
    for (const std::string& name : config.only) {
      if (std::none_of(plan.begin(), plan.end(), [&name](const JobSpec& j) { return j.name == name; })) {
        throw std::invalid_argument("only: unknown run '" + name + "'; the runs" +
                                    (config.quick ? " (--quick)" : "") + " are: " + run_names_text(config.quick));
      }
    }
    plan = kept;
  }
  if (config.full_stack) {
    auto corridor = std::find_if(plan.begin(), plan.end(), [](const JobSpec& j) { return j.name == "corridor"; });
    if (corridor == plan.end()) throw std::invalid_argument("full_stack: needs the corridor run (see --only)");
    JobSpec j = *corridor;
    j.full_stack = true;
    j.limit_branches = 0;
    plan.push_back(j);
  }
  const fs::path out(config.out_dir);
  const fs::path runs = out / "runs";
  {
    // Checked before any run: a report folder that cannot be written fails now, not hours later.
    std::error_code ec;
    fs::create_directories(runs, ec);
    if (ec) throw std::invalid_argument("out: cannot create '" + runs.string() + "': " + ec.message());
    const fs::path probe = out / ".punctual-write-test";
    std::ofstream(probe) << "x";
    const bool writable = fs::exists(probe, ec) && ::access(runs.c_str(), W_OK) == 0;
    fs::remove(probe, ec);
    if (!writable) throw std::invalid_argument("out: cannot write into '" + out.string() + "'");
  }
  log << "punctual-experiments: " << plan.size() << " runs (" << (config.quick ? "quick" : "full") << " size), "
      << config.parallel << " at a time, seed " << config.seed << "\n";
  std::cout.flush();

  if (config.report_only) {
    std::ifstream f(runs / "run.info");
    if (!f) throw std::invalid_argument("report_only: no runs in " + runs.string());
    std::string key;
    double wall = 0.0;
    double parallel = static_cast<double>(config.parallel);
    while (f >> key) {
      if (key == "wall_s") f >> wall;
      else if (key == "parallel") f >> parallel;
      else f.ignore(1 << 20, '\n');
    }
    return write_from_runs(config, plan, runs, std::vector<bool>(plan.size(), true), wall,
                           static_cast<std::size_t>(parallel), log);
  }
  // Full stack: punctual-service on the given (empty) database, loopback DDS, a partition
  // of our own.
  std::unique_ptr<ServiceProcess> service;
  std::optional<sim::DdsLinkConfig> link;
  if (config.full_stack) {
    check_empty_database(config.database);
    const JobSpec& job = plan.back();
    const sim::Scenario scenario = sim::load_scenario(job.scenario);
    const fs::path service_config = fs::absolute(runs / "service.yaml");
    {
      std::ofstream f(service_config);
      f << "# Written by punctual-experiments --full-stack for the " << job.name << " run.\n"
        << "environments:\n  - id: " << scenario.environment << "\n    time_zone: " << scenario.time_zone
        << "\n    history_capacity: " << job.history_capacity << "\n";
    }
    sim::DdsLinkConfig l;
    l.dds.domain_id = config.domain_id;
    l.dds.profiles_file = default_profiles_file();
    l.dds.participant_profile = dds::kProfileParticipantLocal;
    l.dds.partition = "punctual-experiments-" + std::to_string(::getpid());
    l.dds.name = "punctual-experiments";
    // Generous: the runs share two cores with the service, and a timeout fails the run.
    l.reply_timeout = std::chrono::milliseconds(30000);
    l.connect_timeout = std::chrono::milliseconds(60000);
    link = l;
    const std::string bin = config.service_bin.empty() ? default_service_bin() : config.service_bin;
    if (::access(bin.c_str(), X_OK) != 0) throw std::invalid_argument("service_bin: cannot run '" + bin + "'");
    std::vector<std::string> argv = {bin, "--config", service_config.string(), "--domain",
                                     std::to_string(config.domain_id), "--partition", l.dds.partition,
                                     "--qos-profiles", l.dds.profiles_file, "--participant-profile",
                                     dds::kProfileParticipantLocal, "--min-history", std::to_string(job.min_history),
                                     "--log-level", "warn"};
    if (!config.database.empty()) {
      argv.push_back("--database");
      argv.push_back(config.database);
    }
    service = std::make_unique<ServiceProcess>(argv, runs / "service.log");
    log << "punctual-experiments: punctual-service started for the full-stack run (log: "
        << (runs / "service.log").string() << ")\n";
  }

  const bool tty = ::isatty(STDERR_FILENO) == 1 && &log == &std::cerr;
  std::vector<Running> running;
  std::vector<bool> ok(plan.size(), false);
  std::size_t next = 0;
  std::size_t finished = 0;
  auto elapsed = [&started] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count(); };
  double last_line = -100.0;
  auto status = [&](bool force) {
    if (!config.progress) return;
    const double now = elapsed();
    if (!force && now - last_line < (tty ? 0.5 : 20.0)) return;
    last_line = now;
    std::ostringstream s;
    s << "[" << clock_text(now) << "] " << finished << "/" << plan.size() << " runs done";
    for (const Running& r : running) {
      s << " | " << plan[r.job].name << " ";
      if (r.total > 0) {
        s << static_cast<int>(100.0 * static_cast<double>(r.done) / static_cast<double>(r.total)) << "%";
      } else {
        s << "…";
      }
    }
    if (tty) {
      std::string line = s.str();
      if (line.size() > 150) line.resize(150);
      log << "\r" << line << "\033[K" << std::flush;
    } else {
      log << s.str() << "\n" << std::flush;
    }
  };

  while (next < plan.size() || !running.empty()) {
    while (running.size() < config.parallel && next < plan.size()) {
      int fds[2];
      if (::pipe(fds) != 0) throw std::runtime_error("pipe() failed");
      log.flush();
      const pid_t pid = ::fork();
      if (pid < 0) throw std::runtime_error("fork() failed");
      if (pid == 0) {
        ::close(fds[0]);
        for (const Running& r : running) ::close(r.fd);
        worker(plan[next], runs, fds[1], link);
      }
      ::close(fds[1]);
      Running r;
      r.pid = pid;
      r.fd = fds[0];
      r.job = next++;
      running.push_back(r);
    }
    std::vector<pollfd> pfds;
    for (const Running& r : running) pfds.push_back(pollfd{r.fd, POLLIN, 0});
    const int n = ::poll(pfds.data(), pfds.size(), 500);
    if (n < 0 && errno != EINTR) throw std::runtime_error("poll() failed");
    for (std::size_t i = running.size(); i-- > 0;) {
      if (n <= 0 || (pfds[i].revents & (POLLIN | POLLHUP | POLLERR)) == 0) continue;
      Running& r = running[i];
      char buf[512];
      const ssize_t got = ::read(r.fd, buf, sizeof buf);
      if (got > 0) {
        r.buffer.append(buf, static_cast<std::size_t>(got));
        std::size_t nl;
        while ((nl = r.buffer.find('\n')) != std::string::npos) {
          std::istringstream line(r.buffer.substr(0, nl));
          line >> r.done >> r.total;
          r.buffer.erase(0, nl + 1);
        }
        continue;
      }
      if (got < 0 && errno == EINTR) continue;
      ::close(r.fd);
      int wstatus = 0;
      while (::waitpid(r.pid, &wstatus, 0) < 0 && errno == EINTR) {
      }
      ok[r.job] = WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == 0;
      ++finished;
      if (config.progress) {
        if (tty) log << "\r\033[K";
        log << "[" << clock_text(elapsed()) << "] " << plan[r.job].name << (ok[r.job] ? " done" : " FAILED") << "\n";
      }
      running.erase(running.begin() + static_cast<std::ptrdiff_t>(i));
      status(true);
    }
    status(false);
    if (service && !service->running()) {
      log << "punctual-experiments: punctual-service exited early (code " << service->stop() << "); see "
          << (runs / "service.log").string() << "\n";
      service.reset();
    }
  }
  if (service) {
    const int code = service->stop();
    if (code != 0) {
      log << "punctual-experiments: punctual-service stopped with code " << code << "; see "
          << (runs / "service.log").string() << "\n";
    }
  }
  if (tty && config.progress) log << "\r\033[K";
  {
    std::ofstream f(runs / "run.info");
    f << "wall_s " << elapsed() << "\nparallel " << config.parallel << "\nseed " << config.seed << "\nquick "
      << (config.quick ? 1 : 0) << "\n";
  }
  return write_from_runs(config, plan, runs, ok, elapsed(), config.parallel, log);
}

int write_from_runs(const ExperimentsConfig& config, const std::vector<JobSpec>& plan, const fs::path& runs,
                    const std::vector<bool>& ok, double wall_s, std::size_t parallel, std::ostream& log) {
  const fs::path out(config.out_dir);
  RunInfo info;
  info.seed = config.seed;
  info.quick = config.quick;
  info.parallel = parallel;
  info.command = config.command;
  std::vector<ExperimentRow> rows;
  bool all_ok = true;
  for (std::size_t i = 0; i < plan.size(); ++i) {
    if (!ok[i]) {
      all_ok = false;
      continue;
    }
    std::ifstream csv(runs / (stem(plan[i]) + ".csv"));
    if (!csv) throw std::invalid_argument("no rows for run " + stem(plan[i]) + " in " + runs.string());
    std::vector<ExperimentRow> part = read_csv(csv);
    std::vector<ExperimentRow>& into = plan[i].full_stack ? info.full_stack_rows : rows;
    into.insert(into.end(), part.begin(), part.end());
    info.jobs.emplace_back(plan[i], read_summary(runs / (stem(plan[i]) + ".summary")));
  }
  if (!all_ok) {
    log << "punctual-experiments: some runs failed; no report written\n";
    return 1;
  }
  info.wall_s = wall_s;
  write_report(out.string(), rows, info, log);
  log << "punctual-experiments: " << rows.size() << " tasks in " << clock_text(info.wall_s) << " (m:s); report in "
      << (out / "report.md").string() << "\n";
  log << "regenerate with: " << config.command << "\n";
  return 0;
}


namespace {

/// The calibrated preset with the fitted components off: what the base runs drive with.
sim::DriveNoise base_noise() {
  sim::DriveNoise n = *sim::noise_preset("calibrated");
  n.start_delay_mean_s = n.start_delay_sd_s = 0.0;
  n.task_speed_sd = n.leg_speed_sd = n.payload_sd = 0.0;
  n.robot_speed_mean = 1.0;  // fitted too: the surrogate applies it
  return n;
}

std::string f2(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

std::string f4(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4f", v);
  return buf;
}

double stddev_of(const std::vector<double>& v) {
  if (v.size() < 2) return 0.0;
  double m = 0.0;
  for (double x : v) m += x;
  m /= static_cast<double>(v.size());
  double s = 0.0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

CalibrationGrid coarse_grid(bool with_delay) {
  CalibrationGrid g;
  for (int i = 0; i <= 15; ++i) g.start_delay_sd_s.push_back(0.2 * i);
  if (!with_delay) g.start_delay_sd_s = {0.0};
  g.start_delay_mean_ratio = {0.0, 1.0, 2.0, 3.0};
  for (int i = 0; i <= 8; ++i) g.task_speed_sd.push_back(0.003 * i);
  for (int i = 0; i <= 8; ++i) g.leg_speed_sd.push_back(0.003 * i);
  for (int i = 0; i <= 6; ++i) g.payload_sd.push_back(0.004 * i);
  return g;
}

void write_fit_table(std::ostream& md, const CalibrationFit& fit, const std::vector<TableThreeRow>& targets) {
  md << "| config | time | fit min | fit mean | fit max | paper min | paper mean | paper max | Δ(mean − min) | Δ(max − mean) |\n"
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (std::size_t i = 0; i < targets.size(); ++i) {
    auto row = [&](const char* what, const TimeRange& o, const TimeRange& p) {
      md << "| " << targets[i].config << " | " << what << " | " << f2(o.min_s) << " | " << f2(o.mean_s) << " | "
         << f2(o.max_s) << " | " << f2(p.min_s) << " | " << f2(p.mean_s) << " | " << f2(p.max_s) << " | "
         << f2((o.mean_s - o.min_s) - (p.mean_s - p.min_s)) << " | " << f2((o.max_s - o.mean_s) - (p.max_s - p.mean_s))
         << " |\n";
    };
    row("PT", fit.per_config[i].pt, targets[i].pt);
    row("TT", fit.per_config[i].tt, targets[i].tt);
  }
  md << "\n";
}

}  // namespace

int run_calibration(const ExperimentsConfig& config, std::ostream& log) {
  if (config.out_dir.empty()) throw std::invalid_argument("out: must be given");
  if (config.calibrate_tasks < 10) throw std::invalid_argument("calibrate_tasks: must be >= 10");
  const auto started = std::chrono::steady_clock::now();
  const fs::path out(config.out_dir);
  const fs::path runs = out / "runs-calibrate";
  std::error_code ec;
  fs::create_directories(runs, ec);
  if (ec) throw std::invalid_argument("out: cannot create '" + runs.string() + "': " + ec.message());
  const std::vector<TableThreeRow>& targets = paper_table_three();
  std::vector<JobSpec> jobs;
  for (const TableThreeRow& t : targets) {
    JobSpec j;
    j.name = "calibrate-base-" + t.config;
    j.experiment = "calibrate";
    j.config = t.config;
    j.scenario = t.config;
    j.seed = sim::mix_seed(config.seed, sim::hash_name(j.name));
    j.history_capacity = 100000;
    j.min_history = 100000;  // never predicts: only the times are wanted
    j.learn_tasks = config.calibrate_tasks;
    j.phases = {{"predict", 1, std::nullopt}};
    j.noise = base_noise();
    jobs.push_back(j);
  }
  log << "punctual-experiments --calibrate: " << jobs.size() << " base runs of " << config.calibrate_tasks
      << " tasks, " << config.parallel << " at a time\n";
  // Each base run in its own process, as the evaluation's runs.
  std::vector<std::pair<pid_t, std::size_t>> running;
  std::vector<bool> ok(jobs.size(), false);
  std::size_t next = 0;
  while (next < jobs.size() || !running.empty()) {
    while (running.size() < config.parallel && next < jobs.size()) {
      const int devnull = ::open("/dev/null", O_WRONLY);
      log.flush();
      const pid_t pid = ::fork();
      if (pid < 0) throw std::runtime_error("fork() failed");
      if (pid == 0) worker(jobs[next], runs, devnull, std::nullopt);
      ::close(devnull);
      running.emplace_back(pid, next++);
    }
    int status = 0;
    const pid_t done = ::wait(&status);
    if (done < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error("wait() failed");
    }
    for (std::size_t i = 0; i < running.size(); ++i) {
      if (running[i].first != done) continue;
      ok[running[i].second] = WIFEXITED(status) && WEXITSTATUS(status) == 0;
      log << "  " << jobs[running[i].second].name << (ok[running[i].second] ? " done" : " FAILED") << "\n";
      running.erase(running.begin() + static_cast<std::ptrdiff_t>(i));
      break;
    }
  }
  if (std::find(ok.begin(), ok.end(), false) != ok.end()) {
    log << "punctual-experiments --calibrate: a base run failed\n";
    return 1;
  }
  std::vector<std::vector<BaseTask>> bases;
  std::vector<double> base_pt_sd, base_rt_sd;
  double cpu_s = 0.0;
  for (const JobSpec& j : jobs) {
    std::ifstream csv(runs / (j.name + ".csv"));
    std::vector<BaseTask> base;
    std::vector<double> pt, rt;
    for (const ExperimentRow& r : read_csv(csv)) {
      if (r.end != "completed") continue;
      base.push_back({r.pt_s, r.tt_s - r.pt_s});
      pt.push_back(r.pt_s);
      rt.push_back(r.tt_s - r.pt_s);
    }
    bases.push_back(base);
    base_pt_sd.push_back(stddev_of(pt));
    base_rt_sd.push_back(stddev_of(rt));
    cpu_s += read_summary(runs / (j.name + ".summary")).cpu_s;
  }
  const std::uint64_t fit_seed = sim::mix_seed(config.seed, sim::hash_name("calibration-fit"));
  constexpr std::size_t kBlocks = 30;
  constexpr std::size_t kBlock = 100;  // Table III: 100 runs per configuration
  const CalibrationFit full = fit_noise(bases, targets, coarse_grid(true), fit_seed, kBlocks, kBlock);
  const CalibrationFit speed_only = fit_noise(bases, targets, coarse_grid(false), fit_seed, kBlocks, kBlock);
  const sim::DriveNoise preset = *sim::noise_preset("calibrated");
  std::vector<TimeStats> at_preset;
  for (std::size_t i = 0; i < bases.size(); ++i) {
    at_preset.push_back(surrogate_stats(bases[i],
                                        {preset.start_delay_sd_s, preset.start_delay_mean_s, preset.task_speed_sd, preset.leg_speed_sd, preset.payload_sd,
                                         preset.robot_speed_mean},
                                        sim::mix_seed(fit_seed, i), kBlocks, kBlock));
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();

  std::ofstream md(out / "calibration.md");
  md << "# Calibration of the drive noise to the paper's Table III\n\n"
     << "Written by `punctual-experiments --calibrate --out " << config.out_dir << " --seed " << config.seed
     << " --calibrate-tasks " << config.calibrate_tasks << "` (" << f2(wall_s) << " s wall, " << f2(cpu_s)
     << " s CPU of simulation). The correct-prediction rates play no part in it.\n\n"
     << "1. **Base runs.** Each paper room (C1–C3) runs " << config.calibrate_tasks
     << " tasks with the calibrated preset's fixed components on (slip and jitter as in the legacy preset, a "
        "battery drift of " << preset.drift_per_h << "/h over " << preset.shift_h
     << " h shifts) and the fitted ones off. Table III has one robot: no per-robot factor.\n"
     << "2. **Surrogate.** For candidate sizes of the fitted components, each base task gets fresh draws of them "
        "as the robot draws them (NoiseModel, DiffDrive): its outbound driving time is divided by task × leg factor, "
        "its return by task × leg × payload factor, and a start delay, N(mean, s.d.) cut at 0, is added to PT. Min, mean and "
        "max are taken over blocks of 100 tasks (Table III's runs per configuration), averaged over "
     << kBlocks << " blocks; every candidate sees the same draws.\n"
     << "3. **Fit.** A grid over the sizes (start delay s.d. 0–3 s with its mean 0, 1, 2 or 3 s.d., task and leg factor s.d. 0–0.024, payload s.d. "
        "0–0.024), then a finer grid around the best point, minimising the RMS of the spread residuals: "
        "(mean − min) and (max − mean) of PT and TT against the paper's, 12 numbers; then the paper robot's own "
        "persistent factor (robot_speed_mean, 0.90–1.10) that brings the 6 means closest (the start delay adds its "
        "mean to PT and TT; the rooms were sized with the legacy robot).\n"
     << "4. **Check.** The calibrated preset in `sim_fleet/src/Scenario.cpp` takes the fitted sizes; the "
        "evaluation's `static-cal` runs then simulate them for real, and the report compares those runs with "
        "Table III.\n\n";
  md << "## Base runs\n\n| config | tasks | PT s.d. s | return leg s.d. s |\n|---|---:|---:|---:|\n";
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    md << "| " << targets[i].config << " | " << bases[i].size() << " | " << f2(base_pt_sd[i]) << " | "
       << f2(base_rt_sd[i]) << " |\n";
  }
  md << "\n## Fit with every component\n\n"
     << "start_delay_sd_s " << f2(full.sizes.start_delay_sd_s) << ", start_delay_mean_s "
     << f2(full.sizes.start_delay_mean_s) << ", task_speed_sd " << f4(full.sizes.task_speed_sd)
     << ", leg_speed_sd " << f4(full.sizes.leg_speed_sd) << ", payload_sd " << f4(full.sizes.payload_sd)
     << ", robot_speed_mean " << f4(full.sizes.robot_speed_mean) << "; RMS of the spread residuals " << f2(full.rms_s)
     << " s, of the mean residuals " << f2(full.mean_rms_s) << " s (" << full.evaluated << " grid points).\n\n";
  write_fit_table(md, full, targets);
  md << "## Fit with the speed factors only (no start delay)\n\n"
     << "task_speed_sd " << f4(speed_only.sizes.task_speed_sd) << ", leg_speed_sd " << f4(speed_only.sizes.leg_speed_sd)
     << ", payload_sd " << f4(speed_only.sizes.payload_sd) << ", robot_speed_mean " << f4(speed_only.sizes.robot_speed_mean)
     << "; RMS " << f2(speed_only.rms_s) << " s (means " << f2(speed_only.mean_rms_s)
     << " s). A speed factor stretches the return leg (about 1.4 times the outbound one) at least as much as PT, so "
        "TT's spread can never come close to PT's as it does in Table III; only a component of PT alone (the wait "
        "before moving off) can give that.\n\n";
  write_fit_table(md, speed_only, targets);
  CalibrationFit preset_fit;
  preset_fit.per_config = at_preset;
  md << "## The preset as committed\n\n"
     << "`calibrated`: start_delay_sd_s " << f2(preset.start_delay_sd_s) << ", start_delay_mean_s "
     << f2(preset.start_delay_mean_s) << ", task_speed_sd " << f4(preset.task_speed_sd)
     << ", leg_speed_sd " << f4(preset.leg_speed_sd) << ", payload_sd " << f4(preset.payload_sd)
     << ", robot_speed_mean " << f4(preset.robot_speed_mean) << " (the fit above, rounded); surrogate RMS "
     << f2(spread_rms(at_preset, targets)) << " s, means " << f2(mean_rms(at_preset, targets)) << " s.\n\n";
  write_fit_table(md, preset_fit, targets);
  md.close();
  std::ofstream csv(out / "calibration.csv");
  csv << "fit,start_delay_sd_s,start_delay_mean_s,task_speed_sd,leg_speed_sd,payload_sd,robot_speed_mean,spread_rms_s,mean_rms_s\n";
  auto csv_row = [&csv](const char* name, const NoiseSizes& z, double spread, double mean) {
    csv << name << "," << z.start_delay_sd_s << "," << z.start_delay_mean_s << "," << z.task_speed_sd << "," << z.leg_speed_sd
        << "," << z.payload_sd << "," << z.robot_speed_mean << "," << spread << "," << mean << "\n";
  };
  csv_row("full", full.sizes, full.rms_s, full.mean_rms_s);
  csv_row("speed_only", speed_only.sizes, speed_only.rms_s, speed_only.mean_rms_s);
  csv_row("preset",
          {preset.start_delay_sd_s, preset.start_delay_mean_s, preset.task_speed_sd, preset.leg_speed_sd, preset.payload_sd,
           preset.robot_speed_mean},
          spread_rms(at_preset, targets), mean_rms(at_preset, targets));
  log << "punctual-experiments --calibrate: fit start_delay_sd_s " << f2(full.sizes.start_delay_sd_s) << " start_delay_mean_s "
      << f2(full.sizes.start_delay_mean_s) << " task_speed_sd "
      << f4(full.sizes.task_speed_sd) << " leg_speed_sd " << f4(full.sizes.leg_speed_sd) << " payload_sd "
      << f4(full.sizes.payload_sd) << " robot_speed_mean " << f4(full.sizes.robot_speed_mean) << " (RMS " << f2(full.rms_s) << " s; speed factors only: RMS " << f2(speed_only.rms_s)
      << " s); written to " << (out / "calibration.md").string() << "\n";
  return 0;
}

}  // namespace punctual::experiments
