// The simulation's seams for outside code: reseed_noise(), an outside TaskSource, and sinks
// that read the simulation while it steps.
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <punctual/engine/PredictionEngine.hpp>
#include <punctual/sim/Simulation.hpp>
#include <punctual/store/MemoryHistoryStore.hpp>

#include "TestWorlds.hpp"

namespace punctual::sim {
namespace {

bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// Poses of every robot, bit for bit comparable.
std::vector<double> state_of(const Simulation& sim) {
  std::vector<double> out;
  for (const auto& r : sim.robots()) {
    const Pose p = r->pose();
    out.push_back(p.position.x());
    out.push_back(p.position.y());
    out.push_back(p.heading_rad);
  }
  return out;
}

bool identical(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) {
    return false;
  }
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!same(a[i], b[i])) {
      return false;
    }
  }
  return true;
}

TEST(Seams, ReseedNoiseKeepsTheStateAndChangesWhatFollows) {
  const Scenario sc = load_scenario(test::shipped("warehouse"));
  SimulationOptions opt;
  opt.seed = 5;
  opt.max_tasks = 1000;
  Simulation a(sc, opt);
  Simulation b(sc, opt);
  Simulation c(sc, opt);
  Simulation d(sc, opt);
  for (Simulation* s : {&a, &b, &c, &d}) {
    s->run_for(120.0);
  }
  const std::vector<double> before = state_of(a);
  a.reseed_noise(1);
  b.reseed_noise(1);
  c.reseed_noise(2);
  // The world is untouched by a reseed.
  EXPECT_TRUE(identical(state_of(a), before));
  EXPECT_TRUE(identical(state_of(c), before));
  for (Simulation* s : {&a, &b, &c, &d}) {
    s->run_for(60.0);
  }
  // The same salt from the same state: the same continuation, bit for bit.
  EXPECT_TRUE(identical(state_of(a), state_of(b)));
  // Another salt, or no reseed at all: another continuation.
  EXPECT_FALSE(identical(state_of(a), state_of(c)));
  EXPECT_FALSE(identical(state_of(a), state_of(d)));
  EXPECT_FALSE(identical(state_of(c), state_of(d)));
}

TEST(Seams, ReseedChangesTheLaserNoiseOfAStandingRobot) {
  Scenario sc = test::empty_room();
  sc.robots[0].laser.noise_sd_m = 0.01;
  SimulationOptions opt;
  opt.max_tasks = 0;
  Simulation a(sc, opt);
  Simulation b(sc, opt);
  a.run_for(0.5);
  b.run_for(0.5);
  a.reseed_noise(9);
  a.run_for(0.2);
  b.run_for(0.2);
  const Scan& sa = a.robots()[0]->last_scan();
  const Scan& sb = b.robots()[0]->last_scan();
  ASSERT_EQ(sa.ranges.size(), sb.ranges.size());
  int differ = 0;
  for (std::size_t i = 0; i < sa.ranges.size(); ++i) {
    differ += sa.ranges[i] != sb.ranges[i] ? 1 : 0;
  }
  EXPECT_GT(differ, 100);
}

/// Hands out a fixed list of tasks.
class ListSource : public TaskSource {
 public:
  explicit ListSource(Simulation** sim) : sim_(sim) {}
  std::optional<TaskOrder> next_task(const std::string& robot, double t_s) override {
    asked.push_back(robot);
    if (given >= 4) {
      return std::nullopt;
    }
    ++given;
    TaskOrder o;
    o.task_id = "list-" + std::to_string(given);
    o.home = "home";
    o.goal = "goal";
    o.deadline_s = 40.0 + static_cast<double>(given);
    (void)t_s;
    return o;
  }
  void on_event(Redraw event, double t_s) override {
    ++events;
    (*sim_)->on_event(event, t_s);
  }
  int given = 0;
  int events = 0;
  std::vector<std::string> asked;

 private:
  Simulation** sim_;
};

TEST(Seams, AnOutsideTaskSourceAssignsTasksAndDeadlines) {
  Simulation* ptr = nullptr;
  ListSource source(&ptr);
  SimulationOptions opt;
  opt.max_tasks = 3;  // still enforced with an outside source
  opt.task_source = &source;
  Simulation sim(test::empty_room(), opt);
  ptr = &sim;
  sim.run_tasks(5000.0);
  ASSERT_EQ(sim.results().size(), 3U);
  EXPECT_EQ(sim.tasks_started(), 3U);
  EXPECT_EQ(source.given, 3);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(sim.results()[i].task_id, "list-" + std::to_string(i + 1));
    EXPECT_DOUBLE_EQ(sim.results()[i].deadline_s, 41.0 + static_cast<double>(i));
  }
  EXPECT_EQ(source.events, 6);  // a task start and a goal per task
}

