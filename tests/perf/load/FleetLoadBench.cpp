// punctual-bench-load: one punctual-service process holding a fleet in steady state.
//
// N fake robots (DdsAgentEventWriter, the real agent topics and QoS, spread over a few agent
// participants in this process; not the simulator) each run tasks of 10-40 s in a loop:
// TaskStarted, progress at 10 Hz on the way out, GoalReached at half the task, progress at
// 10 Hz on the way back, TaskFinished, the next task at once. Robots start spread over the
// warm-up and their 10 Hz slots are spread over each 100 ms, so the load is steady, not a
// burst. The service is the real executable on a PostgreSQL database made for the run
// (through the PG* variables; dropped at the end), its output read here.
//
// Measured over the window after the warm-up, per task: goal -> prediction (GoalReached
// written -> Prediction received here); beside it, in the same run and under the same load,
// the bare Fast DDS ping of BarePing.hpp (a Prediction sample through plain DataWriter /
// DataReader listeners, ping -> echo -> pong: two hops like goal -> prediction), on a domain
// of its own. Also the service's CPU (utime + stime from /proc/<pid>/stat) and RSS (VmRSS)
// over the window, predictions missing (goals without a prediction 5 s after the load
// stopped), tasks finished against rows in PostgreSQL, the host's UDP receive-buffer drops
// (/proc/net/snmp RcvbufErrors, host-wide: other processes' too), this bench's own CPU (the
// fleet shares the cores with the service) and the load average. The service's config,
// journal and log are in a temporary folder, removed after the run.
//
// Usage: punctual-bench-load [--robots N] [--duration S] [--warmup S] [--routes R]
//                            [--early-warnings on|off] [--agents K] [--domain D]
//                            [--service PATH] [--profiles FILE] [--ping-hz H]
//                            [--task-min S] [--task-max S] [--seed N] [--check]
// --check (the smoke test of tests/run.sh): exit 2 unless every goal got its prediction and
// every finished task is in PostgreSQL. Exit 77 (skipped) when PostgreSQL cannot be reached
// and PUNCTUAL_REQUIRE_PG is not 1.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <optional>
#include <queue>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <libpq-fe.h>

#include <punctual/dds/DdsAgentEvents.hpp>
#include <punctual/dds/DdsDispatcher.hpp>
#include <punctual/dds/DdsServiceOutput.hpp>

#include "BarePing.hpp"
#include "BenchSupport.hpp"

namespace {

using punctual::bench::Clock;
using Seconds = std::chrono::duration<double>;

constexpr const char* kEnvironment = "bench-load";
constexpr std::chrono::milliseconds kProgressPeriod{100};  // 10 Hz

struct Options {
  int robots = 10;
  double duration_s = 60.0;
  double warmup_s = 10.0;
  int routes = 20;
  bool early_warnings = false;
  int agents = 0;  // 0: one agent participant per 500 robots, at least 1, at most 6
  int domain = 150;
  std::string service = PUNCTUAL_SERVICE_BIN;
  std::string profiles = PUNCTUAL_QOS_FILE;
  double ping_hz = 50.0;
  double task_min_s = 10.0;
  double task_max_s = 40.0;
  unsigned seed = 1;
  bool check = false;
};

// PostgreSQL could not be reached: skip (77) unless PUNCTUAL_REQUIRE_PG=1.
class NoDatabase : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(arg + ": missing value");
      return argv[++i];
    };
    if (arg == "--robots") o.robots = std::stoi(value());
    else if (arg == "--duration") o.duration_s = std::stod(value());
    else if (arg == "--warmup") o.warmup_s = std::stod(value());
    else if (arg == "--routes") o.routes = std::stoi(value());
    else if (arg == "--early-warnings") {
      const std::string v = value();
      if (v != "on" && v != "off") throw std::invalid_argument("--early-warnings: on or off");
      o.early_warnings = v == "on";
    } else if (arg == "--agents") o.agents = std::stoi(value());
    else if (arg == "--domain") o.domain = std::stoi(value());
    else if (arg == "--service") o.service = value();
    else if (arg == "--profiles") o.profiles = value();
    else if (arg == "--ping-hz") o.ping_hz = std::stod(value());
    else if (arg == "--task-min") o.task_min_s = std::stod(value());
    else if (arg == "--task-max") o.task_max_s = std::stod(value());
    else if (arg == "--seed") o.seed = static_cast<unsigned>(std::stoul(value()));
    else if (arg == "--check") o.check = true;
    else throw std::invalid_argument("unknown argument " + arg);
  }
  if (o.robots < 1 || o.robots > 5000) throw std::invalid_argument("--robots: 1..5000 (max_instances)");
  if (o.duration_s <= 0) throw std::invalid_argument("--duration: must be > 0 s");
  if (o.warmup_s < 0) throw std::invalid_argument("--warmup: must be >= 0 s");
  if (o.routes < 1) throw std::invalid_argument("--routes: must be >= 1");
  if (o.domain < 0 || o.domain > 231) throw std::invalid_argument("--domain: must be 0..231");
  if (o.ping_hz <= 0) throw std::invalid_argument("--ping-hz: must be > 0");
  if (o.task_min_s <= 0 || o.task_max_s < o.task_min_s) {
    throw std::invalid_argument("--task-min/--task-max: 0 < min <= max");
  }
  if (o.agents == 0) o.agents = std::clamp(o.robots / 500, 1, 6);
  if (o.agents < 1) throw std::invalid_argument("--agents: must be >= 1");
  if (!std::filesystem::exists(o.service)) {
    throw std::invalid_argument("--service: no executable at '" + o.service + "'");
  }
  return o;
}

