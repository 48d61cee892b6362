// Discovery through Fast DDS discovery servers where multicast does not cross subnets, with
// the real binaries in three network namespaces the test creates: punctual-service in one,
// punctual-agent and punctual-monitor in another, two discovery servers
// (fast-discovery-server, package fastdds-tools) in a third that bridges the other two.
// Multicast is off: no multicast route anywhere, and iptables drops 239.255.0.0/16 in every
// namespace. Without dds.discovery nothing matches (so multicast is really off); with
// --discovery naming both servers, a task goes through and its prediction reaches the
// monitor, even though the first server is stopped before the agent starts. The same over
// an IPv6-only network, through a server on an IPv6 address.
//
// Needs root, `ip`, `iptables` and fast-discovery-server (deploy/install-deps.sh). Skipped
// without them unless PUNCTUAL_REQUIRE_NETNS=1 (tests/run.sh sets it when run as root).
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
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

bool usable(std::string* why) {
  if (::geteuid() != 0) {
    *why = "needs root for network namespaces";
    return false;
  }
  if (run("command -v ip") != 0 || run("command -v iptables") != 0 ||
      run("command -v ip6tables") != 0 || run("command -v fast-discovery-server") != 0) {
    *why = "needs ip, iptables, ip6tables and fast-discovery-server (deploy/install-deps.sh)";
    return false;
  }
  return true;
}

// Namespaces "service" (.1) and "agents" (.2), each joined by a veth pair to a bridge in
// "servers" (.3), with no multicast route and multicast dropped; removed on destruction.
// IPv6 only (`ipv6`): the links have IPv6 addresses fd00:214:N::1..3 and no IPv4 ones, and
// DDS's IPv6 multicast (ff1e::/16, ff0e::/16) is dropped too (not ff02::/16: neighbour
// discovery needs it).
class ThreeHosts {
 public:
  explicit ThreeHosts(bool ipv6 = false) : ipv6_(ipv6) {
    const std::string tag = std::to_string(::getpid() % 100000);
    names_ = {"pq-dsvc-" + tag, "pq-dagt-" + tag, "pq-dsrv-" + tag};
    net_ = ipv6 ? "fd00:214:" + std::to_string(::getpid() % 250) + "::"
                : "10.214." + std::to_string(::getpid() % 250) + ".";
    // nodad: an address is usable at once, not after duplicate address detection.
    const std::string add = ipv6 ? "ip -6 addr add " : "ip addr add ";
    const std::string prefix = ipv6 ? "/64" : "/24";
    const std::string flags = ipv6 ? " nodad" : "";
    const std::string& srv = names_[2];
    std::vector<std::string> steps = {
        "ip netns add " + names_[0], "ip netns add " + names_[1], "ip netns add " + srv,
        ns(srv) + "ip link add br" + tag + " type bridge",
        ns(srv) + add + net_ + "3" + prefix + " dev br" + tag + flags,
        ns(srv) + "ip link set br" + tag + " up",
        ns(srv) + "ip link set lo up",
    };
    for (int i = 0; i < 2; ++i) {
      const std::string host = "pqh" + std::to_string(i) + tag;
      const std::string port = "pqb" + std::to_string(i) + tag;
      steps.push_back("ip link add " + host + " type veth peer name " + port);
      steps.push_back("ip link set " + host + " netns " + names_[i]);
      steps.push_back("ip link set " + port + " netns " + srv);
      steps.push_back(ns(srv) + "ip link set " + port + " master br" + tag);
      steps.push_back(ns(srv) + "ip link set " + port + " up");
      steps.push_back(ns(names_[i]) + add + net_ + std::to_string(i + 1) + prefix + " dev " +
                      host + flags);
      steps.push_back(ns(names_[i]) + "ip link set " + host + " up");
      steps.push_back(ns(names_[i]) + "ip link set lo up");
    }
    for (const std::string& n : names_) {
      steps.push_back(ns(n) + "iptables -A OUTPUT -d 239.255.0.0/16 -j DROP");
      steps.push_back(ns(n) + "iptables -A INPUT -d 239.255.0.0/16 -j DROP");
      if (!ipv6) continue;
      for (const char* scope : {"ff1e::/16", "ff0e::/16"}) {
        steps.push_back(ns(n) + "ip6tables -A OUTPUT -d " + scope + " -j DROP");
        steps.push_back(ns(n) + "ip6tables -A INPUT -d " + scope + " -j DROP");
      }
    }
    for (const std::string& step : steps) {
      if (run(step) != 0) {
        remove();
        throw std::runtime_error("network set-up failed at: " + step);
      }
    }
  }
  ~ThreeHosts() { remove(); }
  ThreeHosts(const ThreeHosts&) = delete;
  ThreeHosts& operator=(const ThreeHosts&) = delete;

