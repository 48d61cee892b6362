// End to end: punctual-service (in-process, or as a child process) with real DDS on
// loopback and a real PostgreSQL database per test; scripted robot agents built on
// punctual::agent; the expected predictions computed with the core on the same inputs.

#include <algorithm>
#include <utility>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <fstream>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>

#include <punctual/agent/TaskAgent.hpp>
#include <punctual/app/ServiceApp.hpp>
#include <punctual/app/ServiceConfig.hpp>
#include <punctual/core/Auxiliary.hpp>
#include <punctual/core/Formula.hpp>
#include <punctual/core/Outcome.hpp>
#include <punctual/core/Predictors.hpp>
#include <punctual/core/Statistics.hpp>
#include <punctual/dds/DdsAgentEvents.hpp>
#include <punctual/dds/DdsCommands.hpp>
#include <punctual/dds/DdsServiceOutput.hpp>
#include <punctual/engine/PredictionEngine.hpp>

#include "../engine/EngineTestSupport.hpp"
#include "../metrics/HttpGet.hpp"
#include "AppTestSupport.hpp"

namespace punctual {
namespace {

using namespace std::chrono_literals;
using test::Child;
using test::eventually;
using test::FreshDatabase;
using test::RecordingOutputSink;

constexpr const char* kEnv = "wh-e2e";

RouteKey e2e_route() {
  RouteKey r;
  r.environment = kEnv;
  r.home = Station{"dock-1", Point{0.0, 0.0}};
  r.goal = Station{"shelf-12", Point{30.0, 12.0}};
  return r;  // signature filled by the agent from the known obstacles
}

const std::vector<Point> kKnown = {Point{10.0, 4.0}, Point{20.0, 8.0}};

// Reads the service's output over DDS into a recording sink.
struct Observer {
  /// @param early_warnings also read kTopicEarlyWarning (the service must publish it, or
  /// reader.wait_for_writers() cannot succeed)
  explicit Observer(const std::string& partition, const std::string& name = "observer",
                    int domain = test::test_domain(), bool early_warnings = false)
      : participant(test::local_dds(partition, name, domain)),
        reader(participant, callbacks(early_warnings), dispatcher) {}

  ServiceOutputCallbacks callbacks(bool early_warnings) {
    ServiceOutputCallbacks c;
    c.on_prediction = [this](const PredictionMessage& m) { out.publish_prediction(m); };
    c.on_outcome = [this](const OutcomeMessage& m) { out.publish_outcome(m); };
    c.on_summary = [this](const EnvironmentSummary& s) { out.publish_summary(s); };
    c.on_estimate = [this](const EstimateReply& r) { out.publish_estimate(r); };
    if (early_warnings) {
      c.on_early_warning = [this](const EarlyWarningMessage& m) { out.publish_early_warning(m); };
    }
    return c;
  }

  std::vector<EarlyWarningMessage> early_warnings(const std::string& task) {
    std::lock_guard<std::mutex> lock(out.mutex);
    std::vector<EarlyWarningMessage> mine;
    for (const auto& w : out.early_warnings) {
      if (w.task_id == task) mine.push_back(w);
    }
    return mine;
  }

  std::optional<PredictionMessage> prediction(const std::string& task, std::size_t nth = 1) {
    std::optional<PredictionMessage> found;
    out.wait_for([&] {
      std::size_t seen = 0;
      for (const auto& p : out.predictions) {
        if (p.task_id == task && ++seen == nth) {
          found = p;
          return true;
        }
      }
      return false;
    });
    return found;
  }

  std::optional<OutcomeMessage> outcome(const std::string& task) {
    std::optional<OutcomeMessage> found;
    out.wait_for([&] {
      for (const auto& o : out.outcomes) {
        if (o.task_id == task) {
          found = o;
          return true;
        }
      }
      return false;
    });
    return found;
  }

  bool summary_where(const std::string& env,
                     const std::function<bool(const EnvironmentSummary&)>& done) {
    return out.wait_for([&] {
      for (auto it = out.summaries.rbegin(); it != out.summaries.rend(); ++it) {
        if (it->environment == env) return done(*it);
      }
      return false;
    });
  }

  RecordingOutputSink out;
  DdsParticipant participant;
  DdsDispatcher dispatcher;
  DdsServiceOutputReader reader;
};

// Robots on one participant, plus a command writer for the fleet manager's part.
struct Fleet {
  explicit Fleet(const std::string& partition)
      : participant(test::local_dds(partition, "fleet")), writer(participant),
        commands(participant) {}

  TaskAgent& robot(const std::string& id) {
    auto& a = robots[id];
    if (!a) a = std::make_unique<TaskAgent>(id, writer);
    return *a;
  }

  DdsParticipant participant;
  DdsAgentEventWriter writer;
  DdsCommandWriter commands;
  std::map<std::string, std::unique_ptr<TaskAgent>> robots;
};

// What the histories hold, kept by the test with the core's own functions.
struct Model {
  PredictionConfig config;
  bool auxiliary = false;
  AuxiliaryCriterion criterion;
  std::vector<HistoryRecord> history;
  std::vector<AuxiliaryRecord> records;

  Prediction expect(const GoalState& state) const {
    std::optional<AuxiliaryCorrection> correction;
    CriterionKind kind = CriterionKind::None;
    if (auxiliary) {
      correction = apply_majority_rule(select_auxiliary(records, criterion, "UTC"));
      kind = criterion.kind;
    }
    return predict(state, compute_statistics(history), config, correction, kind);
  }

  void book(const TaskResult& result, const std::optional<Prediction>& prediction) {
    const Bookkeeping b = book_outcome(result, prediction);
    if (b.main_record) history.push_back(*b.main_record);
    if (b.auxiliary_record) records.push_back(*b.auxiliary_record);
  }
};

void expect_near(const Prediction& got, const Prediction& want) {
  // PostgreSQL averages in SQL: equal to the last few bits.
  auto near_term = [](double a, double b, const char* what) {
    if (std::isnan(a) || std::isnan(b)) {  // not known (LEARNING with no history): on both
      EXPECT_TRUE(std::isnan(a) && std::isnan(b)) << what << ": " << a << " vs " << b;
      return;
    }
    EXPECT_NEAR(a, b, 1e-9) << what;
  };
  EXPECT_EQ(got.mode, want.mode);
  EXPECT_EQ(got.verdict, want.verdict);
  EXPECT_EQ(got.history_count, want.history_count);
  EXPECT_EQ(got.min_history, want.min_history);
  near_term(got.deadline_s, want.deadline_s, "deadline_s");
  near_term(got.cet_s, want.cet_s, "cet_s");
  near_term(got.pat_s, want.pat_s, "pat_s");
  near_term(got.tat_s, want.tat_s, "tat_s");
  near_term(got.tafo_s, want.tafo_s, "tafo_s");
  near_term(got.tafo_formula_s, want.tafo_formula_s, "tafo_formula_s");
  near_term(got.tmo_s, want.tmo_s, "tmo_s");
  near_term(got.auxiliary_correction_s, want.auxiliary_correction_s, "auxiliary_correction_s");
  EXPECT_EQ(got.criterion, want.criterion);
  EXPECT_EQ(got.auxiliary_class, want.auxiliary_class);
  EXPECT_EQ(got.auxiliary_count, want.auxiliary_count);
  EXPECT_EQ(got.reduced, want.reduced);
  near_term(got.remaining_s, want.remaining_s, "remaining_s");
  near_term(got.estimated_return_s, want.estimated_return_s, "estimated_return_s");
  near_term(got.slack_s, want.slack_s, "slack_s");
}

// One task of a script.
struct Trip {
  std::string robot;
  double cet_s = 40.0;         // start to goal
  double return_s = 60.0;      // goal to home
  int fixed_out = 0;
  int moving_out = 0;
  int fixed_back = 0;
  double deadline_s = 110.0;
};

class EndToEnd : public ::testing::Test {
 protected:
  void SetUp() override {
    PUNCTUAL_NEED_PG();
    db = std::make_unique<FreshDatabase>();
    partition = test::unique_partition();
  }

