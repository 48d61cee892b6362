// Writer -> reader over real Fast DDS participants on the loopback interface.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/PublisherQos.hpp>

#include <punctual/dds/Converters.hpp>
#include <punctual/dds/DdsAgentEvents.hpp>
#include <punctual/dds/DdsCommands.hpp>
#include <punctual/dds/DdsServiceOutput.hpp>
#include <punctual/dds/Names.hpp>
#include <punctual/idl/PunctualPubSubTypes.h>

#include "Equality.hpp"
#include "Samples.hpp"
#include "TestSupport.hpp"

namespace punctual {
namespace {

using namespace punctual::test;
using std::chrono::milliseconds;
using std::chrono::seconds;

constexpr milliseconds kMatch{10000};
constexpr milliseconds kDeliver{10000};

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

// Two participants (as two processes would have) in a partition of their own.
class Loopback : public ::testing::Test {
 protected:
  Loopback()
      : partition_(unique_partition()),
        a_(local_config(partition_, "punctual_test_a")),
        b_(local_config(partition_, "punctual_test_b")) {}

  std::string partition_;
  DdsParticipant a_;
  DdsParticipant b_;
};

TEST_F(Loopback, AgentEventsReachTheSink) {
  RecordingSink sink;
  DdsDispatcher dispatcher;
  DdsAgentEventReader reader(b_, sink, dispatcher);
  DdsAgentEventWriter writer(a_);
  ASSERT_TRUE(writer.wait_for_readers(1, kMatch));
  ASSERT_TRUE(reader.wait_for_writers(1, kMatch));

  writer.on_task_started(sample_task_started());
  writer.on_goal_reached(sample_goal());
  writer.on_task_finished(sample_finished());
  ASSERT_TRUE(sink.started.wait_count(1, kDeliver));
  ASSERT_TRUE(sink.goal.wait_count(1, kDeliver));
  ASSERT_TRUE(sink.finished.wait_count(1, kDeliver));
  expect_eq(sample_task_started(), sink.started.values().at(0));
  expect_eq(sample_goal(), sink.goal.values().at(0));
  expect_eq(sample_finished(), sink.finished.values().at(0));

  // Progress is best effort: keep publishing until one arrives (bounded).
  const auto deadline = std::chrono::steady_clock::now() + kDeliver;
  while (!sink.progress.wait_count(1, milliseconds(50)) &&
         std::chrono::steady_clock::now() < deadline) {
    writer.on_progress(sample_progress());
  }
  ASSERT_FALSE(sink.progress.values().empty());
  expect_eq(sample_progress(), sink.progress.values().at(0));
  dispatcher.stop();
}

TEST_F(Loopback, ServiceOutputReachesTheReader) {
  Collector<PredictionMessage> predictions;
  Collector<OutcomeMessage> outcomes;
  Collector<EnvironmentSummary> summaries;
  Collector<EstimateReply> replies;
  DdsDispatcher dispatcher;
  ServiceOutputCallbacks callbacks;
  callbacks.on_prediction = predictions.sink();
  callbacks.on_outcome = outcomes.sink();
  callbacks.on_summary = summaries.sink();
  callbacks.on_estimate = replies.sink();
  DdsServiceOutputReader reader(b_, callbacks, dispatcher);
  DdsServiceOutputWriter writer(a_);
  ASSERT_TRUE(reader.wait_for_writers(1, kMatch));
  ASSERT_TRUE(writer.wait_for_readers(1, kMatch));  // outcomes and replies are volatile

  writer.publish_prediction(sample_prediction());
  writer.publish_outcome(sample_outcome());
  writer.publish_summary(sample_summary());
  writer.publish_estimate(sample_reply());
  ASSERT_TRUE(predictions.wait_count(1, kDeliver));
  ASSERT_TRUE(outcomes.wait_count(1, kDeliver));
  ASSERT_TRUE(summaries.wait_count(1, kDeliver));
  ASSERT_TRUE(replies.wait_count(1, kDeliver));
  expect_eq(sample_prediction(), predictions.values().at(0));
  expect_eq(sample_outcome(), outcomes.values().at(0));
  expect_eq(sample_summary(), summaries.values().at(0));
  expect_eq(sample_reply(), replies.values().at(0));
  EXPECT_TRUE(writer.wait_for_acknowledgments(kDeliver));
  dispatcher.stop();
}

TEST_F(Loopback, CommandsReachTheReader) {
  Collector<AuxiliaryCommand> commands;
  Collector<EstimateRequest> requests;
  DdsDispatcher dispatcher;
  CommandCallbacks callbacks;
  callbacks.on_auxiliary = commands.sink();
  callbacks.on_estimate_request = requests.sink();
  DdsCommandReader reader(b_, callbacks, dispatcher);
  DdsCommandWriter writer(a_);
  ASSERT_TRUE(writer.wait_for_readers(1, kMatch));

  writer.send_auxiliary(sample_auxiliary());
  writer.request_estimate(sample_request());
  ASSERT_TRUE(commands.wait_count(1, kDeliver));
  ASSERT_TRUE(requests.wait_count(1, kDeliver));
  expect_eq(sample_auxiliary(), commands.values().at(0));
  expect_eq(sample_request(), requests.values().at(0));
  dispatcher.stop();
}

TEST_F(Loopback, OnlyTheCallbacksSetGetAReader) {
  Collector<EnvironmentSummary> summaries;
  DdsDispatcher dispatcher;
  ServiceOutputCallbacks callbacks;
  callbacks.on_summary = summaries.sink();
  DdsServiceOutputReader reader(b_, callbacks, dispatcher);
  DdsServiceOutputWriter writer(a_);
  ASSERT_TRUE(reader.wait_for_writers(1, kMatch));
  // The summary reader matched; no prediction reader exists to match.
  writer.publish_summary(sample_summary());
  ASSERT_TRUE(summaries.wait_count(1, kDeliver));
  EXPECT_FALSE(writer.wait_for_prediction_readers(1, milliseconds(300)));
  dispatcher.stop();
}

TEST_F(Loopback, LateJoinerGetsTheCurrentPredictionAndSummaryOfEveryKey) {
  DdsServiceOutputWriter writer(a_);
  writer.publish_prediction(sample_prediction("robot-a", -1.0));
  writer.publish_prediction(sample_prediction("robot-a", 2.0));  // replaces the first
  writer.publish_prediction(sample_prediction("robot-b", 3.0));
  writer.publish_prediction(sample_prediction("robot-c", 4.0));
  writer.publish_summary(sample_summary("warehouse-a"));
  EnvironmentSummary second = sample_summary("warehouse-b");
  second.correct = 26;
  writer.publish_summary(second);

  // Joins after everything was written.
  Collector<PredictionMessage> predictions;
  Collector<EnvironmentSummary> summaries;
  DdsDispatcher dispatcher;
  ServiceOutputCallbacks callbacks;
  callbacks.on_prediction = predictions.sink();
  callbacks.on_summary = summaries.sink();
  DdsServiceOutputReader reader(b_, callbacks, dispatcher);

  auto latest_a_and_others = [](const std::vector<PredictionMessage>& v) {
    std::set<std::string> robots;
    bool latest_a = false;
    for (const PredictionMessage& m : v) {
      robots.insert(m.robot_id);
      if (m.robot_id == "robot-a" && m.prediction.slack_s == 2.0) latest_a = true;
    }
    return latest_a && robots.count("robot-b") == 1 && robots.count("robot-c") == 1;
  };
  ASSERT_TRUE(predictions.wait(latest_a_and_others, kDeliver));
  ASSERT_TRUE(summaries.wait_count(2, kDeliver));
  ASSERT_TRUE(dispatcher.wait_idle(kDeliver));

  std::map<std::string, std::vector<double>> slack_by_robot;
  for (const PredictionMessage& m : predictions.values()) {
    slack_by_robot[m.robot_id].push_back(m.prediction.slack_s);
  }
  // KEEP_LAST 1 per key: the replaced prediction of robot-a is not replayed.
  EXPECT_EQ(slack_by_robot["robot-a"], std::vector<double>{2.0});
  EXPECT_EQ(slack_by_robot["robot-b"], std::vector<double>{3.0});
  EXPECT_EQ(slack_by_robot["robot-c"], std::vector<double>{4.0});
  std::map<std::string, EnvironmentSummary> by_env;
  for (const EnvironmentSummary& s : summaries.values()) by_env[s.environment] = s;
  expect_eq(sample_summary("warehouse-a"), by_env["warehouse-a"]);
  expect_eq(second, by_env["warehouse-b"]);
  dispatcher.stop();
}

// The outcome writer keeps a robot's latest 8 outcomes for late joiners, acknowledged or
// not, and forgets older ones: what the service holds stays bounded by its robots, not by
// their tasks (it kept 64 per robot, about 1 KB each).
TEST_F(Loopback, LateJoinerGetsOnlyTheLatestEightOutcomesOfARobot) {
  DdsServiceOutputWriter writer(a_);
  {
    Collector<OutcomeMessage> live;
    DdsDispatcher dispatcher;
    ServiceOutputCallbacks callbacks;
    callbacks.on_outcome = live.sink();
    // Every topic wait_for_readers() waits for.
    callbacks.on_prediction = [](const PredictionMessage&) {};
    callbacks.on_summary = [](const EnvironmentSummary&) {};
    callbacks.on_estimate = [](const EstimateReply&) {};
    DdsServiceOutputReader reader(b_, callbacks, dispatcher);
    ASSERT_TRUE(reader.wait_for_writers(1, kMatch));
    ASSERT_TRUE(writer.wait_for_readers(1, kMatch));
    for (int i = 0; i < 40; ++i) {
      OutcomeMessage m = sample_outcome("robot-a");
      m.task_id = "task-" + std::to_string(i);
      writer.publish_outcome(m);
    }
    ASSERT_TRUE(live.wait_count(40, kDeliver)) << "a reader that keeps up gets every outcome";
    ASSERT_TRUE(writer.wait_for_acknowledgments(kDeliver));
    dispatcher.stop();
  }

  // Joins after everything was written and acknowledged.
  Collector<OutcomeMessage> late;
  DdsDispatcher dispatcher;
  ServiceOutputCallbacks callbacks;
  callbacks.on_outcome = late.sink();
  DdsServiceOutputReader reader(b_, callbacks, dispatcher);
  auto has_latest = [](const std::vector<OutcomeMessage>& v) {
    return std::any_of(v.begin(), v.end(),
                       [](const OutcomeMessage& m) { return m.task_id == "task-39"; });
  };
  // In order: once the latest is here, so is everything the writer kept before it.
  ASSERT_TRUE(late.wait(has_latest, kDeliver));
  ASSERT_TRUE(dispatcher.wait_idle(kDeliver));
  std::vector<std::string> ids;
  for (const OutcomeMessage& m : late.values()) ids.push_back(m.task_id);
  const std::vector<std::string> latest = {"task-32", "task-33", "task-34", "task-35",
                                           "task-36", "task-37", "task-38", "task-39"};
  EXPECT_EQ(ids, latest);
  dispatcher.stop();
}

// The reader punctual-agent uses: the acknowledgement topic alone.
TEST_F(Loopback, TaskAcceptedReachesTheAgentSideReader) {
  Collector<TaskAcceptedMessage> accepted;
  DdsDispatcher dispatcher;
  ServiceOutputCallbacks callbacks;
  callbacks.on_task_accepted = accepted.sink();
  DdsServiceOutputReader reader(b_, callbacks, dispatcher);
  DdsServiceOutputWriter writer(a_);
  ASSERT_TRUE(reader.wait_for_writers(1, kMatch));
  ASSERT_TRUE(writer.wait_for_task_accepted_readers(1, kMatch));
  EXPECT_FALSE(writer.wait_for_prediction_readers(1, milliseconds(100)));  // only that topic

  writer.publish_task_accepted(sample_task_accepted("robot-7"));
  writer.publish_task_accepted(sample_task_accepted_unknown_route("robot-8"));  // NaN times
  ASSERT_TRUE(accepted.wait_count(2, kDeliver));
  std::map<std::string, TaskAcceptedMessage> by_robot;
  for (const TaskAcceptedMessage& m : accepted.values()) by_robot[m.robot_id] = m;
  ASSERT_EQ(by_robot.size(), 2u);
  expect_eq(sample_task_accepted("robot-7"), by_robot["robot-7"]);
  expect_eq(sample_task_accepted_unknown_route("robot-8"), by_robot["robot-8"]);
  EXPECT_TRUE(writer.wait_for_acknowledgments(kDeliver));
  dispatcher.stop();
}

// An agent restarted mid-task still learns whether its task was taken.
TEST_F(Loopback, LateAgentGetsItsRobotsLatestAcceptance) {
  DdsServiceOutputWriter writer(a_);
  writer.publish_task_accepted(sample_task_accepted("robot-a", "task-a1"));
  writer.publish_task_accepted(sample_task_accepted("robot-a", "task-a2"));  // replaces a1
  writer.publish_task_accepted(sample_task_accepted_unknown_route("robot-b", "task-b1"));

  Collector<TaskAcceptedMessage> accepted;
  DdsDispatcher dispatcher;
  ServiceOutputCallbacks callbacks;
  callbacks.on_task_accepted = accepted.sink();
  DdsServiceOutputReader reader(b_, callbacks, dispatcher);
  ASSERT_TRUE(accepted.wait_count(2, kDeliver));
  ASSERT_TRUE(writer.wait_for_acknowledgments(kDeliver));
  ASSERT_TRUE(dispatcher.wait_idle(kDeliver));
  std::map<std::string, std::vector<std::string>> tasks_by_robot;
  for (const TaskAcceptedMessage& m : accepted.values()) {
    tasks_by_robot[m.robot_id].push_back(m.task_id);
  }
  EXPECT_EQ(tasks_by_robot["robot-a"], std::vector<std::string>{"task-a2"});
  EXPECT_EQ(tasks_by_robot["robot-b"], std::vector<std::string>{"task-b1"});
  dispatcher.stop();
}

TEST_F(Loopback, ThreeHundredRobotsAreAllDelivered) {
  constexpr int kRobots = 300;
  RecordingSink sink;
  Collector<PredictionMessage> predictions;
  DdsDispatcher dispatcher;
  DdsAgentEventReader events(b_, sink, dispatcher);
  ServiceOutputCallbacks callbacks;
  callbacks.on_prediction = predictions.sink();
  DdsServiceOutputReader outputs(b_, callbacks, dispatcher);
  DdsAgentEventWriter agent(a_);
  DdsServiceOutputWriter service(a_);
  ASSERT_TRUE(agent.wait_for_readers(1, kMatch));
  ASSERT_TRUE(service.wait_for_prediction_readers(1, kMatch));

  for (int i = 0; i < kRobots; ++i) {
    const std::string robot = "robot-" + std::to_string(i);
    agent.on_task_started(sample_task_started(robot, "task-" + std::to_string(i)));
    service.publish_prediction(sample_prediction(robot, static_cast<double>(i)));
  }
  ASSERT_TRUE(sink.started.wait_count(kRobots, seconds(20)))
      << sink.started.values().size() << " TaskStarted delivered";
  ASSERT_TRUE(predictions.wait_count(kRobots, seconds(20)))
      << predictions.values().size() << " predictions delivered";
  std::set<std::string> robots;
  for (const TaskStarted& e : sink.started.values()) robots.insert(e.robot_id);
  EXPECT_EQ(robots.size(), static_cast<std::size_t>(kRobots));
  robots.clear();
  for (const PredictionMessage& m : predictions.values()) robots.insert(m.robot_id);
  EXPECT_EQ(robots.size(), static_cast<std::size_t>(kRobots));
  dispatcher.stop();
}

TEST_F(Loopback, AllCallbacksOfOneDispatcherAreSerialised) {
  // Agent events and commands arrive on different DDS threads; with one shared
  // dispatcher the consumer never runs two callbacks at once.
  std::atomic<int> inside{0};
  std::atomic<int> overlap{0};
  Collector<std::string> seen;
  auto guarded = [&](const std::string& what) {
    if (++inside > 1) ++overlap;
    seen.add(what);
    --inside;
  };
  class GuardSink : public AgentEventSink {
   public:
    explicit GuardSink(std::function<void(const std::string&)> f) : f_(std::move(f)) {}
    void on_task_started(const TaskStarted&) override { f_("started"); }
    void on_progress(const TaskProgress&) override { f_("progress"); }
    void on_goal_reached(const GoalReached&) override { f_("goal"); }
    void on_task_finished(const TaskFinished&) override { f_("finished"); }

   private:
    std::function<void(const std::string&)> f_;
  } sink(guarded);
  DdsDispatcher dispatcher;
  DdsAgentEventReader events(b_, sink, dispatcher);
  CommandCallbacks callbacks;
  callbacks.on_auxiliary = [&](const AuxiliaryCommand&) { guarded("aux"); };
  callbacks.on_estimate_request = [&](const EstimateRequest&) { guarded("request"); };
  DdsCommandReader commands(b_, callbacks, dispatcher);
  DdsAgentEventWriter agent(a_);
  DdsCommandWriter fleet(a_);
  ASSERT_TRUE(agent.wait_for_readers(1, kMatch));
  ASSERT_TRUE(fleet.wait_for_readers(1, kMatch));
  constexpr int kEach = 100;
  for (int i = 0; i < kEach; ++i) {
    agent.on_task_started(sample_task_started("robot-" + std::to_string(i)));
    fleet.send_auxiliary(sample_auxiliary("env-" + std::to_string(i)));
  }
  ASSERT_TRUE(seen.wait_count(2 * kEach, kDeliver));
  EXPECT_EQ(overlap.load(), 0);
  dispatcher.stop();
}

// While the service's dispatch thread is busy, a flood of progress (500 robots, 10 samples
// each) must not queue up in front of a goal: the goal runs first once the thread is free,
// and only the latest progress of each robot runs.
TEST_F(Loopback, GoalOvertakesProgressQueuedWhileTheDispatchThreadIsBusy) {
  constexpr int kRobots = 500;
  constexpr int kRounds = 10;
  std::mutex gate_mutex;
  std::condition_variable gate_cv;
  bool held = false;
  bool open = false;
  std::vector<std::string> order;  // what the busy service ran, in order
  class GatedSink : public AgentEventSink {
   public:
    GatedSink(std::function<void()> gate, std::vector<std::string>& order)
        : gate_(std::move(gate)), order_(order) {}
    void on_task_started(const TaskStarted&) override { gate_(); }
    void on_progress(const TaskProgress& e) override { order_.push_back("progress " + e.robot_id); }
    void on_goal_reached(const GoalReached& e) override { order_.push_back("goal " + e.robot_id); }
    void on_task_finished(const TaskFinished&) override {}

   private:
    std::function<void()> gate_;
    std::vector<std::string>& order_;
  } sink(
      [&] {
        std::unique_lock<std::mutex> lock(gate_mutex);
        held = true;
        gate_cv.notify_all();
        gate_cv.wait(lock, [&] { return open; });
      },
      order);
  auto release = [&] {
    {
      std::lock_guard<std::mutex> lock(gate_mutex);
      open = true;
    }
    gate_cv.notify_all();
  };
  DdsDispatcher dispatcher;
  // Opens the gate however the test ends, before the dispatcher joins its thread.
  struct OpenOnExit {
    std::function<void()> f;
    ~OpenOnExit() { f(); }
  } open_on_exit{release};
  DdsAgentEventReader busy(b_, sink, dispatcher);
  // A second reader on the same participant, inline, tells when the samples have arrived.
  RecordingSink arrived;
  DdsDispatcher inline_dispatcher(DeliveryMode::Inline);
  DdsAgentEventReader watcher(b_, arrived, inline_dispatcher);
  DdsAgentEventWriter agent(a_);
  ASSERT_TRUE(agent.wait_for_readers(2, kMatch));

  agent.on_task_started(sample_task_started("robot-goal", "task-goal"));
  {
    std::unique_lock<std::mutex> lock(gate_mutex);
    ASSERT_TRUE(gate_cv.wait_for(lock, kDeliver, [&] { return held; }));
  }
  for (int round = 0; round < kRounds; ++round) {
    for (int r = 0; r < kRobots; ++r) agent.on_progress(sample_progress("robot-" + std::to_string(r)));
    // Best effort: pace the rounds so that the loopback socket keeps up.
    ASSERT_TRUE(arrived.progress.wait_count(static_cast<std::size_t>((round + 1) * kRobots) * 9 / 10,
                                            kDeliver));
  }
  agent.on_goal_reached(sample_goal("robot-goal"));
  ASSERT_TRUE(arrived.goal.wait_count(1, kDeliver));
  // Acknowledged by both readers: the busy one has it too (a datagram lost in the flood is
  // repaired before the acknowledgement).
  ASSERT_TRUE(agent.unacknowledged(kDeliver).empty());
  const std::size_t progress_arrived = arrived.progress.values().size();
  release();
  ASSERT_TRUE(dispatcher.wait_idle(kDeliver));
  dispatcher.stop();
  inline_dispatcher.stop();
  ASSERT_FALSE(order.empty());
  EXPECT_EQ(order.front(), "goal robot-goal");
  std::size_t progress_ran = 0;
  for (const std::string& what : order) progress_ran += what.rfind("progress ", 0) == 0 ? 1 : 0;
  EXPECT_GE(progress_arrived, static_cast<std::size_t>(kRounds * kRobots) * 9 / 10);
  EXPECT_LE(progress_ran, static_cast<std::size_t>(kRobots));
}

// A fleet view (a dashboard) whose dispatcher falls behind runs each robot's newest pose
// once when it catches up, not the backlog of every sample received meanwhile.
TEST_F(Loopback, AProgressViewThatFallsBehindRunsOnlyEachRobotsLatestSample) {
  constexpr int kRobots = 50;
  constexpr int kRounds = 20;
  std::mutex mutex;
  std::condition_variable cv;
  bool held = false;
  bool open = false;
  std::vector<TaskProgress> ran;  // what the slow view ran, in order
  DdsDispatcher dispatcher;
  auto release = [&] {
    {
      std::lock_guard<std::mutex> lock(mutex);
      open = true;
    }
    cv.notify_all();
  };
  struct OpenOnExit {
    std::function<void()> f;
    ~OpenOnExit() { f(); }
  } open_on_exit{release};
  DdsProgressReader view(b_, [&](const TaskProgress& p) {
    std::lock_guard<std::mutex> lock(mutex);
    ran.push_back(p);
  }, dispatcher);
  // A second reader on the same participant, inline, tells when the samples have arrived.
  RecordingSink arrived;
  DdsDispatcher inline_dispatcher(DeliveryMode::Inline);
  DdsAgentEventReader watcher(b_, arrived, inline_dispatcher);
  DdsAgentEventWriter agent(a_);
  ASSERT_TRUE(view.wait_for_writers(1, kMatch));
  ASSERT_TRUE(watcher.wait_for_writers(1, kMatch));

  dispatcher.post([&] {  // the view is busy (drawing, a slow client)
    std::unique_lock<std::mutex> lock(mutex);
    held = true;
    cv.notify_all();
    cv.wait(lock, [&] { return open; });
  });
  {
    std::unique_lock<std::mutex> lock(mutex);
    ASSERT_TRUE(cv.wait_for(lock, kDeliver, [&] { return held; }));
  }
  for (int round = 0; round < kRounds; ++round) {
    for (int r = 0; r < kRobots; ++r) {
      TaskProgress p = sample_progress("robot-" + std::to_string(r));
      p.elapsed_s = round;
      agent.on_progress(p);
    }
    // Best effort: pace the rounds so that the loopback socket keeps up.
    ASSERT_TRUE(arrived.progress.wait_count(static_cast<std::size_t>((round + 1) * kRobots) * 9 / 10,
                                            kDeliver));
  }
  // The newest sample of each robot that arrived, by the inline reader.
  std::map<std::string, double> newest;
  const std::vector<TaskProgress> before_release = arrived.progress.values();
  for (const TaskProgress& p : before_release) newest[p.robot_id] = p.elapsed_s;
  release();
  ASSERT_TRUE(dispatcher.wait_idle(kDeliver));
  dispatcher.stop();
  inline_dispatcher.stop();

  // One job per robot, plus any sample still on its way when the view caught up.
  const std::size_t late = arrived.progress.values().size() - before_release.size();
  EXPECT_LE(ran.size(), static_cast<std::size_t>(kRobots) + late);
  EXPECT_GE(dispatcher.coalesced(), static_cast<std::size_t>(kRounds * kRobots) * 9 / 10 - kRobots);
  std::map<std::string, double> shown;
  for (const TaskProgress& p : ran) shown[p.robot_id] = p.elapsed_s;
  // Samples of the last round may still have been on their way when the inline reader was
  // read: the view shows each robot's newest pose at least as new as that.
  for (const auto& [robot, elapsed] : newest) {
    ASSERT_TRUE(shown.count(robot)) << robot;
    EXPECT_GE(shown[robot], elapsed) << robot;
  }
}

TEST_F(Loopback, ForeignSampleWithUnknownEnumeratorIsRejected) {
  Collector<PredictionMessage> predictions;
  Collector<std::string> rejected;
  DdsDispatcher dispatcher;
  ServiceOutputCallbacks callbacks;
  callbacks.on_prediction = predictions.sink();
  DdsServiceOutputReader reader(b_, callbacks, dispatcher, rejected.sink());

  // A bare Fast DDS writer, as another vendor's or a newer service would be.
  namespace fdds = eprosima::fastdds::dds;
  fdds::DomainParticipant& native = a_.native();
  fdds::TypeSupport type(new msg::PredictionPubSubType());
  ASSERT_EQ(type.register_type(&native), ReturnCode_t::RETCODE_OK);
  fdds::Topic* topic = native.create_topic(dds::kTopicPrediction, type.get_type_name(),
                                           fdds::TOPIC_QOS_DEFAULT);
  ASSERT_NE(topic, nullptr);
  fdds::PublisherQos pub_qos;
  pub_qos.partition().push_back(partition_.c_str());
  fdds::Publisher* publisher = native.create_publisher(pub_qos);
  ASSERT_NE(publisher, nullptr);
  fdds::DataWriterQos wqos;
  ASSERT_EQ(publisher->get_datawriter_qos_from_profile(dds::kProfileOutputWriter, wqos),
            ReturnCode_t::RETCODE_OK);
  fdds::DataWriter* writer = publisher->create_datawriter(topic, wqos);
  ASSERT_NE(writer, nullptr);
  ASSERT_TRUE(reader.wait_for_writers(1, kMatch));

  msg::Prediction bad = dds::to_idl(sample_prediction("robot-x"));
  bad.mode(static_cast<msg::Mode>(5));
  ASSERT_TRUE(writer->write(&bad));
  msg::Prediction good = dds::to_idl(sample_prediction("robot-y"));
  ASSERT_TRUE(writer->write(&good));
  ASSERT_TRUE(rejected.wait_count(1, kDeliver));
  ASSERT_TRUE(predictions.wait_count(1, kDeliver));
  EXPECT_NE(rejected.values().at(0).find("Prediction.mode"), std::string::npos);
  EXPECT_EQ(predictions.values().at(0).robot_id, "robot-y");
  dispatcher.stop();
  publisher->delete_datawriter(writer);
  native.delete_publisher(publisher);
}

// A service's agent reader, and a test agent in a process of its own (killed or stopped).
class LoopbackAgentLoss : public ::testing::Test {
 protected:
  LoopbackAgentLoss()
      : partition(unique_partition()),
        service(local_config(partition, "punctual_test_service")),
        reader(service, sink, dispatcher, lost.sink()) {}