// A robot's speed, m/s: the 30 m route over the leg's time, at most 5 m/s (short tasks of a
// smoke run would otherwise be refused as implausible, above 20 m/s).
double speed(double mps) { return std::min(mps, 5.0); }

double epoch_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// ---- PostgreSQL ------------------------------------------------------------------------

PGconn* connect_pg(const std::string& conninfo) {
  PGconn* c = PQconnectdb(conninfo.c_str());
  if (PQstatus(c) != CONNECTION_OK) {
    const std::string why = PQerrorMessage(c);
    PQfinish(c);
    throw std::runtime_error("PostgreSQL: " + why);
  }
  return c;
}

std::string query_one(const std::string& conninfo, const std::string& sql) {
  PGconn* c = connect_pg(conninfo);
  PGresult* r = PQexec(c, sql.c_str());
  std::string out;
  const bool ok = PQresultStatus(r) == PGRES_TUPLES_OK || PQresultStatus(r) == PGRES_COMMAND_OK;
  const std::string why = PQerrorMessage(c);
  if (ok && PQresultStatus(r) == PGRES_TUPLES_OK && PQntuples(r) > 0) out = PQgetvalue(r, 0, 0);
  PQclear(r);
  PQfinish(c);
  if (!ok) throw std::runtime_error("PostgreSQL: " + why + " (" + sql + ")");
  return out;
}

class BenchDatabase {
 public:
  BenchDatabase() : name_("punctual_bench_load_" + std::to_string(::getpid())) {
    PGconn* c = PQconnectdb("");
    const bool up = PQstatus(c) == CONNECTION_OK;
    const std::string why = PQerrorMessage(c);
    PQfinish(c);
    if (!up) throw NoDatabase("PostgreSQL (PG* variables): " + why);
    query_one("", "CREATE DATABASE " + name_);
  }
  ~BenchDatabase() {
    try {
      query_one("", "DROP DATABASE IF EXISTS " + name_ + " WITH (FORCE)");
    } catch (const std::exception& e) {
      std::fprintf(stderr, "punctual-bench-load: %s\n", e.what());
    }
  }
  BenchDatabase(const BenchDatabase&) = delete;
  BenchDatabase& operator=(const BenchDatabase&) = delete;
  const std::string& name() const { return name_; }
  std::string conninfo() const { return "dbname=" + name_; }

 private:
  std::string name_;
};

// ---- the service process ---------------------------------------------------------------

struct ProcSample {
  double cpu_s = 0.0;   ///< utime + stime, seconds
  double rss_mb = 0.0;  ///< VmRSS, MiB
  double switches = 0;  ///< context switches of all its threads, voluntary and not
};