  void start_service(std::size_t min_history, int domain = test::test_domain(),
                     const std::function<void(ServiceConfig&)>& adjust = {}) {
    config = test::service_config(db->conninfo(), partition, min_history, domain);
    config.environments.push_back(Environment{kEnv, "UTC", 1000});
    if (adjust) adjust(config);
    model.config = config.engine.prediction;
    app = std::make_unique<ServiceApp>(config);
  }

  void connect(bool early_warnings = false) {
    observer = std::make_unique<Observer>(partition, "observer", test::test_domain(),
                                          early_warnings);
    fleet = std::make_unique<Fleet>(partition);
    ASSERT_TRUE(fleet->writer.wait_for_readers(1, 10s));
    ASSERT_TRUE(fleet->commands.wait_for_readers(1, 10s));
    ASSERT_TRUE(observer->reader.wait_for_writers(1, 10s));
    // Both sides must have matched: outcomes are not kept for readers that match later.
    if (app) {
      ASSERT_TRUE(app->wait_for_output_readers(1, 10s));
      if (early_warnings) {
        ASSERT_TRUE(app->wait_for_early_warning_readers(1, 10s));
      }
    }
  }

  GoalState goal_state(const Trip& l) const {
    GoalState s;
    s.deadline_s = l.deadline_s;
    s.current_execution_time_s = l.cet_s;
    s.fixed_unknown_outbound = l.fixed_out;
    s.moving_unknown_outbound = l.moving_out;
    s.moving_avoidance_outbound_s = 1.5 * l.moving_out;
    return s;
  }

  // Starts the task and drives it to its goal; returns the start time.
  double to_goal(const Trip& l, const std::string& id) {
    TaskAgent& a = fleet->robot(l.robot);
    clock_s += 1000.0;
    const double t0 = clock_s;
    TaskAssignment task;
    task.task_id = id;
    task.route = e2e_route();
    task.known_obstacles = kKnown;
    task.deadline_s = l.deadline_s;
    a.start(task, t0);
    std::uint32_t next = 1;
    for (int i = 0; i < l.fixed_out; ++i) {
      a.obstacle(UnknownObstacle{next++, false, Leg::Outbound, Point{9.0, 3.6}, 4.0},
                 t0 + 1.0 + i);
    }
    for (int i = 0; i < l.moving_out; ++i) {
      a.obstacle(UnknownObstacle{next++, true, Leg::Outbound, Point{15.0, 6.0}, 1.5},
                 t0 + 5.0 + i);
    }
    a.goal_reached(t0 + l.cet_s);
    starts[id] = t0;
    return t0;
  }

  // Drives the task home and books it in the model with `prediction`.
  void to_home(const Trip& l, const std::string& id, const std::optional<Prediction>& prediction,
               EndReason end = EndReason::Completed) {
    TaskAgent& a = fleet->robot(l.robot);
    const double t0 = starts[id];
    if (end == EndReason::Cancelled) {
      a.cancel(t0 + l.cet_s + l.return_s);
    } else {
      a.leave_goal(t0 + l.cet_s + 0.5);
      for (int i = 0; i < l.fixed_back; ++i) {
        a.obstacle(UnknownObstacle{static_cast<std::uint32_t>(100 + i), false,
                                   Leg::Return, Point{9.2, 3.7}, 4.0},
                   t0 + l.cet_s + 1.0 + i);
      }
      a.home_reached(t0 + l.cet_s + l.return_s);
    }
    TaskResult r;
    r.task_id = id;
    r.route = fleet->robot(l.robot).assignment()->route;
    r.started_at_s = t0;
    r.deadline_s = l.deadline_s;
    r.partial_time_s = a.account().partial_time_s;
    r.total_time_s = a.account().elapsed_s;
    r.fixed_unknown_outbound = l.fixed_out;
    r.fixed_unknown_return = l.fixed_back;
    r.moving_unknown_outbound = l.moving_out;
    r.known_obstacles = kKnown;
    r.end = end;
    model.book(r, prediction);
  }

  // A whole task, checked: the prediction received over DDS is the core's on the model.
  Prediction run(const Trip& l, const std::string& id) {
    to_goal(l, id);
    const Prediction expected = model.expect(goal_state(l));
    const auto got = observer->prediction(id);
    EXPECT_TRUE(got) << "no prediction for " << id;
    if (got) {
      SCOPED_TRACE(id);
      expect_near(got->prediction, expected);
      EXPECT_EQ(got->robot_id, l.robot);
      EXPECT_EQ(got->environment, kEnv);
    }
    to_home(l, id, expected);
    EXPECT_TRUE(observer->outcome(id)) << "no outcome for " << id;
    return got ? got->prediction : expected;
  }

