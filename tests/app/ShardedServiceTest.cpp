// Shards by environment with the real binaries: two punctual-service instances on one DDS
// domain and one PostgreSQL database, each owning one environment (--environments), agents
// of each environment (--environment), and a monitor reading every environment
// (--environments '*'). Each instance must receive only its environment's samples (counted
// by the service itself: its "event=stopped events=... rejected=..." line), refuse a task of
// the other environment sent from its own environment's partition, and the monitor must see
// both instances' outcomes.
#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <punctual/dds/DdsCommands.hpp>
#include <punctual/dds/DdsDispatcher.hpp>
#include <punctual/dds/DdsServiceOutput.hpp>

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

std::size_t count_lines(const Child& c, const std::string& a, const std::string& b) {
  std::size_t n = 0;
  for (const std::string& l : c.lines()) {
    if (l.find(a) != std::string::npos && l.find(b) != std::string::npos) ++n;
  }
  return n;
}

TEST(ShardedService, TwoInstancesOnOneDomainEachGetOnlyTheirEnvironmentsTasks) {
  PUNCTUAL_NEED_PG();
  constexpr int kTasks = 4;
  FreshDatabase db;
  const std::string partition = test::unique_partition();
  const std::vector<std::string> dds = {"--domain", std::to_string(test::test_domain()),
                                        "--partition", partition, "--qos-profiles",
                                        test::profiles_file(), "--participant-profile",
                                        "punctual_participant_local"};
  // One database for both: each creates its own environment's row and writes its tasks,
  // each through its own write-behind journal (the default one, named after its shard).
  auto service = [&](const std::string& environment) {
    return std::make_unique<Child>(with(
        {PUNCTUAL_SERVICE_BIN, "--config", test::environments_config({environment}),
         "--database", db.conninfo(), "--environments", environment, "--log-level", "info"},
        dds));
  };
  auto service_a = service("wh-shard-a");
  auto service_b = service("wh-shard-b");
  ASSERT_TRUE(service_a->wait_for_line("event=ready", 30s));
  ASSERT_TRUE(service_b->wait_for_line("event=ready", 30s));
  ASSERT_TRUE(service_a->wait_for_line("-env-wh-shard-a\"", 1s));
  ASSERT_TRUE(service_b->wait_for_line("-env-wh-shard-b\"", 1s));
  Child monitor(with({"/bin/sh", "-c", "exec \"$0\" \"$@\" 1>&2", PUNCTUAL_MONITOR_BIN,
                      "--log", "--environments", "*", "--duration", "60", "--until-outcomes",
                      std::to_string(2 * kTasks)},
                     dds));
  // The monitor has both environments' summaries (published at each instance's start).
  ASSERT_TRUE(eventually([&] {
    return count_lines(monitor, "summary", "wh-shard-a") > 0 &&
           count_lines(monitor, "summary", "wh-shard-b") > 0;
  }, 20s));

  struct Agent {
    std::string robot, environment, tasks_environment;
    std::string file;
    std::unique_ptr<Child> child;
  };
  std::vector<Agent> agents(3);
  agents[0] = {"robot-sa", "wh-shard-a", "wh-shard-a", "", nullptr};
  agents[1] = {"robot-sb", "wh-shard-b", "wh-shard-b", "", nullptr};
  // In wh-shard-a's partition, claiming wh-shard-b: refused.
  agents[2] = {"robot-sx", "wh-shard-a", "wh-shard-b", "", nullptr};
  for (Agent& a : agents) {
    a.file = test::write_task_file(a.robot, a.tasks_environment, a.robot == "robot-sx" ? 1 : kTasks);
    a.child = std::make_unique<Child>(
        with({PUNCTUAL_AGENT_BIN, "--robot-id", a.robot, "--environment", a.environment,
              "--wait-for-service", "20", "--ack-timeout", "20"},
             dds),
        a.file);
  }
  for (Agent& a : agents) {
    SCOPED_TRACE(a.robot);
    EXPECT_EQ(a.child->wait_exit(60s), 0);
    std::remove(a.file.c_str());
  }
  auto finished = [&](const std::string& environment) {
    return db.scalar("SELECT count(*) FROM tasks WHERE state = 'finished' AND environment_id = '" +
                     environment + "'");
  };
  EXPECT_TRUE(eventually([&] {
    return finished("wh-shard-a") == kTasks && finished("wh-shard-b") == kTasks;
  }, 20s));
  EXPECT_EQ(monitor.wait_exit(30s), 0);

  // A fleet manager of every environment asks both instances for estimates: only the
  // instance owning the route's environment answers (with that environment's records).
  {
    DdsConfig fleet = test::local_dds(partition, "sharded-fleet-manager");
    fleet.environments = {"*"};
    DdsParticipant participant(fleet);
    std::mutex mutex;
    std::map<std::string, std::vector<std::size_t>> replies;  // request id -> record counts
    ServiceOutputCallbacks callbacks;
    callbacks.on_estimate = [&](const EstimateReply& r) {
      std::lock_guard<std::mutex> lock(mutex);
      replies[r.request_id].push_back(r.statistics.count);
    };
    DdsDispatcher dispatcher;
    DdsServiceOutputReader reader(participant, callbacks, dispatcher);
    DdsCommandWriter commands(participant);
    ASSERT_TRUE(reader.wait_for_writers(2, 20s));
    // Both instances' command readers matched too: a request sent before is not kept.
    ASSERT_TRUE(commands.wait_for_readers(2, 20s));
    const std::string signature =
        db.rows("SELECT obstacle_signature FROM tasks WHERE robot_id = 'robot-sa' LIMIT 1")
            .at(0)
            .at(0);
    for (const char* environment : {"wh-shard-a", "wh-shard-b"}) {
      EstimateRequest q;
      q.request_id = std::string("q-") + environment;
      q.route.environment = environment;
      q.route.home = Station{"dock-1", Point{0.0, 0.0}};
      q.route.goal = Station{"shelf-4", Point{20.0, 0.0}};
      q.route.obstacle_signature = signature;
      commands.request_estimate(q);
    }
    // Each instance answers in order on one writer: once both answers came, a reply of the
    // other instance to the first request would have come before its own second one.
    ASSERT_TRUE(eventually([&] {
      std::lock_guard<std::mutex> lock(mutex);
      return replies.count("q-wh-shard-a") != 0 && replies.count("q-wh-shard-b") != 0;
    }, 20s));
    dispatcher.stop();
    std::lock_guard<std::mutex> lock(mutex);
    EXPECT_EQ(replies["q-wh-shard-a"], std::vector<std::size_t>{kTasks});
    EXPECT_EQ(replies["q-wh-shard-b"], std::vector<std::size_t>{kTasks});
  }
  EXPECT_EQ(service_a->terminate(15s), 0);
  EXPECT_EQ(service_b->terminate(15s), 0);

  const auto a_lines = service_a->lines();
  const auto b_lines = service_b->lines();
  const long long a_events = test::logged_value(a_lines, "event=stopped", "events");
  const long long b_events = test::logged_value(b_lines, "event=stopped", "events");
  const long long a_rejected = test::logged_value(a_lines, "event=stopped", "rejected");
  const long long b_rejected = test::logged_value(b_lines, "event=stopped", "rejected");
  std::printf("samples received: wh-shard-a instance %lld (rejected %lld, finished %lld), "
              "wh-shard-b instance %lld (rejected %lld, finished %lld); monitor outcomes: %zu "
              "of wh-shard-a's robot, %zu of wh-shard-b's\n",
              a_events, a_rejected, test::logged_value(a_lines, "event=stopped", "finished"),
              b_events, b_rejected, test::logged_value(b_lines, "event=stopped", "finished"),
              count_lines(monitor, "outcome", "robot-sa"),
              count_lines(monitor, "outcome", "robot-sb"));
  // Each instance finished its own environment's tasks and nothing else.
  EXPECT_EQ(test::logged_value(a_lines, "event=stopped", "finished"), kTasks);
  EXPECT_EQ(test::logged_value(b_lines, "event=stopped", "finished"), kTasks);
  // The DDS readers' own count: no sample of the other environment's partitions came.
  EXPECT_EQ(test::logged_value(a_lines, "event=stopped", "foreign_environment_samples"), 0);
  EXPECT_EQ(test::logged_value(b_lines, "event=stopped", "foreign_environment_samples"), 0);
  for (const std::string& l : b_lines) {
    if (l.find("event=stopped") == std::string::npos) continue;
    EXPECT_NE(l.find("wh-shard-b:"), std::string::npos) << l;
    EXPECT_EQ(l.find("wh-shard-a:"), std::string::npos) << l;
  }
  EXPECT_EQ(db.scalar("SELECT count(*) FROM tasks"), 2 * kTasks);
  EXPECT_EQ(db.scalar("SELECT count(*) FROM tasks WHERE robot_id = 'robot-sx'"), 0);
  // wh-shard-b's instance never received a sample of wh-shard-a's partitions (none to refuse,
  // and exactly as many events as its one robot sent); wh-shard-a's refused robot-sx's task.
  EXPECT_EQ(b_rejected, 0);
  // robot-sx's task refused at its start, then its goal and finish as of an unknown task.
  EXPECT_EQ(a_rejected, 3);
  bool refused = false;
  for (const std::string& l : a_lines) {
    refused = refused || l.find("from a writer in environment 'wh-shard-a'") != std::string::npos;
  }
  EXPECT_TRUE(refused) << "no refusal logged by wh-shard-a's instance";
  EXPECT_GT(b_events, 0);
  EXPECT_GT(a_events, b_events);  // robot-sa's as many as robot-sb's, plus robot-sx's
  EXPECT_EQ(count_lines(monitor, "outcome", "robot-sa"), static_cast<std::size_t>(kTasks));
  EXPECT_EQ(count_lines(monitor, "outcome", "robot-sb"), static_cast<std::size_t>(kTasks));
}

}  // namespace
}  // namespace punctual
