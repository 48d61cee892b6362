// The simulated fleet over the full stack (DDS to punctual-service, PostgreSQL behind it)
// gives the same predictions as with the engine in-process, task for task.
#include <cmath>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include <memory>

#include <gtest/gtest.h>

#include <punctual/dds/Names.hpp>
#include <punctual/sim/Runner.hpp>

#include "AppTestSupport.hpp"

namespace punctual::sim {
namespace {

using namespace std::chrono_literals;

/// Our own DDS domain, away from the other suites' participants.
int fleet_domain() { return (test::test_domain() + 3) % 233; }

// The example configuration, which lists the scenario's environment (the service refuses
// events of environments it is not configured with); the flags give its paths.
std::string service_config_file() {
  std::ifstream in(PUNCTUAL_EXAMPLE_CONFIG);
  std::stringstream text;
  text << in.rdbuf();
  if (text.str().find("  - id: paper-room-c1\n") == std::string::npos) {
    throw std::runtime_error("the example configuration does not list paper-room-c1");
  }
  return PUNCTUAL_EXAMPLE_CONFIG;
}

RunConfig paper_c1(ServiceMode mode, const std::string& partition) {
  RunConfig c;
  c.scenario = std::string(PUNCTUAL_SIM_TEST_SCENARIOS) + "/paper_c1.yaml";
  c.tasks = 30;
  c.seed = 11;
  c.service = mode;
  c.service_config = PUNCTUAL_EXAMPLE_CONFIG;  // the service runs with the same file
  c.domain = fleet_domain();
  c.partition = partition;
  c.qos_profiles = test::profiles_file();
  c.participant_profile = dds::kProfileParticipantLocal;
  c.deadline = "tat:-6:6:5:110";  // TAT from the service once it has 5 records
  c.run_id = "t1";  // the same ids in both modes
  c.service_timeout_s = 10.0;
  c.connect_timeout_s = 30.0;
  if (mode == ServiceMode::InProcess) {
    c.min_history = 5;
  }
  return c;
}

void run_to_end(FleetRun& run) {
  Simulation& sim = run.simulation();
  while (!sim.done() && sim.time_s() < 20000.0) {
    run.step();
  }
}

TEST(FullStack, PredictionsAreTheSameAsInProcess) {
  PUNCTUAL_NEED_PG();
  test::FreshDatabase db;
  const std::string partition = test::unique_partition();
  test::Child service({PUNCTUAL_SERVICE_BIN, "--config", service_config_file(), "--database",
                       db.conninfo(), "--domain", std::to_string(fleet_domain()), "--partition",
                       partition, "--qos-profiles", test::profiles_file(), "--participant-profile",
                       dds::kProfileParticipantLocal, "--min-history", "5", "--log-level", "warn"});

  FleetRun local(paper_c1(ServiceMode::InProcess, partition));
  run_to_end(local);
  ASSERT_TRUE(local.simulation().done());

  FleetRun full(paper_c1(ServiceMode::FullStack, partition));  // waits for the service
  run_to_end(full);
  ASSERT_TRUE(full.simulation().done());

  const std::vector<TaskFleetInfo> a = local.fleet()->tasks();
  const std::vector<TaskFleetInfo> b = full.fleet()->tasks();
  ASSERT_EQ(a.size(), 30U);
  ASSERT_EQ(b.size(), a.size());
  std::size_t predicted = 0;
  std::size_t miss = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    SCOPED_TRACE(a[i].task_id);
    EXPECT_EQ(a[i].task_id, b[i].task_id);
    EXPECT_EQ(a[i].deadline_source, b[i].deadline_source);
    EXPECT_NEAR(a[i].deadline_s, b[i].deadline_s, 1e-6);
    ASSERT_TRUE(a[i].prediction.has_value());
    ASSERT_TRUE(b[i].prediction.has_value());
    const Prediction& p = *a[i].prediction;
    const Prediction& q = *b[i].prediction;
    EXPECT_EQ(p.mode, q.mode);
    EXPECT_EQ(p.verdict, q.verdict);
    EXPECT_EQ(p.history_count, q.history_count);
    EXPECT_EQ(p.reduced, q.reduced);
    // A term not known (NaN, no history yet) must be unknown on both sides.
    auto near = [](double x, double y, const char* what) {
      if (std::isnan(x) || std::isnan(y)) {
        EXPECT_TRUE(std::isnan(x) && std::isnan(y)) << what << ": " << x << " vs " << y;
      } else {
        EXPECT_NEAR(x, y, 1e-6) << what;
      }
    };
    near(p.deadline_s, q.deadline_s, "deadline_s");
    near(p.cet_s, q.cet_s, "cet_s");
    near(p.pat_s, q.pat_s, "pat_s");
    near(p.tat_s, q.tat_s, "tat_s");
    near(p.tafo_s, q.tafo_s, "tafo_s");
    near(p.tmo_s, q.tmo_s, "tmo_s");
    near(p.auxiliary_correction_s, q.auxiliary_correction_s, "auxiliary_correction_s");
    near(p.slack_s, q.slack_s, "slack_s");
    ASSERT_TRUE(a[i].outcome.has_value());
    ASSERT_TRUE(b[i].outcome.has_value());
    EXPECT_EQ(a[i].outcome->has_correctness, b[i].outcome->has_correctness);
    EXPECT_EQ(a[i].outcome->prediction_correct, b[i].outcome->prediction_correct);
    EXPECT_EQ(a[i].outcome->deadline_met, b[i].outcome->deadline_met);
    predicted += p.mode == Mode::Prediction ? 1 : 0;
    miss += p.verdict == Verdict::Miss ? 1 : 0;
  }
  EXPECT_EQ(predicted, 25U);  // LEARNING for the first five tasks only
  EXPECT_GT(miss, 0U);        // the deadlines straddle TAT: both verdicts occur
  EXPECT_LT(miss, predicted);
  // What the service stored is what was simulated.
  EXPECT_EQ(db.scalar("SELECT count(*) FROM tasks"), 30);
  EXPECT_EQ(service.terminate(10s), 0);
}

TEST(FullStack, ASimulationInAShardTalksToTheInstanceOwningItsEnvironmentOnly) {
  PUNCTUAL_NEED_PG();
  test::FreshDatabase db;
  const std::string partition = test::unique_partition();
  auto instance = [&](const std::string& environment) {
    return std::make_unique<test::Child>(std::vector<std::string>{
        PUNCTUAL_SERVICE_BIN, "--config", service_config_file(), "--database", db.conninfo(),
        "--environments", environment, "--journal-dir",
        ::testing::TempDir() + "punctual-journal-" + partition + "-" + environment, "--domain",
        std::to_string(fleet_domain()), "--partition", partition, "--qos-profiles",
        test::profiles_file(), "--participant-profile", dds::kProfileParticipantLocal,
        "--log-level", "info"});
  };
  auto owner = instance("paper-room-c1");
  auto other = instance("paper-room-c2");
  ASSERT_TRUE(owner->wait_for_line("event=ready", 30s));
  ASSERT_TRUE(other->wait_for_line("event=ready", 30s));

  RunConfig c = paper_c1(ServiceMode::FullStack, partition);
  c.tasks = 4;
  c.environments = "paper-room-c1,paper-room-c2";  // the service's; the scenario's is used
  FleetRun run(c);
  run_to_end(run);
  ASSERT_TRUE(run.simulation().done());
  ASSERT_EQ(run.fleet()->tasks().size(), 4U);
  for (const TaskFleetInfo& t : run.fleet()->tasks()) {
    EXPECT_TRUE(t.prediction.has_value()) << t.task_id;
    EXPECT_TRUE(t.outcome.has_value()) << t.task_id;
  }
  EXPECT_EQ(owner->terminate(10s), 0);
  EXPECT_EQ(other->terminate(10s), 0);
  const long long owner_events = test::logged_value(owner->lines(), "event=stopped", "events");
  const long long other_events = test::logged_value(other->lines(), "event=stopped", "events");
  std::printf("samples received: paper-room-c1's instance %lld, paper-room-c2's %lld\n",
              owner_events, other_events);
  EXPECT_GE(owner_events, 4 * 3);  // at least each task's start, goal and finish
  EXPECT_EQ(other_events, 0);
  EXPECT_EQ(db.scalar("SELECT count(*) FROM tasks WHERE environment_id = 'paper-room-c1'"), 4);

  c.environments = "paper-room-c2";
  try {
    FleetRun outside(c);
    FAIL() << "ran in an environment that is not the scenario's";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("dds.environments: the scenario's environment "
                                         "'paper-room-c1' is not among 'paper-room-c2'"),
              std::string::npos)
        << e.what();
  }
}

