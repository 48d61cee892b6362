// punctual-monitor's table of tasks in flight: rows follow a task from its acceptance to
// its outcome, the most at risk first; "n/a" before anything is judged; ids escaped.

#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "Monitor.hpp"
#include "MonitorTable.hpp"

namespace punctual {
namespace {

TaskAcceptedMessage accepted(const std::string& task, const std::string& robot) {
  TaskAcceptedMessage m;
  m.task_id = task;
  m.robot_id = robot;
  m.environment = "wh-a";
  m.deadline_s = 110.0;
  m.expected_total_s = 100.0;
  m.mode = Mode::Prediction;
  return m;
}

std::string rendered(const TaskTable& t, std::size_t rows = 20) {
  std::ostringstream out;
  t.render(out, rows);
  return out.str();
}

// The line of `text` that contains `what` ("" when none).
std::string line_with(const std::string& text, const std::string& what) {
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.find(what) != std::string::npos) return line;
  }
  return "";
}

TEST(MonitorTable, FollowsATaskFromItsStartToItsOutcome) {
  TaskTable t;
  EXPECT_NE(rendered(t).find("correct n/a"), std::string::npos) << rendered(t);
  EXPECT_EQ(rendered(t).find("0/0"), std::string::npos);
  EXPECT_NE(rendered(t).find("(no task in flight)"), std::string::npos);

  t.on_task_accepted(accepted("t1", "r1"));
  std::string row = line_with(rendered(t), "t1");
  EXPECT_NE(row.find("wh-a"), std::string::npos) << row;
  EXPECT_NE(row.find("r1"), std::string::npos) << row;
  EXPECT_NE(row.find("out"), std::string::npos) << row;
  EXPECT_NE(row.find("110.0"), std::string::npos) << row;
  EXPECT_NE(row.find("100.0"), std::string::npos) << row;

  EarlyWarningMessage w;
  w.task_id = "t1";
  w.robot_id = "r1";
  w.environment = "wh-a";
  w.leg = Leg::Outbound;
  w.elapsed_s = 25.0;
  w.deadline_s = 110.0;
  w.miss_probability = 0.72;
  w.expected_total_s = 118.0;
  w.warning = true;
  t.on_early_warning(w);
  row = line_with(rendered(t), "t1");
  EXPECT_NE(row.find("25.0"), std::string::npos) << row;
  EXPECT_NE(row.find("118.0"), std::string::npos) << row;
  EXPECT_NE(row.find("0.72"), std::string::npos) << row;
  EXPECT_NE(row.find("(warned)"), std::string::npos) << row;

  PredictionMessage p;
  p.task_id = "t1";
  p.robot_id = "r1";
  p.environment = "wh-a";
  p.prediction.mode = Mode::Prediction;
  p.prediction.verdict = Verdict::Miss;
  p.prediction.deadline_s = 110.0;
  p.prediction.cet_s = 45.0;
  p.prediction.estimated_return_s = 70.0;
  p.prediction.miss_probability = 0.9;
  t.on_prediction(p);
  row = line_with(rendered(t), "t1");
  EXPECT_NE(row.find("goal"), std::string::npos) << row;
  EXPECT_NE(row.find("MISS"), std::string::npos) << row;
  EXPECT_NE(row.find("115.0"), std::string::npos) << row;  // CET + estimated return
  EXPECT_NE(row.find("0.90"), std::string::npos) << row;

  OutcomeMessage o;
  o.task_id = "t1";
  o.robot_id = "r1";
  o.environment = "wh-a";
  o.total_time_s = 121.0;
  o.deadline_s = 110.0;
  o.has_correctness = true;
  o.prediction_correct = true;
  t.on_outcome(o);
  const std::string text = rendered(t);
  EXPECT_EQ(t.size(), 0u);
  EXPECT_NE(text.find("(no task in flight)"), std::string::npos) << text;
  EXPECT_NE(line_with(text, "t1").find("missed"), std::string::npos) << text;
  EXPECT_NE(line_with(text, "t1").find("right"), std::string::npos) << text;
  EXPECT_NE(text.find("correct 1/1 = 100.0 %"), std::string::npos) << text;
}

TEST(MonitorTable, TheMostAtRiskComeFirstAndTheRestAreCounted) {
  TaskTable t;
  for (const char* id : {"a-low", "b-none", "c-miss", "d-high"}) t.on_task_accepted(accepted(id, "r"));
  auto warn = [&](const std::string& id, double p) {
    EarlyWarningMessage w;
    w.task_id = id;
    w.robot_id = "r";
    w.environment = "wh-a";
    w.miss_probability = p;
    t.on_early_warning(w);
  };
  warn("a-low", 0.1);
  warn("d-high", 0.8);
  PredictionMessage p;
  p.task_id = "c-miss";
  p.robot_id = "r";
  p.environment = "wh-a";
  p.prediction.mode = Mode::Prediction;
  p.prediction.verdict = Verdict::Miss;
  p.prediction.miss_probability = std::numeric_limits<double>::quiet_NaN();
  t.on_prediction(p);
  const std::string text = rendered(t);
  const auto at = [&](const std::string& id) { return text.find(id); };
  EXPECT_LT(at("c-miss"), at("d-high"));
  EXPECT_LT(at("d-high"), at("a-low"));
  EXPECT_LT(at("a-low"), at("b-none"));
  const std::string two = rendered(t, 2);
  EXPECT_EQ(two.find("a-low"), std::string::npos);
  EXPECT_NE(two.find("... and 2 more"), std::string::npos) << two;
}

TEST(MonitorTable, IsBoundedAndEscapesIds) {
  TaskTable t(3);
  for (int i = 0; i < 5; ++i) t.on_task_accepted(accepted("t" + std::to_string(i), "r"));
  EXPECT_EQ(t.size(), 3u);
  EXPECT_EQ(rendered(t).find("t0 "), std::string::npos);  // the oldest went first
  TaskTable e;
  e.on_task_accepted(accepted("x\n\x1b[2J", "r\r"));
  const std::string text = rendered(e);
  for (unsigned char c : text) EXPECT_FALSE(c < 0x20 && c != '\n') << int(c);
  EXPECT_NE(text.find("x\\n\\x1b[2J"), std::string::npos) << text;
}

TEST(Monitor, SaysNotAvailableBeforeAnythingIsJudged) {
  EXPECT_EQ(format_rate(0, 0), "n/a");
  EXPECT_EQ(format_rate(3, 4), "3/4 = 75.0 %");
  std::ostringstream out;
  MonitorPrinter printer(out);
  OutcomeMessage o;
  o.robot_id = "r1";
  o.task_id = "t1";
  o.has_correctness = false;  // LEARNING
  printer.on_outcome(o);
  EnvironmentSummary s;
  s.environment = "wh-a";
  printer.on_summary(s);
  EXPECT_NE(out.str().find("running n/a"), std::string::npos) << out.str();
  EXPECT_NE(out.str().find("correct n/a"), std::string::npos) << out.str();
  EXPECT_EQ(out.str().find("0/0"), std::string::npos) << out.str();
  EXPECT_EQ(out.str().find("0.0 %"), std::string::npos) << out.str();
}

}  // namespace
}  // namespace punctual