  std::unique_ptr<FreshDatabase> db;
  std::string partition;
  ServiceConfig config;
  Model model;
  std::unique_ptr<ServiceApp> app;
  std::unique_ptr<Observer> observer;
  std::unique_ptr<Fleet> fleet;
  std::map<std::string, double> starts;
  double clock_s = 1.75e9;
};

TEST_F(EndToEnd, ScriptedAgentsLearnThenPredictAsTheCoreComputes) {
  start_service(3, test::test_domain(), [](ServiceConfig& c) { c.commands_enabled = true; });
  connect();
  // Learning: three clean runs of the route.
  EXPECT_EQ(run({"r1", 40.0, 60.0}, "t01").mode, Mode::Learning);
  EXPECT_EQ(run({"r2", 42.0, 62.0}, "t02").mode, Mode::Learning);
  EXPECT_EQ(run({"r3", 41.0, 61.0}, "t03").mode, Mode::Learning);
  // Prediction: formula (3), then (1) with fixed obstacles met again on the way back.
  EXPECT_EQ(run({"r1", 40.0, 60.0}, "t04").mode, Mode::Prediction);
  run({"r2", 45.0, 60.0, 0, 2, 0}, "t05");  // moving obstacles: TMO
  run({"r3", 50.0, 78.0, 1, 0, 2}, "t06");  // one more fixed obstacle on the way back
  run({"r1", 50.0, 79.0, 1, 0, 2}, "t07");
  run({"r2", 50.0, 70.5, 1, 0, 1}, "t08");  // the same obstacle again

  // The fleet manager turns the auxiliary mechanism on: of the latest 3 runs, two met one
  // more obstacle on the way back.
  AuxiliaryCommand on;
  on.environment = kEnv;
  on.enabled = true;
  on.criterion.kind = CriterionKind::LatestN;
  on.criterion.latest_n = 3;
  fleet->commands.send_auxiliary(on);
  ASSERT_TRUE(eventually([&] { return app->engine().auxiliary_setting(kEnv).enabled; }));
  model.auxiliary = true;
  model.criterion = on.criterion;
  const Prediction corrected = run({"r3", 50.0, 70.0, 1, 0, 1}, "t09");
  EXPECT_EQ(corrected.criterion, CriterionKind::LatestN);
  EXPECT_EQ(corrected.auxiliary_class, MajorityClass::More);
  EXPECT_GT(corrected.auxiliary_correction_s, 5.0);

  // An estimate for the route: the statistics of the model's history.
  EstimateRequest request;
  request.request_id = "q-1";
  request.route = fleet->robot("r1").assignment()->route;
  fleet->commands.request_estimate(request);
  ASSERT_TRUE(observer->out.wait_for([&] { return !observer->out.estimates.empty(); }));
  const auto stats = compute_statistics(model.history);
  ASSERT_TRUE(stats);
  EXPECT_EQ(observer->out.estimates[0].statistics.count, stats->count);
  EXPECT_NEAR(observer->out.estimates[0].statistics.tat_s, stats->tat_s, 1e-9);

  ASSERT_TRUE(observer->summary_where(kEnv, [](const EnvironmentSummary& s) {
    return s.tasks_finished == 9;
  }));
  const EnvironmentSummary s = observer->out.last_summary(kEnv);
  EXPECT_EQ(s.learning, 3u);
  EXPECT_EQ(s.predictions, 6u);
  EXPECT_EQ(s.rejected_messages, 0u);
  // Written behind the event path (store.write_behind): PostgreSQL has them soon after.
  EXPECT_TRUE(eventually([&] {
    return db->scalar("SELECT count(*) FROM history") ==
           static_cast<long long>(model.history.size());
  }));
  EXPECT_TRUE(eventually([&] {
    return db->scalar("SELECT count(*) FROM auxiliary") ==
           static_cast<long long>(model.records.size());
  })) << db->scalar("SELECT count(*) FROM auxiliary") << " of " << model.records.size();
  EXPECT_EQ(app->engine().stats().rejected, 0u);
}

// Without DDS Security anyone on the domain may publish a command: off unless configured.
TEST_F(EndToEnd, CommandsAreRefusedUnlessEnabledAndLoggedOncePerSender) {
  auto ring = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(4096);
  ring->set_pattern("%v");
  auto logger = std::make_shared<spdlog::logger>("app-test", ring);
  config = test::service_config(db->conninfo(), partition, 1, test::test_domain());
  config.environments.push_back(Environment{kEnv, "UTC", 1000});
  ASSERT_FALSE(config.commands_enabled);
  app = std::make_unique<ServiceApp>(config, logger);
  connect();
  AuxiliaryCommand on;
  on.environment = kEnv;
  on.enabled = true;
  on.criterion.kind = CriterionKind::All;
  for (std::uint64_t i = 1; i <= 3; ++i) {
    fleet->commands.send_auxiliary(on);
    ASSERT_TRUE(eventually([&] { return app->engine().stats().rejected == i; })) << i;
  }
  EXPECT_FALSE(app->engine().auxiliary_setting(kEnv).enabled);
  EXPECT_EQ(app->engine().rejected(kEnv), 3u);
  ASSERT_TRUE(observer->summary_where(kEnv, [](const EnvironmentSummary& s) {
    return s.rejected_messages == 3;
  }));
  std::size_t logged = 0;
  for (const std::string& l : ring->last_formatted()) {
    if (l.find("event=rejected kind=auxiliary_command sender=") != std::string::npos &&
        l.find("commands.enabled") != std::string::npos) {
      ++logged;
    }
  }
  EXPECT_EQ(logged, 1u) << "one line per sender and minute";
}

TEST_F(EndToEnd, ALateJoiningReaderGetsTheCurrentPredictions) {
  start_service(1);
  connect();
  run({"r1", 40.0, 60.0}, "a1");
  to_goal({"r1", 41.0}, "a2");
  to_goal({"r2", 43.0}, "b1");
  to_goal({"r3", 39.0}, "c1");
  std::map<std::string, PredictionMessage> latest;  // per robot, as the first reader saw it
  for (const char* id : {"a2", "b1", "c1"}) {
    const auto p = observer->prediction(id);
    ASSERT_TRUE(p) << id;
    latest[p->robot_id] = *p;
  }

  Observer late(partition, "late-observer");
  ASSERT_TRUE(late.out.wait_for([&] {
    std::map<std::string, std::string> seen;
    for (const auto& p : late.out.predictions) seen[p.robot_id] = p.task_id;
    return seen.size() == 3 && seen["r1"] == "a2" && seen["r2"] == "b1" && seen["r3"] == "c1";
  }));
  for (const auto& p : late.out.predictions) {
    if (latest[p.robot_id].task_id != p.task_id) continue;
    SCOPED_TRACE(p.task_id);
    expect_near(p.prediction, latest[p.robot_id].prediction);
  }
  EXPECT_TRUE(late.summary_where(kEnv, [](const EnvironmentSummary& s) {
    return s.tasks_finished == 1;
  }));
}

TEST_F(EndToEnd, BadInputOverDdsIsRejectedCountedAndTheServiceGoesOn) {
  start_service(3);
  connect();
  AgentEventSink& wire = fleet->writer;
  auto started = [&](const std::string& id, double deadline) {
    TaskStarted e;
    e.task_id = id;
    e.robot_id = "r1";
    e.route = e2e_route();
    e.known_obstacles = kKnown;
    e.deadline_s = deadline;
    e.started_at_s = 1.75e9;
    return e;
  };
  auto goal = [](const std::string& id, double cet, int fixed) {
    GoalReached g;
    g.task_id = id;
    g.robot_id = "r1";
    g.cet_s = cet;
    g.fixed_unknown_outbound = fixed;
    return g;
  };
  auto finished = [](const std::string& id, double pt, double tt) {
    TaskFinished f;
    f.task_id = id;
    f.robot_id = "r1";
    f.partial_time_s = pt;
    f.total_time_s = tt;
    return f;
  };

  wire.on_goal_reached(goal("ghost", 40.0, 0));                    // unknown task
  wire.on_task_started(started("bad-deadline", 0.0));              // deadline <= 0
  wire.on_task_started(started("t1", 110.0));                      // fine
  ASSERT_TRUE(eventually([&] { return app->engine().tasks_in_flight() == 1; }));
  wire.on_goal_reached(goal("t1", std::numeric_limits<double>::quiet_NaN(), 0));  // NaN
  wire.on_goal_reached(goal("t1", 40.0, -2));                      // negative count
  wire.on_task_finished(finished("t1", 50.0, 40.0));               // PT > TT
  wire.on_task_finished(finished("t1", 40.0, 100.0));              // completed before goal
  // Over-long ids never reach the wire: the IDL bound is enforced at the writer.
  EXPECT_THROW(wire.on_task_started(started(std::string(65, 'x'), 100.0)), std::invalid_argument);

  EXPECT_TRUE(observer->summary_where(
      "*", [](const EnvironmentSummary& s) { return s.rejected_messages == 1; }));
  EXPECT_TRUE(observer->summary_where(
      kEnv, [](const EnvironmentSummary& s) { return s.rejected_messages == 5; }));
  EXPECT_TRUE(observer->out.predictions_copy().empty());

  // The goal comes after all: predicted, and the held finish is applied.
  wire.on_goal_reached(goal("t1", 40.0, 0));
  const auto p = observer->prediction("t1");
  ASSERT_TRUE(p);
  EXPECT_EQ(p->prediction.mode, Mode::Learning);
  ASSERT_TRUE(observer->outcome("t1"));
  EXPECT_EQ(db->scalar("SELECT count(*) FROM history"), 1);
  // The held finish was early, not bad: five stay rejected.
  EXPECT_EQ(app->engine().stats().rejected, 5u);
  EXPECT_EQ(app->engine().stats().recovered, 1u);
  EXPECT_TRUE(observer->summary_where(
      kEnv, [](const EnvironmentSummary& s) { return s.rejected_messages == 4; }));
}

TEST_F(EndToEnd, TheExampleStreamRunsThroughPunctualAgent) {
  start_service(10, test::test_domain(), [](ServiceConfig& c) {
    c.environments.push_back(Environment{"warehouse-a", "UTC", 1000});  // the example's
  });
  observer = std::make_unique<Observer>(partition);
  ASSERT_TRUE(observer->reader.wait_for_writers(1, 10s));
  ASSERT_TRUE(app->wait_for_output_readers(1, 10s));  // outcomes are not kept for later
  Child agent({PUNCTUAL_AGENT_BIN, "--robot-id", "robot-1", "--domain",
               std::to_string(test::test_domain()), "--partition", partition, "--qos-profiles",
               test::profiles_file(), "--participant-profile", "punctual_participant_local"},
              PUNCTUAL_AGENT_EXAMPLE);
  const auto o = observer->outcome("wa-0001");
  ASSERT_TRUE(o);
  EXPECT_EQ(o->end, EndReason::Completed);
  EXPECT_DOUBLE_EQ(o->total_time_s, 93.0);
  const auto p = observer->prediction("wa-0001");
  ASSERT_TRUE(p);
  EXPECT_DOUBLE_EQ(p->prediction.cet_s, 46.0);
  EXPECT_EQ(p->prediction.mode, Mode::Learning);
  EXPECT_EQ(agent.wait_exit(20s), 0);
  EXPECT_TRUE(agent.wait_for_line("errors=0", 1s));
  EXPECT_EQ(db->rows("SELECT state FROM tasks WHERE task_id = 'wa-0001'").at(0).at(0),
            "finished");
}

TEST_F(EndToEnd, AKilledAgentsTaskIsAbandonedAndBadLinesAreReported) {
  // On a domain of its own: with other processes' participants starting and stopping on
  // the same domain (other tests), Fast DDS 2.9 was seen to miss the killed agent's
  // liveliness loss now and then (suspected: the dead participant's ports taken over).
  const int domain = test::isolated_domain();
  start_service(10, domain);
  observer = std::make_unique<Observer>(partition, "observer", domain);
  ASSERT_TRUE(observer->reader.wait_for_writers(1, 10s));
  ASSERT_TRUE(app->wait_for_output_readers(1, 10s));  // outcomes are not kept for later
  Child agent({PUNCTUAL_AGENT_BIN, "--robot-id", "robot-9", "--domain",
               std::to_string(domain), "--partition", partition, "--qos-profiles",
               test::profiles_file(), "--participant-profile", "punctual_participant_local"});
  ASSERT_TRUE(agent.wait_for_line("ready"));
  agent.write_stdin(
      R"({"type":"task","time":1750000000,"task_id":"k-1","environment":"wh-e2e",)"
      R"("home":{"name":"dock-1"},"goal":{"name":"shelf-12"},"deadline_s":100})"
      "\n");
  agent.write_stdin("this is not json\n");
  agent.write_stdin(R"({"type":"status","time":1750000001,"status":"home_reached"})" "\n");
  agent.write_stdin(R"({"type":"pose","time":1750000002,"x":1,"y":0})" "\n");
  EXPECT_TRUE(agent.wait_for_line("line 2: not valid JSON"));
  EXPECT_TRUE(agent.wait_for_line("line 3: home_reached is not allowed in state outbound"));
  ASSERT_TRUE(eventually([&] { return app->engine().tasks_in_flight() == 1; }));

  agent.kill_now();  // no clean shutdown: liveliness runs out
  const auto o = observer->outcome("k-1");
  ASSERT_TRUE(o);
  EXPECT_EQ(o->end, EndReason::Abandoned);
  EXPECT_EQ(db->rows("SELECT state FROM tasks WHERE task_id = 'k-1'").at(0).at(0), "abandoned");
  EXPECT_EQ(app->engine().tasks_in_flight(), 0u);
}

// The probability predictor and the early warning, configured in the service, over DDS.
class PredictorsEndToEnd : public EndToEnd {
 protected:
  void start_probability_service() {
    start_service(3, test::test_domain(), [](ServiceConfig& c) {
      c.engine.predictor = PredictorKind::MissProbability;
      c.engine.probability.risk_threshold = 0.2;
      c.engine.early_warning.enabled = true;
      c.engine.early_warning.risk_threshold = 0.5;
      c.engine.early_warning.min_interval_s = 2.0;
    });
  }

