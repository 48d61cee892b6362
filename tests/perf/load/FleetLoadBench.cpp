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
// Several instances (--instances K): K punctual-service processes on one PostgreSQL
// database, instance i owning environment `shard-i` (dds.environments) and driven by its
// share of the fleet (N / K robots in shard-i's partitions), all on one DDS domain. With
// --netns each instance, its share of the fleet, its observer and its bare ping run on a
// network-namespace "host" of their own (NetnsHosts.hpp: veth pairs to one bridge, multicast
// discovery across it), made for the run and removed after it; the instances reach
// PostgreSQL through its UNIX socket (the namespaces share the file system). This process
// makes the database and the hosts, starts one copy of itself per host (--worker, which
// runs one instance as above and reports on its stdout), starts every fleet at once when
// all have matched, and prints one line per instance. Each observer reads the predictions
// of every environment, so it also shows that the hosts reach each other (the other
// shards' predictions it saw); each service counts the agent samples its DDS readers
// received by the environment of their partition (punctual_agent_samples_received_total,
// punctual_foreign_environment_samples_total on its metrics endpoint, scraped here).
//
// Usage: punctual-bench-load [--robots N] [--duration S] [--warmup S] [--routes R]
//                            [--early-warnings on|off] [--agents K] [--domain D]
//                            [--service PATH] [--profiles FILE] [--ping-hz H]
//                            [--task-min S] [--task-max S] [--seed N] [--check]
//                            [--instances K [--netns]]
//                            [--rss-csv FILE] [--rss-interval S] [--unknown-share F]
//                            [--remembered-tasks N] [--history-capacity N]
// --remembered-tasks N: the service's store.remembered_tasks (ended tasks its write-behind
// copy keeps; its default when not given); --history-capacity N: the environment's
// history_capacity per route (1000).
// --unknown-share: the share of tasks (0..1, default 0) whose robot met one fixed unknown
// obstacle on each leg: those go to the auxiliary history instead of the main one.
// --rss-csv: the service's memory every --rss-interval seconds (5) from the fleet's start
// to the end of the window, as CSV (MemorySeries.hpp: VmRSS, RssAnon, RssFile, threads,
// CPU, tasks so far, and the service's own sizes from its /metrics, served on a free
// loopback port); plot it with memory.gp. The growth
// over the window (slope, last half's slope, first against last 5-minute medians) is
// printed in every run.
// --robots is the whole fleet (split evenly over the instances), at most 5000 per instance.
// --check (the smoke tests of tests/run.sh): exit 2 unless every goal got its prediction and
// every finished task is in PostgreSQL; with --instances also unless no instance received a
// sample of another environment, each published as many predictions as its shard reached
// goals, and each observer saw every instance's prediction writer. Exit 77 (skipped) when
// PostgreSQL cannot be reached and PUNCTUAL_REQUIRE_PG is not 1, or --netns cannot make
// namespaces (not root, no ip) and PUNCTUAL_REQUIRE_NETNS is not 1.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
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
#include <limits>
#include <map>
#include <unordered_map>
#include <vector>

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <libpq-fe.h>
#include <sys/socket.h>
#include <netinet/in.h>
#include <arpa/inet.h>

#include <punctual/dds/DdsAgentEvents.hpp>
#include <punctual/dds/DdsDispatcher.hpp>
#include <punctual/dds/DdsServiceOutput.hpp>

#include "BarePing.hpp"
#include "BenchSupport.hpp"
#include "HttpGet.hpp"
#include "NetnsHosts.hpp"
#include "MemorySeries.hpp"

namespace {

using punctual::bench::Clock;
using Seconds = std::chrono::duration<double>;

constexpr const char* kEnvironment = "bench-load";  // of the single-instance run (unsharded)
constexpr std::chrono::milliseconds kProgressPeriod{100};  // 10 Hz
constexpr int kMaxRobotsPerInstance = 5000;  // the service readers' max_instances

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
  int instances = 0;  ///< 0: one unsharded instance (the classic run); K: K shards
  bool netns = false;  ///< each shard on a network-namespace host of its own
  // A worker (--worker, started by the run of several instances): one shard.
  bool worker = false;
  std::string environment;  ///< its environment
  std::string database;     ///< its conninfo
  std::string run_tag;      ///< the partition's tag, the same for every worker of a run
  /// The participants' profile: UDP on every interface on network-namespace hosts
  /// (the hosts reach each other over the bridge), loopback only otherwise.
  std::string participant_profile() const {
    return netns ? "punctual_participant_udp" : punctual::dds::kProfileParticipantLocal;
  }
  std::string rss_csv;        ///< empty: the series is kept in memory only
  double rss_interval_s = 5.0;
  double unknown_share = 0.0;  ///< tasks meeting unknown obstacles (auxiliary records)
  long remembered_tasks = 0;   ///< store.remembered_tasks; 0: the service's default
  long history_capacity = 1000;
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
    else if (arg == "--instances") o.instances = std::stoi(value());
    else if (arg == "--netns") o.netns = true;
    else if (arg == "--worker") o.worker = true;
    else if (arg == "--environment") o.environment = value();
    else if (arg == "--database") o.database = value();
    else if (arg == "--run-tag") o.run_tag = value();
    else if (arg == "--rss-csv") o.rss_csv = value();
    else if (arg == "--rss-interval") o.rss_interval_s = std::stod(value());
    else if (arg == "--unknown-share") o.unknown_share = std::stod(value());
    else if (arg == "--remembered-tasks") o.remembered_tasks = std::stol(value());
    else if (arg == "--history-capacity") o.history_capacity = std::stol(value());
    else throw std::invalid_argument("unknown argument " + arg);
  }
  if (o.instances < 0 || o.instances > 16) throw std::invalid_argument("--instances: 1..16");
  if (o.netns && o.instances == 0) throw std::invalid_argument("--netns: with --instances");
  if (o.worker && (o.environment.empty() || o.database.empty() || o.run_tag.empty() ||
                   o.instances < 1)) {
    throw std::invalid_argument("--worker: with --environment, --database, --run-tag, --instances");
  }
  const int shards = o.worker ? 1 : std::max(o.instances, 1);
  if (o.robots < shards || o.robots > kMaxRobotsPerInstance * shards) {
    throw std::invalid_argument("--robots: 1.." + std::to_string(kMaxRobotsPerInstance) +
                                " per instance (the readers' max_instances)");
  }
  if (o.duration_s <= 0) throw std::invalid_argument("--duration: must be > 0 s");
  if (o.warmup_s < 0) throw std::invalid_argument("--warmup: must be >= 0 s");
  if (o.routes < 1) throw std::invalid_argument("--routes: must be >= 1");
  if (o.domain < 0 || o.domain > 231) throw std::invalid_argument("--domain: must be 0..231");
  if (o.ping_hz <= 0) throw std::invalid_argument("--ping-hz: must be > 0");
  if (o.task_min_s <= 0 || o.task_max_s < o.task_min_s) {
    throw std::invalid_argument("--task-min/--task-max: 0 < min <= max");
  }
  if (o.remembered_tasks < 0) throw std::invalid_argument("--remembered-tasks: must be >= 1");
  if (o.history_capacity < 1) throw std::invalid_argument("--history-capacity: must be >= 1");
  if (!(o.unknown_share >= 0.0 && o.unknown_share <= 1.0)) {
    throw std::invalid_argument("--unknown-share: 0..1");
  }
  if (o.rss_interval_s < 0.2) throw std::invalid_argument("--rss-interval: must be >= 0.2 s");
  if (o.agents == 0) o.agents = std::clamp(o.robots / shards / 500, 1, 6);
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