  // Starts the test agent for `robot` (with `mode`, e.g. "progress-only") and waits for its
  // "started" line.
  std::unique_ptr<ChildProcess> start_agent(const std::string& robot, const char* mode = nullptr) {
    std::vector<std::string> argv{PUNCTUAL_TEST_AGENT, std::to_string(test_domain()), partition,
                                  robot, PUNCTUAL_QOS_FILE};
    if (mode != nullptr) argv.emplace_back(mode);
    auto agent = std::make_unique<ChildProcess>(argv);
    std::string line;
    EXPECT_TRUE(agent->read_line(line, seconds(15)));
    EXPECT_EQ(line, "started");
    return agent;
  }

  std::string partition;
  DdsParticipant service;
  RecordingSink sink;
  Collector<std::string> lost;
  DdsDispatcher dispatcher;
  DdsAgentEventReader reader;
};

TEST_F(LoopbackAgentLoss, KilledAgentIsReportedLost) {
  const auto agent = start_agent("robot-doomed");
  ASSERT_FALSE(HasFailure());
  ASSERT_TRUE(sink.started.wait_count(1, kDeliver));
  EXPECT_EQ(sink.started.values().at(0).robot_id, "robot-doomed");
  EXPECT_TRUE(lost.values().empty());

  const auto killed_at = std::chrono::steady_clock::now();
  agent->kill_now();
  // Lease 2 s in the profiles (about 2 s here when idle): allow slack for a loaded machine.
  ASSERT_TRUE(lost.wait_count(1, seconds(10)));
  const auto after = std::chrono::duration_cast<milliseconds>(std::chrono::steady_clock::now() -
                                                              killed_at);
  EXPECT_EQ(lost.values().at(0), "robot-doomed");
  EXPECT_LT(after.count(), 8000) << "liveliness loss took " << after.count() << " ms";
  ASSERT_TRUE(dispatcher.wait_idle(kDeliver));
  EXPECT_EQ(lost.values().size(), 1u) << "one report per robot, not one per topic";
  dispatcher.stop();
}

// A publisher of progress alone (a gateway of another make) has no writer that a lease of
// the service watches (progress asks for none): when it dies without a goodbye, discovery
// drops its participant once its lease (3 s here) runs out, and its robots are lost then.
TEST_F(LoopbackAgentLoss, AKilledProgressOnlyPublisherIsLostWhenItsParticipantLeaseRunsOut) {
  const auto agent = start_agent("robot-gateway", "progress-only");
  ASSERT_FALSE(HasFailure());
  ASSERT_TRUE(sink.progress.wait_count(1, kDeliver));
  agent->kill_now();
  ASSERT_TRUE(lost.wait_count(1, seconds(15)));
  EXPECT_EQ(lost.values().at(0), "robot-gateway");
  ASSERT_TRUE(dispatcher.wait_idle(kDeliver));
  EXPECT_EQ(lost.values().size(), 1u);
  dispatcher.stop();
}

TEST_F(LoopbackAgentLoss, AProgressOnlyPublisherThatSaysGoodbyeIsNotALoss) {
  const auto agent = start_agent("robot-leaving", "progress-only");
  ASSERT_FALSE(HasFailure());
  ASSERT_TRUE(sink.progress.wait_count(1, kDeliver));
  agent->signal(SIGTERM);
  ASSERT_EQ(agent->wait_exit(seconds(10)), 0);
  // A report would come once the 3 s lease ran out: wait past it.
  EXPECT_FALSE(lost.wait_count(1, milliseconds(5000)));
  dispatcher.stop();
}

TEST_F(LoopbackAgentLoss, CleanShutdownIsNotALoss) {
  const auto agent = start_agent("robot-retiring");
  ASSERT_FALSE(HasFailure());
  ASSERT_TRUE(sink.started.wait_count(1, kDeliver));
  agent->signal(SIGTERM);
  ASSERT_EQ(agent->wait_exit(seconds(10)), 0);
  // Its writers are gone; a report would come within the 2 s lease: wait past it.
  EXPECT_FALSE(lost.wait_count(1, milliseconds(3500)));
  dispatcher.stop();
}

}  // namespace
}  // namespace punctual