TEST(FullStack, ServiceNotFoundIsAClearError) {
  RunConfig c = paper_c1(ServiceMode::FullStack, test::unique_partition());
  c.connect_timeout_s = 1.0;
  try {
    FleetRun run(c);
    FAIL() << "connected to nothing";
  } catch (const ServiceTimeout& e) {
    EXPECT_NE(std::string(e.what()).find("punctual-service not found"), std::string::npos)
        << e.what();
  }
}

TEST(FullStack, AServiceThatStopsAnsweringStopsTheRunWithAClearError) {
  PUNCTUAL_NEED_PG();
  test::FreshDatabase db;
  const std::string partition = test::unique_partition();
  test::Child service({PUNCTUAL_SERVICE_BIN, "--config", service_config_file(), "--database",
                       db.conninfo(), "--domain", std::to_string(fleet_domain()), "--partition",
                       partition, "--qos-profiles", test::profiles_file(), "--participant-profile",
                       dds::kProfileParticipantLocal, "--min-history", "5", "--log-level", "warn"});
  RunConfig c = paper_c1(ServiceMode::FullStack, partition);
  c.service_timeout_s = 2.0;
  FleetRun run(c);
  Simulation& sim = run.simulation();
  while (sim.results().size() < 2) {
    run.step();
  }
  service.kill_now();
  const auto t0 = std::chrono::steady_clock::now();
  try {
    while (!sim.done()) {
      run.step();
    }
    FAIL() << "the run went on without its service";
  } catch (const ServiceTimeout& e) {
    const std::string what = e.what();
    // The next answer due: the estimate for the third task's deadline (or, had the kill come
    // later, that task's prediction or outcome).
    EXPECT_TRUE(what.find("no estimate reply from punctual-service") != std::string::npos ||
                what.find("no prediction for task t1-paper_c1-pioneer-1-000003") != std::string::npos ||
                what.find("no outcome for task t1-paper_c1-pioneer-1-00000") != std::string::npos)
        << what;
    EXPECT_NE(what.find("within 2 s"), std::string::npos) << what;
  }
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 10s);
}