// The events the service's engine handled so far: punctual_events_received_total (every
// label) on its /metrics at 127.0.0.1:`port`; -1 when it cannot be read.
double events_received(int port) {
  const auto figures = punctual::bench::scrape_metrics(port);
  const auto it = figures.find("punctual_events_received_total");
  return it == figures.end() ? -1.0 : it->second;
}

// The service's own histogram of goal received by its engine -> prediction written
// (punctual_prediction_latency_seconds, every environment): cumulative count by upper bound
// in seconds; empty when it cannot be read.
std::map<double, double> engine_latency_buckets(int port) {
  std::map<double, double> out;
  const auto reply = punctual::test::http_get(port, "/metrics");
  if (!reply || reply->status != 200) return out;
  std::istringstream in(reply->body);
  std::string line;
  const std::string family = "punctual_prediction_latency_seconds_bucket{";
  while (std::getline(in, line)) {
    if (line.rfind(family, 0) != 0) continue;
    const auto le = line.find("le=\"");
    const auto space = line.rfind(' ');
    if (le == std::string::npos || space == std::string::npos) continue;
    const std::string bound = line.substr(le + 4, line.find('"', le + 4) - le - 4);
    const double upper = bound == "+Inf" ? std::numeric_limits<double>::infinity() : std::atof(bound.c_str());
    out[upper] += std::atof(line.c_str() + space + 1);
  }
  return out;
}

// The smallest bucket bound (ms) holding a share `q` of the observations made between two
// scrapes; -1 without observations.
double bucket_quantile_ms(const std::map<double, double>& before, const std::map<double, double>& after,
                          double q) {
  if (after.empty()) return -1.0;
  const double total = after.rbegin()->second - (before.empty() ? 0.0 : before.rbegin()->second);
  if (total <= 0) return -1.0;
  for (const auto& [upper, count] : after) {
    const auto b = before.find(upper);
    const double in_window = count - (b == before.end() ? 0.0 : b->second);
    if (in_window >= q * total) return upper * 1e3;
  }
  return -1.0;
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
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);  // not left behind when this bench dies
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

// `environment`: the one this instance owns (dds.environments), or kEnvironment unsharded.
std::string service_config(const Options& o, const std::string& conninfo,
                           const std::string& partition, const std::string& journal,
                           const std::string& environment, bool sharded, int metrics_port) {
  std::ostringstream y;
  y << "database:\n  conninfo: \"" << conninfo << "\"\n  start_wait_s: 10\n"
    << "store:\n  journal_dir: \"" << journal << "\"\n";
  if (o.remembered_tasks > 0) y << "  remembered_tasks: " << o.remembered_tasks << "\n";
  y
    << "dds:\n  domain_id: " << o.domain << "\n  profiles_file: \""
    << std::filesystem::absolute(o.profiles).string() << "\"\n"
    << "  participant_profile: " << o.participant_profile() << "\n  partition: " << partition
    << "\n  name: punctual-service-bench-load-" << environment << "\n";
  if (sharded) y << "  environments: [" << environment << "]\n";
  y << "early_warning:\n  enabled: " << (o.early_warnings ? "true" : "false") << "\n"
    << "metrics:\n  listen: \"127.0.0.1:" << metrics_port << "\"\n"
    << "logging:\n  level: warn\n"
    << "environments:\n  - id: " << environment
    << "\n    history_capacity: " << o.history_capacity << "\n    history_capacity_scope: route\n";
  return y.str();
}

// What the service's metrics endpoint says of the agent samples its readers received and
// of the predictions it published.
struct ServiceCounts {
  std::map<std::string, double> samples;  ///< by environment label ("*": naming none)
  double foreign = -1.0;                  ///< -1: not scraped
  double predictions = 0.0;               ///< every environment, verdict and predictor
};

