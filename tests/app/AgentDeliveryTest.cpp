// What punctual-agent guarantees on the wire, against the real punctual-service and
// PostgreSQL: a burst read from a file is delivered whole (back-pressure, never a silent
// drop), a task in flight when the agent stops (end of input, SIGTERM) is ended
// explicitly, and an agent whose events are not acknowledged says so and exits non-zero.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/rtps/transport/test_UDPv4TransportDescriptor.h>

#include <punctual/dds/DdsAgentEvents.hpp>
#include <punctual/dds/DdsDispatcher.hpp>
#include <punctual/dds/DdsParticipant.hpp>

#include "AppTestSupport.hpp"

namespace punctual {
namespace {

using namespace std::chrono_literals;
using test::Child;
using test::eventually;
using test::FreshDatabase;

std::vector<std::string> with(std::vector<std::string> argv, const std::vector<std::string>& more) {
  argv.insert(argv.end(), more.begin(), more.end());
  return argv;
}

std::vector<std::string> dds_args(const std::string& partition) {
  return {"--domain", std::to_string(test::test_domain()), "--partition", partition,
          "--qos-profiles", test::profiles_file(), "--participant-profile",
          "punctual_participant_local"};
}

bool any_line_has(const Child& c, const std::string& text) {
  for (const std::string& l : c.lines()) {
    if (l.find(text) != std::string::npos) return true;
  }
  return false;
}

std::string task_line(const std::string& id, double t) {
  return R"({"type":"task","time":)" + std::to_string(t) + R"(,"task_id":")" + id +
         R"(","environment":"wh-delivery","home":{"name":"dock-1","x":0,"y":0},)"
         R"("goal":{"name":"shelf-4","x":20,"y":0},"deadline_s":100})";
}

std::string pose_line(double t, double x) {
  return R"({"type":"pose","time":)" + std::to_string(t) + R"(,"x":)" + std::to_string(x) +
         R"(,"y":0,"velocity":1})";
}

std::string status_line(double t, const char* status) {
  return R"({"type":"status","time":)" + std::to_string(t) + R"(,"status":")" + status + "\"}";
}

// `tasks` complete tasks, 9 lines each, as a robot stack would log them.
std::string write_task_file(int tasks) {
  char path[] = "/tmp/punctual-agent-burst-XXXXXX";
  const int fd = ::mkstemp(path);
  if (fd < 0) throw std::runtime_error("mkstemp failed");
  ::close(fd);
  std::ofstream out(path);
  double t = 1750000000.0;
  for (int i = 0; i < tasks; ++i) {
    out << task_line("burst-" + std::to_string(i), t) << "\n"
        << pose_line(t + 5, 5) << "\n"
        << pose_line(t + 10, 10) << "\n"
        << status_line(t + 20, "goal_reached") << "\n"
        << status_line(t + 21, "leaving_goal") << "\n"
        << pose_line(t + 30, 10) << "\n"
        << pose_line(t + 35, 5) << "\n"
        << pose_line(t + 40, 0) << "\n"
        << status_line(t + 41, "home_reached") << "\n";
    t += 100.0;
  }
  return path;
}

class AgentDelivery : public ::testing::Test {
 protected:
  void SetUp() override {
    PUNCTUAL_NEED_PG();
    db = std::make_unique<FreshDatabase>();
    partition = test::unique_partition();
  }

  void start_service() {
    service = std::make_unique<Child>(with(
        {PUNCTUAL_SERVICE_BIN, "--config", test::environments_config({"wh-delivery"}),
         "--database", db->conninfo(), "--log-level", "info"},
        dds_args(partition)));
    ASSERT_TRUE(service->wait_for_line("event=ready", 30s));
  }

  std::string task_state(const std::string& id) const {
    const auto rows = db->rows("SELECT state || '/' || coalesce(end_reason, '-') FROM tasks "
                               "WHERE task_id = '" + id + "'");
    return rows.empty() ? "" : rows.at(0).at(0);
  }

  std::unique_ptr<FreshDatabase> db;
  std::string partition;
  std::unique_ptr<Child> service;
};

TEST_F(AgentDelivery, AnAgentFedThreeHundredTasksFromAFileDeliversThemAll) {
  constexpr int kTasks = 300;
  const std::string file = write_task_file(kTasks);
  start_service();
  Child agent(with({PUNCTUAL_AGENT_BIN, "--robot-id", "robot-burst", "--wait-for-service", "20"},
                   dds_args(partition)),
              file);
  const int code = agent.wait_exit(90s);
  std::remove(file.c_str());
  EXPECT_EQ(code, 0);
  EXPECT_TRUE(any_line_has(agent, "applied=2700 errors=0"));
  EXPECT_TRUE(any_line_has(agent, "undelivered=0"));
  EXPECT_TRUE(any_line_has(agent, "unacknowledged=none"));
  const auto finished = [&] {
    return db->scalar("SELECT count(*) FROM tasks WHERE state = 'finished' AND "
                      "end_reason = 'completed'");
  };
  EXPECT_TRUE(eventually([&] { return finished() == kTasks; }, 30s));
  std::printf("tasks finished: %lld of %d\n", finished(), kTasks);
  EXPECT_EQ(service->terminate(15s), 0);
}

