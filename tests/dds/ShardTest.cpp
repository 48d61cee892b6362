// Shards by environment (DdsConfig::environments): each environment's traffic in its own
// partition `<partition>/env/<id>` and its robots' under it. A service instance owning some
// environments never receives another's samples (partition matching: nothing arrives to be
// filtered, hence nothing is rejected either), refuses a task whose environment is not its
// writer's partition's, and readers of every environment ("*") see them all.
#include <gtest/gtest.h>

#include <atomic>
#include <functional>
#include <future>
#include <memory>
#include <thread>
#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <punctual/dds/DdsAgentEvents.hpp>
#include <punctual/dds/DdsDispatcher.hpp>
#include <punctual/dds/DdsParticipant.hpp>
#include <punctual/dds/DdsServiceOutput.hpp>

#include "Samples.hpp"
#include "TestSupport.hpp"

namespace punctual {
namespace {

using namespace punctual::test;
using std::chrono::milliseconds;

constexpr milliseconds kMatch{10000};
constexpr milliseconds kDeliver{10000};

// Lifecycle samples received, per robot, and the robots whose progress came.
class CountingSink : public AgentEventSink {
 public:
  void on_task_started(const TaskStarted& e) override { add(e.robot_id, &started_); }
  void on_progress(const TaskProgress& e) override {
    std::lock_guard<std::mutex> lock(mutex_);
    progress_robots_.insert(e.robot_id);
  }
  void on_goal_reached(const GoalReached& e) override { add(e.robot_id, &goals_); }
  void on_task_finished(const TaskFinished& e) override { add(e.robot_id, &finished_); }

  std::size_t lifecycle() const { return total_.load(); }
  std::map<std::string, int> started() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return started_;
  }
  std::map<std::string, int> finished() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return finished_;
  }
  std::set<std::string> progress_robots() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return progress_robots_;
  }

 private:
  void add(const std::string& robot, std::map<std::string, int>* counts) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++(*counts)[robot];
    ++total_;
  }
  mutable std::mutex mutex_;
  std::map<std::string, int> started_, goals_, finished_;
  std::set<std::string> progress_robots_;
  std::atomic<std::size_t> total_{0};
};

bool eventually_true(const std::function<bool()>& done, milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(milliseconds(2));
  }
  return true;
}

// Waits until every job `dispatcher` holds now has run (it runs them in order).
bool drain(DdsDispatcher& dispatcher) {
  auto done = std::make_shared<std::promise<void>>();
  std::future<void> ran = done->get_future();
  dispatcher.post([done] { done->set_value(); });
  return ran.wait_for(kDeliver) == std::future_status::ready;
}

DdsConfig shard(const std::string& partition, const std::string& name,
                std::vector<std::string> environments) {
  DdsConfig c = local_config(partition, name);
  c.environments = std::move(environments);
  return c;
}

// One service-like reader: participant, dispatcher, sink, rejections.
struct Instance {
  Instance(const std::string& partition, const std::string& name,
           std::vector<std::string> environments)
      : participant(shard(partition, name, std::move(environments))),
        reader(participant, sink, dispatcher, {}, rejected.sink()) {}
  ~Instance() { dispatcher.stop(); }
  DdsParticipant participant;
  CountingSink sink;
  Collector<std::string> rejected;
  DdsDispatcher dispatcher;
  DdsAgentEventReader reader;
};

// `tasks` tasks of `robot` in `environment`: started, progress, goal, finished each.
void run_tasks(DdsAgentEventWriter& writer, const std::string& robot,
               const std::string& environment, int tasks) {
  for (int i = 0; i < tasks; ++i) {
    TaskStarted s = sample_task_started(robot, robot + "-t" + std::to_string(i));
    s.route.environment = environment;
    writer.on_task_started(s);
    TaskProgress p = sample_progress(robot);
    p.task_id = s.task_id;
    writer.on_progress(p);
    GoalReached g = sample_goal(robot);
    g.task_id = s.task_id;
    writer.on_goal_reached(g);
    TaskFinished f = sample_finished(robot);
    f.task_id = s.task_id;
    writer.on_task_finished(f);
  }
}