ServiceCounts scrape(int port) {
  ServiceCounts c;
  const auto reply = punctual::test::http_get(port, "/metrics");
  if (!reply || reply->status != 200) return c;
  std::istringstream in(reply->body);
  std::string line;
  const std::string samples = "punctual_agent_samples_received_total{environment=\"";
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    const auto space = line.rfind(' ');
    if (space == std::string::npos) continue;
    const double value = std::atof(line.c_str() + space + 1);
    if (line.rfind(samples, 0) == 0) {
      const auto end = line.find('"', samples.size());
      c.samples[line.substr(samples.size(), end - samples.size())] += value;
    } else if (line.rfind("punctual_foreign_environment_samples_total ", 0) == 0) {
      c.foreign = value;
    } else if (line.rfind("punctual_predictions_total{", 0) == 0) {
      c.predictions += value;
    }
  }
  return c;
}

// ---- the fleet -------------------------------------------------------------------------

punctual::RouteKey route(const std::string& environment, int r) {
  punctual::RouteKey k;
  k.environment = environment;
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
  std::size_t other_predictions = 0;  ///< predictions of other environments seen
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
  Agent(const Options& o, const std::string& partition, const std::string& environment,
        bool sharded, int index, std::vector<Robot> robots, Record& record,
        std::atomic<bool>& stop)
      : participant_(participant(o, partition, environment, sharded, index)),
        writer_(participant_, writer_options()),
        environment_(environment),
        robots_(std::move(robots)),
        record_(record),
        stop_(stop),
        rng_(o.seed * 7919u + static_cast<unsigned>(index)),
        task_(o.task_min_s, o.task_max_s),
        unknown_(o.unknown_share) {}

  static punctual::DdsConfig participant(const Options& o, const std::string& partition,
                                         const std::string& environment, bool sharded, int index) {
    punctual::DdsConfig c = punctual::bench::participant_config(
        o.domain, o.profiles, "bench_load_agent_" + std::to_string(index), partition);
    c.participant_profile = o.participant_profile();
    if (sharded) c.environments = {environment};
    return c;
  }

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
    s.route = route(environment_, r.route);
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
      if (unknown_(rng_)) {
        f.fixed_unknown_outbound = 1;
        f.fixed_unknown_return = 1;
      }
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
  std::string environment_;
  std::vector<Robot> robots_;
  Record& record_;
  Clock::time_point window_start_;
  std::atomic<bool>& stop_;
  std::mt19937 rng_;
  std::uniform_real_distribution<double> task_;
  std::bernoulli_distribution unknown_;
  std::thread thread_;
};

// ---- the service's memory over the run -----------------------------------------------

// Samples the service every interval from the fleet's start until stopped: kept in memory
// and, with --rss-csv, written line by line (a run cut short keeps what it had).
class MemorySampler {
 public:
  MemorySampler(const Options& o, int metrics_port, pid_t pid, const Record& record,
                Clock::time_point start, Clock::time_point window)
      : interval_(std::chrono::duration_cast<Clock::duration>(Seconds(o.rss_interval_s))),
        metrics_port_(metrics_port),
        pid_(pid),
        record_(record),
        start_(start),
        window_(window) {
    if (!o.rss_csv.empty()) {
      csv_.open(o.rss_csv, std::ios::trunc);
      if (!csv_) throw std::runtime_error("--rss-csv: cannot write '" + o.rss_csv + "'");
      csv_ << punctual::bench::csv_header() << '\n' << std::flush;
    }
    thread_ = std::thread([this] { run(); });
  }
  ~MemorySampler() { stop(); }
  MemorySampler(const MemorySampler&) = delete;
  MemorySampler& operator=(const MemorySampler&) = delete;

  /// Takes one last sample and stops.
  void stop() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (stopped_) return;
      stopped_ = true;
    }
    wake_.notify_all();
    if (thread_.joinable()) thread_.join();
  }
  std::vector<punctual::bench::MemorySample> series() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return series_;
  }

 private:
  void run() {
    auto next = start_;
    for (;;) {
      bool last = false;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        last = wake_.wait_until(lock, next, [this] { return stopped_; });
      }
      sample();
      if (last) return;
      next += interval_;
    }
  }

  void sample() {
    punctual::bench::MemorySample s;
    const auto now = Clock::now();
    s.t_s = Seconds(now - start_).count();
    s.steady = now >= window_;
    s.proc = punctual::bench::proc_memory(pid_);
    s.cpu_s = sample_proc(pid_).cpu_s;
    s.started = record_.started.load();
    s.finished = record_.finished.load();
    if (metrics_port_ > 0) s.metrics = punctual::bench::scrape_metrics(metrics_port_);
    std::lock_guard<std::mutex> lock(mutex_);
    if (csv_.is_open()) csv_ << punctual::bench::csv_line(s) << '\n' << std::flush;
    series_.push_back(std::move(s));
  }

  Clock::duration interval_;
  int metrics_port_;
  pid_t pid_;
  const Record& record_;
  Clock::time_point start_;
  Clock::time_point window_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool stopped_ = false;
  std::ofstream csv_;
  std::vector<punctual::bench::MemorySample> series_;
  std::thread thread_;  // last: started once the members above exist
};

void print_growth(const std::vector<punctual::bench::MemorySample>& series) {
  const punctual::bench::GrowthFigures g = punctual::bench::growth(series);
  if (g.samples < 2) {
    std::printf("RSS series: %zu samples in the window, too few for a slope\n", g.samples);
    return;
  }
  std::printf("RSS over the window (%zu samples, %.0f s): %.1f-%.1f MiB; slope %+.2f MiB/min, "
              "over its last half %+.2f MiB/min; median of the first %.0f s %.1f MiB, of the "
              "last %.0f s %.1f MiB: %+.1f %%\n",
              g.samples, g.span_s, g.min_mib, g.max_mib, g.slope_mib_per_min,
              g.slope_last_half_mib_per_min, g.edge_s, g.first_median_mib, g.edge_s,
              g.last_median_mib, g.change_percent);
}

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

// ---- one instance ----------------------------------------------------------------------