  /// argv run in host 0 (service), 1 (agents) or 2 (discovery servers).
  std::vector<std::string> in(int host, std::vector<std::string> argv) const {
    argv.insert(argv.begin(), {"/usr/sbin/ip", "netns", "exec", names_[host]});
    return argv;
  }
  /// The address of host 0, 1 or 2 (IPv6: without brackets).
  std::string address(int host) const { return net_ + std::to_string(host + 1); }
  /// Multicast packets dropped so far in host `host`'s OUTPUT and INPUT chains (IPv4 and,
  /// on an IPv6 network, IPv6).
  long long multicast_dropped(int host) const {
    long long n = 0;
    n += dropped(host, "iptables");
    if (ipv6_) n += dropped(host, "ip6tables");
    return n;
  }

 private:
  long long dropped(int host, const std::string& tool) const {
    long long n = 0;
    for (const char* chain : {"OUTPUT", "INPUT"}) {
      const std::string list = ns(names_[host]) + tool + " -L " + chain + " -v -n -x 2>/dev/null";
      FILE* p = ::popen(list.c_str(), "r");
      if (p == nullptr) return -1;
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
    }
    return n;
  }
  static std::string ns(const std::string& name) { return "ip netns exec " + name + " "; }
  void remove() {
    for (const std::string& n : names_) run("ip netns del " + n);
  }
  bool ipv6_;
  std::vector<std::string> names_;
  std::string net_;
};

std::vector<std::string> with(std::vector<std::string> argv, const std::vector<std::string>& more) {
  argv.insert(argv.end(), more.begin(), more.end());
  return argv;
}

bool has(const Child& c, const std::string& text) {
  for (const std::string& l : c.lines()) {
    if (l.find(text) != std::string::npos) return true;
  }
  return false;
}

