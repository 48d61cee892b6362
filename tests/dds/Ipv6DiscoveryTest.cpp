// Discovery through a Fast DDS discovery server on the IPv6 loopback ([::1]), with the
// participants, writers and readers the service and the agents use. The participants have
// punctual_participant_local6: UDPv6 on ::1 only, no UDPv4, no shared memory, so whatever
// arrives came over IPv6. Without dds.discovery they do not match (no multicast on the
// loopback); with the server they do, and the agent's lifecycle events and progress reach
// the service's reader. A profile without UDPv6 (punctual_participant_local) gets one for
// an IPv6 server, in a list that also names an IPv4 server.
//
// Needs IPv6 on the loopback interface (a UDP socket bound to [::1]) and
// fast-discovery-server (fastdds-tools, deploy/install-deps.sh). Skipped without them
// unless PUNCTUAL_REQUIRE_NETNS=1 (tests/run.sh sets it when run as root).
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include <punctual/dds/DdsAgentEvents.hpp>
#include <punctual/dds/DdsDispatcher.hpp>
#include <punctual/dds/Names.hpp>

#include "Equality.hpp"
#include "Samples.hpp"
#include "TestSupport.hpp"

namespace punctual {
namespace {

using namespace punctual::test;
using std::chrono::milliseconds;

constexpr const char* kServerBinary = "/usr/bin/fast-discovery-server";
constexpr milliseconds kMatch{10000};
constexpr milliseconds kDeliver{10000};
// Fast DDS's simple discovery announces a participant 5 times 100 ms apart at start: with
// working multicast two participants match well within this.
constexpr milliseconds kNoMatch{2500};

// A free UDP port on [::1] (0 when IPv6 is off on the loopback interface).
int free_ipv6_loopback_port() {
  const int fd = ::socket(AF_INET6, SOCK_DGRAM, 0);
  if (fd < 0) return 0;
  sockaddr_in6 a{};
  a.sin6_family = AF_INET6;
  a.sin6_addr = in6addr_loopback;
  socklen_t size = sizeof a;
  int port = 0;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &size) == 0) {
    port = ntohs(a.sin6_port);
  }
  ::close(fd);
  return port;
}

// Why this machine cannot run the tests; empty when it can.
std::string ipv6_unavailable() {
  if (free_ipv6_loopback_port() == 0) {
    return "IPv6 is off on the loopback interface (no [::1]; see "
           "/proc/sys/net/ipv6/conf/lo/disable_ipv6)";
  }
  if (::access(kServerBinary, X_OK) != 0) {
    return std::string("needs ") + kServerBinary + " (fastdds-tools, deploy/install-deps.sh)";
  }
  return "";
}

bool required() {
  const char* r = std::getenv("PUNCTUAL_REQUIRE_NETNS");
  return r != nullptr && std::string(r) == "1";
}

// Skips the test (fails it under PUNCTUAL_REQUIRE_NETNS=1) when it cannot run here.
#define PUNCTUAL_NEED_IPV6_LOOPBACK()                          \
  if (const std::string why = ipv6_unavailable(); !why.empty()) { \
    if (required()) FAIL() << why;                             \
    GTEST_SKIP() << why;                                       \
  }

class RecordingSink : public AgentEventSink {
 public:
  void on_task_started(const TaskStarted& e) override { started.add(e); }
  void on_progress(const TaskProgress& e) override { progress.add(e); }
  void on_goal_reached(const GoalReached& e) override { goal.add(e); }
  void on_task_finished(const TaskFinished& e) override { finished.add(e); }

  Collector<TaskStarted> started;
  Collector<TaskProgress> progress;
  Collector<GoalReached> goal;
  Collector<TaskFinished> finished;
};

// fast-discovery-server `-i id` listening on [::1]:port, up when constructed.
class Ipv6Server {
 public:
  Ipv6Server(int id, int port)
      : child_({kServerBinary, "-i", std::to_string(id), "-l", "::1", "-p",
                std::to_string(port)}) {
    std::string line;
    while (child_.read_line(line, milliseconds(10000))) {
      if (line.find("UDPv6:[::1]:" + std::to_string(port)) != std::string::npos) return;
    }
    ADD_FAILURE() << "the discovery server did not report listening on [::1]:" << port;
  }

 private:
  ChildProcess child_;
};

DdsConfig config(const std::string& partition, const std::string& name, const char* profile,
                 const std::vector<std::string>& discovery) {
  DdsConfig c = local_config(partition, name);
  c.participant_profile = profile;
  c.discovery = discovery;
  return c;
}