// What one instance's run measured (the figures of the single-instance report, one line of
// the several-instance table; a worker sends them to its parent as "@@result" lines).
struct InstanceResult {
  std::string environment;
  std::string load0;
  std::string load1;
  std::string log_file;
  double robots = 0, latency_samples = 0, p50 = 0, p99 = 0, max = 0, p999 = 0;
  double ping_samples = 0, ping_p50 = 0, ping_p99 = 0, ping_max = 0, ping_p999 = 0, ping_lost = 0;
  double window_s = 0, progress_per_s = 0, service_cpu_pct = 0, rss0_mb = 0, rss1_mb = 0;
  double bench_cpu_pct = 0, started = 0, goals = 0, goals_in_window = 0, predictions = 0;
  double learning = 0, missing = 0, missing_in_window = 0, early_warnings = 0, write_errors = 0;
  double finished = 0, rows = 0, history_rows = 0, udp_drops = 0, other_predictions = 0;
  double samples_own = 0, samples_other = 0, foreign = -1, published = 0;
  /// Service CPU per progress sample written and per event its engine handled (-1: not
  /// read), events handled per second, the service's context switches per event.
  double cpu_per_sample_us = -1, cpu_per_event_us = -1, events_per_s = -1, switches_per_event = -1;
  /// Of the latency, the service's engine alone (its histogram, goal received -> prediction
  /// written): the bucket bounds holding p50 and p99, ms; -1: not read.
  double engine_p50_ms = -1, engine_p99_ms = -1;
  std::vector<punctual::bench::MemorySample> memory;  ///< the service's, over the run (not sent)

  std::vector<std::pair<const char*, double*>> numbers() {
    return {{"robots", &robots}, {"latency_samples", &latency_samples}, {"p50", &p50},
            {"p99", &p99}, {"max", &max}, {"p999", &p999}, {"ping_samples", &ping_samples},
            {"ping_p50", &ping_p50}, {"ping_p99", &ping_p99}, {"ping_max", &ping_max},
            {"ping_p999", &ping_p999}, {"ping_lost", &ping_lost}, {"window_s", &window_s},
            {"progress_per_s", &progress_per_s}, {"service_cpu_pct", &service_cpu_pct},
            {"rss0_mb", &rss0_mb}, {"rss1_mb", &rss1_mb}, {"bench_cpu_pct", &bench_cpu_pct},
            {"started", &started}, {"goals", &goals}, {"goals_in_window", &goals_in_window},
            {"predictions", &predictions}, {"learning", &learning}, {"missing", &missing},
            {"missing_in_window", &missing_in_window}, {"early_warnings", &early_warnings},
            {"write_errors", &write_errors}, {"finished", &finished}, {"rows", &rows},
            {"history_rows", &history_rows}, {"udp_drops", &udp_drops},
            {"other_predictions", &other_predictions}, {"samples_own", &samples_own},
            {"samples_other", &samples_other}, {"foreign", &foreign}, {"published", &published},
            {"cpu_per_sample_us", &cpu_per_sample_us}, {"cpu_per_event_us", &cpu_per_event_us},
            {"events_per_s", &events_per_s}, {"switches_per_event", &switches_per_event},
            {"engine_p50_ms", &engine_p50_ms}, {"engine_p99_ms", &engine_p99_ms}};
  }
  std::vector<std::pair<const char*, std::string*>> texts() {
    return {{"environment", &environment}, {"load0", &load0}, {"load1", &load1},
            {"log_file", &log_file}};
  }
  /// Every goal predicted, every finished task in PostgreSQL, nothing failed to write.
  bool complete() const {
    return missing == 0 && predictions > 0 && finished > 0 && rows >= finished &&
           write_errors == 0;
  }
};

// How an instance runs: unsharded (the classic run) or as one shard of several.
struct InstanceSetup {
  std::string conninfo;
  std::string environment;  ///< kEnvironment unsharded
  bool sharded = false;
  std::string partition;
  std::string tag;  ///< names of this run's files and bare-ping partitions
  /// Prediction writers the observer waits for: 1, or every shard's (it reads them all).
  std::size_t outputs = 1;
  /// Called once everything matched, before the fleet starts (a worker waits for its
  /// parent's go there).
  std::function<void()> before_start;
  /// Called with the figures once the service has stopped, before this process's DDS
  /// entities go (a worker sends them to its parent there and exits).
  std::function<void(InstanceResult&)> report;
  FILE* out = stdout;  ///< progress messages
};