/// Reads the simulation from inside every event, and tries to step it.
class ReadingSink : public AgentEventSink {
 public:
  explicit ReadingSink(Simulation** sim) : sim_(sim) {}
  void on_task_started(const TaskStarted& e) override {
    const SimRobot& r = robot(e.robot_id);
    EXPECT_TRUE(r.order().has_value());
    EXPECT_EQ(r.order()->task_id, e.task_id);
    ++started;
  }
  void on_progress(const TaskProgress& e) override {
    (void)robot(e.robot_id).pose();
    ++progress;
  }
  void on_goal_reached(const GoalReached& e) override {
    const SimRobot& r = robot(e.robot_id);
    EXPECT_EQ(r.phase(), SimRobot::Phase::AtGoal);
    EXPECT_EQ(r.order()->task_id, e.task_id);
    results_at_goal.push_back((*sim_)->results().size());
    EXPECT_THROW((*sim_)->step(), std::logic_error);
    EXPECT_THROW((*sim_)->reseed_noise(3), std::logic_error);
  }
  void on_task_finished(const TaskFinished& e) override {
    finished.push_back(e.task_id);
    // Delivered inside step(): the record is not in results() yet.
    results_at_finish.push_back((*sim_)->results().size());
    time_at_finish.push_back((*sim_)->time_s());
  }
  int started = 0;
  int progress = 0;
  std::vector<std::size_t> results_at_goal;
  std::vector<std::size_t> results_at_finish;
  std::vector<double> time_at_finish;
  std::vector<std::string> finished;

 private:
  const SimRobot& robot(const std::string& name) const {
    for (const auto& r : (*sim_)->robots()) {
      if (r->name() == name) {
        return *r;
      }
    }
    throw std::logic_error("no robot " + name);
  }
  Simulation** sim_;
};

TEST(Seams, SinksMayReadTheSimulationButNotStepIt) {
  Simulation* ptr = nullptr;
  ReadingSink sink(&ptr);
  SimulationOptions opt;
  opt.max_tasks = 3;
  opt.sink = &sink;
  Simulation sim(test::empty_room(), opt);
  ptr = &sim;
  sim.run_tasks(5000.0);
  ASSERT_EQ(sim.results().size(), 3U);
  EXPECT_EQ(sink.started, 3);
  EXPECT_GT(sink.progress, 10);
  ASSERT_EQ(sink.finished.size(), 3U);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(sink.results_at_goal[i], i);
    EXPECT_EQ(sink.results_at_finish[i], i);
    EXPECT_EQ(sink.finished[i], sim.results()[i].task_id);
  }
  // The step goes on normally after the refused calls.
  EXPECT_GT(sim.time_s(), sink.time_at_finish.back());
}

TEST(Seams, CancelSendsTheRobotHomeFree) {
  SimulationOptions opt;
  opt.max_tasks = 2;
  Simulation sim(test::empty_room(), opt);
  while (!sim.robots()[0]->in_task()) {
    sim.step();
  }
  sim.run_for(5.0);
  SimRobot& r = *sim.robots()[0];
  EXPECT_TRUE(r.cancel(sim.time_s()));
  EXPECT_FALSE(r.cancel(sim.time_s()));
  EXPECT_EQ(r.phase(), SimRobot::Phase::Recover);
  sim.run_tasks(5000.0);
  ASSERT_EQ(sim.results().size(), 2U);
  EXPECT_EQ(sim.results()[0].end, EndReason::Cancelled);
  EXPECT_FALSE(sim.results()[0].deadline_met);
  EXPECT_EQ(sim.results()[1].end, EndReason::Completed);
}

/// The engine's output, reading the simulation when a prediction or an outcome comes.
class ReadingOutput : public ServiceOutputSink {
 public:
  explicit ReadingOutput(Simulation** sim) : sim_(sim) {}
  void publish_prediction(const PredictionMessage& m) override {
    const SimRobot* r = (*sim_)->find_robot(m.robot_id);
    ASSERT_NE(r, nullptr);
    EXPECT_EQ(r->phase(), SimRobot::Phase::AtGoal);
    EXPECT_EQ(r->order()->task_id, m.task_id);
    // Delivered synchronously, inside the step in which the goal was reached.
    EXPECT_NEAR(m.made_at_s - (*sim_)->scenario().start_epoch_s, (*sim_)->time_s(), 1e-6);
    ++predictions;
  }
  void publish_outcome(const OutcomeMessage& m) override {
    const SimRobot* r = (*sim_)->find_robot(m.robot_id);
    ASSERT_NE(r, nullptr);
    EXPECT_FALSE(r->in_task());  // off its task when it reports the end
    ++outcomes;
  }
  void publish_summary(const EnvironmentSummary& /*s*/) override { ++summaries; }
  void publish_estimate(const EstimateReply& /*r*/) override {}
  int predictions = 0;
  int outcomes = 0;
  int summaries = 0;

 private:
  Simulation** sim_;
};

TEST(Seams, AnEngineAsSinkWhoseOutputReadsTheSimulation) {
  Simulation* ptr = nullptr;
  MemoryHistoryStore store;
  ReadingOutput output(&ptr);
  EngineConfig config;
  config.prediction.min_history = 2;
  config.accept_unknown_environments = true;  // the room's environment is the test's own
  PredictionEngine engine(store, output, config);
  SimulationOptions opt;
  opt.max_tasks = 4;
  opt.sink = &engine;
  Simulation sim(test::empty_room(), opt);
  ptr = &sim;
  sim.run_tasks(5000.0);
  ASSERT_EQ(sim.results().size(), 4U);
  EXPECT_EQ(output.predictions, 4);
  EXPECT_EQ(output.outcomes, 4);
  EXPECT_GT(output.summaries, 0);
  EXPECT_EQ(engine.stats().rejected, 0U);
}

}  // namespace
}  // namespace punctual::sim