ProcSample sample_proc(pid_t pid) {
  ProcSample s;
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  const auto close = text.rfind(')');
  if (close != std::string::npos) {
    std::istringstream rest(text.substr(close + 2));
    std::string field;
    unsigned long long utime = 0;
    unsigned long long stime = 0;
    // Fields after the name: state(3) ... utime(14) stime(15).
    for (int i = 3; i <= 15 && rest >> field; ++i) {
      if (i == 14) utime = std::stoull(field);
      if (i == 15) stime = std::stoull(field);
    }
    s.cpu_s = static_cast<double>(utime + stime) / static_cast<double>(::sysconf(_SC_CLK_TCK));
  }
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) s.rss_mb = std::stod(line.substr(6)) / 1024.0;
  }
  std::error_code ec;
  const std::filesystem::path tasks = "/proc/" + std::to_string(pid) + "/task";
  for (const auto& task : std::filesystem::directory_iterator(tasks, ec)) {
    std::ifstream thread_status(task.path() / "status");
    while (std::getline(thread_status, line)) {
      if (line.rfind("voluntary_ctxt_switches:", 0) == 0) s.switches += std::stod(line.substr(24));
      if (line.rfind("nonvoluntary_ctxt_switches:", 0) == 0) s.switches += std::stod(line.substr(27));
    }
  }
  return s;
}

// A TCP port free on 127.0.0.1 now (for the service's metrics endpoint); 0 when none.
int free_tcp_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return 0;
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof(a);
  int port = 0;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) == 0) {
    port = ntohs(a.sin_port);
  }
  ::close(fd);
  return port;
}

// The events the service's engine handled so far: the sum of punctual_events_received_total
// on its /metrics endpoint at 127.0.0.1:`port`; -1 when it cannot be read.
double events_received(int port) {
  if (port <= 0) return -1.0;
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return -1.0;
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  std::string body;
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) == 0) {
    const std::string request = "GET /metrics HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n";
    if (::send(fd, request.data(), request.size(), 0) == static_cast<ssize_t>(request.size())) {
      char buffer[65536];
      for (;;) {
        const ssize_t n = ::recv(fd, buffer, sizeof(buffer), 0);
        if (n <= 0) break;
        body.append(buffer, static_cast<std::size_t>(n));
      }
    }
  }
  ::close(fd);
  double total = -1.0;
  std::istringstream lines(body);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.rfind("punctual_events_received_total", 0) != 0) continue;
    const std::size_t space = line.rfind(' ');
    if (space == std::string::npos) continue;
    total = std::max(total, 0.0) + std::stod(line.substr(space + 1));
  }
  return total;
}

// Host-wide UDP receive-buffer drops so far (/proc/net/snmp, Udp: RcvbufErrors).
long long udp_rcvbuf_errors() {
  std::ifstream snmp("/proc/net/snmp");
  std::string header;
  std::string values;
  std::string line;
  while (std::getline(snmp, line)) {
    if (line.rfind("Udp:", 0) != 0) continue;
    if (header.empty()) {
      header = line;
    } else {
      values = line;
      break;
    }
  }
  std::istringstream h(header);
  std::istringstream v(values);
  std::string name;
  std::string value;
  while (h >> name && v >> value) {
    if (name == "RcvbufErrors") return std::stoll(value);
  }
  return -1;
}

std::string load_average() {
  std::ifstream in("/proc/loadavg");
  std::string a;
  std::string b;
  std::string c;
  in >> a >> b >> c;
  return a + " " + b + " " + c;
}

class ServiceProcess {
 public:
  ServiceProcess(const std::string& binary, const std::string& config, const std::string& log) {
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd >= 0) {
        ::dup2(fd, 1);
        ::dup2(fd, 2);
      }
      ::execl(binary.c_str(), binary.c_str(), "--config", config.c_str(), static_cast<char*>(nullptr));
      std::_Exit(127);
    }
  }
  ~ServiceProcess() { stop(); }
  ServiceProcess(const ServiceProcess&) = delete;
  ServiceProcess& operator=(const ServiceProcess&) = delete;

  pid_t pid() const { return pid_; }
  bool alive() const { return pid_ > 0 && ::waitpid(pid_, nullptr, WNOHANG) == 0; }
  // SIGTERM, then SIGKILL after 20 s.
  void stop() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGTERM);
    for (int i = 0; i < 200; ++i) {
      if (::waitpid(pid_, nullptr, WNOHANG) == pid_) {
        pid_ = -1;
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }

 private:
  pid_t pid_ = -1;
};

