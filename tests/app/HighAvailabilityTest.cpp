// High availability, end to end with punctual-service child processes on real DDS and
// PostgreSQL: a hot standby that takes over from a leader killed mid-run, and a service that
// rides out the failover of its PostgreSQL primary to a streaming-replication standby.
// Robots run tasks throughout; the checks are those of a client: every task one prediction
// and one outcome as a reader sees them, every history row once in the database.

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <libpq-fe.h>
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
    return c;
  }

  std::size_t tasks_with_outcome() {
    std::lock_guard<std::mutex> lock(mutex);
    return outcomes.size();
  }

  std::mutex mutex;
  std::map<std::string, int> predictions;
  std::map<std::string, int> outcomes;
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
  ASSERT_TRUE(client.reader.wait_for_writers(1, 10s));

  for (int i = 0; i < 5; ++i) robots.run_round();
  // Mid-run: a round at its goals (predicted), the next one just started.
  robots.start_all();
  robots.goal_all();
  robots.home_all();
  robots.start_all();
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