TEST(DiscoveryServer, ServiceAndAgentInOtherSubnetsMatchOnlyThroughTheServers) {
  PUNCTUAL_NEED_PG();
  std::string why;
  if (!usable(&why)) {
    const char* required = std::getenv("PUNCTUAL_REQUIRE_NETNS");
    if (required != nullptr && std::string(required) == "1") FAIL() << why;
    GTEST_SKIP() << why;
  }
  FreshDatabase db;
  ThreeHosts hosts;
  const std::string partition = test::unique_partition();
  const std::vector<std::string> dds = {"--domain", std::to_string(test::test_domain()),
                                        "--partition", partition, "--qos-profiles",
                                        test::profiles_file(), "--participant-profile",
                                        "punctual_participant_udp"};
  const std::string servers = "udp://" + hosts.address(2) + ":11811,udp://" +
                              hosts.address(2) + ":11812";
  if (db.scalar("SELECT count(*) FROM pg_roles WHERE rolname = 'root'") == 0) {
    db.execute("CREATE ROLE root LOGIN SUPERUSER");
  }
  // PGHOST is localhost, the namespace's own: PostgreSQL by its UNIX socket instead.
  const std::string conninfo = db.conninfo() + " host=/var/run/postgresql user=root";
  const std::string config = test::environments_config({"wh-ds"});
  const std::string journal = ::testing::TempDir() + "punctual-journal-ds-" + partition;
  const std::string tasks = test::write_task_file("robot-ds", "wh-ds", 1);

  {  // No discovery servers configured: multicast is off, so nothing matches.
    Child service(hosts.in(0, with({PUNCTUAL_SERVICE_BIN, "--config", config, "--database",
                                    conninfo, "--journal-dir", journal, "--log-level", "info"},
                                   dds)));
    ASSERT_TRUE(service.wait_for_line("event=ready", 30s));
    Child agent(hosts.in(1, with({PUNCTUAL_AGENT_BIN, "--robot-id", "robot-ds",
                                  "--wait-for-service", "3", "--ack-timeout", "1"},
                                 dds)),
                "/dev/null");
    EXPECT_TRUE(agent.wait_for_line("no service matched within", 15s));
    agent.wait_exit(15s);
    EXPECT_EQ(service.terminate(15s), 0);
  }
  const long long dropped = hosts.multicast_dropped(0) + hosts.multicast_dropped(1);
  EXPECT_EQ(db.scalar("SELECT count(*) FROM tasks"), 0);

  Child server0(hosts.in(2, {"/usr/bin/fast-discovery-server", "-i", "0", "-l", hosts.address(2),
                             "-p", "11811"}));
  Child server1(hosts.in(2, {"/usr/bin/fast-discovery-server", "-i", "1", "-l", hosts.address(2),
                             "-p", "11812"}));
  Child service(hosts.in(0, with({PUNCTUAL_SERVICE_BIN, "--config", config, "--database", conninfo,
                                  "--journal-dir", journal, "--discovery", servers,
                                  "--log-level", "info"},
                                 dds)));
  ASSERT_TRUE(service.wait_for_line("event=ready", 30s));
  Child monitor(hosts.in(1, with({"/bin/sh", "-c", "exec \"$0\" \"$@\" 1>&2", PUNCTUAL_MONITOR_BIN,
                                  "--log", "--discovery", servers, "--duration", "40",
                                  "--until-outcomes", "1"},
                                 dds)));
  // The monitor found the service (its summary, published at start, came through).
  ASSERT_TRUE(eventually([&] { return has(monitor, "summary wh-ds"); }, 20s));
  // The first server goes away: the second one is enough for the agent to be discovered.
  server0.kill_now();
  const auto started = std::chrono::steady_clock::now();
  Child agent(hosts.in(1, with({PUNCTUAL_AGENT_BIN, "--robot-id", "robot-ds", "--discovery",
                                servers, "--wait-for-service", "20", "--ack-timeout", "20"},
                               dds)),
              tasks);
  EXPECT_EQ(agent.wait_exit(40s), 0);
  EXPECT_FALSE(has(agent, "no service matched"));
  EXPECT_EQ(monitor.wait_exit(30s), 0);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  EXPECT_TRUE(has(monitor, "predict robot-ds")) << "no prediction reached the monitor";
  EXPECT_TRUE(has(monitor, "outcome"));
  EXPECT_TRUE(eventually([&] {
    return db.scalar("SELECT count(*) FROM tasks WHERE state = 'finished'") == 1;
  }, 10s));
  std::printf("multicast off: %lld multicast packets dropped, no match without servers; "
              "through server 1 alone: agent start to outcome at the monitor in %.1f s\n",
              dropped, seconds);
  EXPECT_EQ(service.terminate(15s), 0);
  std::remove(tasks.c_str());
}

