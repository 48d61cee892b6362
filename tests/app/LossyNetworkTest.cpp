// Lifecycle events across a lossy network, with the real binaries: punctual-service in one
// network namespace, two punctual-agent processes in another, joined by a veth pair on
// which iptables drops a share of the UDP packets at random in both directions
// (`-m statistic --mode random`), discovery included. The agents publish 60 tasks each from
// a file without waiting for any answer; every task must reach PostgreSQL finished, none
// abandoned or replaced.
//
// Needs root, `ip` and `iptables` (deploy/install-deps.sh installs them). Skipped without
// them unless PUNCTUAL_REQUIRE_NETNS=1 (tests/run.sh sets it when run as root): then it fails.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "AppTestSupport.hpp"

namespace punctual {
namespace {

using namespace std::chrono_literals;
using test::Child;
using test::eventually;
using test::FreshDatabase;

int run(const std::string& command) { return std::system((command + " >/dev/null 2>&1").c_str()); }

bool netns_usable(std::string* why) {
  if (::geteuid() != 0) {
    *why = "needs root for network namespaces";
    return false;
  }
  if (run("command -v ip") != 0 || run("command -v iptables") != 0) {
    *why = "needs ip and iptables (deploy/install-deps.sh)";
    return false;
  }
  return true;
}

// 20 % unless PUNCTUAL_TEST_LOSS_PERCENT says otherwise (to measure other rates by hand).
int loss_percent() {
  const char* v = std::getenv("PUNCTUAL_TEST_LOSS_PERCENT");
  return v != nullptr && *v != '\0' ? std::atoi(v) : 20;
}

// Two namespaces joined by a veth pair, each dropping `percent` of the UDP packets it
// receives; removed (with the pair) on destruction.
class LossyLink {
 public:
  explicit LossyLink(int percent) {
    const std::string tag = std::to_string(::getpid() % 100000);
    service_ns_ = "pq-svc-" + tag;
    agents_ns_ = "pq-agt-" + tag;
    const std::string net = "10.213." + std::to_string(::getpid() % 250) + ".";
    const std::string probability = std::to_string(percent / 100.0);
    const std::vector<std::string> steps = {
        "ip netns add " + service_ns_,
        "ip netns add " + agents_ns_,
        "ip link add pqs" + tag + " type veth peer name pqa" + tag,
        "ip link set pqs" + tag + " netns " + service_ns_,
        "ip link set pqa" + tag + " netns " + agents_ns_,
        ns(service_ns_) + "ip addr add " + net + "1/24 dev pqs" + tag,
        ns(agents_ns_) + "ip addr add " + net + "2/24 dev pqa" + tag,
        ns(service_ns_) + "ip link set lo up",
        ns(agents_ns_) + "ip link set lo up",
        ns(service_ns_) + "ip link set pqs" + tag + " up",
        ns(agents_ns_) + "ip link set pqa" + tag + " up",
        // DDS discovery is multicast: route it over the pair.
        ns(service_ns_) + "ip route add 224.0.0.0/4 dev pqs" + tag,
        ns(agents_ns_) + "ip route add 224.0.0.0/4 dev pqa" + tag,
        ns(service_ns_) + "iptables -A INPUT -i pqs" + tag +
            " -p udp -m statistic --mode random --probability " + probability + " -j DROP",
        ns(agents_ns_) + "iptables -A INPUT -i pqa" + tag +
            " -p udp -m statistic --mode random --probability " + probability + " -j DROP",
    };
    for (const std::string& step : steps) {
      if (run(step) != 0) {
        remove();
        throw std::runtime_error("network set-up failed at: " + step);
      }
    }
  }
  ~LossyLink() { remove(); }
  LossyLink(const LossyLink&) = delete;
  LossyLink& operator=(const LossyLink&) = delete;

  /// argv prefixed to run in the service's or the agents' namespace.
  std::vector<std::string> in_service_ns(std::vector<std::string> argv) const {
    return prefixed(service_ns_, std::move(argv));
  }
  std::vector<std::string> in_agents_ns(std::vector<std::string> argv) const {
    return prefixed(agents_ns_, std::move(argv));
  }
  /// Packets dropped so far in the namespace (both chains' counters).
  long long dropped(bool service_side) const {
    const std::string command = ns(service_side ? service_ns_ : agents_ns_) +
                                "iptables -L INPUT -v -n -x 2>/dev/null";
    FILE* p = ::popen(command.c_str(), "r");
    if (p == nullptr) return -1;
    long long n = 0;
    char line[512];
    while (std::fgets(line, sizeof line, p) != nullptr) {
      long long packets = 0;
      char target[64] = {0};
      if (std::sscanf(line, " %lld %*s %63s", &packets, target) == 2 &&
          std::string(target) == "DROP") {
        n += packets;
      }
    }
    ::pclose(p);
    return n;
  }

