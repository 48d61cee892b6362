// High availability, end to end with punctual-service child processes on real DDS and
// PostgreSQL: a hot standby that takes over from a leader killed mid-run, and a service that
// rides out the failover of its PostgreSQL primary to a streaming-replication standby.
// Robots run tasks throughout; the checks are those of a client: every task one prediction
// and one outcome as a reader sees them, every history row once in the database.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <libpq-fe.h>
#include <sys/wait.h>
#include <sys/stat.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <punctual/agent/TaskAgent.hpp>
#include <punctual/dds/DdsAgentEvents.hpp>
#include <punctual/dds/DdsServiceOutput.hpp>

#include "AppTestSupport.hpp"

namespace punctual {
namespace {

using namespace std::chrono_literals;
using test::Child;
using test::eventually;

constexpr const char* kEnv = "wh-ha";
constexpr int kRobots = 6;

RouteKey ha_route() {
  RouteKey r;
  r.environment = kEnv;
  r.home = Station{"dock-1", Point{0.0, 0.0}};
  r.goal = Station{"shelf-7", Point{24.0, 10.0}};
  return r;
}

// One value from PostgreSQL; nullopt when the server cannot answer.
std::optional<long long> scalar(const std::string& conninfo, const std::string& sql) {
  PGconn* c = PQconnectdb(conninfo.c_str());
  std::optional<long long> value;
  if (PQstatus(c) == CONNECTION_OK) {
    PGresult* r = PQexec(c, sql.c_str());
    if (PQresultStatus(r) == PGRES_TUPLES_OK && PQntuples(r) == 1) {
      value = std::atoll(PQgetvalue(r, 0, 0));
    }
    PQclear(r);
  }
  PQfinish(c);
  return value;
}

// What a client of the service receives: predictions and outcomes per task.
struct Client {
  explicit Client(const std::string& partition)
      : participant(test::local_dds(partition, "ha-client")),
        reader(participant, callbacks(), dispatcher) {}

  ServiceOutputCallbacks callbacks() {
    ServiceOutputCallbacks c;
    c.on_prediction = [this](const PredictionMessage& m) {
      std::lock_guard<std::mutex> lock(mutex);
      ++predictions[m.task_id];
    };
    c.on_outcome = [this](const OutcomeMessage& m) {
      std::lock_guard<std::mutex> lock(mutex);
      ++outcomes[m.task_id];
    };
    c.on_summary = [](const EnvironmentSummary&) {};
    c.on_task_accepted = [this](const TaskAcceptedMessage& m) {
      std::lock_guard<std::mutex> lock(mutex);
      accepted.insert(m.task_id);
    };
    return c;
  }

  // True once every task of `tasks` was accepted, within `timeout`.
  bool wait_accepted(const std::vector<std::string>& tasks, std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      {
        std::lock_guard<std::mutex> lock(mutex);
        if (std::all_of(tasks.begin(), tasks.end(),
                        [this](const std::string& t) { return accepted.count(t) != 0; })) {
          return true;
        }
      }
      if (std::chrono::steady_clock::now() >= deadline) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }

  std::size_t tasks_with_outcome() {
    std::lock_guard<std::mutex> lock(mutex);
    return outcomes.size();
  }

  std::mutex mutex;
  std::map<std::string, int> predictions;
  std::map<std::string, int> outcomes;
  std::set<std::string> accepted;
  DdsParticipant participant;
  DdsDispatcher dispatcher;
  DdsServiceOutputReader reader;
};

// kRobots robots running tasks in rounds: every robot starts, then every robot reaches its
// goal, then every robot comes home.
struct Robots {
  explicit Robots(const std::string& partition)
      : participant(test::local_dds(partition, "ha-robots")), writer(participant) {
    for (int i = 0; i < kRobots; ++i) {
      agents.push_back(std::make_unique<TaskAgent>("r" + std::to_string(i), writer));
    }
  }

  void start_all() {
    ++round;
    for (int i = 0; i < kRobots; ++i) {
      TaskAssignment a;
      a.task_id = "t" + std::to_string(round) + "-" + std::to_string(i);
      a.route = ha_route();
      a.known_obstacles = {Point{8.0, 3.0}};
      a.deadline_s = 100.0;
      t0 = 1.75e9 + round * 1000.0;
      agents[i]->start(a, t0);
      tasks.push_back(a.task_id);
    }
  }
  void goal_all() {
    for (int i = 0; i < kRobots; ++i) agents[i]->goal_reached(t0 + 40.0 + i);
  }
  void home_all() {
    for (int i = 0; i < kRobots; ++i) {
      agents[i]->leave_goal(t0 + 41.0 + i);
      agents[i]->home_reached(t0 + 95.0 + 2 * i);
    }
  }
  // A whole round, paced so that the service sees the phases apart.
  void run_round() {
    start_all();
    std::this_thread::sleep_for(15ms);
    goal_all();
    std::this_thread::sleep_for(15ms);
    home_all();
    std::this_thread::sleep_for(15ms);
  }

