#include <cmath>
#include <limits>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <punctual/dashboard/Dashboard.hpp>
#include <punctual/dashboard/SseSession.hpp>

namespace punctual::dashboard {
namespace {

using nlohmann::json;

struct FakeClock {
  std::int64_t now = 1'700'000'000'000;
};

class DashboardTest : public ::testing::Test {
 protected:
  DashboardTest() : dash(DashboardLimits{}, [this] { return clock.now; }) {}

  static TaskProgress progress(const std::string& robot, const std::string& task, double x,
                               double elapsed, Leg leg = Leg::Outbound) {
    TaskProgress p;
    p.robot_id = robot;
    p.task_id = task;
    p.pose = Point{x, 2.0};
    p.heading_rad = 0.5;
    p.elapsed_s = elapsed;
    p.leg = leg;
    return p;
  }
  static TaskAcceptedMessage accepted(const std::string& robot, const std::string& task) {
    TaskAcceptedMessage m;
    m.robot_id = robot;
    m.task_id = task;
    m.environment = "floor";
    m.mode = Mode::Prediction;
    m.deadline_s = 60.0;
    m.expected_total_s = 52.0;
    m.history_count = 3;
    m.min_history = 3;
    return m;
  }
  static PredictionMessage prediction(const std::string& robot, const std::string& task, Verdict v) {
    PredictionMessage m;
    m.robot_id = robot;
    m.task_id = task;
    m.environment = "floor";
    Prediction& p = m.prediction;
    p.mode = Mode::Prediction;
    p.verdict = v;
    p.deadline_s = 60.0;
    p.cet_s = 34.0;
    p.pat_s = 20.0;
    p.tat_s = 52.0;
    p.tafo_s = 0.0;
    p.tmo_s = 0.0;
    p.remaining_s = 26.0;
    p.estimated_return_s = 32.0;
    p.slack_s = -6.0;
    p.history_count = 3;
    p.min_history = 3;
    p.miss_probability = 0.97;
    return m;
  }
  static OutcomeMessage outcome(const std::string& robot, const std::string& task, bool correct) {
    OutcomeMessage o;
    o.robot_id = robot;
    o.task_id = task;
    o.environment = "floor";
    o.mode = Mode::Prediction;
    o.verdict = Verdict::Miss;
    o.has_correctness = true;
    o.prediction_correct = correct;
    o.deadline_s = 60.0;
    o.total_time_s = 66.0;
    return o;
  }
  json snapshot() const { return json::parse(dash.snapshot_json()); }
  static const json* robot_in(const json& s, const std::string& id) {
    for (const json& r : s["robots"]) {
      if (r["robot"] == id) return &r;
    }
    return nullptr;
  }