InstanceResult run_instance(const Options& o, const InstanceSetup& setup) {
  using punctual::bench::percentile;
  InstanceResult result;
  result.environment = setup.environment;
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("punctual-bench-load-" + setup.tag);
  std::filesystem::create_directories(dir / "journal");
  const int metrics_port = punctual::test::free_port();
  const std::string config_file = (dir / "service.yaml").string();
  {
    std::ofstream out(config_file);
    out << service_config(o, setup.conninfo, setup.partition, (dir / "journal").string(),
                          setup.environment, setup.sharded, metrics_port);
  }
  const std::string log_file = (dir / "service.log").string();
  result.log_file = log_file;
  std::fprintf(setup.out, "punctual-bench-load: %d robots at 10 Hz in environment %s, tasks "
               "%.0f-%.0f s in a loop, %d routes, early warnings %s, %d agent participant(s); "
               "%.0f s warm-up + %.0f s measured; service %s on %s (log %s); load average %s\n",
               o.robots, setup.environment.c_str(), o.task_min_s, o.task_max_s, o.routes,
               o.early_warnings ? "on" : "off", o.agents, o.warmup_s, o.duration_s,
               o.service.c_str(), setup.conninfo.c_str(), log_file.c_str(), load_average().c_str());
  std::fflush(setup.out);
  // Started before this process opens any DDS socket, so that it inherits none of them.
  ServiceProcess service(o.service, config_file, log_file);

  // The observer: the predictions (and early warnings), as a fleet manager would read them;
  // of every environment when sharded (the other shards' are counted, not measured).
  Record record;
  punctual::DdsConfig observer_config = punctual::bench::participant_config(
      o.domain, o.profiles, "bench_load_observer", setup.partition);
  observer_config.participant_profile = o.participant_profile();
  if (setup.sharded) observer_config.environments = {punctual::kAllEnvironments};
  punctual::DdsParticipant observer(observer_config);
  punctual::DdsDispatcher observe(punctual::DeliveryMode::Inline);
  punctual::ServiceOutputCallbacks callbacks;
  callbacks.on_prediction = [&record, env = setup.environment](const punctual::PredictionMessage& m) {
    const auto now = Clock::now();
    std::lock_guard<std::mutex> lock(record.mutex);
    if (m.environment != env) {
      ++record.other_predictions;
      return;
    }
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

  // The fleet, its robots' first starts spread over the warm-up (or 1 s). Robot ids name
  // the shard: the instances share the tasks table.
  const double spread_s = std::max(1.0, o.warmup_s);
  const std::string prefix = setup.sharded ? setup.environment + "-robot-" : "robot-";
  std::vector<std::vector<Robot>> split(static_cast<std::size_t>(o.agents));
  for (int i = 0; i < o.robots; ++i) {
    Robot r;
    r.id = prefix + std::to_string(i);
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
    agents.push_back(std::make_unique<Agent>(o, setup.partition, setup.environment, setup.sharded,
                                             a, std::move(split[static_cast<std::size_t>(a)]),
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
    if (!outputs.wait_for_writers(setup.outputs, std::max(left, std::chrono::milliseconds(1)))) {
      throw std::runtime_error("the prediction writers (" + std::to_string(setup.outputs) +
                               ") did not match within 60 s");
    }
  }
  // The bare ping on a domain of its own, under the same load, with the fleet's profile.
  punctual::bench::EchoLatch latch;
  punctual::bench::Space ping_space{o.domain + 1, o.profiles, ""};
  ping_space.participant_profile = o.participant_profile();
  auto bare = punctual::bench::build_with_retry<punctual::bench::Bare>(
      "bare ping", [&] { return std::make_unique<punctual::bench::Bare>(ping_space, "load_" + setup.tag, latch); });

  if (setup.before_start) setup.before_start();
  std::fprintf(setup.out, "matched; fleet starting\n");
  std::fflush(setup.out);
  const auto start = Clock::now();
  const auto window = start + std::chrono::duration_cast<Clock::duration>(Seconds(o.warmup_s));
  for (auto& a : agents) a->start(start, window);
  MemorySampler memory(o, metrics_port, service.pid(), record, start, window);
  PingResult ping;
  std::atomic<bool> stop_ping{false};
  std::thread pinger([&] { ping_loop(*bare, latch, o.ping_hz, window, stop_ping, ping); });

  std::this_thread::sleep_until(window);
  const ProcSample p0 = sample_proc(service.pid());
  const ProcSample self0 = sample_proc(::getpid());
  const std::size_t progress0 = record.progress.load();
  const double events0 = events_received(metrics_port);
  const auto engine0 = engine_latency_buckets(metrics_port);
  const long long drops0 = udp_rcvbuf_errors();
  const auto w0 = Clock::now();
  result.load0 = load_average();
  const auto end = window + std::chrono::duration_cast<Clock::duration>(Seconds(o.duration_s));
  while (Clock::now() < end) {
    if (!service.alive()) throw std::runtime_error("the service died (see " + log_file + ")");
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  const ProcSample p1 = sample_proc(service.pid());
  const ProcSample self1 = sample_proc(::getpid());
  const std::size_t progress1 = record.progress.load();
  const double events1 = events_received(metrics_port);
  const auto engine1 = engine_latency_buckets(metrics_port);
  const long long drops1 = udp_rcvbuf_errors();
  const auto w1 = Clock::now();
  result.load1 = load_average();
  memory.stop();
  result.memory = memory.series();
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
  const std::string mine = " environment_id = '" + setup.environment + "'";
  std::size_t rows = 0;
  const auto rows_deadline = Clock::now() + std::chrono::seconds(20);
  for (;;) {
    rows = std::stoul(query_one(setup.conninfo,
                                "SELECT count(*) FROM tasks WHERE state = 'finished' AND" + mine));
    if (rows >= finished || Clock::now() >= rows_deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
  result.history_rows = static_cast<double>(
      std::stoul(query_one(setup.conninfo, "SELECT count(*) FROM history WHERE" + mine)));
  // What the service's DDS readers received, by environment, and what it published.
  const ServiceCounts counts = scrape(metrics_port);
  result.foreign = counts.foreign;
  result.published = counts.predictions;
  for (const auto& [env, n] : counts.samples) {
    (env == setup.environment ? result.samples_own : result.samples_other) += n;
  }

  result.window_s = Seconds(w1 - w0).count();
  result.engine_p50_ms = bucket_quantile_ms(engine0, engine1, 0.5);
  result.engine_p99_ms = bucket_quantile_ms(engine0, engine1, 0.99);
  {
    std::lock_guard<std::mutex> lock(record.mutex);
    std::size_t in_window = 0;
    for (const auto& [task, at] : record.goal_at) in_window += record.measured[task] ? 1 : 0;
    result.missing = static_cast<double>(record.goal_at.size());
    result.missing_in_window = static_cast<double>(in_window);
    const std::vector<double>& ms = record.latency_ms;
    result.latency_samples = static_cast<double>(ms.size());
    if (!ms.empty()) {
      result.p50 = percentile(ms, 0.5);
      result.p99 = percentile(ms, 0.99);
      result.p999 = percentile(ms, 0.999);
      result.max = *std::max_element(ms.begin(), ms.end());
    }
    result.predictions = static_cast<double>(record.predictions);
    result.learning = static_cast<double>(record.learning);
    result.early_warnings = static_cast<double>(record.early_warnings);
    result.other_predictions = static_cast<double>(record.other_predictions);
  }
  result.ping_samples = static_cast<double>(ping.rtt_ms.size());
  result.ping_lost = ping.lost;
  if (!ping.rtt_ms.empty()) {
    result.ping_p50 = percentile(ping.rtt_ms, 0.5);
    result.ping_p99 = percentile(ping.rtt_ms, 0.99);
    result.ping_p999 = percentile(ping.rtt_ms, 0.999);
    result.ping_max = *std::max_element(ping.rtt_ms.begin(), ping.rtt_ms.end());
  }
  result.robots = o.robots;
  result.progress_per_s = static_cast<double>(progress1 - progress0) / result.window_s;
  result.service_cpu_pct = 100.0 * (p1.cpu_s - p0.cpu_s) / result.window_s;
  // What decides how many robots one instance holds: the service's CPU per sample (progress
  // is 90 % of its events). Under overload it handles fewer than written (the rest
  // coalesced per robot or dropped at the socket), so per event handled too.
  if (progress1 > progress0) {
    result.cpu_per_sample_us =
        1e6 * (p1.cpu_s - p0.cpu_s) / static_cast<double>(progress1 - progress0);
  }
  if (events0 >= 0 && events1 > events0) {
    result.cpu_per_event_us = 1e6 * (p1.cpu_s - p0.cpu_s) / (events1 - events0);
    result.events_per_s = (events1 - events0) / result.window_s;
    result.switches_per_event = (p1.switches - p0.switches) / (events1 - events0);
  }
  result.rss0_mb = p0.rss_mb;
  result.rss1_mb = p1.rss_mb;
  result.bench_cpu_pct = 100.0 * (self1.cpu_s - self0.cpu_s) / result.window_s;
  result.started = static_cast<double>(record.started.load());
  result.goals = static_cast<double>(record.goals.load());
  result.goals_in_window = static_cast<double>(record.goals_in_window.load());
  result.write_errors = static_cast<double>(record.write_errors.load());
  result.finished = static_cast<double>(finished);
  result.rows = static_cast<double>(rows);
  result.udp_drops = drops0 >= 0 && drops1 >= 0 ? static_cast<double>(drops1 - drops0) : -1.0;
  service.stop();
  std::error_code ec;
  // Kept for a look when the run is not complete: config, journal and the service's log.
  if (result.complete()) std::filesystem::remove_all(dir, ec);
  if (setup.report) setup.report(result);
  return result;
}

void print_latency(const char* name, double samples, double p50, double p99, double max,
                   double p999, double lost) {
  if (samples == 0) {
    std::printf("%-32s no samples (lost %.0f)\n", name, lost);
    return;
  }
  std::printf("%-32s %8.0f %9.3f %9.3f %9.3f %9.3f %6.0f\n", name, samples, p50, p99, max, p999,
              lost);
}

// The report of the classic run (one unsharded instance).
void print_report(const InstanceResult& r) {
  std::printf("\n%-32s %8s %9s %9s %9s %9s %6s\n", "latency, ms", "samples", "p50", "p99", "max",
              "p99.9", "lost");
  print_latency("goal -> prediction (service)", r.latency_samples, r.p50, r.p99, r.max, r.p999,
                r.missing_in_window);
  print_latency("bare Fast DDS ping (round trip)", r.ping_samples, r.ping_p50, r.ping_p99,
                r.ping_max, r.ping_p999, r.ping_lost);
  if (r.engine_p99_ms >= 0) {
    std::printf("of which in the service's engine (goal taken from its queue -> prediction written; "
                "its histogram's bucket bounds): p50 <= %.2f, p99 <= %.2f\n",
                r.engine_p50_ms, r.engine_p99_ms);
  }
  if (r.latency_samples > 0 && r.ping_samples > 0) {
    std::printf("p99 ratio service / bare ping: %.2f; p50 ratio: %.2f\n", r.p99 / r.ping_p99,
                r.p50 / r.ping_p50);
  }
  std::printf("\nwindow %.1f s: progress %.0f samples/s written; service CPU %.1f %% of a core; "
              "RSS %.1f -> %.1f MiB (%+.2f MiB/min); this bench (the fleet, the observer, the "
              "ping) %.1f %% of a core\n",
              r.window_s, r.progress_per_s, r.service_cpu_pct, r.rss0_mb, r.rss1_mb,
              (r.rss1_mb - r.rss0_mb) / r.window_s * 60.0, r.bench_cpu_pct);
  print_growth(r.memory);
  if (r.cpu_per_sample_us >= 0) {
    std::printf("service CPU per progress sample written: %.1f us", r.cpu_per_sample_us);
    if (r.cpu_per_event_us >= 0) {
      std::printf("; per event handled: %.1f us (%.0f events/s handled, %.2f context switches "
                  "of the service per event)",
                  r.cpu_per_event_us, r.events_per_s, r.switches_per_event);
    }
    std::printf("\n");
  }
  std::printf("tasks: %.0f started, %.0f goals (%.0f in the window), %.0f predictions (%.0f "
              "LEARNING), %.0f missing (%.0f in the window), %.0f early warnings, %.0f write "
              "errors\n",
              r.started, r.goals, r.goals_in_window, r.predictions, r.learning, r.missing,
              r.missing_in_window, r.early_warnings, r.write_errors);
  std::printf("rows: %.0f tasks finished, %.0f finished rows in PostgreSQL, %.0f history rows\n",
              r.finished, r.rows, r.history_rows);
  std::printf("service: %.0f agent samples received, %.0f predictions published\n",
              r.samples_own + r.samples_other, r.published);
  std::printf("host UDP RcvbufErrors in the window: %.0f; load average %s -> %s\n", r.udp_drops,
              r.load0.c_str(), r.load1.c_str());
}

// ---- several instances -----------------------------------------------------------------

// A copy of this bench as a worker (argv, in a network namespace or not), its stdin and
// stdout on pipes: it says "@@matched" when ready, starts its fleet on "go", then sends its
// figures as "@@result <key> <value>" lines and exits.
class Worker {
 public:
  explicit Worker(const std::vector<std::string>& argv) {
    int in[2];
    int out[2];
    if (::pipe(in) != 0 || ::pipe(out) != 0) throw std::runtime_error("pipe failed");
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);  // and its service with it (ServiceProcess)
      ::dup2(in[0], 0);
      ::dup2(out[1], 1);
      ::close(in[0]);
      ::close(in[1]);
      ::close(out[0]);
      ::close(out[1]);
      std::vector<char*> args;
      for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      ::execvp(args[0], args.data());
      std::_Exit(127);
    }
    ::close(in[0]);
    ::close(out[1]);
    to_ = in[1];
    from_ = ::fdopen(out[0], "r");
  }
  ~Worker() {
    if (to_ >= 0) ::close(to_);
    if (from_ != nullptr) std::fclose(from_);
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  Worker(const Worker&) = delete;
  Worker& operator=(const Worker&) = delete;

  /// Reads lines until "@@matched" (true) or the end of its output (false: it failed).
  bool wait_matched() {
    std::string line;
    while (read_line(line)) {
      if (line == "@@matched") return true;
    }
    return false;
  }
  void go() {
    const char go[] = "go\n";
    if (::write(to_, go, sizeof go - 1) != static_cast<ssize_t>(sizeof go - 1)) {
      throw std::runtime_error("a worker went away before its start");
    }
  }
  /// Reads its figures until its output ends; returns its exit status.
  int collect(InstanceResult& r) {
    std::string line;
    auto numbers = r.numbers();
    auto texts = r.texts();
    while (read_line(line)) {
      std::istringstream in(line);
      std::string marker;
      std::string key;
      in >> marker >> key;
      std::string value;
      std::getline(in, value);
      if (!value.empty() && value[0] == ' ') value.erase(0, 1);
      if (marker == "@@result") {
        for (auto& [name, field] : numbers) {
          if (key == name) *field = std::atof(value.c_str());
        }
      } else if (marker == "@@text") {
        for (auto& [name, field] : texts) {
          if (key == name) *field = value;
        }
      }
    }
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
  }

 private:
  bool read_line(std::string& line) {
    char buffer[4096];
    if (std::fgets(buffer, sizeof buffer, from_) == nullptr) return false;
    line = buffer;
    while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.pop_back();
    return true;
  }
  pid_t pid_ = -1;
  int to_ = -1;
  FILE* from_ = nullptr;
};

std::string self_executable() {
  std::error_code ec;
  const auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot read /proc/self/exe");
  return p.string();
}

std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

// One worker: one shard, its figures on stdout for the parent.
int run_worker(const Options& o) {
  InstanceSetup setup;
  setup.conninfo = o.database;
  setup.environment = o.environment;
  setup.sharded = true;
  setup.partition = "bench_load_" + o.run_tag;
  setup.tag = o.run_tag + "-" + o.environment;
  setup.outputs = static_cast<std::size_t>(o.instances);
  setup.out = stderr;
  setup.before_start = [] {
    std::printf("@@matched\n");
    std::fflush(stdout);
    char line[16];
    if (std::fgets(line, sizeof line, stdin) == nullptr) {
      throw std::runtime_error("the parent went away before the start");
    }
  };
  setup.report = [](InstanceResult& r) {
    for (auto& [name, field] : r.numbers()) std::printf("@@result %s %.17g\n", name, *field);
    for (auto& [name, field] : r.texts()) std::printf("@@text %s %s\n", name, field->c_str());
    std::fflush(stdout);
    // Without deleting the participants: Fast DDS 2.9.1 deadlocked here in one of four
    // workers at 10,000 robots (a receive thread removing a departed remote participant's
    // writer, holding the PDP mutex, waits for the timer thread, which waits for that
    // mutex to check a participant's liveliness). The service has stopped, the files are
    // gone; the remote participants forget these ones when their lease ends.
    std::_Exit(0);
  };
  run_instance(o, setup);
  return 0;
}

// The UNIX socket directory of the PG* variables' server (for the network namespaces).
std::string pg_socket_directory() {
  const std::string dirs = query_one("", "SHOW unix_socket_directories");
  return dirs.substr(0, dirs.find(','));
}

// K instances (shard-0 .. shard-K-1) on one database, on network-namespace hosts with
// --netns; one line per instance.
int run_shards(const Options& o) {
  std::unique_ptr<punctual::bench::NetnsHosts> hosts;
  if (o.netns) hosts = std::make_unique<punctual::bench::NetnsHosts>(o.instances);
  BenchDatabase database;
  std::string conninfo = database.conninfo();
  if (o.netns) {
    // Over the UNIX socket (the namespaces share the file system, not localhost), as the
    // root user the workers run as (peer authentication).
    if (query_one("", "SELECT count(*) FROM pg_roles WHERE rolname = 'root'") == "0") {
      query_one("", "CREATE ROLE root LOGIN SUPERUSER");
    }
    conninfo += " host=" + pg_socket_directory() + " user=root";
  }
  const std::string tag = std::to_string(::getpid());
  std::printf("punctual-bench-load: %d robots over %d instances (%s), one database %s; load "
              "average %s\n",
              o.robots, o.instances,
              o.netns ? "each on a network-namespace host of its own" : "on this host",
              database.name().c_str(), load_average().c_str());
  std::fflush(stdout);
  const std::string self = self_executable();
  std::vector<std::unique_ptr<Worker>> workers;
  for (int i = 0; i < o.instances; ++i) {
    const int share = o.robots / o.instances + (i < o.robots % o.instances ? 1 : 0);
    std::vector<std::string> argv = {
        self, "--worker", "--environment", "shard-" + std::to_string(i), "--database", conninfo,
        "--run-tag", tag, "--instances", std::to_string(o.instances), "--robots",
        std::to_string(share), "--agents", std::to_string(o.agents), "--duration",
        fixed(o.duration_s, 3), "--warmup", fixed(o.warmup_s, 3), "--routes",
        std::to_string(o.routes), "--early-warnings", o.early_warnings ? "on" : "off",
        "--domain", std::to_string(o.domain), "--service", o.service, "--profiles", o.profiles,
        "--ping-hz", fixed(o.ping_hz, 3), "--task-min", fixed(o.task_min_s, 3), "--task-max",
        fixed(o.task_max_s, 3), "--seed", std::to_string(o.seed + static_cast<unsigned>(i))};
    if (o.netns) argv.push_back("--netns");
    workers.push_back(std::make_unique<Worker>(hosts ? hosts->in(i, argv) : argv));
  }
  for (int i = 0; i < o.instances; ++i) {
    if (!workers[static_cast<std::size_t>(i)]->wait_matched()) {
      throw std::runtime_error("instance " + std::to_string(i) + " did not get ready (see above)");
    }
  }
  std::printf("all %d instances matched; fleets starting\n", o.instances);
  std::fflush(stdout);
  for (auto& w : workers) w->go();
  std::vector<InstanceResult> results(static_cast<std::size_t>(o.instances));
  bool failed = false;
  for (int i = 0; i < o.instances; ++i) {
    const int rc = workers[static_cast<std::size_t>(i)]->collect(results[static_cast<std::size_t>(i)]);
    if (rc != 0) {
      std::fprintf(stderr, "punctual-bench-load: instance %d exited with %d\n", i, rc);
      failed = true;
    }
  }
  workers.clear();
  if (failed) return 1;

  std::printf("\nper instance (latencies in ms; goal->prediction over the window; the bare "
              "ping's round trip on the same host in the same run)\n");
  std::printf("%-8s %-13s %6s %8s %8s %8s %8s %7s %8s %8s %6s %8s %8s %7s %6s %6s %8s %6s %7s\n",
              "instance", "host", "robots", "p50", "p99", "max", "ping_p99", "missing",
              "finished", "rows", "CPU%", "RSS_MiB", "goals", "predict", "foreign", "others",
              "progr/s", "fleet%", "drops");
  bool ok = true;
  for (int i = 0; i < o.instances; ++i) {
    const InstanceResult& r = results[static_cast<std::size_t>(i)];
    std::printf("%-8s %-13s %6.0f %8.2f %8.2f %8.2f %8.2f %7.0f %8.0f %8.0f %6.1f %8.1f %8.0f "
                "%7.0f %6.0f %6.0f %8.0f %6.1f %7.0f\n",
                r.environment.c_str(), hosts ? hosts->address(i).c_str() : "this", r.robots,
                r.p50, r.p99, r.max, r.ping_p99, r.missing, r.finished, r.rows,
                r.service_cpu_pct, r.rss1_mb, r.goals, r.published, r.foreign,
                r.other_predictions, r.progress_per_s, r.bench_cpu_pct, r.udp_drops);
    const bool good = r.complete() && r.foreign == 0 && r.published == r.goals &&
                      (o.instances == 1 || r.other_predictions > 0);
    if (!good) {
      ok = false;
      std::printf("  %s incomplete: missing %.0f, rows %.0f of %.0f, write errors %.0f, foreign "
                  "samples %.0f, predictions published %.0f for %.0f goals; log %s\n",
                  r.environment.c_str(), r.missing, r.rows, r.finished, r.write_errors,
                  r.foreign, r.published, r.goals, r.log_file.c_str());
    }
  }
  std::printf("columns: goals = GoalReached its shard wrote, predict = predictions the instance "
              "published (its metrics), foreign = agent samples its DDS readers received of an "
              "environment it does not own, others = predictions of the other instances its "
              "host's observer received (the hosts reach each other), progr/s = progress samples "
              "its fleet wrote per second (10 per robot asked), fleet%% = CPU of its fleet, "
              "observer and ping (%% of a core), drops = UDP receive-buffer drops in its host\n");
  double robots = 0, missing = 0, finished = 0, rows = 0, progress = 0;
  for (const InstanceResult& r : results) {
    robots += r.robots;
    missing += r.missing;
    finished += r.finished;
    rows += r.rows;
    progress += r.progress_per_s;
  }
  std::printf("all: %.0f robots, %.0f progress samples/s written, %.0f missing predictions, %.0f "
              "tasks finished, %.0f finished rows; per instance the samples received of its own "
              "environment:",
              robots, progress, missing, finished, rows);
  for (const InstanceResult& r : results) std::printf(" %.0f", r.samples_own);
  std::printf("; load average %s -> %s\n", results.front().load0.c_str(),
              results.back().load1.c_str());
  return o.check && !ok ? 2 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Options o = parse(argc, argv);
    std::signal(SIGPIPE, SIG_IGN);
    if (o.worker) return run_worker(o);
    if (o.netns) {
      const std::string why = punctual::bench::NetnsHosts::unusable();
      if (!why.empty()) {
        const char* require = std::getenv("PUNCTUAL_REQUIRE_NETNS");
        std::fprintf(stderr, "punctual-bench-load: %s\n", why.c_str());
        return require != nullptr && std::string(require) == "1" ? 1 : 77;
      }
    }
    if (o.instances > 0) return run_shards(o);

    BenchDatabase database;
    InstanceSetup setup;
    setup.conninfo = database.conninfo();
    setup.environment = kEnvironment;
    setup.tag = std::to_string(::getpid());
    setup.partition = "bench_load_" + setup.tag;
    const InstanceResult r = run_instance(o, setup);
    print_report(r);
    if (!o.rss_csv.empty()) std::printf("RSS series written to %s\n", o.rss_csv.c_str());
    if (o.check && !r.complete()) {
      std::fprintf(stderr, "punctual-bench-load: check failed (%.0f missing, %.0f predictions, "
                   "%.0f of %.0f finished tasks in PostgreSQL, %.0f write errors); service log "
                   "in %s\n",
                   r.missing, r.predictions, r.rows, r.finished, r.write_errors,
                   r.log_file.c_str());
      return 2;
    }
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
