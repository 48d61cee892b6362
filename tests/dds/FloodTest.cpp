// A flood of fake robot ids over DDS: the readers' and writers' instance limits are reached
// (a small max_instances here, 40, in a copy of the profiles file, so that the flood is
// quick), the attacker leaves, and a new legitimate robot still gets its acknowledgement
// and its prediction; the refused samples are counted and logged.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <memory>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>

#include <punctual/dds/DdsAgentEvents.hpp>
#include <punctual/dds/DdsDispatcher.hpp>
#include <punctual/dds/DdsParticipant.hpp>
#include <punctual/dds/DdsServiceOutput.hpp>
#include <punctual/engine/PredictionEngine.hpp>
#include <punctual/store/MemoryHistoryStore.hpp>

#include "TestSupport.hpp"

namespace punctual {
namespace {

constexpr int kMaxInstances = 40;

// Polls `done` every 10 ms until it holds or `timeout` passes.
bool wait_until(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

// The project's profiles with max_instances lowered on the service's intake and on every
// writer, so that the service itself is flooded. The state readers (the observer's, as a
// dashboard's: predictions, acknowledgements) keep theirs: a client reader flooded too would
// hold on to the fake robots' acknowledgements, which is not what these tests are about.
std::string small_profiles() {
  std::ifstream in(PUNCTUAL_QOS_FILE);
  std::stringstream text;
  text << in.rdbuf();
  const std::string original = text.str();
  std::string xml = std::regex_replace(original,
                                       std::regex("<max_instances>5000</max_instances>"),
                                       "<max_instances>" + std::to_string(kMaxInstances) +
                                           "</max_instances>");
  const auto block = [](const std::string& s, const std::string& name) {
    const std::string open = "<data_reader profile_name=\"" + name + "\">";
    const auto begin = s.find(open);
    const auto end = s.find("</data_reader>", begin);
    if (begin == std::string::npos || end == std::string::npos) {
      throw std::runtime_error("no " + name + " profile in " PUNCTUAL_QOS_FILE);
    }
    return std::make_pair(begin, end - begin);
  };
  // The client's readers of the service's outputs: punctual_output_reader (and the state
  // reader, as before the outputs had a profile of their own).
  for (const char* name : {"punctual_state_reader", "punctual_output_reader"}) {
    const auto [from, length] = block(xml, name);
    const auto [orig_from, orig_length] = block(original, name);
    xml.replace(from, length, original.substr(orig_from, orig_length));
  }
  const std::string path = testing::TempDir() + "punctual_flood_profiles.xml";
  std::ofstream(path) << xml;
  return path;
}

DdsConfig config_for(const std::string& partition, const std::string& name,
                     const std::string& profiles) {
  DdsConfig c = test::local_config(partition, name);
  c.profiles_file = profiles;
  return c;
}

RouteKey flood_route() {
  RouteKey r;
  r.environment = "wh-flood";
  r.home = Station{"dock", Point{0.0, 0.0}};
  r.goal = Station{"shelf", Point{20.0, 0.0}};
  return r;
}

TaskStarted start_of(const std::string& task, const std::string& robot) {
  TaskStarted e;
  e.task_id = task;
  e.robot_id = robot;
  e.route = flood_route();
  e.deadline_s = 100.0;
  e.started_at_s = 1.7e9;
  return e;
}

GoalReached goal_of(const std::string& task, const std::string& robot) {
  GoalReached e;
  e.task_id = task;
  e.robot_id = robot;
  e.cet_s = 30.0;
  e.mean_velocity_outbound_mps = 0.8;
  return e;
}

// The service: the engine over an in-memory store, its DDS reader and writer.
struct Service {
  Service(const std::string& partition, const std::string& profiles,
          std::shared_ptr<spdlog::logger> log)
      : participant(config_for(partition, "flood-service", profiles)),
        output(participant),
        engine(store, output, engine_config(), std::move(log)),
        reader(participant, engine, dispatcher,
               [this](const std::string& robot) { engine.on_agent_lost(robot); },
               [this](const std::string& why) { engine.on_undecodable(why); }) {
    engine.add_environment("wh-flood");
  }
  static EngineConfig engine_config() {
    EngineConfig c;
    c.summary_min_interval_s = 0.0;
    return c;
  }
  MemoryHistoryStore store;
  DdsParticipant participant;
  DdsServiceOutputWriter output;
  DdsDispatcher dispatcher;
  PredictionEngine engine;
  DdsAgentEventReader reader;
};

TEST(Flood, ANewRobotIsServedAfterAFloodOfFakeRobotIdsAndTheRefusalsAreCounted) {
  const std::string profiles = small_profiles();
  const std::string partition = test::unique_partition();
  auto ring = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(4096);
  ring->set_pattern("%v");
  auto log = std::make_shared<spdlog::logger>("flood", ring);
  Service service(partition, profiles, log);

  DdsParticipant observer_participant(config_for(partition, "flood-observer", profiles));
  DdsDispatcher observer_dispatcher;
  test::Collector<PredictionMessage> predictions;
  test::Collector<TaskAcceptedMessage> accepted;
  ServiceOutputCallbacks callbacks;
  callbacks.on_prediction = predictions.sink();
  callbacks.on_task_accepted = accepted.sink();
  DdsServiceOutputReader observer(observer_participant, callbacks, observer_dispatcher);

  {
    // Two raw writers, each within its own writer limit, together past the reader's.
    AgentWriterOptions options;
    options.ordered = false;
    options.back_pressure_limit = std::chrono::milliseconds(2000);
    std::vector<std::unique_ptr<DdsParticipant>> attackers;
    std::vector<std::unique_ptr<DdsAgentEventWriter>> writers;
    for (int a = 0; a < 2; ++a) {
      attackers.push_back(std::make_unique<DdsParticipant>(
          config_for(partition, "flood-attacker-" + std::to_string(a), profiles)));
      writers.push_back(std::make_unique<DdsAgentEventWriter>(*attackers.back(), options));
      ASSERT_TRUE(writers.back()->wait_for_readers(1, std::chrono::seconds(10)));
    }
    const int per_writer = kMaxInstances * 3 / 4;  // 30 each, 60 in all
    for (int i = 0; i < per_writer; ++i) {
      for (int a = 0; a < 2; ++a) {
        const std::string robot = "fake-" + std::to_string(a) + "-" + std::to_string(i);
        writers[a]->on_task_started(start_of("task-" + robot, robot));
        writers[a]->on_goal_reached(goal_of("task-" + robot, robot));
      }
    }
    // The service takes what its limits let in, and refuses the rest.
    wait_until([&] { return service.engine.stats().predictions >= kMaxInstances / 2; },
                     std::chrono::seconds(15));
    wait_until([&] { return service.engine.rejected(kUnattributed) > 0; },
                     std::chrono::seconds(10));
  }  // the attacker leaves

  DdsParticipant robot_participant(config_for(partition, "flood-robot", profiles));
  DdsAgentEventWriter robot(robot_participant);
  ASSERT_TRUE(robot.wait_for_readers(1, std::chrono::seconds(10)));
  const auto start = std::chrono::steady_clock::now();
  robot.on_task_started(start_of("legit-task", "legit-robot"));
  robot.on_goal_reached(goal_of("legit-task", "legit-robot"));
  const bool predicted = predictions.wait(
      [](const std::vector<PredictionMessage>& v) {
        for (const auto& p : v) {
          if (p.task_id == "legit-task") return true;
        }
        return false;
      },
      std::chrono::seconds(15));
  const double waited_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_TRUE(predicted) << "the legitimate robot got no prediction within 15 s";
  EXPECT_TRUE(accepted.wait(
      [](const std::vector<TaskAcceptedMessage>& v) {
        for (const auto& m : v) {
          if (m.task_id == "legit-task") return true;
        }
        return false;
      },
      std::chrono::seconds(5)))
      << "the legitimate robot's task was not acknowledged";
  std::printf("legitimate prediction after %.2f s; %llu samples refused by the readers\n",
              waited_s,
              static_cast<unsigned long long>(service.engine.rejected(kUnattributed)));
  EXPECT_GT(service.engine.rejected(kUnattributed), 0u);
  bool logged = false;
  for (const std::string& line : ring->last_formatted()) {
    logged = logged || line.find("REJECTED_BY_INSTANCES_LIMIT") != std::string::npos;
  }
  EXPECT_TRUE(logged) << "no refusal logged";
  service.dispatcher.stop();
  observer_dispatcher.stop();
}

TaskFinished finish_of(const std::string& task, const std::string& robot) {
  TaskFinished e;
  e.task_id = task;
  e.robot_id = robot;
  e.partial_time_s = 30.0;
  e.total_time_s = 70.0;
  e.mean_velocity_mps = 0.8;
  e.end = EndReason::Completed;
  return e;
}

TEST(Flood, MoreRobotsOverTimeThanInstancesAreServedByOneLiveWriter) {
  const std::string profiles = small_profiles();
  const std::string partition = test::unique_partition();
  Service service(partition, profiles, spdlog::default_logger());
  DdsParticipant agent_participant(config_for(partition, "flood-fleet", profiles));
  AgentWriterOptions options;
  options.back_pressure_limit = std::chrono::milliseconds(1000);
  DdsAgentEventWriter agent(agent_participant, options);
  ASSERT_TRUE(agent.wait_for_readers(1, std::chrono::seconds(10)));
  const int robots = kMaxInstances * 3 / 2;  // 60 robots, one task each, one after the other
  for (int i = 0; i < robots; ++i) {
    const std::string robot = "robot-" + std::to_string(i);
    const std::string task = "task-" + std::to_string(i);
    try {
      agent.on_task_started(start_of(task, robot));
      agent.on_goal_reached(goal_of(task, robot));
      agent.on_task_finished(finish_of(task, robot));
    } catch (const std::exception& e) {
      ADD_FAILURE() << "robot " << i << ": " << e.what();
      break;
    }
  }
  EXPECT_TRUE(wait_until([&] { return service.engine.stats().finished >= std::uint64_t(robots); },
                         std::chrono::seconds(20)))
      << service.engine.stats().finished << " of " << robots << " tasks finished at the service";
  EXPECT_EQ(service.engine.rejected(kUnattributed), 0u);
  service.dispatcher.stop();
}

}  // namespace
}  // namespace punctual
