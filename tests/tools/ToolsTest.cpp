#include <gtest/gtest.h>

#include <limits>
#include <sstream>
#include <string>

#include <punctual/core/Formula.hpp>
#include <punctual/store/MemoryHistoryStore.hpp>

#include "HistoryTool.hpp"
#include "Monitor.hpp"

namespace punctual {
namespace {

TEST(HistoryDemo, LoadsTheHistoryAndPrintsEveryTerm) {
  MemoryHistoryStore store;
  HistoryDemoOptions options;
  options.records_per_route = 60;
  options.min_history = 50;
  std::ostringstream out;
  run_history_demo(store, options, out);
  const std::string text = out.str();
  EXPECT_EQ(store.history_size("demo-lab"), 180);
  EXPECT_NE(text.find("180 new main-history records"), std::string::npos) << text;
  EXPECT_NE(text.find("home -> goal-c1: n=60"), std::string::npos) << text;
  for (const char* column : {"DL", "CET", "PAT", "TAT", "TAFO", "TMO", "slack"}) {
    EXPECT_NE(text.find(column), std::string::npos) << column;
  }
  EXPECT_NE(text.find("prediction  meet"), std::string::npos) << text;
  EXPECT_NE(text.find("prediction  miss"), std::string::npos) << text;
  EXPECT_NE(text.find("mode learning, 0 of 50 records"), std::string::npos) << text;
  // With no history PAT, TAT, TAFO and the slack are not known: n/a, not 0 or CET.
  EXPECT_NE(text.find("PAT     n/a  TAT     n/a  TAFO     n/a  TMO    0.00  slack     n/a"),
            std::string::npos)
      << text;
  EXPECT_EQ(text.find("nan"), std::string::npos) << text;
  // Loading again inserts nothing new: the task ids are already recorded.
  std::ostringstream again;
  run_history_demo(store, options, again);
  EXPECT_NE(again.str().find("0 new main-history records"), std::string::npos) << again.str();
}

TEST(HistoryDemo, RejectsBadOptions) {
  MemoryHistoryStore store;
  HistoryDemoOptions options;
  options.records_per_route = 0;
  std::ostringstream out;
  EXPECT_THROW(run_history_demo(store, options, out), std::invalid_argument);
}

// punctual-history retention --auxiliary-days N --auxiliary-max-per-trip K, on a store.
TEST(HistoryRetention, TheAuxiliaryBoundsRemoveWhatTheySayAndOnlyThat) {
  MemoryHistoryStore store;
  const double now_s = 1.75e9;
  Station home;
  home.name = "dock";
  home.position = Point{0.0, 0.0};
  Station goal;
  goal.name = "shelf";
  goal.position = Point{10.0, 0.0};
  for (int i = 0; i < 40; ++i) {  // one a day, the newest a day old
    for (const char* env : {"w", "x"}) {
      AuxiliaryRecord a;
      a.task_id = std::string(env) + "-" + std::to_string(i);
      a.environment = env;
      a.home = home;
      a.goal = goal;
      a.started_at_s = now_s - 86400.0 * (i + 1) + 60.0;
      a.dif_obstacles = 1;
      a.dif_time_s = 2.0;
      ASSERT_TRUE(store.add_auxiliary(a, MatchingRule{}));
    }
  }
  AuxiliaryRetentionOptions o;
  o.days = 30;  // keeps i = 0..29
  o.environments = {"w"};
  std::ostringstream out;
  EXPECT_EQ(run_auxiliary_retention(store, o, now_s, out), 10);
  EXPECT_EQ(out.str(),
            "auxiliary history of w: records of the last 30 days, any number per trip kept; "
            "10 records removed\n");
  EXPECT_EQ(store.sizes().auxiliary, 70u);
  o = AuxiliaryRetentionOptions{};
  o.max_per_trip = 5;
  std::ostringstream capped;
  EXPECT_EQ(run_auxiliary_retention(store, o, now_s, capped), 25 + 35);
  EXPECT_NE(capped.str().find("every environment: records of any age, at most 5 per trip kept; "
                              "60 records removed"),
            std::string::npos)
      << capped.str();
  AuxiliaryCriterion all;
  all.kind = CriterionKind::All;
  const auto kept = store.auxiliary_records(RouteKey{"x", home, goal, ""}, MatchingRule{}, all);
  ASSERT_EQ(kept.size(), 5u);
  EXPECT_EQ(kept.front().task_id, "x-0");
  EXPECT_EQ(kept.back().task_id, "x-4");
  o.max_per_trip = 0;
  EXPECT_THROW(run_auxiliary_retention(store, o, now_s, capped), std::invalid_argument);
}

TEST(Monitor, CountsOnlyJudgedOutcomes) {
  std::ostringstream out;
  MonitorPrinter printer(out);
  OutcomeMessage o;
  o.robot_id = "r1";
  o.task_id = "t1";
  o.has_correctness = true;
  o.prediction_correct = true;
  printer.on_outcome(o);
  o.task_id = "t2";
  o.prediction_correct = false;
  printer.on_outcome(o);
  o.task_id = "t3";
  o.has_correctness = false;
  printer.on_outcome(o);
  EXPECT_EQ(printer.outcomes(), 3U);
  EXPECT_EQ(printer.judged(), 2U);
  EXPECT_EQ(printer.correct(), 1U);
  EXPECT_NE(out.str().find("running 1/2 = 50.0 %"), std::string::npos) << out.str();
  EXPECT_NE(out.str().find("WRONG"), std::string::npos);
}

TEST(Monitor, PrintsPredictionTerms) {
  std::ostringstream out;
  MonitorPrinter printer(out);
  PredictionMessage m;
  m.robot_id = "r7";
  m.task_id = "t9";
  m.prediction.mode = Mode::Prediction;
  m.prediction.verdict = Verdict::Miss;
  m.prediction.slack_s = -2.5;
  m.prediction.tat_s = 102.0;
  printer.on_prediction(m);
  EXPECT_NE(out.str().find("MISS"), std::string::npos) << out.str();
  EXPECT_NE(out.str().find("slack   -2.50 s"), std::string::npos) << out.str();
  EXPECT_NE(out.str().find("TAT 102.0"), std::string::npos) << out.str();
}

TEST(Monitor, PrintsUnknownTermsAsNotAvailable) {
  std::ostringstream out;
  MonitorPrinter printer(out);
  PredictionMessage m;
  m.robot_id = "r7";
  m.task_id = "t10";
  GoalState g;
  g.deadline_s = 100.0;
  g.current_execution_time_s = 40.0;
  g.fixed_unknown_outbound = 1;
  m.prediction = predict(g, std::nullopt, PredictionConfig{});
  printer.on_prediction(m);
  const std::string text = out.str();
  EXPECT_NE(text.find("LEARNING"), std::string::npos) << text;
  EXPECT_NE(text.find("0 of 10 records"), std::string::npos) << text;
  EXPECT_NE(text.find("DL 100.0 - CET 40.0"), std::string::npos) << text;
  EXPECT_NE(text.find("TAT n/a - PAT n/a + TAFO n/a + TMO 0.0"), std::string::npos) << text;
  EXPECT_NE(text.find("slack     n/a s"), std::string::npos) << text;
  EXPECT_EQ(text.find("nan"), std::string::npos) << text;
  // A LEARNING prediction with a few records shows its terms.
  std::ostringstream few;
  MonitorPrinter second(few);
  RouteStatistics s;
  s.count = 3;
  s.pat_s = 38.0;
  s.tat_s = 90.0;
  m.prediction = predict(g, s, PredictionConfig{});
  second.on_prediction(m);
  EXPECT_NE(few.str().find("TAT 90.0 - PAT 38.0 + TAFO 2.0"), std::string::npos) << few.str();
}

TEST(Monitor, PrintsOnlyWarningsThatWarn) {
  std::ostringstream out;
  MonitorPrinter printer(out);
  EarlyWarningMessage m;
  m.robot_id = "r2";
  m.task_id = "t4";
  m.miss_probability = 0.2;
  printer.on_early_warning(m);
  EXPECT_TRUE(out.str().empty());
  m.warning = true;
  m.miss_probability = 0.81;
  printer.on_early_warning(m);
  EXPECT_NE(out.str().find("P(miss) 0.81"), std::string::npos) << out.str();
}

TEST(Monitor, PrintsTheAcknowledgementOfATask) {
  std::ostringstream out;
  MonitorPrinter printer(out);
  TaskAcceptedMessage m;
  m.robot_id = "r3";
  m.task_id = "t5";
  m.mode = Mode::Prediction;
  m.history_count = 12;
  m.min_history = 10;
  m.pat_s = 41.5;
  m.tat_s = 88.25;
  m.expected_total_s = 88.25;
  m.deadline_s = 95.0;
  printer.on_task_accepted(m);
  EXPECT_NE(out.str().find("accept  r3"), std::string::npos) << out.str();
  EXPECT_NE(out.str().find("PREDICTION 12 of 10 records"), std::string::npos) << out.str();
  EXPECT_NE(out.str().find("PAT   41.5  TAT   88.2"), std::string::npos) << out.str();
  EXPECT_NE(out.str().find("expected TT   88.2 s vs DL 95.0 s"), std::string::npos) << out.str();

  // A route with no record yet: no times to show, and no "nan" either.
  std::ostringstream first;
  MonitorPrinter learning(first);
  m.mode = Mode::Learning;
  m.history_count = 0;
  m.pat_s = m.tat_s = m.expected_total_s = std::numeric_limits<double>::quiet_NaN();
  learning.on_task_accepted(m);
  EXPECT_NE(first.str().find("LEARNING   0 of 10 records  PAT    -    TAT    -  "),
            std::string::npos)
      << first.str();
  EXPECT_EQ(first.str().find("nan"), std::string::npos) << first.str();
}

}  // namespace
}  // namespace punctual