TEST(FullStack, ASecureFleetTalksToASecureService) {
  PUNCTUAL_NEED_PG();
  char tmpl[] = "/tmp/punctual-sim-pki-XXXXXX";
  ASSERT_NE(::mkdtemp(tmpl), nullptr);
  const std::string pki = tmpl;
  const std::string make = std::string("bash '") + PUNCTUAL_MAKE_PKI + "' '" + pki + "' --agents 1 >/dev/null 2>&1";
  ASSERT_EQ(std::system(make.c_str()), 0);
  test::FreshDatabase db;
  const std::string partition = test::unique_partition();
  // The service's file names its own identity; punctual-sim never takes it from there.
  test::Child service({PUNCTUAL_SERVICE_BIN, "--config", service_config_file(), "--database",
                       db.conninfo(), "--domain", std::to_string(fleet_domain()), "--partition",
                       partition, "--qos-profiles", test::profiles_file(), "--participant-profile",
                       dds::kProfileParticipantLocal, "--min-history", "5", "--log-level", "info",
                       "--security-dir", pki});
  ASSERT_TRUE(service.wait_for_line("event=ready", 30s));
  RunConfig c = paper_c1(ServiceMode::FullStack, partition);
  c.tasks = 8;
  c.security_dir = pki;
  {
    FleetRun run(c);
    run_to_end(run);
    ASSERT_TRUE(run.simulation().done());
    std::size_t predicted = 0;
    for (const TaskFleetInfo& t : run.fleet()->tasks()) {
      ASSERT_TRUE(t.prediction.has_value()) << t.task_id;
      ASSERT_TRUE(t.outcome.has_value()) << t.task_id;
      predicted += t.prediction->mode == Mode::Prediction ? 1 : 0;
    }
    EXPECT_EQ(predicted, 3U);  // after 5 records
  }
  EXPECT_EQ(db.scalar("SELECT count(*) FROM tasks WHERE state = 'finished'"), 8);
  // Without credentials the secure service is not found.
  RunConfig plain = paper_c1(ServiceMode::FullStack, partition);
  plain.connect_timeout_s = 2.0;
  EXPECT_THROW(FleetRun run(plain), ServiceTimeout);
  EXPECT_EQ(service.terminate(15s), 0);
  std::filesystem::remove_all(pki);
}

}  // namespace
}  // namespace punctual::sim