TEST_F(AgentDelivery, EndOfInputWithATaskInFlightEndsItAsAbandoned) {
  start_service();
  Child agent(with({PUNCTUAL_AGENT_BIN, "--robot-id", "robot-eof"}, dds_args(partition)));
  ASSERT_TRUE(agent.wait_for_line("ready"));
  agent.write_stdin(task_line("eof-1", 1750000000.0) + "\n" + pose_line(1750000004.0, 4) + "\n");
  ASSERT_TRUE(eventually([&] { return task_state("eof-1") == "started/-"; }, 10s));
  // The service's acknowledgement reaches the agent: a route with no record yet.
  EXPECT_TRUE(agent.wait_for_line("accepted task=eof-1 mode=learning records=0", 10s));
  agent.close_stdin();
  EXPECT_EQ(agent.wait_exit(20s), 0);
  EXPECT_TRUE(any_line_has(agent, "abandoned task=eof-1 reason=end_of_input"));
  // Ended by the agent itself, not by a liveliness lapse (none: it exited cleanly).
  EXPECT_TRUE(eventually([&] { return task_state("eof-1") == "finished/abandoned"; }, 5s))
      << task_state("eof-1");
  EXPECT_EQ(service->terminate(15s), 0);
}

TEST_F(AgentDelivery, SigtermWithATaskInFlightEndsItAsAbandoned) {
  start_service();
  Child agent(with({PUNCTUAL_AGENT_BIN, "--robot-id", "robot-term"}, dds_args(partition)));
  ASSERT_TRUE(agent.wait_for_line("ready"));
  agent.write_stdin(task_line("term-1", 1750000000.0) + "\n" +
                    status_line(1750000020.0, "goal_reached") + "\n");
  ASSERT_TRUE(eventually([&] { return task_state("term-1") == "at_goal/-"; }, 10s));
  EXPECT_EQ(agent.terminate(20s), 0);
  EXPECT_TRUE(any_line_has(agent, "abandoned task=term-1 reason=stopped"));
  EXPECT_TRUE(eventually([&] { return task_state("term-1") == "finished/abandoned"; }, 5s))
      << task_state("term-1");
  EXPECT_EQ(service->terminate(15s), 0);
}

// A reader that receives everything and acknowledges nothing: Fast DDS's test transport on
// its participant drops every ACKNACK it sends.
class DeafReader : public AgentEventSink {
 public:
  explicit DeafReader(const std::string& partition)
      : participant_(deaf_config(partition)), reader_(participant_, *this, dispatcher_) {}
  ~DeafReader() override { dispatcher_.stop(); }
  void on_task_started(const TaskStarted&) override {}
  void on_progress(const TaskProgress&) override {}
  void on_goal_reached(const GoalReached&) override {}
  void on_task_finished(const TaskFinished&) override {}

 private:
  static DdsConfig deaf_config(const std::string& partition) {
    DdsConfig c = test::local_dds(partition, "deaf-reader");
    c.adjust_participant_qos = [](eprosima::fastdds::dds::DomainParticipantQos& qos) {
      auto deaf = std::make_shared<eprosima::fastdds::rtps::test_UDPv4TransportDescriptor>();
      deaf->interfaceWhiteList.push_back("127.0.0.1");
      deaf->dropAckNackMessagesPercentage = 100;
      qos.transport().user_transports.clear();
      qos.transport().user_transports.push_back(deaf);
      qos.transport().use_builtin_transports = false;
    };
    return c;
  }

  DdsParticipant participant_;
  DdsDispatcher dispatcher_;
  DdsAgentEventReader reader_;
};

TEST(AgentUndelivered, AnAgentWhoseEventsAreNotAcknowledgedSaysSoAndExitsNonZero) {
  const std::string partition = test::unique_partition();
  DeafReader service(partition);
  Child agent(with({PUNCTUAL_AGENT_BIN, "--robot-id", "robot-unheard", "--ack-timeout", "1",
                    "--back-pressure-limit", "1"},
                   dds_args(partition)));
  ASSERT_TRUE(agent.wait_for_line("ready"));
  agent.write_stdin(task_line("unheard-1", 1750000000.0) + "\n" +
                    status_line(1750000030.0, "cancelled") + "\n");
  agent.close_stdin();
  EXPECT_EQ(agent.wait_exit(20s), 3);
  EXPECT_TRUE(any_line_has(agent, "unacknowledged=punctual_task_started,punctual_task_finished"));
  EXPECT_TRUE(any_line_has(agent, "not every event reached the service"));
}

}  // namespace
}  // namespace punctual