// The agent's events through `agent` reach the reader on `service`; seconds to match.
double events_reach_the_reader(DdsParticipant& service, DdsParticipant& agent) {
  const auto start = std::chrono::steady_clock::now();
  RecordingSink sink;
  DdsDispatcher dispatcher;
  DdsAgentEventReader reader(service, sink, dispatcher);
  DdsAgentEventWriter writer(agent);
  const bool matched_both =
      writer.wait_for_readers(1, kMatch) && reader.wait_for_writers(1, kMatch);
  const double matched =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!matched_both) {
    ADD_FAILURE() << "the agent's writer and the service's reader did not match within "
                  << kMatch.count() << " ms";
    dispatcher.stop();
    return matched;
  }
  writer.on_task_started(sample_task_started());
  EXPECT_TRUE(sink.started.wait_count(1, kDeliver));
  if (!sink.started.values().empty()) expect_eq(sample_task_started(), sink.started.values()[0]);
  // Progress is best effort: keep publishing until one arrives (bounded).
  const auto deadline = std::chrono::steady_clock::now() + kDeliver;
  while (!sink.progress.wait_count(1, milliseconds(50)) &&
         std::chrono::steady_clock::now() < deadline) {
    writer.on_progress(sample_progress());
  }
  EXPECT_FALSE(sink.progress.values().empty()) << "no progress sample arrived";
  if (!sink.progress.values().empty()) expect_eq(sample_progress(), sink.progress.values()[0]);
  writer.on_task_finished(sample_finished());
  EXPECT_TRUE(sink.finished.wait_count(1, kDeliver));
  dispatcher.stop();
  return matched;
}

TEST(Ipv6Discovery, AgentEventsReachTheServiceOnlyThroughAServerOnIpv6Loopback) {
  PUNCTUAL_NEED_IPV6_LOOPBACK();
  const std::string partition = unique_partition();
  {  // No discovery server: nothing matches over UDPv6 on ::1 (no multicast there).
    DdsParticipant service(config(partition, "punctual_ipv6_service",
                                  dds::kProfileParticipantLocal6, {}));
    DdsParticipant agent(config(partition, "punctual_ipv6_agent",
                                dds::kProfileParticipantLocal6, {}));
    RecordingSink sink;
    DdsDispatcher dispatcher;
    DdsAgentEventReader reader(service, sink, dispatcher);
    DdsAgentEventWriter writer(agent);
    EXPECT_FALSE(writer.wait_for_readers(1, kNoMatch))
        << "matched without a discovery server: multicast reaches ::1 here";
    dispatcher.stop();
  }
  const int port = free_ipv6_loopback_port();
  Ipv6Server server(0, port);
  const std::vector<std::string> servers = {"[::1]:" + std::to_string(port)};
  DdsParticipant service(config(partition, "punctual_ipv6_service",
                                dds::kProfileParticipantLocal6, servers));
  DdsParticipant agent(config(partition, "punctual_ipv6_agent",
                              dds::kProfileParticipantLocal6, {"udp://" + servers[0]}));
  const double seconds = events_reach_the_reader(service, agent);
  std::printf("UDPv6 only, through [::1]:%d: matched in %.2f s; none in %.1f s without it\n",
              port, seconds, kNoMatch.count() / 1000.0);
}

TEST(Ipv6Discovery, AProfileWithoutUdpv6GetsOneForAnIpv6ServerInAMixedList) {
  PUNCTUAL_NEED_IPV6_LOOPBACK();
  // Server 0 is IPv4 and not running; server 1, on [::1], is the one found.
  const int port = free_ipv6_loopback_port();
  Ipv6Server server(1, port);
  const std::vector<std::string> servers = {"udp://127.0.0.1:" + std::to_string(port),
                                            "udp://[::1]:" + std::to_string(port)};
  const std::string partition = unique_partition();
  DdsParticipant service(config(partition, "punctual_ipv6_service",
                                dds::kProfileParticipantLocal, servers));
  DdsParticipant agent(config(partition, "punctual_ipv6_agent",
                              dds::kProfileParticipantLocal, servers));
  const double seconds = events_reach_the_reader(service, agent);
  std::printf("UDPv4 loopback profile and an added UDPv6, through server 1 [::1]:%d: "
              "matched in %.2f s\n", port, seconds);
}

}  // namespace
}  // namespace punctual