std::string service_config(const Options& o, const std::string& conninfo,
                           const std::string& partition, const std::string& journal,
                           int metrics_port) {
  std::ostringstream y;
  if (metrics_port > 0) y << "metrics:\n  listen: \"127.0.0.1:" << metrics_port << "\"\n";
  y << "database:\n  conninfo: \"" << conninfo << "\"\n  start_wait_s: 10\n"
    << "store:\n  journal_dir: \"" << journal << "\"\n"
    << "dds:\n  domain_id: " << o.domain << "\n  profiles_file: \""
    << std::filesystem::absolute(o.profiles).string() << "\"\n"
    << "  participant_profile: punctual_participant_local\n  partition: " << partition
    << "\n  name: punctual-service-bench-load\n"
    << "early_warning:\n  enabled: " << (o.early_warnings ? "true" : "false") << "\n"
    << "logging:\n  level: warn\n"
    << "environments:\n  - id: " << kEnvironment
    << "\n    history_capacity: 1000\n    history_capacity_scope: route\n";
  return y.str();
}

// ---- the fleet -------------------------------------------------------------------------

punctual::RouteKey route(int r) {
  punctual::RouteKey k;
  k.environment = kEnvironment;
  k.home = punctual::Station{"dock-" + std::to_string(r), punctual::Point{0.0, 3.0 * r}};
  k.goal = punctual::Station{"shelf-" + std::to_string(r), punctual::Point{30.0, 3.0 * r}};
  return k;
}

// What the run records, shared by the agent threads and the prediction reader.
struct Record {
  std::mutex mutex;
  std::unordered_map<std::string, Clock::time_point> goal_at;  ///< task -> GoalReached written
  std::unordered_map<std::string, bool> measured;              ///< task -> goal in the window
  std::vector<double> latency_ms;                              ///< goals in the window
  std::size_t predictions = 0;
  std::size_t predictions_in_window = 0;
  std::size_t learning = 0;
  std::size_t early_warnings = 0;
  std::atomic<std::size_t> started{0};
  std::atomic<std::size_t> goals{0};
  std::atomic<std::size_t> goals_in_window{0};
  std::atomic<std::size_t> finished{0};
  std::atomic<std::size_t> progress{0};
  std::atomic<std::size_t> write_errors{0};
};

struct Robot {
  std::string id;
  int route = 0;
  int task = 0;
  std::string task_id;
  double duration_s = 0.0;
  Clock::duration offset{};    ///< its first start after the fleet's start
  Clock::time_point start_at;  ///< the first task's start; then the task's start
  double started_epoch_s = 0.0;
  enum class Phase { Idle, Outbound, Return } phase = Phase::Idle;
};

// One agent participant and the thread that drives its robots.
class Agent {
 public:
  Agent(const Options& o, const std::string& partition, int index, std::vector<Robot> robots,
        Record& record, std::atomic<bool>& stop)
      : participant_(punctual::bench::participant_config(o.domain, o.profiles,
                                                         "bench_load_agent_" + std::to_string(index),
                                                         partition)),
        writer_(participant_, writer_options()),
        robots_(std::move(robots)),
        record_(record),
        stop_(stop),
        rng_(o.seed * 7919u + static_cast<unsigned>(index)),
        task_(o.task_min_s, o.task_max_s) {}

  // A writer for many robots (a gateway): without the per-robot ordering wait, which would
  // make every robot's event wait for the acknowledgement of the other robots' ones.
  static punctual::AgentWriterOptions writer_options() {
    punctual::AgentWriterOptions w;
    w.ordered = false;
    return w;
  }

  bool wait_matched(std::chrono::milliseconds timeout) { return writer_.wait_for_readers(1, timeout); }

  /// Starts the robots from `t0` on (each at its offset); goals from `window` on are measured.
  void start(Clock::time_point t0, Clock::time_point window) {
    for (Robot& r : robots_) r.start_at = t0 + r.offset;
    window_start_ = window;
    thread_ = std::thread([this] { run(); });
  }
  void join() {
    if (thread_.joinable()) thread_.join();
  }

 private:
  using Slot = std::pair<Clock::time_point, std::size_t>;  // due, robot index