 private:
  static std::string ns(const std::string& name) { return "ip netns exec " + name + " "; }
  static std::vector<std::string> prefixed(const std::string& name, std::vector<std::string> argv) {
    argv.insert(argv.begin(), {"/usr/sbin/ip", "netns", "exec", name});
    return argv;
  }
  void remove() {
    run("ip netns del " + service_ns_);  // takes the veth pair with it
    run("ip netns del " + agents_ns_);
  }
  std::string service_ns_;
  std::string agents_ns_;
};

std::vector<std::string> with(std::vector<std::string> argv, const std::vector<std::string>& more) {
  argv.insert(argv.end(), more.begin(), more.end());
  return argv;
}

// `tasks` complete tasks of `robot`, 9 lines each, as a robot stack logs them.
std::string write_tasks(const std::string& robot, int tasks) {
  const std::string path = ::testing::TempDir() + "punctual-lossy-" + robot + "-" +
                           std::to_string(::getpid()) + ".jsonl";
  std::ofstream out(path);
  double t = 1750000000.0;
  const auto pose = [&](double at, double x) {
    out << R"({"type":"pose","time":)" << at << R"(,"x":)" << x << R"(,"y":0,"velocity":1})"
        << "\n";
  };
  const auto status = [&](double at, const char* s) {
    out << R"({"type":"status","time":)" << at << R"(,"status":")" << s << "\"}\n";
  };
  out.precision(12);
  for (int i = 0; i < tasks; ++i) {
    out << R"({"type":"task","time":)" << t << R"(,"task_id":")" << robot << "-" << i
        << R"(","environment":"wh-lossy","home":{"name":"dock-1","x":0,"y":0},)"
        << R"("goal":{"name":"shelf-4","x":20,"y":0},"deadline_s":100})" << "\n";
    pose(t + 5, 5);
    pose(t + 10, 10);
    status(t + 20, "goal_reached");
    status(t + 21, "leaving_goal");
    pose(t + 30, 10);
    pose(t + 40, 0);
    status(t + 41, "home_reached");
    t += 100.0;
  }
  return path;
}

TEST(LossyNetwork, AgentsThatDoNotWaitLoseNoTaskAcrossALossyLinkBetweenNamespaces) {
  PUNCTUAL_NEED_PG();
  std::string why;
  if (!netns_usable(&why)) {
    const char* required = std::getenv("PUNCTUAL_REQUIRE_NETNS");
    if (required != nullptr && std::string(required) == "1") FAIL() << why;
    GTEST_SKIP() << why;
  }
  constexpr int kTasks = 60;
  FreshDatabase db;
  LossyLink link(loss_percent());
  const std::string partition = test::unique_partition();
  const std::vector<std::string> dds = {"--domain", std::to_string(test::test_domain()),
                                        "--partition", partition, "--qos-profiles",
                                        test::profiles_file(), "--participant-profile",
                                        "punctual_participant_udp"};
  const auto started = std::chrono::steady_clock::now();
  // PGHOST is localhost, which inside the namespace is the namespace's own: the service
  // reaches PostgreSQL by its UNIX socket instead, as the OS user it runs as.
  if (db.scalar("SELECT count(*) FROM pg_roles WHERE rolname = 'root'") == 0) {
    db.execute("CREATE ROLE root LOGIN SUPERUSER");
  }
  const std::string conninfo = db.conninfo() + " host=/var/run/postgresql user=root";
  Child service(link.in_service_ns(
      with({PUNCTUAL_SERVICE_BIN, "--config", test::environments_config({"wh-lossy"}),
            "--database", conninfo, "--log-level", "info"},
           dds)));
  ASSERT_TRUE(service.wait_for_line("event=ready", 30s));
  const std::vector<std::string> robots = {"robot-l1", "robot-l2"};
  std::vector<std::string> files;
  std::vector<std::unique_ptr<Child>> agents;
  for (const std::string& robot : robots) {
    files.push_back(write_tasks(robot, kTasks));
    agents.push_back(std::make_unique<Child>(
        link.in_agents_ns(with({PUNCTUAL_AGENT_BIN, "--robot-id", robot, "--wait-for-service",
                                "30", "--ack-timeout", "60"},
                               dds)),
        files.back()));
  }
  for (std::size_t i = 0; i < agents.size(); ++i) {
    SCOPED_TRACE(robots[i]);
    EXPECT_EQ(agents[i]->wait_exit(110s), 0);
    bool summary = false;
    for (const std::string& l : agents[i]->lines()) {
      if (l.find("done lines=") != std::string::npos) {
        summary = true;
        std::printf("%s: %s\n", robots[i].c_str(), l.c_str());
        EXPECT_NE(l.find("errors=0"), std::string::npos) << l;
        EXPECT_NE(l.find("undelivered=0"), std::string::npos) << l;
      }
    }
    EXPECT_TRUE(summary) << "no summary line";
    std::remove(files[i].c_str());
  }
  const auto completed = [&] {
    return db.scalar("SELECT count(*) FROM tasks WHERE state = 'finished' AND "
                     "end_reason = 'completed'");
  };
  EXPECT_TRUE(eventually([&] { return completed() == 2 * kTasks; }, 30s));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  std::printf("loss %d %%: %lld of %d tasks completed, %lld other ended, in %.1f s; packets "
              "dropped: %lld at the service, %lld at the agents\n",
              loss_percent(), completed(), 2 * kTasks,
              db.scalar("SELECT count(*) FROM tasks WHERE state <> 'finished' OR "
                        "end_reason <> 'completed'"),
              seconds, link.dropped(true), link.dropped(false));
  EXPECT_EQ(db.scalar("SELECT count(*) FROM tasks WHERE state = 'abandoned'"), 0);
  EXPECT_EQ(db.scalar("SELECT count(*) FROM history"), 2 * kTasks);
  EXPECT_GT(link.dropped(true) + link.dropped(false), 0) << "nothing was dropped: not a test";
  EXPECT_EQ(service.terminate(15s), 0);
}

}  // namespace
}  // namespace punctual