  FakeClock clock;
  Dashboard dash;
};

TEST_F(DashboardTest, ProgressAndAcceptanceMakeATaskInFlightWithItsPose) {
  dash.on_progress(progress("r1", "t1", 3.0, 5.0));
  dash.on_task_accepted(accepted("r1", "t1"));
  const json s = snapshot();
  const json* r = robot_in(s, "r1");
  ASSERT_NE(r, nullptr);
  EXPECT_EQ((*r)["environment"], "floor");
  EXPECT_DOUBLE_EQ((*r)["pose"]["x"].get<double>(), 3.0);
  EXPECT_DOUBLE_EQ((*r)["pose"]["heading"].get<double>(), 0.5);
  EXPECT_EQ((*r)["task"]["id"], "t1");
  EXPECT_EQ((*r)["task"]["leg"], "outbound");
  EXPECT_DOUBLE_EQ((*r)["task"]["elapsed_s"].get<double>(), 5.0);
  EXPECT_DOUBLE_EQ((*r)["task"]["deadline_s"].get<double>(), 60.0);
  EXPECT_DOUBLE_EQ((*r)["task"]["expected_total_s"].get<double>(), 52.0);
  EXPECT_EQ((*r)["risk"], "ok");
  EXPECT_EQ((*r)["seen_ms"], clock.now);
  ASSERT_EQ(s["environments"].size(), 1u);
  EXPECT_EQ(s["environments"][0]["id"], "floor");
}

TEST_F(DashboardTest, APredictedMissCarriesTheFormulasTermsAndMarksTheRobot) {
  dash.on_task_accepted(accepted("r1", "t1"));
  dash.on_prediction(prediction("r1", "t1", Verdict::Miss));
  const json s = snapshot();
  const json* r = robot_in(s, "r1");
  ASSERT_NE(r, nullptr);
  EXPECT_EQ((*r)["risk"], "miss");
  const json& p = (*r)["task"]["prediction"];
  EXPECT_EQ(p["verdict"], "miss");
  EXPECT_DOUBLE_EQ(p["dl"].get<double>(), 60.0);
  EXPECT_DOUBLE_EQ(p["cet"].get<double>(), 34.0);
  EXPECT_DOUBLE_EQ(p["tat"].get<double>(), 52.0);
  EXPECT_DOUBLE_EQ(p["pat"].get<double>(), 20.0);
  EXPECT_DOUBLE_EQ(p["slack"].get<double>(), -6.0);
  EXPECT_DOUBLE_EQ((*r)["task"]["p_miss"].get<double>(), 0.97);
  EXPECT_EQ((*r)["task"]["leg"], "at_goal");
  EXPECT_DOUBLE_EQ((*r)["task"]["expected_total_s"].get<double>(), 66.0);  // CET + estimated return
}

TEST_F(DashboardTest, UnknownTermsAreNullNotZero) {
  PredictionMessage m = prediction("r1", "t1", Verdict::Unknown);
  m.prediction.mode = Mode::Learning;
  m.prediction.pat_s = m.prediction.tat_s = m.prediction.slack_s = std::numeric_limits<double>::quiet_NaN();
  m.prediction.miss_probability = -1.0;
  dash.on_prediction(m);
  const json s = snapshot();
  const json* r = robot_in(s, "r1");
  ASSERT_NE(r, nullptr);
  EXPECT_TRUE((*r)["task"]["prediction"]["pat"].is_null());
  EXPECT_TRUE((*r)["task"]["prediction"]["slack"].is_null());
  EXPECT_TRUE((*r)["task"]["p_miss"].is_null());
  EXPECT_EQ((*r)["risk"], "learning");
}

TEST_F(DashboardTest, AnEarlyWarningPutsTheTaskAtRisk) {
  EarlyWarningMessage w;
  w.robot_id = "r1";
  w.task_id = "t1";
  w.environment = "floor";
  w.elapsed_s = 12.0;
  w.deadline_s = 60.0;
  w.miss_probability = 0.8;
  w.expected_total_s = 70.0;
  w.sigma_s = 4.0;
  w.warning = true;
  dash.on_early_warning(w);
  const json s = snapshot();
  const json* r = robot_in(s, "r1");
  ASSERT_NE(r, nullptr);
  EXPECT_EQ((*r)["risk"], "warning");
  EXPECT_DOUBLE_EQ((*r)["task"]["p_miss"].get<double>(), 0.8);
  EXPECT_DOUBLE_EQ((*r)["task"]["sigma_s"].get<double>(), 4.0);
}

TEST_F(DashboardTest, AnOutcomeEndsTheTaskAndALateSampleOfItDoesNotBringItBack) {
  dash.on_progress(progress("r1", "t1", 3.0, 5.0));
  dash.on_outcome(outcome("r1", "t1", true));
  dash.on_progress(progress("r1", "t1", 4.0, 6.0));  // best effort, arrives after the outcome
  json s = snapshot();
  const json* r = robot_in(s, "r1");
  ASSERT_NE(r, nullptr);
  EXPECT_TRUE((*r)["task"].is_null());
  EXPECT_EQ((*r)["risk"], "idle");
  EXPECT_DOUBLE_EQ((*r)["pose"]["x"].get<double>(), 4.0);  // the pose is still where it is
  ASSERT_EQ(s["outcomes"].size(), 1u);
  EXPECT_EQ(s["outcomes"][0]["task"], "t1");
  EXPECT_EQ(s["outcomes"][0]["correct"], true);
  // The robot's next task is a new one.
  dash.on_progress(progress("r1", "t2", 0.0, 1.0));
  s = snapshot();
  EXPECT_EQ((*robot_in(s, "r1"))["task"]["id"], "t2");
}

TEST_F(DashboardTest, RecentOutcomesAreBoundedNewestFirst) {
  DashboardLimits limits;
  limits.recent_outcomes = 3;
  Dashboard d(limits, [this] { return clock.now; });
  for (int i = 0; i < 10; ++i) d.on_outcome(outcome("r1", "t" + std::to_string(i), true));
  const json s = json::parse(d.snapshot_json());
  ASSERT_EQ(s["outcomes"].size(), 3u);
  EXPECT_EQ(s["outcomes"][0]["task"], "t9");
  EXPECT_EQ(s["outcomes"][2]["task"], "t7");
}

TEST_F(DashboardTest, SummariesDrawTheCorrectRateOverTimeWithTheWindowedRate) {
  for (int i = 0; i < 4; ++i) dash.on_outcome(outcome("r1", "t" + std::to_string(i), i != 2));
  EnvironmentSummary s;
  s.environment = "floor";
  s.judged = 4;
  s.correct = 3;
  s.correct_rate = 0.75;
  s.rejected_messages = 7;
  dash.on_summary(s);
  clock.now += 1000;
  dash.on_summary(s);  // nothing newly judged: no new point
  s.judged = 5;
  s.correct = 4;
  s.correct_rate = 0.8;
  dash.on_summary(s);
  const json e = snapshot()["environments"][0];
  ASSERT_EQ(e["rate_history"].size(), 2u);
  EXPECT_DOUBLE_EQ(e["rate_history"][0][1].get<double>(), 0.75);
  EXPECT_EQ(e["rate_history"][1][2], 5);
  EXPECT_DOUBLE_EQ(e["window_rate"].get<double>(), 0.75);
  EXPECT_EQ(e["summary"]["rejected_messages"], 7);
}

TEST_F(DashboardTest, TheRateChartStaysBoundedOverALongRun) {
  DashboardLimits limits;
  limits.rate_points = 50;
  Dashboard d(limits, [this] { return clock.now; });
  EnvironmentSummary s;
  s.environment = "floor";
  for (std::uint64_t j = 1; j <= 5000; ++j) {
    s.judged = j;
    s.correct = j / 2;
    s.correct_rate = 0.5;
    d.on_summary(s);
  }
  const json e = json::parse(d.snapshot_json())["environments"][0];
  EXPECT_LE(e["rate_history"].size(), 51u);
  EXPECT_GE(e["rate_history"].size(), 25u);
  EXPECT_EQ(e["rate_history"][0][2], 1);  // still from the start of the run
}

TEST_F(DashboardTest, RobotsAndEnvironmentsAreBoundedAndWhatIsIgnoredCounted) {
  DashboardLimits limits;
  limits.max_robots = 10;
  Dashboard d(limits, [this] { return clock.now; });
  for (int i = 0; i < 25; ++i) d.on_progress(progress("r" + std::to_string(i), "t", 1.0, 1.0));
  EXPECT_EQ(d.stats().robots, 10u);
  EXPECT_EQ(d.stats().ignored, 15u);
}

TEST_F(DashboardTest, AResumingClientGetsTheLatestOfEveryKeyChangedSinceItsId) {
  dash.on_progress(progress("a", "ta", 1.0, 1.0));
  dash.on_progress(progress("b", "tb", 1.0, 1.0));
  const std::uint64_t seen = dash.seq();
  dash.on_progress(progress("b", "tb", 2.0, 2.0));
  dash.on_progress(progress("c", "tc", 1.0, 1.0));
  dash.on_progress(progress("b", "tb", 3.0, 3.0));
  auto q = dash.subscribe(seen);
  ASSERT_NE(q, nullptr);
  const Batch b = q->take(std::chrono::milliseconds(0));
  EXPECT_FALSE(b.resync);
  ASSERT_EQ(b.events.size(), 2u);  // c once, b's latest; a unchanged
  EXPECT_EQ(b.events[0]->key, "robot/c");
  EXPECT_EQ(b.events[1]->key, "robot/b");
  EXPECT_NE(b.events[1]->data.find("\"x\":3.0"), std::string::npos);
  EXPECT_GT(b.events[0]->seq, seen);
  dash.unsubscribe(q);
}

TEST_F(DashboardTest, ANewClientOrAnIdThisDashboardNeverIssuedStartsWithASnapshot) {
  dash.on_progress(progress("a", "ta", 1.0, 1.0));
  auto fresh = dash.subscribe(std::nullopt);
  EXPECT_TRUE(fresh->take(std::chrono::milliseconds(0)).resync);
  auto stale = dash.subscribe(dash.seq() + 100);  // e.g. the dashboard was restarted
  EXPECT_TRUE(stale->take(std::chrono::milliseconds(0)).resync);
  EXPECT_EQ(dash.stats().clients, 2u);
  dash.unsubscribe(fresh);
  dash.unsubscribe(stale);
  EXPECT_EQ(dash.stats().clients, 0u);
}

TEST_F(DashboardTest, AnIdFromBeforeARestartResumesWithEveryKey) {
  for (int i = 0; i < 50; ++i) dash.on_progress(progress("a", "ta", i, i));
  const std::uint64_t before_restart = dash.seq();
  clock.now += 2000;  // restarted two seconds later, with less state so far
  Dashboard restarted(DashboardLimits{}, [this] { return clock.now; });
  restarted.on_progress(progress("a", "ta", 1.0, 1.0));
  restarted.on_progress(progress("b", "tb", 1.0, 1.0));
  auto q = restarted.subscribe(before_restart);
  const Batch b = q->take(std::chrono::milliseconds(0));
  EXPECT_FALSE(b.resync);
  ASSERT_EQ(b.events.size(), 2u) << "every key of the new process is newer than the old id";
  restarted.unsubscribe(q);
}

TEST_F(DashboardTest, ClientsPastTheLimitAreRefused) {
  DashboardLimits limits;
  limits.max_clients = 2;
  Dashboard d(limits, [this] { return clock.now; });
  auto a = d.subscribe(std::nullopt);
  auto b = d.subscribe(std::nullopt);
  EXPECT_EQ(d.subscribe(std::nullopt), nullptr);
  EXPECT_EQ(d.stats().refused_clients, 1u);
  d.unsubscribe(a);
  EXPECT_NE(d.subscribe(std::nullopt), nullptr);
}

TEST_F(DashboardTest, ASessionSendsASnapshotThenEachEventOnceInOrder) {
  dash.on_progress(progress("a", "ta", 1.0, 1.0));
  SseSession session(dash, std::nullopt);
  ASSERT_TRUE(session.accepted());
  const std::string first = session.next(std::chrono::milliseconds(0));
  EXPECT_EQ(first.rfind("retry: 2000\n\n", 0), 0u);
  EXPECT_NE(first.find("event: snapshot\n"), std::string::npos);
  EXPECT_NE(first.find("id: " + std::to_string(dash.seq()) + "\n"), std::string::npos);
  dash.on_progress(progress("a", "ta", 2.0, 2.0));
  const std::string second = session.next(std::chrono::milliseconds(100));
  EXPECT_EQ(second, "id: " + std::to_string(dash.seq()) + "\nevent: robot\ndata: " +
                        second.substr(second.find("data: ") + 6));
  EXPECT_EQ(session.last_sent(), dash.seq());
  EXPECT_TRUE(session.next(std::chrono::milliseconds(10)).empty());
}

TEST_F(DashboardTest, ASessionThatFellBehindGetsASnapshotAndNothingTwice) {
  DashboardLimits limits;
  limits.queue_capacity = 4;
  Dashboard d(limits, [this] { return clock.now; });
  SseSession session(d, std::nullopt);
  (void)session.next(std::chrono::milliseconds(0));
  for (int i = 0; i < 20; ++i) d.on_progress(progress("r" + std::to_string(i), "t", 1.0, 1.0));
  const std::string out = session.next(std::chrono::milliseconds(0));
  EXPECT_NE(out.find("event: snapshot\n"), std::string::npos);
  EXPECT_EQ(out.find("event: robot\n"), std::string::npos);  // all in the snapshot
  EXPECT_EQ(session.last_sent(), d.seq());
  EXPECT_GE(d.stats().dropped, 20u - 4u);
  EXPECT_EQ(d.stats().resyncs, 1u);
}

TEST(DashboardMetrics, ThePrometheusTextHasEveryFigureWithHelpAndType) {
  DashboardStats s;
  s.clients = 3;
  s.dropped = 12;
  const std::string text = prometheus_text(s);
  EXPECT_NE(text.find("# TYPE punctual_dashboard_clients gauge\npunctual_dashboard_clients 3\n"), std::string::npos);
  EXPECT_NE(text.find("# TYPE punctual_dashboard_events_dropped_total counter\npunctual_dashboard_events_dropped_total 12\n"),
            std::string::npos);
  EXPECT_NE(text.find("# HELP punctual_dashboard_events_dropped_total "), std::string::npos);
}

TEST(DashboardLimitsTest, OutOfRangeLimitsNameTheField) {
  DashboardLimits l;
  l.queue_capacity = 0;
  try {
    validate_limits(l);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("queue_capacity"), std::string::npos);
  }
  l = DashboardLimits{};
  l.risk_probability = std::nan("");
  EXPECT_THROW(validate_limits(l), std::invalid_argument);
}

}  // namespace
}  // namespace punctual::dashboard