  void run() {
    std::priority_queue<Slot, std::vector<Slot>, std::greater<Slot>> due;
    for (std::size_t i = 0; i < robots_.size(); ++i) due.emplace(robots_[i].start_at, i);
    while (!stop_.load() && !due.empty()) {
      const auto [at, i] = due.top();
      if (at > Clock::now()) {
        std::this_thread::sleep_until(std::min(at, Clock::now() + std::chrono::milliseconds(20)));
        continue;
      }
      due.pop();
      try {
        step(robots_[i]);
      } catch (const std::exception& e) {
        if (record_.write_errors.fetch_add(1) < 5) std::fprintf(stderr, "write: %s\n", e.what());
      }
      due.emplace(at + kProgressPeriod, i);
    }
  }

  void begin_task(Robot& r) {
    r.task_id = r.id + "-t" + std::to_string(r.task++);
    r.duration_s = task_(rng_);
    r.start_at = Clock::now();
    r.started_epoch_s = epoch_s();
    punctual::TaskStarted s;
    s.task_id = r.task_id;
    s.robot_id = r.id;
    s.route = route(r.route);
    s.deadline_s = r.duration_s * 1.25;
    s.started_at_s = r.started_epoch_s;
    writer_.on_task_started(s);
    ++record_.started;
    r.phase = Robot::Phase::Outbound;
  }

  void step(Robot& r) {
    if (r.phase == Robot::Phase::Idle) begin_task(r);
    const double elapsed = Seconds(Clock::now() - r.start_at).count();
    const double half = r.duration_s / 2.0;
    if (r.phase == Robot::Phase::Outbound && elapsed >= half) {
      punctual::GoalReached g;
      g.task_id = r.task_id;
      g.robot_id = r.id;
      g.cet_s = elapsed;
      g.mean_velocity_outbound_mps = speed(30.0 / half);
      const auto at = Clock::now();
      const bool in_window = at >= window_start_;
      {
        std::lock_guard<std::mutex> lock(record_.mutex);
        record_.goal_at[r.task_id] = at;
        record_.measured[r.task_id] = in_window;
      }
      writer_.on_goal_reached(g);
      ++record_.goals;
      if (in_window) ++record_.goals_in_window;
      r.phase = Robot::Phase::Return;
    } else if (r.phase == Robot::Phase::Return && elapsed >= r.duration_s) {
      punctual::TaskFinished f;
      f.task_id = r.task_id;
      f.robot_id = r.id;
      f.partial_time_s = half;
      f.total_time_s = elapsed;
      f.mean_velocity_mps = speed(60.0 / elapsed);
      writer_.on_task_finished(f);
      ++record_.finished;
      begin_task(r);
      return;  // this slot went to the finish and the next start
    }
    const double now_s = Seconds(Clock::now() - r.start_at).count();
    const bool out = r.phase == Robot::Phase::Outbound;
    const double share = std::clamp(out ? now_s / half : (now_s - half) / half, 0.0, 1.0);
    punctual::TaskProgress p;
    p.task_id = r.task_id;
    p.robot_id = r.id;
    p.pose = punctual::Point{out ? 30.0 * share : 30.0 * (1.0 - share), 3.0 * r.route};
    p.velocity_mps = speed(30.0 / half);
    p.leg = out ? punctual::Leg::Outbound : punctual::Leg::Return;
    p.elapsed_s = now_s;
    p.leg_progress = share;
    writer_.on_progress(p);
    ++record_.progress;
  }

  punctual::DdsParticipant participant_;
  punctual::DdsAgentEventWriter writer_;
  std::vector<Robot> robots_;
  Record& record_;
  Clock::time_point window_start_;
  std::atomic<bool>& stop_;
  std::mt19937 rng_;
  std::uniform_real_distribution<double> task_;
  std::thread thread_;
};

// ---- the bare ping under the same load -------------------------------------------------

struct PingResult {
  std::vector<double> rtt_ms;
  int lost = 0;
};