TEST(Shard, PartitionNamesAndValidation) {
  EXPECT_EQ(environment_partition("punctual", "wh-a"), "punctual/env/wh-a");
  EXPECT_EQ(environment_partition("", "wh-a"), "env/wh-a");
  EXPECT_EQ(robot_partition("punctual", "wh-a", "r1"), "punctual/env/wh-a/robot/r1");
  EXPECT_EQ(robot_partition("punctual", "", "r1"), "punctual/robot/r1");
  EXPECT_THROW(environment_partition("punctual", "a/b"), std::invalid_argument);
  EXPECT_THROW(environment_partition("punctual", "a*"), std::invalid_argument);
  EXPECT_EQ(environment_of_partitions("punctual", {"punctual/env/wh-a/robot/r1"}), "wh-a");
  EXPECT_EQ(environment_of_partitions("punctual", {"punctual/env/wh-a"}), "wh-a");
  EXPECT_EQ(environment_of_partitions("punctual", {"punctual/robot/r1"}), std::nullopt);
  EXPECT_EQ(environment_of_partitions("punctual", {"punctual/env/*"}), std::nullopt);
  EXPECT_EQ(environment_of_partitions("punctual", {"punctual/env/a", "punctual/env/b"}),
            std::nullopt);
  EXPECT_EQ(robot_of_partitions("punctual", {"punctual/env/wh-a/robot/r1"}), "r1");
  EXPECT_EQ(robot_of_partitions("punctual", {"punctual/env/wh-a"}), std::nullopt);

  DdsConfig c = local_config("punctual", "shard-names");
  EXPECT_EQ(participant_partitions(c), std::vector<std::string>{"punctual"});
  EXPECT_EQ(robots_partitions(c), (std::vector<std::string>{"punctual", "punctual/robot/*"}));
  c.environments = {"wh-a", "wh-b"};
  EXPECT_EQ(participant_partitions(c),
            (std::vector<std::string>{"punctual/env/wh-a", "punctual/env/wh-b"}));
  EXPECT_EQ(robots_partitions(c),
            (std::vector<std::string>{"punctual/env/wh-a", "punctual/env/wh-a/robot/*",
                                      "punctual/env/wh-b", "punctual/env/wh-b/robot/*"}));
  c.environments = {"*"};
  EXPECT_EQ(participant_partitions(c), (std::vector<std::string>{"punctual", "punctual/env/*"}));
  EXPECT_NO_THROW(validate_config(c));

  auto error = [](std::vector<std::string> envs, std::vector<std::string> discovery) {
    DdsConfig bad = local_config("punctual", "shard-bad");
    bad.environments = std::move(envs);
    bad.discovery = std::move(discovery);
    try {
      validate_config(bad);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(error({"a/b"}, {}).find("dds.environments: 'a/b'"), std::string::npos);
  EXPECT_NE(error({"a", "a"}, {}).find("given twice"), std::string::npos);
  EXPECT_NE(error({"*", "a"}, {}).find("stands alone"), std::string::npos);
  EXPECT_NE(error({""}, {}).find("dds.environments"), std::string::npos);
  EXPECT_NE(error({}, {"10.0.0.1"}).find("dds.discovery: '10.0.0.1'"), std::string::npos);
  EXPECT_NE(error({}, {"udp://host:11811"}).find("dds.discovery"), std::string::npos);
  EXPECT_NE(error({}, {"udp://10.0.0.1:70000"}).find("dds.discovery"), std::string::npos);
  EXPECT_EQ(error({}, {"udp://10.0.0.1:11811", "10.0.0.2:11812"}), "accepted");

  EXPECT_EQ(split_list(" a, b ,c"), (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_TRUE(split_list("").empty());
}

TEST(Shard, ASampleCountsUnderItsWritersEnvironmentAndIsForeignOnlyToAShardNotOwningIt) {
  const std::vector<std::string> a = {"wh-a"};
  const std::vector<std::string> ab = {"wh-a", "wh-b"};
  const std::vector<std::string> all = {"*"};
  const std::vector<std::string> unsharded;
  auto is = [](const SampleEnvironment& s, const std::string& env, bool foreign) {
    return s.environment == env && s.foreign == foreign;
  };
  EXPECT_TRUE(is(sample_environment(a, std::string("wh-a"), ""), "wh-a", false));
  EXPECT_TRUE(is(sample_environment(a, std::string("wh-b"), ""), "wh-b", true));
  EXPECT_TRUE(is(sample_environment(ab, std::string("wh-b"), ""), "wh-b", false));
  // The writer's partition decides; the sample's own environment only without one (a
  // writer of every environment), and the sample still counts under "".
  EXPECT_TRUE(is(sample_environment(a, std::string("wh-a"), "wh-b"), "wh-a", false));
  EXPECT_TRUE(is(sample_environment(a, std::nullopt, "wh-b"), "", true));
  EXPECT_TRUE(is(sample_environment(a, std::nullopt, "wh-a"), "", false));
  EXPECT_TRUE(is(sample_environment(a, std::nullopt, ""), "", false));
  // Readers of every environment and unsharded ones own everything.
  EXPECT_TRUE(is(sample_environment(all, std::string("wh-b"), ""), "wh-b", false));
  EXPECT_TRUE(is(sample_environment(all, std::nullopt, "wh-b"), "", false));
  EXPECT_TRUE(is(sample_environment(unsharded, std::string("wh-b"), ""), "wh-b", false));
  EXPECT_TRUE(is(sample_environment(unsharded, std::nullopt, "wh-b"), "", false));
}

TEST(Shard, AnAgentWriterNeedsExactlyOneEnvironment) {
  DdsParticipant two(shard(unique_partition(), "shard-two", {"wh-a", "wh-b"}));
  AgentWriterOptions options;
  options.robot_id = "r1";
  try {
    DdsAgentEventWriter writer(two, options);
    FAIL() << "a writer in two environments was created";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("dds.environments"), std::string::npos) << e.what();
  }
  EXPECT_THROW(DdsAgentEventWriter{two}, std::invalid_argument);  // a simulator's too
}

TEST(Shard, TwoInstancesEachReceiveOnlyTheirEnvironmentsSamples) {
  constexpr int kTasks = 5;
  const std::string partition = unique_partition();
  Instance a(partition, "shard-service-a", {"wh-a"});
  Instance b(partition, "shard-service-b", {"wh-b"});
  Instance unsharded(partition, "shard-service-u", {});
  Instance all(partition, "shard-monitor", {"*"});

  DdsParticipant agent_a(shard(partition, "shard-agent-a", {"wh-a"}));
  DdsParticipant sim_a(shard(partition, "shard-sim-a", {"wh-a"}));
  DdsParticipant agent_b(shard(partition, "shard-agent-b", {"wh-b"}));
  DdsParticipant agent_u(shard(partition, "shard-agent-u", {}));
  AgentWriterOptions robot;
  robot.robot_id = "ra1";
  DdsAgentEventWriter writer_a(agent_a, robot);
  DdsAgentEventWriter writer_sim(sim_a);  // any robot, in wh-a's partition
  robot.robot_id = "rb1";
  DdsAgentEventWriter writer_b(agent_b, robot);
  robot.robot_id = "ru1";
  DdsAgentEventWriter writer_u(agent_u, robot);
  // Each writer meets its environment's instance and the reader of all, no other.
  for (DdsAgentEventWriter* w : {&writer_a, &writer_sim, &writer_b, &writer_u}) {
    ASSERT_TRUE(w->wait_for_readers(2, kMatch));
  }
  ASSERT_TRUE(a.reader.wait_for_writers(2, kMatch));
  ASSERT_TRUE(b.reader.wait_for_writers(1, kMatch));
  ASSERT_TRUE(all.reader.wait_for_writers(4, kMatch));

  run_tasks(writer_a, "ra1", "wh-a", kTasks);
  run_tasks(writer_sim, "ra2", "wh-a", kTasks);
  run_tasks(writer_b, "rb1", "wh-b", kTasks);
  run_tasks(writer_u, "ru1", "wh-u", kTasks);
  for (DdsAgentEventWriter* w : {&writer_a, &writer_sim, &writer_b, &writer_u}) {
    EXPECT_TRUE(w->unacknowledged(kDeliver).empty());
    EXPECT_EQ(w->matched_readers(), 2u);
  }
  const std::size_t per_robot = 3 * kTasks;  // started, goal, finished
  ASSERT_TRUE(eventually_true([&] { return all.sink.lifecycle() >= 4 * per_robot; }, kDeliver));
  ASSERT_TRUE(eventually_true([&] { return a.sink.lifecycle() >= 2 * per_robot; }, kDeliver));
  ASSERT_TRUE(eventually_true([&] { return b.sink.lifecycle() >= per_robot; }, kDeliver));
  ASSERT_TRUE(eventually_true([&] { return unsharded.sink.lifecycle() >= per_robot; }, kDeliver));
  // Everything was acknowledged by every matched reader: what has not come will not.
  for (Instance* i : {&a, &b, &unsharded, &all}) ASSERT_TRUE(drain(i->dispatcher));

  std::printf("lifecycle samples received: wh-a instance %zu, wh-b instance %zu, unsharded "
              "%zu, reader of all %zu; rejected %zu / %zu / %zu / %zu\n",
              a.sink.lifecycle(), b.sink.lifecycle(), unsharded.sink.lifecycle(),
              all.sink.lifecycle(), a.rejected.values().size(), b.rejected.values().size(),
              unsharded.rejected.values().size(), all.rejected.values().size());
  EXPECT_EQ(a.sink.lifecycle(), 2 * per_robot);
  EXPECT_EQ(b.sink.lifecycle(), per_robot);
  EXPECT_EQ(unsharded.sink.lifecycle(), per_robot);
  EXPECT_EQ(all.sink.lifecycle(), 4 * per_robot);
  EXPECT_EQ(a.sink.started(), (std::map<std::string, int>{{"ra1", kTasks}, {"ra2", kTasks}}));
  EXPECT_EQ(b.sink.started(), (std::map<std::string, int>{{"rb1", kTasks}}));
  EXPECT_EQ(unsharded.sink.started(), (std::map<std::string, int>{{"ru1", kTasks}}));
  EXPECT_EQ(b.sink.finished(), (std::map<std::string, int>{{"rb1", kTasks}}));
  // Not filtered after receipt: nothing foreign came, so nothing was refused.
  for (Instance* i : {&a, &b, &unsharded, &all}) EXPECT_TRUE(i->rejected.values().empty());
  // The readers' own count of what came, by the environment of the writer's partition
  // (lifecycle and progress samples; "" names none): nothing of another shard, while the
  // reader of every environment counts each environment's samples under its name.
  // Each robot sent 3 lifecycle samples per task (reliable, all acknowledged above) and one
  // progress sample (best effort: may be lost or replaced before it is taken).
  auto within = [](const ReceivedSamples& r, const std::string& env, std::uint64_t robots) {
    const auto it = r.by_environment.find(env);
    const std::uint64_t n = it == r.by_environment.end() ? 0 : it->second;
    return n >= 3 * kTasks * robots && n <= 4 * kTasks * robots;
  };
  const ReceivedSamples ra = a.reader.received();
  const ReceivedSamples rb = b.reader.received();
  const ReceivedSamples ru = unsharded.reader.received();
  const ReceivedSamples rall = all.reader.received();
  for (const ReceivedSamples* r : {&ra, &rb, &ru, &rall}) EXPECT_EQ(r->foreign, 0u);
  EXPECT_EQ(ra.by_environment.size(), 1u);
  EXPECT_TRUE(within(ra, "wh-a", 2));
  EXPECT_EQ(rb.by_environment.size(), 1u);
  EXPECT_TRUE(within(rb, "wh-b", 1));
  EXPECT_EQ(ru.by_environment.size(), 1u);
  EXPECT_TRUE(within(ru, "", 1));
  EXPECT_EQ(rall.by_environment.size(), 3u);
  EXPECT_TRUE(within(rall, "", 1));
  EXPECT_TRUE(within(rall, "wh-a", 2));
  EXPECT_TRUE(within(rall, "wh-b", 1));
  for (const std::string& r : b.sink.progress_robots()) EXPECT_EQ(r, "rb1");
  for (const std::string& r : a.sink.progress_robots()) EXPECT_TRUE(r == "ra1" || r == "ra2");
}

TEST(Shard, ATaskOfAnotherEnvironmentFromAnEnvironmentsPartitionIsRefused) {
  const std::string partition = unique_partition();
  Instance a(partition, "shard-mismatch-a", {"wh-a"});
  Instance b(partition, "shard-mismatch-b", {"wh-b"});
  DdsParticipant agent(shard(partition, "shard-mismatch-agent", {"wh-a"}));
  AgentWriterOptions robot;
  robot.robot_id = "ra9";
  DdsAgentEventWriter writer(agent, robot);
  ASSERT_TRUE(writer.wait_for_readers(1, kMatch));
  TaskStarted s = sample_task_started("ra9", "ra9-foreign");
  s.route.environment = "wh-b";  // the agent is in wh-a's partition
  writer.on_task_started(s);
  s.task_id = "ra9-own";
  s.route.environment = "wh-a";
  writer.on_task_started(s);
  EXPECT_TRUE(writer.unacknowledged(kDeliver).empty());
  ASSERT_TRUE(a.rejected.wait_count(1, kDeliver));
  ASSERT_TRUE(eventually_true([&] { return a.sink.lifecycle() >= 1; }, kDeliver));
  ASSERT_TRUE(drain(a.dispatcher));
  ASSERT_TRUE(drain(b.dispatcher));
  EXPECT_NE(a.rejected.values().at(0).find(
                "environment: 'wh-b' from a writer in environment 'wh-a' (partition '" +
                partition + "/env/wh-a')"),
            std::string::npos)
      << a.rejected.values().at(0);
  EXPECT_EQ(a.rejected.values().size(), 1u);
  EXPECT_EQ(a.sink.started(), (std::map<std::string, int>{{"ra9", 1}}));
  EXPECT_EQ(b.sink.lifecycle(), 0u);
  EXPECT_TRUE(b.rejected.values().empty());
}

TEST(Shard, AReaderOfAllEnvironmentsSeesEveryInstancesOutputsAndProgress) {
  const std::string partition = unique_partition();
  DdsParticipant service_a(shard(partition, "shard-out-a", {"wh-a"}));
  DdsParticipant service_b(shard(partition, "shard-out-b", {"wh-b"}));
  DdsParticipant monitor(shard(partition, "shard-out-monitor", {"*"}));
  DdsParticipant agent_b(shard(partition, "shard-out-agent-b", {"wh-b"}));
  DdsServiceOutputWriter out_a(service_a);
  DdsServiceOutputWriter out_b(service_b);
  Collector<PredictionMessage> seen_all;
  Collector<PredictionMessage> seen_b;
  DdsDispatcher dispatcher;
  ServiceOutputCallbacks all_callbacks;
  all_callbacks.on_prediction = seen_all.sink();
  ServiceOutputCallbacks b_callbacks;
  b_callbacks.on_prediction = seen_b.sink();
  DdsServiceOutputReader all_reader(monitor, all_callbacks, dispatcher);
  DdsServiceOutputReader b_reader(agent_b, b_callbacks, dispatcher);
  ASSERT_TRUE(all_reader.wait_for_writers(2, kMatch));
  ASSERT_TRUE(out_b.wait_for_prediction_readers(2, kMatch));
  ASSERT_TRUE(out_a.wait_for_prediction_readers(1, kMatch));

  PredictionMessage pa = sample_prediction("ra1");
  pa.environment = "wh-a";
  out_a.publish_prediction(pa);
  PredictionMessage pb = sample_prediction("rb1");
  pb.environment = "wh-b";
  out_b.publish_prediction(pb);
  ASSERT_TRUE(seen_all.wait_count(2, kDeliver));
  ASSERT_TRUE(seen_b.wait_count(1, kDeliver));

  // The dashboard's progress reader of every environment sees both environments' robots.
  Collector<TaskProgress> progress;
  DdsProgressReader progress_reader(monitor, progress.sink(), dispatcher);
  DdsParticipant agent_a(shard(partition, "shard-out-agent-a", {"wh-a"}));
  AgentWriterOptions robot;
  robot.robot_id = "ra1";
  DdsAgentEventWriter wa(agent_a, robot);
  robot.robot_id = "rb1";
  DdsAgentEventWriter wb(agent_b, robot);
  ASSERT_TRUE(progress_reader.wait_for_writers(2, kMatch));
  const auto deadline = std::chrono::steady_clock::now() + kDeliver;
  auto both = [&](const std::vector<TaskProgress>& v) {
    std::set<std::string> robots;
    for (const TaskProgress& p : v) robots.insert(p.robot_id);
    return robots.size() == 2;
  };
  while (!progress.wait(both, milliseconds(50)) && std::chrono::steady_clock::now() < deadline) {
    wa.on_progress(sample_progress("ra1"));  // best effort: again until it arrives
    wb.on_progress(sample_progress("rb1"));
  }
  dispatcher.stop();
  EXPECT_TRUE(both(progress.values()));
  std::set<std::string> all_robots;
  for (const PredictionMessage& m : seen_all.values()) all_robots.insert(m.robot_id);
  EXPECT_EQ(all_robots, (std::set<std::string>{"ra1", "rb1"}));
  // An agent of wh-b hears its own environment's service only.
  ASSERT_EQ(seen_b.values().size(), 1u);
  EXPECT_EQ(seen_b.values().at(0).robot_id, "rb1");
}

}  // namespace
}  // namespace punctual