  DdsParticipant participant;
  DdsAgentEventWriter writer;
  std::vector<std::unique_ptr<TaskAgent>> agents;
  std::vector<std::string> tasks;
  int round = 0;
  double t0 = 0.0;
};

// The time stamp of a service log line ("ts=2026-12-19T21:40:28.170+00:00 ..."), UTC.
std::optional<std::chrono::system_clock::time_point> line_time(const std::string& line) {
  const auto at = line.find("ts=");
  if (at == std::string::npos) return std::nullopt;
  std::tm tm{};
  int ms = 0;
  if (std::sscanf(line.c_str() + at, "ts=%d-%d-%dT%d:%d:%d.%d", &tm.tm_year, &tm.tm_mon,
                  &tm.tm_mday, &tm.tm_hour, &tm.tm_min, &tm.tm_sec, &ms) != 7) {
    return std::nullopt;
  }
  tm.tm_year -= 1900;
  tm.tm_mon -= 1;
  return std::chrono::system_clock::from_time_t(timegm(&tm)) + std::chrono::milliseconds(ms);
}

// The first line of `child` containing `text`, if any.
std::optional<std::string> first_line(const Child& child, const std::string& text) {
  for (const std::string& l : child.lines()) {
    if (l.find(text) != std::string::npos) return l;
  }
  return std::nullopt;
}

std::vector<std::string> service_argv(const std::string& conninfo, const std::string& config,
                                      const std::string& partition, const std::string& journal,
                                      bool standby) {
  std::vector<std::string> argv = {
      PUNCTUAL_SERVICE_BIN, "--config", config, "--database", conninfo,
      "--journal-dir", journal, "--database-start-wait", "30",
      "--domain", std::to_string(test::test_domain()), "--partition", partition,
      "--qos-profiles", test::profiles_file(), "--participant-profile",
      "punctual_participant_local", "--min-history", "2", "--log-level", "info"};
  if (standby) argv.emplace_back("--standby");
  return argv;
}

// Every task once in the database, finished, with one history row; every task one
// prediction and one outcome at the client.
void expect_each_task_once(const std::string& conninfo, Client& client,
                           const std::vector<std::string>& tasks) {
  const auto n = static_cast<long long>(tasks.size());
  EXPECT_TRUE(eventually([&] {
    return scalar(conninfo, "SELECT count(*) FROM tasks WHERE state = 'finished'") == n;
  }, 20s)) << "finished: " << scalar(conninfo, "SELECT count(*) FROM tasks WHERE state = 'finished'").value_or(-1);
  EXPECT_EQ(scalar(conninfo, "SELECT count(*) FROM tasks"), n);
  EXPECT_EQ(scalar(conninfo, "SELECT count(*) FROM history"), n);
  EXPECT_EQ(scalar(conninfo, "SELECT count(DISTINCT task_id) FROM history"), n);
  EXPECT_EQ(scalar(conninfo, "SELECT count(*) FROM tasks WHERE prediction IS NOT NULL"), n);
  EXPECT_EQ(scalar(conninfo, "SELECT tasks_finished FROM environments WHERE id = '" +
                                 std::string(kEnv) + "'"),
            n);
  EXPECT_TRUE(eventually([&] { return client.tasks_with_outcome() == tasks.size(); }, 10s));
  std::lock_guard<std::mutex> lock(client.mutex);
  int missing = 0, twice = 0;
  for (const std::string& id : tasks) {
    const int p = client.predictions.count(id) ? client.predictions[id] : 0;
    const int o = client.outcomes.count(id) ? client.outcomes[id] : 0;
    if (p == 0 || o == 0) ++missing;
    if (p > 1 || o > 1) ++twice;
    EXPECT_EQ(p, 1) << "predictions of " << id;
    EXPECT_EQ(o, 1) << "outcomes of " << id;
  }
  std::printf("[ figures  ] tasks=%zu missing=%d seen_twice=%d\n", tasks.size(), missing, twice);
}


// Runs a shell command (as postgres when this process is root: the server refuses root);
// true when it exits 0. Its output goes to `log`.
bool run_pg(const std::string& command, const std::string& log) {
  const std::string as = ::geteuid() == 0 ? "runuser -u postgres -- " : "";
  const std::string line = as + command + " >>" + log + " 2>&1";
  const int status = std::system(line.c_str());
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

int free_port(int other = 0) {
  for (;;) {
    FILE* f = ::popen(PUNCTUAL_FREE_PG_PORT, "r");
    int port = 0;
    if (f != nullptr) {
      if (std::fscanf(f, "%d", &port) != 1) port = 0;
      ::pclose(f);
    }
    if (port == 0) throw std::runtime_error("deploy/free-pg-port.sh found no port");
    if (port != other) return port;
  }
}

// A PostgreSQL 15 primary and its streaming-replication hot standby (pg_basebackup -R),
// synchronous (a commit the primary acknowledged is on the standby), in a temporary folder
// of the test's own, on free ports; both stopped and removed on destruction.
class ReplicatedCluster {
 public:
  ReplicatedCluster() {
    char name[] = "/tmp/punctual-ha-pg-XXXXXX";
    if (::mkdtemp(name) == nullptr) throw std::runtime_error("mkdtemp failed");
    dir_ = name;
    log_ = dir_ + "/commands.log";
    if (::geteuid() == 0 && std::system(("chown postgres " + dir_).c_str()) != 0) {
      throw std::runtime_error("chown postgres " + dir_ + " failed");
    }
    const std::string bin = "/usr/lib/postgresql/15/bin/";
    const std::string primary = dir_ + "/primary", standby = dir_ + "/standby";
    must(run_pg(bin + "initdb -D " + primary + " -A trust -U postgres --no-sync", log_), "initdb");
    must(run_pg("sh -c \"printf '%s\\n' \\\"listen_addresses = '127.0.0.1'\\\" "
                "\\\"unix_socket_directories = '" + dir_ + "'\\\" >> " + primary +
                    "/postgresql.conf\"",
                log_),
         "configuring the primary");
    must(start_on_a_free_port(primary, "postgresql.conf", 0, primary_port_),
         "starting the primary");
    must(run_pg(bin + "psql -h 127.0.0.1 -p " + std::to_string(primary_port_) +
                    " -U postgres -d postgres -qc 'CREATE DATABASE punctual'",
                log_),
         "CREATE DATABASE");
    must(run_pg(bin + "pg_basebackup -h 127.0.0.1 -p " + std::to_string(primary_port_) +
                    " -U postgres -D " + standby + " -R -X stream -c fast",
                log_),
         "pg_basebackup");
    must(start_on_a_free_port(standby, "postgresql.auto.conf", primary_port_, standby_port_),
         "starting the standby");
    must(eventually([&] {
           return scalar(primary_conninfo("postgres"),
                         "SELECT count(*) FROM pg_stat_replication WHERE state = 'streaming'") ==
                  1;
         }, 30s),
         "replication streaming");
    // Synchronous from now on (not before: the standby's copy must not wait for itself once
    // promoted, and CREATE DATABASE above would have waited for a standby not there yet).
    must(run_pg(bin + "psql -h 127.0.0.1 -p " + std::to_string(primary_port_) +
                    " -U postgres -d postgres -qc \"ALTER SYSTEM SET synchronous_standby_names "
                    "= '*'\" -c 'SELECT pg_reload_conf()'",
                log_),
         "synchronous_standby_names");
    must(eventually([&] {
           return scalar(primary_conninfo("postgres"),
                         "SELECT count(*) FROM pg_stat_replication WHERE sync_state = 'sync'") ==
                  1;
         }, 30s),
         "synchronous replication");
  }

  ~ReplicatedCluster() {
    const std::string bin = "/usr/lib/postgresql/15/bin/";
    run_pg(bin + "pg_ctl -D " + dir_ + "/standby stop -m immediate", log_);
    run_pg(bin + "pg_ctl -D " + dir_ + "/primary stop -m immediate", log_);
    std::system(("rm -rf " + dir_).c_str());
  }
  ReplicatedCluster(const ReplicatedCluster&) = delete;
  ReplicatedCluster& operator=(const ReplicatedCluster&) = delete;

  /// Both servers, the writable one chosen by libpq.
  std::string conninfo() const {
    return "host=127.0.0.1,127.0.0.1 port=" + std::to_string(primary_port_) + "," +
           std::to_string(standby_port_) +
           " user=postgres dbname=punctual target_session_attrs=read-write connect_timeout=2";
  }
  std::string primary_conninfo(const std::string& db = "punctual") const {
    return "host=127.0.0.1 port=" + std::to_string(primary_port_) + " user=postgres dbname=" + db;
  }
  std::string standby_conninfo() const {
    return "host=127.0.0.1 port=" + std::to_string(standby_port_) +
           " user=postgres dbname=punctual";
  }
  /// The primary dies (immediate shutdown: no checkpoint, connections cut).
  bool stop_primary() {
    return run_pg("/usr/lib/postgresql/15/bin/pg_ctl -D " + dir_ + "/primary stop -m immediate",
                  log_);
  }
  /// The standby becomes the primary (waits until it accepts writes).
  bool promote_standby() {
    return run_pg("/usr/lib/postgresql/15/bin/pg_ctl -D " + dir_ + "/standby promote -w", log_);
  }

 private:
  bool start(const std::string& data) {
    return run_pg("/usr/lib/postgresql/15/bin/pg_ctl -D " + data + " -l " + data +
                      ".log -w -t 30 start",
                  log_);
  }
  // Starts the server of `data` on a port free-pg-port.sh finds (not `other`), set at the end
  // of its `conf` file. A port found free may be taken by another process before the server
  // binds it (tests run in parallel): then once more on another port, at most 5 times.
  bool start_on_a_free_port(const std::string& data, const std::string& conf, int other,
                            int& port) {
    for (int attempt = 0; attempt < 5; ++attempt) {
      port = free_port(other);
      if (!run_pg("sh -c \"echo 'port = " + std::to_string(port) + "' >> " + data + "/" + conf +
                      "\"",
                  log_)) {
        return false;
      }
      if (start(data)) return true;
    }
    return false;
  }
  void must(bool ok, const std::string& what) const {
    if (!ok) throw std::runtime_error(what + " failed (see " + log_ + ")");
  }
  std::string dir_;
  std::string log_;
  int primary_port_ = 0;
  int standby_port_ = 0;
};

class HighAvailability : public ::testing::Test {
 protected:
  void SetUp() override {
    PUNCTUAL_NEED_PG();
    partition = test::unique_partition();
    journals = ::testing::TempDir() + "punctual-ha-" + partition;
  }
  std::string partition;
  std::string journals;
};

// Two instances for one environment: the leader is killed (SIGKILL) with tasks in flight and
// robots going on; the standby takes the leadership (the advisory lock is released with the
// dead leader's session) and the start, within 2 s, and nothing is lost or seen twice.
TEST_F(HighAvailability, TheStandbyTakesOverFromAKilledLeaderWithinTwoSeconds) {
  test::FreshDatabase db;
  const std::string config = test::environments_config({kEnv});
  auto leader = std::make_unique<Child>(
      service_argv(db.conninfo(), config, partition, journals + "-a", false));
  ASSERT_TRUE(leader->wait_for_line("event=ready"));
  Child standby(service_argv(db.conninfo(), config, partition, journals + "-b", true));
  ASSERT_TRUE(standby.wait_for_line("event=standing_by reason=\"held by another instance\""));
  ASSERT_TRUE(standby.wait_for_line("event=following_leader"));
  Client client(partition);
  Robots robots(partition);
  ASSERT_TRUE(robots.writer.wait_for_readers(1, 10s));
  // The leader's writers and the standby's (made up front): matched to the standby's alone,
  // the client would miss the leader's first predictions (only the latest is kept).
  ASSERT_TRUE(client.reader.wait_for_writers(2, 10s));

  for (int i = 0; i < 5; ++i) robots.run_round();
  // Mid-run: a round at its goals (predicted), the next one just started.
  robots.start_all();
  robots.goal_all();
  robots.home_all();
  robots.start_all();
  // The leader has accepted the new round (what the standby must not publish again).
  const std::vector<std::string> round(robots.tasks.end() - kRobots, robots.tasks.end());
  ASSERT_TRUE(client.wait_accepted(round, 10s));
  const auto killed = std::chrono::system_clock::now();
  leader->kill_now();
  // The robots go on while the standby takes over (their writers wait a while for the dead
  // leader's acknowledgements: the time is taken from the standby's log).
  robots.goal_all();
  robots.home_all();
  ASSERT_TRUE(standby.wait_for_line("event=ready", 10s));
  const auto took = line_time(first_line(standby, "event=takeover").value_or(""));
  const auto ready = line_time(first_line(standby, "event=ready").value_or(""));
  ASSERT_TRUE(took && ready);
  const double lock_s = std::chrono::duration<double>(*took - killed).count();
  const double takeover_s = std::chrono::duration<double>(*ready - killed).count();
  std::printf("[ figures  ] kill_to_lock_s=%.3f kill_to_ready_s=%.3f\n", lock_s, takeover_s);
  EXPECT_LT(takeover_s, 2.0);
  for (int i = 0; i < 5; ++i) robots.run_round();

  expect_each_task_once(db.conninfo(), client, robots.tasks);
  bool skipped = false;
  for (const std::string& l : standby.lines()) {
    if (l.find("event=taken_over") != std::string::npos) {
      std::printf("[ figures  ] %s\n", l.c_str());
      skipped = l.find("not_republished=0") == std::string::npos;
    }
  }
  EXPECT_TRUE(skipped) << "the standby republished everything the leader had published";
  EXPECT_EQ(standby.terminate(), 0);
}

// The service on a primary and its streaming-replication standby, with a multi-host conninfo
// (target_session_attrs=read-write). The primary dies mid-run with tasks in flight; the robots
// go on; the standby is promoted; the service's writes (held in its journal meanwhile) reach
// the new primary, and its leadership is taken again there: every row once, nothing lost.
TEST_F(HighAvailability, APostgresFailoverToThePromotedStandbyLosesAndDuplicatesNothing) {
  if (::access("/usr/lib/postgresql/15/bin/pg_basebackup", X_OK) != 0) {
    FAIL() << "postgresql-15 binaries needed in /usr/lib/postgresql/15/bin";
  }
  ReplicatedCluster pg;
  const std::string config = test::environments_config({kEnv});
  Child service(service_argv(pg.conninfo(), config, partition, journals + "-f", false));
  ASSERT_TRUE(service.wait_for_line("event=ready"));
  Client client(partition);
  Robots robots(partition);
  ASSERT_TRUE(robots.writer.wait_for_readers(1, 10s));
  ASSERT_TRUE(client.reader.wait_for_writers(1, 10s));

  for (int i = 0; i < 4; ++i) robots.run_round();
  ASSERT_TRUE(eventually([&] {
    return scalar(pg.primary_conninfo(), "SELECT count(*) FROM history") == 4 * kRobots;
  }));
  robots.start_all();
  robots.goal_all();
  ASSERT_TRUE(pg.stop_primary());
  const auto stopped = std::chrono::system_clock::now();
  // While no server takes writes: the rest of the round and two more, served as usual.
  robots.home_all();
  for (int i = 0; i < 2; ++i) robots.run_round();
  ASSERT_TRUE(service.wait_for_line("event=store_unavailable", 10s));
  ASSERT_TRUE(pg.promote_standby());
  const auto promoted = std::chrono::system_clock::now();
  ASSERT_TRUE(service.wait_for_line("event=store_available", 20s));
  ASSERT_TRUE(service.wait_for_line("event=leadership_held", 10s));
  const auto available = line_time(first_line(service, "event=store_available").value_or(""));
  ASSERT_TRUE(available);
  std::printf("[ figures  ] primary_down_s=%.3f promotion_to_writes_s=%.3f\n",
              std::chrono::duration<double>(promoted - stopped).count(),
              std::chrono::duration<double>(*available - promoted).count());
  for (int i = 0; i < 3; ++i) robots.run_round();

  EXPECT_EQ(scalar(pg.primary_conninfo(), "SELECT 1"), std::nullopt);  // still down
  expect_each_task_once(pg.standby_conninfo(), client, robots.tasks);
  EXPECT_EQ(service.terminate(), 0);
}

// A leader already leads the environment: a second instance not started as a standby says so
// and exits.
TEST_F(HighAvailability, ASecondLeaderIsRefusedWithAClearMessage) {
  test::FreshDatabase db;
  const std::string config = test::environments_config({kEnv});
  Child leader(service_argv(db.conninfo(), config, partition, journals + "-a", false));
  ASSERT_TRUE(leader.wait_for_line("event=ready"));
  std::vector<std::string> argv =
      service_argv(db.conninfo(), config, partition, journals + "-b", false);
  argv[8] = "0";  // --database-start-wait 0: the leadership is waited for 5 s
  Child second(argv);
  EXPECT_EQ(second.wait_exit(20s), 1);
  EXPECT_TRUE(second.wait_for_line("another instance leads them", 1s));
  EXPECT_EQ(leader.terminate(), 0);
}

}  // namespace
}  // namespace punctual