void ping_loop(punctual::bench::Bare& bare, punctual::bench::EchoLatch& latch, double hz,
               Clock::time_point from, const std::atomic<bool>& stop, PingResult& out) {
  std::uint64_t seq = 1;
  const auto period = std::chrono::duration_cast<Clock::duration>(Seconds(1.0 / hz));
  auto next = Clock::now();
  while (!stop.load()) {
    next += period;
    const auto us = punctual::bench::one_way([&](std::uint64_t s) { bare.ping(s); }, latch, seq++);
    if (Clock::now() >= from) {
      if (us) {
        out.rtt_ms.push_back(*us * 2.0 / 1000.0);
      } else {
        ++out.lost;
      }
    }
    std::this_thread::sleep_until(std::max(next, Clock::now()));
  }
}

void print_latency(const char* name, const std::vector<double>& ms, std::size_t lost) {
  using punctual::bench::percentile;
  if (ms.empty()) {
    std::printf("%-32s no samples (lost %zu)\n", name, lost);
    return;
  }
  std::printf("%-32s %8zu %9.3f %9.3f %9.3f %9.3f %6zu\n", name, ms.size(), percentile(ms, 0.5),
              percentile(ms, 0.99), *std::max_element(ms.begin(), ms.end()),
              percentile(ms, 0.999), lost);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Options o = parse(argc, argv);
    std::signal(SIGPIPE, SIG_IGN);
    const std::string tag = std::to_string(::getpid());
    const std::string partition = "bench_load_" + tag;
    const std::filesystem::path dir =
        std::filesystem::temp_directory_path() / ("punctual-bench-load-" + tag);
    std::filesystem::create_directories(dir / "journal");

    BenchDatabase database;
    const std::string config_file = (dir / "service.yaml").string();
    const int metrics_port = free_tcp_port();
    {
      std::ofstream out(config_file);
      out << service_config(o, database.conninfo(), partition, (dir / "journal").string(),
                            metrics_port);
    }
    const std::string log_file = (dir / "service.log").string();
    std::printf("punctual-bench-load: %d robots at 10 Hz, tasks %.0f-%.0f s in a loop, %d routes, "
                "early warnings %s, %d agent participant(s); %.0f s warm-up + %.0f s measured; "
                "service %s on database %s (log %s); load average %s\n",
                o.robots, o.task_min_s, o.task_max_s, o.routes, o.early_warnings ? "on" : "off",
                o.agents, o.warmup_s, o.duration_s, o.service.c_str(), database.name().c_str(),
                log_file.c_str(), load_average().c_str());
    std::fflush(stdout);

    // The observer: the predictions (and early warnings), as a fleet manager would read them.
    Record record;
    punctual::DdsParticipant observer(punctual::bench::participant_config(
        o.domain, o.profiles, "bench_load_observer", partition));
    punctual::DdsDispatcher observe(punctual::DeliveryMode::Inline);
    punctual::ServiceOutputCallbacks callbacks;
    callbacks.on_prediction = [&record](const punctual::PredictionMessage& m) {
      const auto now = Clock::now();
      std::lock_guard<std::mutex> lock(record.mutex);
      auto it = record.goal_at.find(m.task_id);
      if (it == record.goal_at.end()) return;  // a repeat (TRANSIENT_LOCAL) or a stranger
      ++record.predictions;
      if (m.prediction.mode == punctual::Mode::Learning) ++record.learning;
      if (record.measured[m.task_id]) {
        ++record.predictions_in_window;
        record.latency_ms.push_back(std::chrono::duration<double, std::milli>(now - it->second).count());
      }
      record.goal_at.erase(it);
    };
    if (o.early_warnings) {  // the service has that writer only then
      callbacks.on_early_warning = [&record](const punctual::EarlyWarningMessage&) {
        std::lock_guard<std::mutex> lock(record.mutex);
        ++record.early_warnings;
      };
    }
    punctual::DdsServiceOutputReader outputs(observer, callbacks, observe);

    ServiceProcess service(o.service, config_file, log_file);

    // The fleet, its robots' first starts spread over the warm-up (or 1 s).
    const double spread_s = std::max(1.0, o.warmup_s);
    std::vector<std::vector<Robot>> split(static_cast<std::size_t>(o.agents));
    for (int i = 0; i < o.robots; ++i) {
      Robot r;
      r.id = "robot-" + std::to_string(i);
      r.route = i % o.routes;
      r.offset = std::chrono::duration_cast<Clock::duration>(Seconds(spread_s * i / o.robots));
      split[static_cast<std::size_t>(i % o.agents)].push_back(std::move(r));
    }
    std::atomic<bool> stop{false};
    std::vector<std::unique_ptr<Agent>> agents;
    const auto match_deadline = Clock::now() + std::chrono::seconds(60);
    // Wait for the service: its readers match the agents' writers, its prediction writer
    // our reader.
    for (int a = 0; a < o.agents; ++a) {
      agents.push_back(std::make_unique<Agent>(o, partition, a, std::move(split[static_cast<std::size_t>(a)]),
                                               record, stop));
    }
    for (auto& a : agents) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(match_deadline - Clock::now());
      if (!a->wait_matched(std::max(left, std::chrono::milliseconds(1)))) {
        throw std::runtime_error("the service's readers did not match the agents within 60 s "
                                 "(see " + log_file + ")");
      }
    }

    {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(match_deadline - Clock::now());
      if (!outputs.wait_for_writers(1, std::max(left, std::chrono::milliseconds(1)))) {
        throw std::runtime_error("the service's prediction writer did not match within 60 s");
      }
    }
    // The bare ping on a domain of its own, under the same load.
    punctual::bench::EchoLatch latch;
    const punctual::bench::Space ping_space{o.domain + 1, o.profiles, ""};
    auto bare = punctual::bench::build_with_retry<punctual::bench::Bare>(
        "bare ping", [&] { return std::make_unique<punctual::bench::Bare>(ping_space, "load_" + tag, latch); });

    std::printf("matched; fleet starting\n");
    std::fflush(stdout);
    const auto start = Clock::now();
    const auto window = start + std::chrono::duration_cast<Clock::duration>(Seconds(o.warmup_s));
    for (auto& a : agents) a->start(start, window);
    PingResult ping;
    std::atomic<bool> stop_ping{false};
    std::thread pinger([&] { ping_loop(*bare, latch, o.ping_hz, window, stop_ping, ping); });

    std::this_thread::sleep_until(window);
    const ProcSample p0 = sample_proc(service.pid());
    const ProcSample self0 = sample_proc(::getpid());
    const std::size_t progress0 = record.progress.load();
    const double events0 = events_received(metrics_port);
    const long long drops0 = udp_rcvbuf_errors();
    const auto w0 = Clock::now();
    const std::string load0 = load_average();
    const auto end = window + std::chrono::duration_cast<Clock::duration>(Seconds(o.duration_s));
    while (Clock::now() < end) {
      if (!service.alive()) throw std::runtime_error("the service died (see " + log_file + ")");
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    const ProcSample p1 = sample_proc(service.pid());
    const ProcSample self1 = sample_proc(::getpid());
    const std::size_t progress1 = record.progress.load();
    const double events1 = events_received(metrics_port);
    const long long drops1 = udp_rcvbuf_errors();
    const auto w1 = Clock::now();
    const std::string load1 = load_average();
    stop = true;
    for (auto& a : agents) a->join();
    stop_ping = true;
    pinger.join();

    // Predictions still on their way: at most 5 s.
    const auto settle = Clock::now() + std::chrono::seconds(5);
    for (;;) {
      {
        std::lock_guard<std::mutex> lock(record.mutex);
        if (record.goal_at.empty()) break;
      }
      if (Clock::now() >= settle) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    // Rows written behind: wait until the finished tasks are all in PostgreSQL (at most 20 s).
    const std::size_t finished = record.finished.load();
    std::size_t rows = 0;
    std::size_t history_rows = 0;
    const auto rows_deadline = Clock::now() + std::chrono::seconds(20);
    for (;;) {
      rows = std::stoul(query_one(database.conninfo(),
                                  "SELECT count(*) FROM tasks WHERE state = 'finished'"));
      if (rows >= finished || Clock::now() >= rows_deadline) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
    }
    history_rows = std::stoul(query_one(database.conninfo(), "SELECT count(*) FROM history"));

    const double window_s = Seconds(w1 - w0).count();
    std::size_t missing = 0;
    std::size_t missing_in_window = 0;
    std::vector<double> latency;
    std::size_t predictions = 0;
    std::size_t learning = 0;
    std::size_t warnings = 0;
    {
      std::lock_guard<std::mutex> lock(record.mutex);
      missing = record.goal_at.size();
      for (const auto& [task, at] : record.goal_at) missing_in_window += record.measured[task] ? 1 : 0;
      latency = record.latency_ms;
      predictions = record.predictions;
      learning = record.learning;
      warnings = record.early_warnings;
    }
    std::printf("\n%-32s %8s %9s %9s %9s %9s %6s\n", "latency, ms", "samples", "p50", "p99", "max",
                "p99.9", "lost");
    print_latency("goal -> prediction (service)", latency, missing_in_window);
    print_latency("bare Fast DDS ping (round trip)", ping.rtt_ms, static_cast<std::size_t>(ping.lost));
    if (!latency.empty() && !ping.rtt_ms.empty()) {
      using punctual::bench::percentile;
      std::printf("p99 ratio service / bare ping: %.2f; p50 ratio: %.2f\n",
                  percentile(latency, 0.99) / percentile(ping.rtt_ms, 0.99),
                  percentile(latency, 0.5) / percentile(ping.rtt_ms, 0.5));
    }
    std::printf("\nwindow %.1f s: progress %.0f samples/s written; service CPU %.1f %% of a core; "
                "RSS %.1f -> %.1f MiB (%+.2f MiB/min); this bench (the fleet, the observer, the "
                "ping) %.1f %% of a core\n",
                window_s, static_cast<double>(progress1 - progress0) / window_s,
                100.0 * (p1.cpu_s - p0.cpu_s) / window_s, p0.rss_mb, p1.rss_mb,
                (p1.rss_mb - p0.rss_mb) / window_s * 60.0,
                100.0 * (self1.cpu_s - self0.cpu_s) / window_s);
    // What decides how many robots one instance holds: the service's CPU per sample received
    // (progress is 90 % of its events), comparable across runs on a loaded machine.
    // Under overload the service handles fewer samples than written (the rest coalesced per
    // robot or dropped at the socket), so per event handled too (its /metrics).
    if (progress1 > progress0) {
      std::printf("service CPU per progress sample written: %.1f us",
                  1e6 * (p1.cpu_s - p0.cpu_s) / static_cast<double>(progress1 - progress0));
      if (events0 >= 0 && events1 > events0) {
        std::printf("; per event handled: %.1f us (%.0f events/s handled, %.2f context "
                    "switches of the service per event)",
                    1e6 * (p1.cpu_s - p0.cpu_s) / (events1 - events0),
                    (events1 - events0) / window_s, (p1.switches - p0.switches) / (events1 - events0));
      }
      std::printf("\n");
    }
    std::printf("tasks: %zu started, %zu goals (%zu in the window), %zu predictions (%zu LEARNING), "
                "%zu missing (%zu in the window), %zu early warnings, %zu write errors\n",
                record.started.load(), record.goals.load(), record.goals_in_window.load(),
                predictions, learning, missing, missing_in_window, warnings,
                record.write_errors.load());
    std::printf("rows: %zu tasks finished, %zu finished rows in PostgreSQL, %zu history rows\n",
                finished, rows, history_rows);
    std::printf("host UDP RcvbufErrors in the window: %lld; load average %s -> %s\n",
                drops0 >= 0 && drops1 >= 0 ? drops1 - drops0 : -1LL, load0.c_str(), load1.c_str());
    service.stop();
    std::error_code ec;
    if (o.check && (missing > 0 || predictions == 0 || rows < finished || finished == 0 ||
                    record.write_errors.load() > 0)) {
      std::filesystem::remove_all(dir / "journal", ec);
      std::fprintf(stderr, "punctual-bench-load: check failed (%zu missing, %zu predictions, "
                   "%zu of %zu finished tasks in PostgreSQL, %zu write errors); service log "
                   "in %s\n",
                   missing, predictions, rows, finished, record.write_errors.load(),
                   log_file.c_str());
      return 2;
    }
    std::filesystem::remove_all(dir, ec);  // config, journal and the service's log
    return 0;
  } catch (const NoDatabase& e) {
    const char* require = std::getenv("PUNCTUAL_REQUIRE_PG");
    std::fprintf(stderr, "punctual-bench-load: %s\n", e.what());
    return require != nullptr && std::string(require) == "1" ? 1 : 77;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "punctual-bench-load: %s\n", e.what());
    return 1;
  }
}
