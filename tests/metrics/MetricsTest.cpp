// The service's Prometheus metrics: the exposition passes `promtool check metrics`, carries
// the counts it was told (never a robot or task id), measures the prediction latency on the
// clock it is given; the HTTP endpoints answer /metrics, /livez and /readyz.

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include <punctual/metrics/MetricsServer.hpp>
#include <punctual/metrics/PrometheusMetrics.hpp>

#include "HttpGet.hpp"

namespace punctual {
namespace {

using test::sample;

// Runs `command`; its exit code, and its output (stdout and stderr) in `output`.
int run(const std::string& command, std::string& output) {
  output.clear();
  FILE* p = ::popen((command + " 2>&1").c_str(), "r");
  if (p == nullptr) return -1;
  char buffer[512];
  while (std::fgets(buffer, sizeof buffer, p) != nullptr) output += buffer;
  const int status = ::pclose(p);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// A metrics object fed a small scripted run, on a clock the test moves.
struct Fed {
  Fed() : metrics([this] { return now; }) {
    metrics.event_received("wh-a");
    metrics.event_received("wh-a");
    metrics.event_received(kUnattributed);
    metrics.event_rejected(kUnattributed, RejectReason::UnknownTask);
    metrics.event_rejected("wh-a", RejectReason::InvalidField);
    metrics.held_event_applied(kUnattributed);
    metrics.goal_received("task-secret-1");
    now += std::chrono::microseconds(3000);
    metrics.prediction_published("wh-a", "task-secret-1", Verdict::Miss,
                                 PredictorKind::MissProbability);
    metrics.goal_received("task-secret-2");
    now += std::chrono::microseconds(700);
    metrics.prediction_published("wh-a", "task-secret-2", Verdict::Meet,
                                 PredictorKind::PaperFormula);
    metrics.outcome_booked("wh-a", EndReason::Completed, false, true);
    metrics.outcome_booked("wh-a", EndReason::Completed, true, true);
    metrics.outcome_booked("wh-a", EndReason::Abandoned, false, std::nullopt);
    EnvironmentSummary s;
    s.environment = "wh-a";
    s.judged = 4;
    s.correct = 3;
    s.correct_rate = 0.75;
    metrics.summary_published(s);
    EnvironmentSummary empty;
    empty.environment = "wh-b";
    metrics.summary_published(empty);
    metrics.store_write(std::chrono::milliseconds(2));
    metrics.auxiliary_records_removed(5);
    metrics.auxiliary_records_removed(0);
    metrics.auxiliary_records_removed(3);
    ServiceFigures f;
    f.store_errors = 2;
    f.tasks_in_flight = {{"wh-a", 3}};
    WriteBehindStats w;
    w.pending = 7;
    w.retries = 4;
    w.written = 10;
    w.durable_up = false;
    w.memory_tasks = 21;
    w.memory_history = 12;
    w.memory_auxiliary = 5;
    f.store = w;
    f.samples_received = {{"wh-a", 40}, {"", 3}};
    metrics.update(f);
  }

  std::chrono::steady_clock::time_point now{};
  PrometheusMetrics metrics;
};

TEST(PrometheusMetrics, TheExpositionPassesPromtoolCheckMetrics) {
  ASSERT_STRNE(PUNCTUAL_PROMTOOL, "") << "promtool not found (Debian package prometheus)";
  Fed fed;
  const std::string path = ::testing::TempDir() + "punctual-metrics.prom";
  std::ofstream(path) << fed.metrics.exposition();
  std::string output;
  const int rc = run(std::string(PUNCTUAL_PROMTOOL) + " check metrics < " + path, output);
  EXPECT_EQ(rc, 0) << output;
  EXPECT_EQ(output, "") << "promtool's lint found problems";
}

TEST(PrometheusMetrics, CarriesTheCountsByLabelAndNoIds) {
  Fed fed;
  const std::string text = fed.metrics.exposition();
  EXPECT_EQ(sample(text, "punctual_events_received_total{environment=\"wh-a\"}"), 2.0);
  EXPECT_EQ(sample(text, "punctual_events_received_total{environment=\"*\"}"), 1.0);
  EXPECT_EQ(sample(text, "punctual_events_rejected_total{environment=\"*\",reason=\"unknown_task\"}"),
            1.0);
  EXPECT_EQ(sample(text,
                   "punctual_events_rejected_total{environment=\"wh-a\",reason=\"invalid_field\"}"),
            1.0);
  EXPECT_EQ(sample(text, "punctual_held_events_applied_total{environment=\"*\"}"), 1.0);
  EXPECT_EQ(sample(text, "punctual_predictions_total{environment=\"wh-a\",predictor=\"probability\","
                         "verdict=\"miss\"}"),
            1.0);
  EXPECT_EQ(sample(text, "punctual_predictions_total{environment=\"wh-a\",predictor=\"paper\","
                         "verdict=\"meet\"}"),
            1.0);
  EXPECT_EQ(sample(text, "punctual_tasks_ended_total{environment=\"wh-a\",reason=\"completed\"}"),
            2.0);
  EXPECT_EQ(sample(text, "punctual_tasks_ended_total{environment=\"wh-a\",reason=\"abandoned\"}"),
            1.0);
  EXPECT_EQ(sample(text, "punctual_deadlines_missed_total{environment=\"wh-a\"}"), 1.0);
  EXPECT_EQ(sample(text, "punctual_predictions_judged_total{environment=\"wh-a\"}"), 2.0);
  EXPECT_EQ(sample(text, "punctual_predictions_correct_total{environment=\"wh-a\"}"), 2.0);
  EXPECT_EQ(sample(text, "punctual_correct_rate{environment=\"wh-a\"}"), 0.75);
  const auto before_any = sample(text, "punctual_correct_rate{environment=\"wh-b\"}");
  ASSERT_TRUE(before_any);
  EXPECT_TRUE(std::isnan(*before_any)) << "0/0 is not a rate";
  EXPECT_EQ(sample(text, "punctual_tasks_in_flight{environment=\"wh-a\"}"), 3.0);
  EXPECT_EQ(sample(text, "punctual_engine_store_errors_total"), 2.0);
  EXPECT_EQ(sample(text, "punctual_store_queue_depth"), 7.0);
  EXPECT_EQ(sample(text, "punctual_store_retries_total"), 4.0);
  EXPECT_EQ(sample(text, "punctual_store_written_total"), 10.0);
  EXPECT_EQ(sample(text, "punctual_store_up"), 0.0);
  EXPECT_EQ(sample(text, "punctual_store_write_seconds_count"), 1.0);
  EXPECT_EQ(sample(text, "punctual_agent_samples_received_total{environment=\"wh-a\"}"), 40.0);
  EXPECT_EQ(sample(text, "punctual_agent_samples_received_total{environment=\"*\"}"), 3.0);
  EXPECT_EQ(sample(text, "punctual_foreign_environment_samples_total"), 0.0);
  EXPECT_EQ(sample(text, "punctual_store_memory_tasks"), 21.0);
  EXPECT_EQ(sample(text, "punctual_store_memory_history_records"), 12.0);
  EXPECT_EQ(sample(text, "punctual_store_memory_auxiliary_records"), 5.0);
  EXPECT_EQ(sample(text, "punctual_auxiliary_records_removed_total"), 8.0);
  const auto heap = sample(text, "punctual_heap_in_use_bytes");
  ASSERT_TRUE(heap);
  EXPECT_GT(*heap, 0.0) << "this process has allocated something";
  EXPECT_TRUE(sample(text, "punctual_heap_free_bytes"));
  EXPECT_EQ(text.find("task-secret"), std::string::npos) << "a task id in the labels";
  EXPECT_EQ(text.find("robot"), std::string::npos);

  // Totals read when scraped advance the counters by what they grew; a task-less
  // environment shows 0.
  ServiceFigures later;
  later.store_errors = 5;
  WriteBehindStats w;
  w.pending = 0;
  w.retries = 6;
  w.written = 17;
  later.store = w;
  later.samples_received = {{"wh-a", 52}, {"", 3}};
  later.foreign_samples = 2;
  fed.metrics.update(later);
  const std::string again = fed.metrics.exposition();
  EXPECT_EQ(sample(again, "punctual_engine_store_errors_total"), 5.0);
  EXPECT_EQ(sample(again, "punctual_store_retries_total"), 6.0);
  EXPECT_EQ(sample(again, "punctual_store_written_total"), 17.0);
  EXPECT_EQ(sample(again, "punctual_store_up"), 1.0);
  EXPECT_EQ(sample(again, "punctual_agent_samples_received_total{environment=\"wh-a\"}"), 52.0);
  EXPECT_EQ(sample(again, "punctual_agent_samples_received_total{environment=\"*\"}"), 3.0);
  EXPECT_EQ(sample(again, "punctual_foreign_environment_samples_total"), 2.0);
  EXPECT_EQ(sample(again, "punctual_tasks_in_flight{environment=\"wh-a\"}"), 0.0);
}

TEST(PrometheusMetrics, MeasuresGoalToPredictionOnItsClock) {
  Fed fed;
  const std::string text = fed.metrics.exposition();
  const std::string h = "punctual_prediction_latency_seconds";
  EXPECT_EQ(sample(text, h + "_count{environment=\"wh-a\"}"), 2.0);
  const auto sum = sample(text, h + "_sum{environment=\"wh-a\"}");
  ASSERT_TRUE(sum);
  EXPECT_NEAR(*sum, 0.0037, 1e-9);
  EXPECT_EQ(sample(text, h + "_bucket{environment=\"wh-a\",le=\"0.001\"}"), 1.0);  // 0.7 ms
  EXPECT_EQ(sample(text, h + "_bucket{environment=\"wh-a\",le=\"0.0025\"}"), 1.0);
  EXPECT_EQ(sample(text, h + "_bucket{environment=\"wh-a\",le=\"0.005\"}"), 2.0);  // 3 ms
  // A prediction without its goal (a resumed task) is counted, not timed.
  fed.metrics.prediction_published("wh-a", "resumed", Verdict::Meet, PredictorKind::PaperFormula);
  EXPECT_EQ(sample(fed.metrics.exposition(), h + "_count{environment=\"wh-a\"}"), 2.0);
}

TEST(MetricsServer, ServesMetricsLivenessAndReadiness) {
  std::optional<std::string> not_ready = std::string("starting: waiting for PostgreSQL");
  MetricsEndpoints e;
  e.metrics = [] { return std::string("# HELP x y\n# TYPE x counter\nx 1\n"); };
  e.not_ready = [&] { return not_ready; };
  MetricsServer server("127.0.0.1:0", e);
  ASSERT_GT(server.port(), 0);
  const auto metrics = test::http_get(server.port(), "/metrics");
  ASSERT_TRUE(metrics);
  EXPECT_EQ(metrics->status, 200);
  EXPECT_EQ(metrics->body, "# HELP x y\n# TYPE x counter\nx 1\n");
  const auto live = test::http_get(server.port(), "/livez");
  ASSERT_TRUE(live);
  EXPECT_EQ(live->status, 200);
  auto ready = test::http_get(server.port(), "/readyz");
  ASSERT_TRUE(ready);
  EXPECT_EQ(ready->status, 503);
  EXPECT_EQ(ready->body, "not ready: starting: waiting for PostgreSQL\n");
  not_ready.reset();
  ready = test::http_get(server.port(), "/readyz");
  ASSERT_TRUE(ready);
  EXPECT_EQ(ready->status, 200);
  EXPECT_EQ(ready->body, "ready\n");
  for (const char* other : {"/", "/metricsx", "/readyz/x", "/etc/passwd"}) {
    const auto r = test::http_get(server.port(), other);
    ASSERT_TRUE(r) << other;
    EXPECT_EQ(r->status, 404) << other;
  }
  // A second server on the same port: a clear error, not a silent start.
  try {
    MetricsServer twice("127.0.0.1:" + std::to_string(server.port()), e);
    FAIL() << "listened twice on one port";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("cannot listen"), std::string::npos) << error.what();
  }
}

TEST(MetricsServer, ListenAddressesAreCheckedWithAReason) {
  EXPECT_EQ(parse_listen_address("127.0.0.1:9464").host, "127.0.0.1");
  EXPECT_EQ(parse_listen_address("127.0.0.1:9464").port, 9464);
  EXPECT_EQ(parse_listen_address("localhost:80").host, "127.0.0.1");
  EXPECT_EQ(parse_listen_address("[::1]:9464").host, "[::1]");
  EXPECT_EQ(parse_listen_address("0.0.0.0:0").port, 0);
  for (const char* bad : {"", "9464", "127.0.0.1", "127.0.0.1:", ":9464", "127.0.0.1:http",
                          "127.0.0.1:65536", "127.0.0.1:99999999999", "example.org:9464",
                          "300.1.1.1:9464", "[::g]:9464", "::1:9464"}) {
    EXPECT_THROW(parse_listen_address(bad), std::invalid_argument) << bad;
  }
}

}  // namespace
}  // namespace punctual
