// A robot's own partition: an agent publishes its robot's events in
// `<partition>/robot/<robot id>`, the service reads that and the common partition, and a
// writer in a robot's partition speaks for that robot only (DDS Security then binds the
// partition to one identity: SecurityTest.cpp).
#include <gtest/gtest.h>

#include <chrono>
#include <stdexcept>
#include <string>

#include <punctual/dds/DdsAgentEvents.hpp>
#include <punctual/dds/DdsDispatcher.hpp>
#include <punctual/dds/DdsParticipant.hpp>

#include "Equality.hpp"
#include "PartitionWriter.hpp"
#include "Samples.hpp"
#include "TestSupport.hpp"

namespace punctual {
namespace {

using namespace punctual::test;
using std::chrono::milliseconds;

constexpr milliseconds kMatch{10000};
constexpr milliseconds kDeliver{10000};

class GoalSink : public AgentEventSink {
 public:
  void on_task_started(const TaskStarted&) override {}
  void on_progress(const TaskProgress&) override {}
  void on_goal_reached(const GoalReached& e) override { goals.add(e); }
  void on_task_finished(const TaskFinished&) override {}
  Collector<GoalReached> goals;
};

TEST(RobotPartition, NamesAndParsing) {
  EXPECT_EQ(robot_partition("punctual", "robot-1"), "punctual/robot/robot-1");
  EXPECT_EQ(robot_partition("", "robot-1"), "robot/robot-1");
  EXPECT_THROW(robot_partition("punctual", "robot-*"), std::invalid_argument);
  EXPECT_THROW(robot_partition("punctual", "r[1]"), std::invalid_argument);
  EXPECT_THROW(robot_partition("punctual", ""), std::invalid_argument);
  EXPECT_EQ(robot_of_partitions("punctual", {"punctual/robot/robot-1"}), "robot-1");
  EXPECT_EQ(robot_of_partitions("punctual", {"punctual"}), std::nullopt);
  EXPECT_EQ(robot_of_partitions("punctual", {}), std::nullopt);
  EXPECT_EQ(robot_of_partitions("punctual", {"other/robot/robot-1"}), std::nullopt);
  // A pattern or two robots: no single robot to bind to.
  EXPECT_EQ(robot_of_partitions("punctual", {"punctual/robot/*"}), std::nullopt);
  EXPECT_EQ(robot_of_partitions("punctual", {"punctual/robot/a", "punctual/robot/b"}),
            std::nullopt);
  EXPECT_EQ(robot_of_partitions("", {"robot/r2"}), "r2");
}

TEST(RobotPartition, ARobotsWriterRefusesAnotherRobotsEvent) {
  DdsParticipant agent(local_config(unique_partition(), "robot-partition-agent"));
  AgentWriterOptions options;
  options.robot_id = "robot-7";
  DdsAgentEventWriter writer(agent, options);
  EXPECT_THROW(writer.on_goal_reached(sample_goal("robot-8")), std::invalid_argument);
  EXPECT_NO_THROW(writer.on_goal_reached(sample_goal("robot-7")));
}

TEST(RobotPartition, TheServiceReadsARobotsPartitionAndRefusesAnotherRobotFromIt) {
  const std::string partition = unique_partition();
  DdsParticipant service(local_config(partition, "robot-partition-service"));
  DdsParticipant agent(local_config(partition, "robot-partition-agent"));
  DdsParticipant hacked(local_config(partition, "robot-partition-hacked"));
  DdsParticipant gateway(local_config(partition, "robot-partition-gateway"));
  GoalSink sink;
  Collector<std::string> rejected;
  DdsDispatcher dispatcher;
  DdsAgentEventReader reader(service, sink, dispatcher, {}, rejected.sink());

  // The agent in its robot's partition is read.
  AgentWriterOptions options;
  options.robot_id = "robot-7";
  DdsAgentEventWriter writer(agent, options);
  ASSERT_TRUE(writer.wait_for_readers(1, kMatch));
  writer.on_goal_reached(sample_goal("robot-7"));
  ASSERT_TRUE(sink.goals.wait_count(1, kDeliver));
  expect_eq(sample_goal("robot-7"), sink.goals.values().at(0));

  // A writer in robot-8's partition that claims robot-9: refused, with the reason.
  PartitionGoalWriter impostor(hacked, robot_partition(partition, "robot-8"));
  ASSERT_TRUE(impostor.ok());
  ASSERT_TRUE(impostor.wait_matched(kMatch));
  ASSERT_TRUE(impostor.write(sample_goal("robot-9")));
  ASSERT_TRUE(impostor.write(sample_goal("robot-8")));  // its own robot: read
  ASSERT_TRUE(sink.goals.wait_count(2, kDeliver));
  ASSERT_TRUE(rejected.wait_count(1, kDeliver));
  EXPECT_NE(rejected.values().at(0).find("'robot-9' from the writer of robot 'robot-8'"),
            std::string::npos)
      << rejected.values().at(0);
  EXPECT_EQ(sink.goals.values().at(1).robot_id, "robot-8");
  EXPECT_EQ(sink.goals.values().size(), 2u);

  // A writer in the common partition (a simulator, a gateway) speaks for any robot.
  DdsAgentEventWriter fleet(gateway);
  ASSERT_TRUE(fleet.wait_for_readers(1, kMatch));
  fleet.on_goal_reached(sample_goal("robot-42"));
  ASSERT_TRUE(sink.goals.wait_count(3, kDeliver));
  EXPECT_EQ(sink.goals.values().at(2).robot_id, "robot-42");
  EXPECT_EQ(rejected.values().size(), 1u);
  dispatcher.stop();
}

TEST(RobotPartition, AProgressReaderSeesTheRobotsOfTheirOwnPartitions) {
  // A dashboard's progress reader: agents publish in their robots' partitions.
  const std::string partition = unique_partition();
  DdsParticipant dashboard(local_config(partition, "robot-partition-dashboard"));
  DdsParticipant agent(local_config(partition, "robot-partition-agent"));
  Collector<TaskProgress> progress;
  DdsDispatcher dispatcher;
  DdsProgressReader reader(dashboard, progress.sink(), dispatcher);
  AgentWriterOptions options;
  options.robot_id = "robot-7";
  DdsAgentEventWriter writer(agent, options);
  ASSERT_TRUE(reader.wait_for_writers(1, kMatch));
  TaskProgress p = sample_progress();
  p.robot_id = "robot-7";
  // Best effort: keep publishing until one arrives (bounded).
  const auto deadline = std::chrono::steady_clock::now() + kDeliver;
  while (!progress.wait_count(1, milliseconds(50)) &&
         std::chrono::steady_clock::now() < deadline) {
    writer.on_progress(p);
  }
  ASSERT_FALSE(progress.values().empty());
  EXPECT_EQ(progress.values().at(0).robot_id, "robot-7");
  dispatcher.stop();
}

}  // namespace
}  // namespace punctual