  // A task to its goal; the prediction received over DDS is checked against the core: the
  // formula's terms and verdict as published, P(miss) from the same history, and the
  // verdict of the probability predictor.
  PredictionMessage predicted(const Trip& l, const std::string& id) {
    to_goal(l, id);
    const GoalState g = goal_state(l);
    const Prediction paper = model.expect(g);
    const auto got = observer->prediction(id);
    EXPECT_TRUE(got) << "no prediction for " << id;
    if (!got) return PredictionMessage{};
    SCOPED_TRACE(id);
    const Prediction& p = got->prediction;
    EXPECT_EQ(p.formula_verdict, paper.verdict);
    // Not known (NaN) with no history yet: then on both sides.
    for (const auto& [a, b] : {std::pair<double, double>{p.slack_s, paper.slack_s},
                               {p.estimated_return_s, paper.estimated_return_s}}) {
      if (std::isnan(a) || std::isnan(b)) {
        EXPECT_TRUE(std::isnan(a) && std::isnan(b)) << a << " vs " << b;
      } else {
        EXPECT_NEAR(a, b, 1e-9);
      }
    }
    const auto stats = compute_statistics(model.history);
    if (stats && stats->count >= 2) {
      const MissRisk risk = miss_probability_at_goal(g, &*stats, paper, config.engine.probability);
      EXPECT_NEAR(p.miss_probability, risk.probability, 1e-9);
    } else {
      EXPECT_EQ(p.miss_probability, -1.0);
    }
    if (p.mode == Mode::Prediction) {
      EXPECT_EQ(p.predictor, static_cast<std::uint8_t>(PredictorKind::MissProbability));
      EXPECT_EQ(p.verdict, p.miss_probability >= 0.2 ? Verdict::Miss : Verdict::Meet);
    } else {
      EXPECT_EQ(p.predictor, 0);
      EXPECT_EQ(p.verdict, Verdict::Unknown);
    }
    return *got;
  }

