// punctual-experiments --full-stack: the corridor run over DDS to a punctual-service child
// with a real PostgreSQL behind it gives, task for task, the rows of the in-process run.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <punctual/experiments/ExperimentRow.hpp>
#include <punctual/experiments/Report.hpp>

#include "AppTestSupport.hpp"
#include "ReportCheck.hpp"

namespace fs = std::filesystem;
using namespace punctual::experiments;

namespace {

std::string slurp(const fs::path& p) { return check::slurp(p.string()); }

std::vector<ExperimentRow> rows_of(const fs::path& p) {
  std::ifstream f(p);
  EXPECT_TRUE(f.good()) << p;
  return read_csv(f);
}

std::map<std::string, double> summary_of(const fs::path& p) {
  std::map<std::string, double> s;
  std::ifstream f(p);
  std::string key;
  double value = 0.0;
  while (f >> key >> value) s[key] = value;
  return s;
}

fs::path temp_dir() {
  char tmpl[] = "/tmp/punctual-experiments-fs-XXXXXX";
  const char* made = ::mkdtemp(tmpl);
  return made == nullptr ? fs::path() : fs::path(made);
}

int run(const std::string& args, const fs::path& dir) {
  const std::string cmd = std::string(PUNCTUAL_EXPERIMENTS_BIN) + " " + args + " --out '" + dir.string() + "' > '" +
                          (dir / "run.log").string() + "' 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// A DDS domain of its own: the secure tests' handshakes and the other suites' participants
/// come and go on theirs.
int experiments_domain() { return (punctual::test::test_domain() + 5) % 233; }

TEST(FullStackExperiment, CorridorOverDdsAndPostgresGivesTheInProcessRows) {
  PUNCTUAL_NEED_PG();
  punctual::test::FreshDatabase db;
  const fs::path dir = temp_dir();
  ASSERT_FALSE(dir.empty());
  const std::string args = "--quick --no-progress --seed 5 --only corridor --full-stack --database '" +
                           db.conninfo() + "' --domain " + std::to_string(experiments_domain()) +
                           " --service-bin " + PUNCTUAL_SERVICE_BIN;
  ASSERT_EQ(run(args, dir), 0) << slurp(dir / "run.log") << slurp(dir / "runs" / "service.log");

  const std::vector<ExperimentRow> local = rows_of(dir / "runs" / "corridor.csv");
  const std::vector<ExperimentRow> full = rows_of(dir / "runs" / "corridor@full-stack.csv");
  ASSERT_FALSE(local.empty());
  ASSERT_EQ(full.size(), local.size());
  std::size_t judged = 0;
  for (std::size_t i = 0; i < local.size(); ++i) {
    SCOPED_TRACE(local[i].task_id);
    EXPECT_EQ(comparable_fields(full[i]), comparable_fields(local[i]));
    if (local[i].phase != "learning" && !local[i].paper.empty()) ++judged;
  }
  EXPECT_GT(judged, 0u);

  // The verdicts really came over DDS: one prediction per task from the service, each equal
  // to the in-process engine's, and the service stored every task in PostgreSQL.
  const auto s = summary_of(dir / "runs" / "corridor@full-stack.summary");
  EXPECT_EQ(s.at("full_stack"), 1.0);
  EXPECT_EQ(static_cast<std::size_t>(s.at("service_predictions")), full.size());
  EXPECT_EQ(static_cast<std::size_t>(s.at("service_agree")), full.size());
  EXPECT_EQ(db.scalar("SELECT count(*) FROM tasks"), static_cast<long long>(full.size()));
  EXPECT_EQ(db.scalar("SELECT count(*) FROM tasks WHERE state = 'finished'"), static_cast<long long>(full.size()));

  // The report says so.
  const std::string md = slurp(dir / "report.md");
  EXPECT_NE(md.find("### Over the full stack"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir / "tasks_full_stack.csv"));
  fs::remove_all(dir);
}

TEST(FullStackExperiment, ADatabaseThatAlreadyHoldsTasksIsRefused) {
  PUNCTUAL_NEED_PG();
  punctual::test::FreshDatabase db;
  // Another run's tasks: the service would take this run's events for replays of them.
  db.rows("CREATE TABLE tasks (task_id text PRIMARY KEY); INSERT INTO tasks VALUES ('corridor-r1-000001'); SELECT 1");
  const fs::path dir = temp_dir();
  ASSERT_FALSE(dir.empty());
  const std::string args = "--quick --no-progress --seed 5 --only corridor --full-stack --database '" +
                           db.conninfo() + "' --service-bin " + PUNCTUAL_SERVICE_BIN;
  EXPECT_NE(run(args, dir), 0);
  const std::string log = slurp(dir / "run.log");
  EXPECT_NE(log.find("already holds 1 tasks; --full-stack needs an empty database"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(dir / "report.md"));
  fs::remove_all(dir);
}

TEST(FullStackExperiment, AnUnreachableDatabaseIsAClearError) {
  const fs::path dir = temp_dir();
  ASSERT_FALSE(dir.empty());
  EXPECT_NE(run("--quick --no-progress --only corridor --full-stack --database 'host=127.0.0.1 port=1 connect_timeout=2'",
                dir),
            0);
  const std::string log = slurp(dir / "run.log");
  EXPECT_NE(log.find("database: cannot connect"), std::string::npos) << log;
  fs::remove_all(dir);
}

}  // namespace