namespace punctual {
namespace {

// Every line of `text` (split at '\n') holds no control character, and the text ends
// with a newline.
void expect_plain_lines(const std::string& text, std::size_t lines) {
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n');
  std::size_t count = 0;
  std::size_t start = 0;
  while (start < text.size()) {
    const std::size_t end = text.find('\n', start);
    const std::string line = text.substr(start, end - start);
    for (unsigned char c : line) {
      EXPECT_FALSE(c < 0x20 || c == 0x7f) << "control byte " << int(c) << " in: " << line;
    }
    ++count;
    start = end == std::string::npos ? text.size() : end + 1;
  }
  EXPECT_EQ(count, lines) << text;
}

TEST(Monitor, AnIdWithANewlineAQuoteAndAnEscapeSequencePrintsAsOneLine) {
  const std::string task = "t\"1\nforged line \x1b[2J\x1b[H";
  const std::string robot = "r\x1b[2J\r";
  std::ostringstream out;
  MonitorPrinter printer(out);
  PredictionMessage p;
  p.robot_id = robot;
  p.task_id = task;
  printer.on_prediction(p);
  p.prediction.mode = Mode::Learning;
  printer.on_prediction(p);
  OutcomeMessage o;
  o.robot_id = robot;
  o.task_id = task;
  printer.on_outcome(o);
  EarlyWarningMessage w;
  w.robot_id = robot;
  w.task_id = task;
  w.warning = true;
  printer.on_early_warning(w);
  TaskAcceptedMessage a;
  a.robot_id = robot;
  a.task_id = task;
  printer.on_task_accepted(a);
  EnvironmentSummary s;
  s.environment = "wh\n\x1b[2J";
  printer.on_summary(s);
  expect_plain_lines(out.str(), 6);
  EXPECT_NE(out.str().find("t\\\"1\\nforged line \\x1b[2J\\x1b[H"), std::string::npos) << out.str();
}

TEST(HistoryDemo, StationNamesFromTheStorePrintAsOneLine) {
  MemoryHistoryStore store;
  Environment env;
  env.id = "lab\x1b[2J";
  store.put_environment(env);
  RouteKey route;
  route.environment = env.id;
  route.home = Station{"home\nforged", Point{0.0, 0.0}};
  route.goal = Station{"goal\x1b]0;t\x07", Point{5.0, 0.0}};
  HistoryRecord r;
  r.task_id = "t1";
  r.route = route;
  r.partial_time_s = 10.0;
  r.total_time_s = 20.0;
  r.mean_velocity_mps = 1.0;
  ASSERT_TRUE(store.add_history(r, MatchingRule{}));
  std::ostringstream out;
  ASSERT_TRUE(print_route_statistics(store, route, out));
  expect_plain_lines(out.str(), 1);
}

}  // namespace
}  // namespace punctual