// The same over a network that has IPv6 only (no IPv4 address on any link, IPv6 multicast
// dropped): the server listens on an IPv6 address, every piece names it
// udp://[fd00:214:N::3]:11811 and has punctual_participant_udp6 (UDPv6 only). With
// punctual_participant_udp instead (UDPv4, which has only 127.0.0.1 there, and an added
// UDPv6) the monitor never received the service's summary (measured here).
TEST(DiscoveryServer, OverAnIpv6OnlyNetworkTheServiceAndAgentMatchThroughAServer) {
  PUNCTUAL_NEED_PG();
  std::string why;
  if (!usable(&why)) {
    const char* required = std::getenv("PUNCTUAL_REQUIRE_NETNS");
    if (required != nullptr && std::string(required) == "1") FAIL() << why;
    GTEST_SKIP() << why;
  }
  FreshDatabase db;
  ThreeHosts hosts(/*ipv6=*/true);
  const std::string partition = test::unique_partition();
  const std::vector<std::string> dds = {"--domain", std::to_string(test::test_domain()),
                                        "--partition", partition, "--qos-profiles",
                                        test::profiles_file(), "--participant-profile",
                                        "punctual_participant_udp6"};
  const std::string servers = "udp://[" + hosts.address(2) + "]:11811";
  if (db.scalar("SELECT count(*) FROM pg_roles WHERE rolname = 'root'") == 0) {
    db.execute("CREATE ROLE root LOGIN SUPERUSER");
  }
  const std::string conninfo = db.conninfo() + " host=/var/run/postgresql user=root";
  const std::string config = test::environments_config({"wh-ds6"});
  const std::string journal = ::testing::TempDir() + "punctual-journal-ds6-" + partition;
  const std::string tasks = test::write_task_file("robot-ds6", "wh-ds6", 1);

  Child server(hosts.in(2, {"/bin/sh", "-c", "exec \"$0\" \"$@\" 1>&2",
                            "/usr/bin/fast-discovery-server", "-i", "0", "-l", hosts.address(2),
                            "-p", "11811"}));
  ASSERT_TRUE(server.wait_for_line("UDPv6:[" + hosts.address(2) + "]:11811", 10s));
  Child service(hosts.in(0, with({PUNCTUAL_SERVICE_BIN, "--config", config, "--database", conninfo,
                                  "--journal-dir", journal, "--discovery", servers,
                                  "--log-level", "info"},
                                 dds)));
  ASSERT_TRUE(service.wait_for_line("event=ready", 30s));
  Child monitor(hosts.in(1, with({"/bin/sh", "-c", "exec \"$0\" \"$@\" 1>&2", PUNCTUAL_MONITOR_BIN,
                                  "--log", "--discovery", servers, "--duration", "40",
                                  "--until-outcomes", "1"},
                                 dds)));
  ASSERT_TRUE(eventually([&] { return has(monitor, "summary wh-ds6"); }, 20s));
  const auto started = std::chrono::steady_clock::now();
  Child agent(hosts.in(1, with({PUNCTUAL_AGENT_BIN, "--robot-id", "robot-ds6", "--discovery",
                                servers, "--wait-for-service", "20", "--ack-timeout", "20"},
                               dds)),
              tasks);
  EXPECT_EQ(agent.wait_exit(40s), 0);
  EXPECT_FALSE(has(agent, "no service matched"));
  EXPECT_EQ(monitor.wait_exit(30s), 0);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  EXPECT_TRUE(has(monitor, "predict robot-ds6")) << "no prediction reached the monitor";
  EXPECT_TRUE(has(monitor, "outcome"));
  EXPECT_TRUE(eventually([&] {
    return db.scalar("SELECT count(*) FROM tasks WHERE state = 'finished'") == 1;
  }, 10s));
  const long long dropped = hosts.multicast_dropped(0) + hosts.multicast_dropped(1);
  std::printf("IPv6 only, through [%s]:11811: agent start to outcome at the monitor in %.1f s; "
              "%lld multicast packets dropped\n",
              hosts.address(2).c_str(), seconds, dropped);
  EXPECT_EQ(service.terminate(15s), 0);
  std::remove(tasks.c_str());
}

}  // namespace
}  // namespace punctual