  void learn() {
    // A spread, and return legs not simply proportional to the way out.
    for (const auto& [trip, id] : {std::pair{Trip{"r1", 40.0, 62.0}, "l1"},
                                   {Trip{"r2", 43.0, 60.0}, "l2"},
                                   {Trip{"r3", 41.0, 64.0}, "l3"}}) {
      const PredictionMessage m = predicted(trip, id);
      to_home(trip, id, m.prediction);
      ASSERT_TRUE(observer->outcome(id));
    }
  }
};

TEST_F(PredictorsEndToEnd, VerdictsFollowPMissAndTheNewFieldsTravelOverDds) {
  start_probability_service();
  connect(true);
  learn();
  // Slack 1.5 s by the formula (MEET), yet P(miss) is about 0.25 >= 0.2: MISS.
  const Trip close{"r1", 41.0, 62.0, 0, 0, 0, 104.5};
  const PredictionMessage a = predicted(close, "p1");
  EXPECT_EQ(a.prediction.formula_verdict, Verdict::Meet);
  EXPECT_EQ(a.prediction.verdict, Verdict::Miss);
  EXPECT_GT(a.prediction.miss_probability, 0.2);
  EXPECT_LT(a.prediction.miss_probability, 0.5);
  to_home(close, "p1", a.prediction);
  ASSERT_TRUE(observer->outcome("p1"));
  const Trip easy{"r2", 41.0, 62.0, 0, 0, 0, 112.0};
  const PredictionMessage b = predicted(easy, "p2");
  EXPECT_EQ(b.prediction.verdict, Verdict::Meet);
  EXPECT_LT(b.prediction.miss_probability, 0.01);
  to_home(easy, "p2", b.prediction);
  ASSERT_TRUE(observer->outcome("p2"));
  EXPECT_EQ(app->engine().stats().rejected, 0u);
}

TEST_F(PredictorsEndToEnd, ASlowRobotsEarlyWarningsRiseOverDds) {
  start_probability_service();
  connect(true);
  learn();
  TaskAgent& robot = fleet->robot("r9");
  clock_s += 1000.0;
  const double t0 = clock_s;
  TaskAssignment task{"slow", e2e_route(), kKnown, 110.0};
  robot.start(task, t0);
  ASSERT_TRUE(eventually([&] { return app->engine().tasks_in_flight() == 1; }));
  // Half the usual pace to the goal (30, 12): 82 s instead of about 41. Progress is best
  // effort: a sample whose warning does not come back is sent again.
  const Point goal = e2e_route().goal.position;
  for (int t = 2; t <= 80; t += 6) {
    const double share = t / 82.0;
    bool seen = false;
    for (int attempt = 0; attempt < 5 && !seen; ++attempt) {
      robot.pose(Point{share * goal.x_m, share * goal.y_m}, 0.38, 0.4, t0 + t);
      seen = observer->out.wait_for(
          [&] {
            for (const auto& w : observer->out.early_warnings) {
              if (w.task_id == "slow" && std::fabs(w.elapsed_s - t) < 1e-6) return true;
            }
            return false;
          },
          2s);
    }
    ASSERT_TRUE(seen) << "no early warning for t = " << t;
  }
  const std::vector<EarlyWarningMessage> w = observer->early_warnings("slow");
  ASSERT_EQ(w.size(), 14u);  // one per sample: 6 s apart, more than min_interval_s
  for (std::size_t i = 0; i < w.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(w[i].robot_id, "r9");
    EXPECT_EQ(w[i].environment, kEnv);
    EXPECT_EQ(w[i].leg, Leg::Outbound);
    EXPECT_EQ(w[i].history_count, 3u);
    EXPECT_EQ(w[i].warning, w[i].miss_probability >= 0.5);
    // Rising once the pace is measured: past the reference (share 0.1, t = 14, i = 2).
    if (i >= 3) {
      EXPECT_GE(w[i].miss_probability, w[i - 1].miss_probability);
    }
  }
  EXPECT_FALSE(w.front().warning);
  EXPECT_TRUE(w.back().warning);
  // Rate limited by robot time: a sample 1 s after the last warning gives none.
  robot.pose(Point{0.99 * goal.x_m, 0.99 * goal.y_m}, 0.38, 0.4, t0 + 81.0);
  robot.goal_reached(t0 + 82.0);
  ASSERT_TRUE(observer->prediction("slow"));
  EXPECT_EQ(observer->early_warnings("slow").size(), 14u);
}

TEST_F(PredictorsEndToEnd, ARestartedServiceRepublishesTheNewFieldsUnchanged) {
  start_probability_service();
  connect(true);
  learn();
  const Trip close{"r1", 41.0, 62.0, 0, 0, 0, 104.5};
  const PredictionMessage before = predicted(close, "kept");
  ASSERT_TRUE(eventually(
      [&] { return db->scalar("SELECT count(*) FROM tasks WHERE state = 'at_goal'") == 1; }));

  app.reset();  // the store keeps the task at its goal
  app = std::make_unique<ServiceApp>(config);
  const auto again = observer->prediction("kept", 2);
  ASSERT_TRUE(again);
  const Prediction& p = again->prediction;
  EXPECT_EQ(p.verdict, before.prediction.verdict);
  EXPECT_EQ(p.formula_verdict, before.prediction.formula_verdict);
  EXPECT_EQ(p.predictor, before.prediction.predictor);
  EXPECT_EQ(p.miss_probability, before.prediction.miss_probability);  // exactly
  EXPECT_EQ(p.predictor, static_cast<std::uint8_t>(PredictorKind::MissProbability));
  expect_near(p, before.prediction);
}

// punctual-service as a child process, killed with SIGKILL while tasks are in flight and
// started again over the same database.
// PostgreSQL stopped mid-run, and the service killed while it is away: every task still
// gets its prediction and its outcome, and once PostgreSQL is back every row is there once.
TEST_F(EndToEnd, APostgresOutageAndAKillDuringItLoseAndDuplicateNothing) {
  if (auto why = test::OwnCluster::unavailable()) {
    FAIL() << "a stoppable PostgreSQL is needed: " << *why;
  }
  test::OwnCluster pg;
  const std::string journal = ::testing::TempDir() + "punctual-outage-" + partition;
  const std::vector<std::string> argv = {
      PUNCTUAL_SERVICE_BIN, "--config", test::environments_config({kEnv}),
      "--database", pg.conninfo(), "--journal-dir", journal,
      "--database-start-wait", "60", "--domain", std::to_string(test::test_domain()),
      "--partition", partition, "--qos-profiles", test::profiles_file(),
      "--participant-profile", "punctual_participant_local", "--min-history", "2",
      "--log-level", "info"};
  model.config.min_history = 2;
  auto service = std::make_unique<Child>(argv);
  ASSERT_TRUE(service->wait_for_line("event=ready"));
  connect();
  run({"r0", 40.0, 60.0}, "before-1");
  run({"r0", 42.0, 61.0}, "before-2");
  ASSERT_TRUE(eventually([&] { return pg.scalar("SELECT count(*) FROM history") == 2; }));

  pg.stop();
  // While PostgreSQL is away: whole tasks, predicted and judged as usual.
  for (int i = 0; i < 6; ++i) {
    run({"r" + std::to_string(1 + i % 3), 40.0 + i, 60.0 + i}, "during-" + std::to_string(i));
  }
  ASSERT_TRUE(service->wait_for_line("event=store_unavailable", 10s));
  // Two more in flight (one at its goal), then the service dies, PostgreSQL still away.
  const Trip k1{"r4", 41.0, 60.5}, k2{"r5", 43.0, 61.5};
  to_goal(k1, "killed-1");
  const Prediction p1 = model.expect(goal_state(k1));
  ASSERT_TRUE(observer->prediction("killed-1"));
  const auto history_at_k2_start = model;
  clock_s += 1000.0;
  starts["killed-2"] = clock_s;
  fleet->robot("r5").start(TaskAssignment{"killed-2", e2e_route(), kKnown, 110.0}, clock_s);
  ASSERT_TRUE(service->wait_for_line("event=task_started task=killed-2"));
  service->kill_now();

  // Restarted while PostgreSQL is still away: it waits for it, then replays its journal.
  service = std::make_unique<Child>(argv);
  ASSERT_TRUE(service->wait_for_line("event=store_unavailable op=connect", 20s));
  pg.start();
  ASSERT_TRUE(service->wait_for_line("event=journal_replayed", 60s));
  ASSERT_TRUE(service->wait_for_line("event=ready tasks_in_flight=2", 20s));
  ASSERT_TRUE(fleet->writer.wait_for_readers(2, 15s));
  ASSERT_TRUE(observer->prediction("killed-1", 2));  // republished, unchanged
  to_home(k1, "killed-1", p1);
  ASSERT_TRUE(observer->outcome("killed-1"));
  TaskAgent& r5 = fleet->robot("r5");
  r5.goal_reached(starts["killed-2"] + k2.cet_s);
  const Prediction p2 = history_at_k2_start.expect(goal_state(k2));
  const auto got2 = observer->prediction("killed-2");
  ASSERT_TRUE(got2);
  expect_near(got2->prediction, p2);
  to_home(k2, "killed-2", p2);
  ASSERT_TRUE(observer->outcome("killed-2"));
  run({"r0", 40.5, 60.5}, "after-1");

  // Every task once, finished; every history row once.
  ASSERT_TRUE(eventually([&] {
    return pg.scalar("SELECT count(*) FROM tasks WHERE state = 'finished'") == 11;
  }, 30s));
  EXPECT_EQ(pg.scalar("SELECT count(*) FROM tasks"), 11);
  EXPECT_EQ(model.history.size(), 11u);
  EXPECT_EQ(pg.scalar("SELECT count(*) FROM history"), 11);
  EXPECT_EQ(pg.scalar("SELECT count(DISTINCT task_id) FROM history"), 11);
  EXPECT_EQ(pg.scalar("SELECT count(*) FROM tasks WHERE prediction IS NOT NULL"), 11);
  EXPECT_EQ(pg.scalar("SELECT tasks_finished FROM environments WHERE id = '" +
                      std::string(kEnv) + "'"),
            11);
  EXPECT_EQ(service->terminate(), 0);
}

TEST_F(EndToEnd, AKilledServiceResumesAndLosesOrDuplicatesNoHistoryRow) {
  const std::vector<std::string> argv = {
      PUNCTUAL_SERVICE_BIN, "--config", test::environments_config({kEnv}),
      "--database", db->conninfo(), "--domain",
      std::to_string(test::test_domain()), "--partition", partition, "--qos-profiles",
      test::profiles_file(), "--participant-profile", "punctual_participant_local",
      "--min-history", "2", "--log-level", "info"};
  model.config.min_history = 2;
  auto service = std::make_unique<Child>(argv);
  ASSERT_TRUE(service->wait_for_line("event=ready"));
  connect();

  run({"r0", 40.0, 60.0}, "h1");
  run({"r0", 42.0, 61.0}, "h2");
  run({"r0", 41.0, 62.0}, "h3");
  // In flight when the service dies: two at their goal, two on the way out.
  const Trip l1{"r1", 41.0, 60.0}, l2{"r2", 44.0, 63.0}, l3{"r3", 43.0, 61.0}, l4{"r4", 20.0, 5.0};
  to_goal(l1, "f1");
  to_goal(l2, "f2");
  const Prediction p1 = model.expect(goal_state(l1));
  const Prediction p2 = model.expect(goal_state(l2));
  ASSERT_TRUE(observer->prediction("f1"));
  ASSERT_TRUE(observer->prediction("f2"));
  TaskAssignment a3{"f3", e2e_route(), kKnown, 110.0};
  TaskAssignment a4{"f4", e2e_route(), kKnown, 110.0};
  TaskAssignment a5{"f5", e2e_route(), kKnown, 110.0};
  // f3 is predicted from the history as it is when it starts (paper III-A), also after the
  // restart: without the records f1 and f2 leave while it runs.
  const auto history_at_f3_start = model;
  const Trip l5{"r5", 42.0, 61.0};
  for (const auto& [robot, task] : {std::pair{"r3", &a3}, {"r4", &a4}, {"r5", &a5}}) {
    clock_s += 1000.0;
    starts[task->task_id] = clock_s;
    fleet->robot(robot).start(*task, clock_s);
  }
  // Wait until the store has them all, as a crash after that must lose nothing.
  ASSERT_TRUE(eventually([&] {
    return db->scalar("SELECT count(*) FROM tasks WHERE state = 'at_goal'") == 2 &&
           db->scalar("SELECT count(*) FROM tasks WHERE state = 'started'") == 3;
  }));

  service->kill_now();
  // The robots go on while no service runs: f5 reaches its goal now, unheard.
  fleet->robot("r5").goal_reached(starts["f5"] + l5.cet_s);
  service = std::make_unique<Child>(argv);
  ASSERT_TRUE(service->wait_for_line("event=ready tasks_in_flight=5"));
  // The dead service's reader stays matched until its lease ends: the new one is the 2nd.
  ASSERT_TRUE(fleet->writer.wait_for_readers(2, 15s));
  // Its predictions come again, unchanged, for late joiners.
  ASSERT_TRUE(observer->prediction("f1", 2));
  ASSERT_TRUE(observer->prediction("f2", 2));

  to_home(l1, "f1", p1);
  to_home(l2, "f2", p2);
  // (Waited for in the store: the new service's outcome writer may match the observer a
  // moment after its prediction writer did, and outcomes are not kept for late readers.)
  ASSERT_TRUE(eventually([&] {
    return db->scalar("SELECT count(*) FROM tasks WHERE state = 'finished' AND task_id IN "
                      "('f1', 'f2')") == 2;
  }));
  // f3 reaches its goal after the restart: predicted from the resumed cache.
  TaskAgent& r3 = fleet->robot("r3");
  r3.goal_reached(starts["f3"] + l3.cet_s);
  const Prediction p3 = history_at_f3_start.expect(goal_state(l3));
  EXPECT_EQ(p3.history_count, 3u);
  const auto got3 = observer->prediction("f3");
  ASSERT_TRUE(got3);
  expect_near(got3->prediction, p3);
  to_home(l3, "f3", p3);
  ASSERT_TRUE(observer->outcome("f3"));
  to_home(l4, "f4", std::nullopt, EndReason::Cancelled);
  ASSERT_TRUE(observer->outcome("f4"));
  // f5 comes home: booked without the prediction its unheard goal would have had.
  to_home(l5, "f5", std::nullopt);
  ASSERT_TRUE(observer->outcome("f5"));
  run({"r0", 40.5, 60.5}, "n1");
  run({"r1", 41.5, 60.0}, "n2");

  // Every history row once: h1-h3, f1-f3, f5, n1-n2 (f4 was cancelled). The rows are
  // written behind the event path: waited for.
  EXPECT_EQ(model.history.size(), 9u);
  EXPECT_TRUE(eventually([&] {
    return db->scalar("SELECT count(*) FROM tasks WHERE state = 'finished'") == 10;
  }));
  EXPECT_EQ(db->scalar("SELECT count(*) FROM history"), 9);
  EXPECT_EQ(db->scalar("SELECT count(DISTINCT task_id) FROM history"), 9);
  EXPECT_EQ(db->scalar("SELECT count(*) FROM tasks"), 10);
  EXPECT_EQ(db->scalar("SELECT count(*) FROM tasks WHERE state = 'finished'"), 10);
  // Never a second, different prediction for a task.
  std::map<std::string, PredictionMessage> first;
  for (const auto& p : observer->out.predictions_copy()) {
    auto [it, inserted] = first.emplace(p.task_id, p);
    if (!inserted) {
      SCOPED_TRACE(p.task_id);
      expect_near(p.prediction, it->second.prediction);
    }
  }
  first.erase("f5");            // its goal was sent while no service ran
  EXPECT_EQ(first.size(), 8u);  // f4 was cancelled before its goal
  EXPECT_EQ(service->terminate(), 0);
  EXPECT_TRUE(service->wait_for_line("event=stopped", 1s));
  // Fast DDS 2.9 can deadlock deleting endpoints while it ends a remote participant's lease
  // (the killed service's, 20 s after the kill; eProsima/Fast-DDS#6502 describes the same
  // pair of locks): one full run hung here in teardown. Let the lease end first.
  EXPECT_TRUE(eventually([&] { return fleet->writer.matched_readers() == 0; }, 30s));
}

// punctual-monitor on a terminal draws the table of tasks in flight in place; with its
// stdout in a pipe it prints the log lines, as scripts read them.
TEST_F(EndToEnd, TheMonitorDrawsATableOnATerminalAndLinesIntoAPipe) {
  start_service(2);
  const std::string dds = "--domain " + std::to_string(test::test_domain()) + " --partition " +
                          partition + " --qos-profiles " + test::profiles_file() +
                          " --participant-profile punctual_participant_local";
  // script(1) gives the monitor a pseudo-terminal; its copy of the screen goes to stderr.
  Child on_tty({"/bin/sh", "-c",
                "exec script -qec \"$0\" /dev/null 1>&2",
                std::string(PUNCTUAL_MONITOR_BIN) + " --refresh 0.2 --duration 60 " + dds});
  Child in_pipe({"/bin/sh", "-c", "exec \"$0\" \"$@\" 1>&2", PUNCTUAL_MONITOR_BIN,
                 "--duration", "60", "--domain", std::to_string(test::test_domain()),
                 "--partition", partition, "--qos-profiles", test::profiles_file(),
                 "--participant-profile", "punctual_participant_local"});
  connect();
  auto has = [](const Child& c, const std::string& text) {
    for (const std::string& l : c.lines()) {
      if (l.find(text) != std::string::npos) return true;
    }
    return false;
  };
  // Both matched (the monitors read no estimate replies, so wait_for_output_readers() does
  // not apply): each has the environment's summary, which the service publishes at start.
  ASSERT_TRUE(eventually([&] { return has(on_tty, "wh-e2e") && has(in_pipe, "summary wh-e2e"); },
                         20s));
  run({"r0", 40.0, 60.0}, "tty-1");
  run({"r0", 42.0, 61.0}, "tty-2");
  to_goal({"r1", 41.0, 60.0, 0, 0, 0, 60.0}, "tty-3");  // predicted MISS, still in flight
  ASSERT_TRUE(observer->prediction("tty-3"));
  // The table: redrawn (ANSI home and clear), the task in flight with its MISS verdict,
  // the two outcomes, and no rate yet (both were LEARNING, so nothing is judged).
  EXPECT_TRUE(eventually([&] {
    for (const std::string& l : on_tty.lines()) {
      if (l.find("tty-3") != std::string::npos && l.find("MISS") != std::string::npos &&
          l.find("goal") != std::string::npos) {
        return true;
      }
    }
    return false;
  }, 10s));
  EXPECT_TRUE(has(on_tty, "\x1b[H\x1b[2J"));
  EXPECT_TRUE(eventually([&] { return has(on_tty, "1 tasks in flight, 2 outcomes, correct n/a"); },
                         5s));
  EXPECT_FALSE(has(on_tty, "predict "));
  // The pipe: one line per message, no control sequence.
  EXPECT_TRUE(eventually([&] { return has(in_pipe, "predict r1"); }, 10s));
  EXPECT_TRUE(has(in_pipe, "outcome r0"));
  EXPECT_TRUE(has(in_pipe, "running n/a"));
  EXPECT_FALSE(has(in_pipe, "\x1b["));
  EXPECT_FALSE(has(in_pipe, "ENVIRONMENT"));
  // script(1) passes SIGTERM on to the monitor, which stops cleanly either way.
  EXPECT_EQ(on_tty.terminate(), 0);
  EXPECT_EQ(in_pipe.terminate(), 0);
  EXPECT_TRUE(has(in_pipe, "monitor: 0 of 0 judged predictions right, 2 outcomes"));
}

// The sum of every sample of `family` in an exposition whose labels contain `having`.
double sum_of(const std::string& exposition, const std::string& family,
              const std::string& having = "") {
  double total = 0.0;
  std::istringstream lines(exposition);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.rfind(family + "{", 0) != 0 && line.rfind(family + " ", 0) != 0) continue;
    const auto space = line.rfind(' ');
    if (line.substr(0, space).find(having) == std::string::npos) continue;
    total += std::strtod(line.c_str() + space + 1, nullptr);
  }
  return total;
}

