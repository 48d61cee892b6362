// punctual-agent as a process, against a stand-in for the service over DDS: it logs the
// acknowledgement (TaskAccepted) of each task it started, ignores those of other robots and
// of tasks it never ran (the topic keeps the latest one per robot for late joiners), and
// its summary tells acknowledged tasks from started ones.
#include <chrono>
#include <limits>
#include <mutex>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include <punctual/dds/DdsAgentEvents.hpp>
#include <punctual/dds/DdsDispatcher.hpp>
#include <punctual/dds/DdsParticipant.hpp>
#include <punctual/dds/DdsServiceOutput.hpp>

#include "AppTestSupport.hpp"

namespace punctual {
namespace {

using namespace std::chrono_literals;
using test::Child;
using test::eventually;

TaskAcceptedMessage acceptance(const std::string& robot, const std::string& task) {
  TaskAcceptedMessage m;
  m.robot_id = robot;
  m.task_id = task;
  m.environment = "wh-accept";
  m.mode = Mode::Learning;
  m.min_history = 10;
  m.pat_s = std::numeric_limits<double>::quiet_NaN();
  m.tat_s = std::numeric_limits<double>::quiet_NaN();
  m.expected_total_s = std::numeric_limits<double>::quiet_NaN();
  m.deadline_s = 100.0;
  return m;
}

// Acknowledges every started task except those named in `unacknowledged`, and, for each,
// also sends another robot's acknowledgement of the same task id.
class StandInService : public AgentEventSink {
 public:
  StandInService(const std::string& partition, std::set<std::string> unacknowledged)
      : participant_(test::local_dds(partition, "stand-in-service")),
        writer_(participant_),
        unacknowledged_(std::move(unacknowledged)),
        reader_(participant_, *this, dispatcher_) {}
  ~StandInService() override { dispatcher_.stop(); }

  void on_task_started(const TaskStarted& e) override {
    writer_.publish_task_accepted(acceptance("robot-other", e.task_id));
    if (unacknowledged_.count(e.task_id) == 0) {
      writer_.publish_task_accepted(acceptance(e.robot_id, e.task_id));
    }
    std::lock_guard<std::mutex> lock(mutex_);
    started_.insert(e.task_id);
  }
  void on_progress(const TaskProgress&) override {}
  void on_goal_reached(const GoalReached&) override {}
  void on_task_finished(const TaskFinished&) override {}

  bool started(const std::string& task) {
    std::lock_guard<std::mutex> lock(mutex_);
    return started_.count(task) != 0;
  }
  DdsServiceOutputWriter& writer() { return writer_; }

 private:
  DdsParticipant participant_;
  DdsServiceOutputWriter writer_;
  std::set<std::string> unacknowledged_;
  std::mutex mutex_;
  std::set<std::string> started_;
  DdsDispatcher dispatcher_;
  DdsAgentEventReader reader_;
};

bool any_line_has(const Child& c, const std::string& text) {
  for (const std::string& l : c.lines()) {
    if (l.find(text) != std::string::npos) return true;
  }
  return false;
}

TEST(AgentAcceptance, TheAgentLogsAndCountsTheAcknowledgementsOfItsOwnTasks) {
  const std::string partition = test::unique_partition();
  StandInService service(partition, {"a-2"});
  // Kept by the topic (TRANSIENT_LOCAL) from a run before this agent: not one of its tasks.
  service.writer().publish_task_accepted(acceptance("robot-5", "a-0"));

  Child agent({PUNCTUAL_AGENT_BIN, "--robot-id", "robot-5", "--domain",
               std::to_string(test::test_domain()), "--partition", partition, "--qos-profiles",
               test::profiles_file(), "--participant-profile", "punctual_participant_local"});
  ASSERT_TRUE(agent.wait_for_line("ready"));
  agent.write_stdin(
      R"({"type":"task","time":1750000000,"task_id":"a-1","environment":"wh-accept",)"
      R"("home":{"name":"dock-1"},"goal":{"name":"shelf-2"},"deadline_s":100})"
      "\n");
  EXPECT_TRUE(agent.wait_for_line("punctual-agent: accepted task=a-1 mode=learning records=0 "
                                  "needed=10 PAT=unknown TAT=unknown expected_total=unknown "
                                  "DL=100.00s"));
  // The next task is never acknowledged: the summary shows it.
  agent.write_stdin(R"({"type":"status","time":1750000005,"status":"cancelled"})" "\n");
  agent.write_stdin(
      R"({"type":"task","time":1750000010,"task_id":"a-2","environment":"wh-accept",)"
      R"("home":{"name":"dock-1"},"goal":{"name":"shelf-2"},"deadline_s":100})"
      "\n");
  ASSERT_TRUE(eventually([&] { return service.started("a-2"); }, 10s));
  agent.close_stdin();
  EXPECT_EQ(agent.wait_exit(20s), 0);
  EXPECT_TRUE(agent.wait_for_line("errors=0", 1s));
  EXPECT_TRUE(any_line_has(agent, "tasks=2 accepted=1"));
  EXPECT_FALSE(any_line_has(agent, "accepted task=a-0"));
  EXPECT_FALSE(any_line_has(agent, "accepted task=a-2"));
}

}  // namespace
}  // namespace punctual