TEST_F(EndToEnd, MetricsCountWhatWasSentAndReadinessFollowsPostgres) {
  if (auto why = test::OwnCluster::unavailable()) {
    FAIL() << "a stoppable PostgreSQL is needed: " << *why;
  }
  ASSERT_STRNE(PUNCTUAL_PROMTOOL, "") << "promtool not found (Debian package prometheus)";
  test::OwnCluster pg;
  const int port = test::free_port();
  const std::string journal = ::testing::TempDir() + "punctual-metrics-" + partition;
  Child service({PUNCTUAL_SERVICE_BIN, "--config", test::environments_config({kEnv}),
                 "--database", pg.conninfo(), "--journal-dir", journal, "--domain",
                 std::to_string(test::test_domain()), "--partition", partition,
                 "--qos-profiles", test::profiles_file(), "--participant-profile",
                 "punctual_participant_local", "--min-history", "2", "--log-level", "info",
                 "--metrics-listen", "127.0.0.1:" + std::to_string(port)});
  model.config.min_history = 2;
  ASSERT_TRUE(service.wait_for_line("event=metrics_listening"));
  auto get = [&](const std::string& path) { return test::http_get(port, path); };
  auto status_of = [&](const std::string& path) {
    const auto r = get(path);
    return r ? r->status : 0;
  };
  EXPECT_EQ(status_of("/livez"), 200);
  ASSERT_TRUE(service.wait_for_line("event=ready"));
  ASSERT_TRUE(eventually([&] { return status_of("/readyz") == 200; }, 10s));
  connect();

  // Two tasks in LEARNING mode, a MEET and a MISS, and two bad events.
  run({"r0", 40.0, 60.0}, "m1");
  run({"r1", 42.0, 61.0}, "m2");
  run({"r0", 41.0, 60.0, 0, 0, 0, 110.0}, "m3");
  run({"r1", 41.0, 60.0, 0, 0, 0, 80.0}, "m4");
  AgentEventSink& wire = fleet->writer;
  GoalReached ghost;
  ghost.task_id = "ghost";
  ghost.robot_id = "r9";
  ghost.cet_s = 40.0;
  wire.on_goal_reached(ghost);  // unknown task
  TaskStarted bad;
  bad.task_id = "bad-deadline";
  bad.robot_id = "r9";
  bad.route = e2e_route();
  bad.known_obstacles = kKnown;
  bad.deadline_s = 0.0;  // deadline <= 0
  bad.started_at_s = 1.75e9;
  wire.on_task_started(bad);
  const std::size_t sent = 4 * 3 + 2;

  std::string text;
  ASSERT_TRUE(eventually([&] {
    const auto r = get("/metrics");
    text = r ? r->body : std::string();
    return sum_of(text, "punctual_events_received_total") >= static_cast<double>(sent);
  }, 10s)) << text;
  const std::string env = "environment=\"" + std::string(kEnv) + "\"";
  EXPECT_EQ(sum_of(text, "punctual_events_received_total"), static_cast<double>(sent));
  EXPECT_EQ(sum_of(text, "punctual_events_rejected_total"), 2.0);
  EXPECT_EQ(sum_of(text, "punctual_events_rejected_total", "reason=\"unknown_task\""), 1.0);
  EXPECT_EQ(sum_of(text, "punctual_events_rejected_total", env + ",reason=\"invalid_field\""),
            1.0);
  // The predictions as the observer received them, by verdict.
  std::map<Verdict, double> verdicts;
  for (const auto& p : observer->out.predictions_copy()) verdicts[p.prediction.verdict] += 1.0;
  EXPECT_EQ(verdicts[Verdict::Unknown], 2.0);
  EXPECT_EQ(verdicts[Verdict::Meet], 1.0);
  EXPECT_EQ(verdicts[Verdict::Miss], 1.0);
  for (const auto& [verdict, n] : verdicts) {
    EXPECT_EQ(sum_of(text, "punctual_predictions_total",
                     env + ",predictor=\"paper\",verdict=\"" + to_string(verdict) + "\""),
              n)
        << to_string(verdict);
  }
  EXPECT_EQ(sum_of(text, "punctual_prediction_latency_seconds_count", env), 4.0);
  // The outcomes as the observer received them.
  double judged = 0.0, correct = 0.0, missed = 0.0;
  {
    std::lock_guard<std::mutex> lock(observer->out.mutex);
    ASSERT_EQ(observer->out.outcomes.size(), 4u);
    for (const auto& o : observer->out.outcomes) {
      judged += o.has_correctness ? 1.0 : 0.0;
      correct += o.has_correctness && o.prediction_correct ? 1.0 : 0.0;
      missed += o.deadline_met ? 0.0 : 1.0;
    }
  }
  EXPECT_EQ(judged, 2.0);
  EXPECT_EQ(missed, 1.0);
  EXPECT_EQ(sum_of(text, "punctual_tasks_ended_total", env + ",reason=\"completed\""), 4.0);
  EXPECT_EQ(sum_of(text, "punctual_predictions_judged_total", env), judged);
  EXPECT_EQ(sum_of(text, "punctual_predictions_correct_total", env), correct);
  EXPECT_EQ(sum_of(text, "punctual_deadlines_missed_total", env), missed);
  // The rate is the environment's summary's, which may come up to
  // engine.summary_min_interval_s after the outcome.
  EXPECT_TRUE(eventually([&] {
    const auto r = get("/metrics");
    return r && sum_of(r->body, "punctual_correct_rate", env) == correct / judged;
  }, 5s));
  EXPECT_EQ(sum_of(text, "punctual_tasks_in_flight", env), 0.0);
  EXPECT_EQ(text.find("\"r0\""), std::string::npos) << "a robot id as a label value";
  EXPECT_EQ(text.find("\"m1\""), std::string::npos) << "a task id as a label value";
  // The live exposition passes promtool's check.
  const std::string file = ::testing::TempDir() + "punctual-live-" + partition + ".prom";
  std::ofstream(file) << text;
  EXPECT_EQ(std::system((std::string(PUNCTUAL_PROMTOOL) + " check metrics < " + file).c_str()),
            0);

  // PostgreSQL stops: not ready, with the reason; a task goes on, its writes queue up.
  pg.stop();
  std::string why;
  ASSERT_TRUE(eventually([&] {
    const auto r = get("/readyz");
    why = r ? r->body : std::string();
    return r && r->status == 503;
  }, 15s));
  EXPECT_NE(why.find("not ready: database unreachable"), std::string::npos) << why;
  run({"r0", 40.0, 60.0}, "during");
  ASSERT_TRUE(eventually([&] {
    const auto r = get("/metrics");
    text = r ? r->body : std::string();
    return sum_of(text, "punctual_store_queue_depth") > 0.0 &&
           sum_of(text, "punctual_store_up") == 0.0 &&
           sum_of(text, "punctual_store_retries_total") > 0.0;
  }, 15s)) << text;
  EXPECT_EQ(status_of("/livez"), 200);

  // It is back: ready again, the queue drained.
  pg.start();
  ASSERT_TRUE(eventually([&] { return status_of("/readyz") == 200; }, 30s));
  ASSERT_TRUE(eventually([&] {
    const auto r = get("/metrics");
    text = r ? r->body : std::string();
    return sum_of(text, "punctual_store_queue_depth") == 0.0 &&
           sum_of(text, "punctual_store_up") == 1.0;
  }, 30s)) << text;
  EXPECT_EQ(service.terminate(), 0);
}

// store.auxiliary_retention_days and store.auxiliary_max_per_trip: the service bounds the
// auxiliary history at start (logged, counted) and again every retention_interval_s, in
// its copy and, behind it, in PostgreSQL, also records written there by someone else.
TEST_F(EndToEnd, TheAuxiliaryRetentionBoundsTheHistoryAtStartAndAtEveryInterval) {
  const double now_s =
      std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  const RouteKey r = e2e_route();
  {
    PgStoreConfig seed_config;
    seed_config.conninfo = db->conninfo();
    PgHistoryStore seed(seed_config);
    for (int i = 0; i < 12; ++i) {  // i days and an hour old: 10 and 11 are beyond 10 days
      AuxiliaryRecord a;
      a.task_id = "old-" + std::to_string(i);
      a.environment = kEnv;
      a.home = r.home;
      a.goal = r.goal;
      a.started_at_s = now_s - 86400.0 * i - 3600.0;
      a.dif_obstacles = 1;
      a.dif_time_s = 4.0;
      ASSERT_TRUE(seed.add_auxiliary(a, MatchingRule{}));
    }
  }
  auto ring = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(4096);
  ring->set_pattern("%v");
  auto logger = std::make_shared<spdlog::logger>("app-test", ring);
  config = test::service_config(db->conninfo(), partition, 1, test::test_domain());
  config.environments.push_back(Environment{kEnv, "UTC", 1000});
  config.auxiliary_retention_days = 10;
  config.auxiliary_max_per_trip = 4;
  config.retention_interval_s = 1.0;
  app = std::make_unique<ServiceApp>(config, logger);
  const auto passes = [&ring](const std::string& removed) {
    std::size_t n = 0;
    for (const std::string& l : ring->last_formatted()) {
      if (l.find("event=auxiliary_retention auxiliary_retention_days=10 "
                 "auxiliary_max_per_trip=4 environments=\"*\" records_removed=" + removed +
                 " store=memory,postgresql_behind") != std::string::npos) {
        ++n;
      }
    }
    return n;
  };
  EXPECT_EQ(passes("8"), 1u) << "the pass at start: 2 too old, then 6 beyond the latest 4";
  const auto kept = [&] {
    std::string ids;
    for (const auto& row : db->rows("SELECT task_id FROM auxiliary ORDER BY started_at DESC")) {
      ids += row[0] + " ";
    }
    return ids;
  };
  ASSERT_TRUE(eventually([&] { return kept() == "old-0 old-1 old-2 old-3 "; })) << kept();
  // Two newer records written to PostgreSQL behind the service's back: the next pass
  // (journaled, applied behind) trims PostgreSQL to the latest 4 again.
  db->execute("INSERT INTO auxiliary (task_id, environment_id, trip_id, started_at, "
              "dif_obstacles, dif_time_s) SELECT 'new-' || g, environment_id, trip_id, "
              "now() - g * interval '1 minute', 0, 0 FROM auxiliary, generate_series(1, 2) g "
              "WHERE task_id = 'old-0'");
  ASSERT_TRUE(eventually([&] { return kept() == "new-1 new-2 old-0 old-1 "; }, 10s)) << kept();
  EXPECT_GE(passes("0"), 1u) << "the passes every second log what the copy removed";
}

}  // namespace
}  // namespace punctual
