// punctual-experiments --quick into a temporary folder: the files and tables of the report,
// and every rate it prints against the task rows of its CSV (recomputed here).
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include <punctual/experiments/ExperimentRow.hpp>

#include "ReportCheck.hpp"

namespace fs = std::filesystem;
using namespace punctual::experiments;

namespace {

std::string slurp(const fs::path& p) { return check::slurp(p.string()); }

class QuickRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    char tmpl[] = "/tmp/punctual-experiments-XXXXXX";
    const char* made = ::mkdtemp(tmpl);
    ASSERT_NE(made, nullptr);
    dir_ = new fs::path(made);
    const std::string cmd = std::string(PUNCTUAL_EXPERIMENTS_BIN) + " --quick --no-progress --seed 3 --out '" +
                            dir_->string() + "' > '" + (*dir_ / "run.log").string() + "' 2>&1";
    exit_code_ = std::system(cmd.c_str());
  }
  static void TearDownTestSuite() {
    if (dir_ != nullptr && !::testing::Test::HasFailure()) fs::remove_all(*dir_);
    delete dir_;
    dir_ = nullptr;
  }
  static const fs::path& dir() { return *dir_; }
  static int exit_code() { return exit_code_; }

 private:
  static fs::path* dir_;
  static int exit_code_;
};

fs::path* QuickRun::dir_ = nullptr;
int QuickRun::exit_code_ = -1;

void check_files(const fs::path& dir_path, int code) {
  auto dir = [&dir_path]() -> const fs::path& { return dir_path; };
  auto exit_code = [code] { return code; };
  ASSERT_EQ(exit_code(), 0) << slurp(dir() / "run.log");
  for (const char* f : {"report.md", "tasks.csv", "fig5_static_rate_per_config.png", "fig6_rate_vs_history.png",
                        "corridor_predictors.png", "aux_phases.png", "warehouse_criteria.png", "reliability.png",
                        "lead_time.png"}) {
    EXPECT_TRUE(fs::exists(dir() / f)) << f;
    if (fs::exists(dir() / f)) {
      EXPECT_GT(fs::file_size(dir() / f), 100u) << f;
    }
  }
  const std::string log = slurp(dir() / "run.log");
  EXPECT_NE(log.find("regenerate with: punctual-experiments"), std::string::npos) << log;
}

void check_sections(const fs::path& dir_path, int code) {
  auto dir = [&dir_path]() -> const fs::path& { return dir_path; };
  auto exit_code = [code] { return code; };
  ASSERT_EQ(exit_code(), 0);
  const std::string md = slurp(dir() / "report.md");
  for (const char* heading : {"## Headline", "## V-A: static environment", "### Table III", "## V-B: the corridor",
                              "## IV: the auxiliary mechanism", "### Time-window criterion in the warehouse",
                              "## Beyond the paper", "### Early warning", "## Consistency checks"}) {
    EXPECT_NE(md.find(heading), std::string::npos) << heading;
  }
  std::size_t rate_tables = 0;
  bool va = false, table3 = false;
  for (const auto& t : check::parse_tables(md)) {
    if (!t.header.empty() && t.header[0] == "experiment" && t.header.size() > 7 && t.header[7] == "rate") ++rate_tables;
    if (!t.header.empty() && t.header[0] == "configuration") va = true;
    if (t.header.size() > 2 && t.header[2] == "ours min") table3 = t.rows.size() == 6;
  }
  EXPECT_GE(rate_tables, 6u);
  EXPECT_TRUE(va);
  EXPECT_TRUE(table3);
}

void check_csv(const fs::path& dir_path, int code) {
  auto dir = [&dir_path]() -> const fs::path& { return dir_path; };
  auto exit_code = [code] { return code; };
  ASSERT_EQ(exit_code(), 0);
  const auto rows = check::parse_csv(slurp(dir() / "tasks.csv"));
  std::map<std::string, std::size_t> per;
  std::set<std::string> ids;
  for (const auto& r : rows) {
    EXPECT_EQ(r.at("#cells"), std::to_string(csv_columns().size()));
    ++per[r.at("experiment")];
    EXPECT_TRUE(ids.insert(r.at("task_id")).second) << "duplicate " << r.at("task_id");
  }
  for (const char* e : {"static", "corridor", "aux-return", "warehouse"}) EXPECT_GT(per[e], 0u) << e;
  // The library reads back what it wrote.
  std::ifstream in(dir() / "tasks.csv");
  EXPECT_EQ(read_csv(in).size(), rows.size());
}

void check_rates(const fs::path& dir_path, int code) {
  auto dir = [&dir_path]() -> const fs::path& { return dir_path; };
  auto exit_code = [code] { return code; };
  ASSERT_EQ(exit_code(), 0);
  const std::string md = slurp(dir() / "report.md");
  const auto rows = check::parse_csv(slurp(dir() / "tasks.csv"));
  std::size_t checked = 0;
  const auto problems = check::compare_report(md, rows, checked);
  EXPECT_GT(checked, 100u);
  for (const auto& p : problems) ADD_FAILURE() << p;
  // Some predictions were judged in each experiment, so the rates are not vacuous.
  for (const char* e : {"static", "corridor", "aux-return", "warehouse"}) {
    EXPECT_GT(check::recount(rows, e, "all", "all", "all", "off").first, 0u) << e;
  }
}

void check_tamper(const fs::path& dir_path, int code) {
  auto dir = [&dir_path]() -> const fs::path& { return dir_path; };
  auto exit_code = [code] { return code; };
  ASSERT_EQ(exit_code(), 0);
  std::string md = slurp(dir() / "report.md");
  const auto rows = check::parse_csv(slurp(dir() / "tasks.csv"));
  const std::string anchor = "| corridor | corridor | all | predict | paper | ";
  const auto at = md.find(anchor);
  ASSERT_NE(at, std::string::npos);
  // Change the judged count of that row.
  const auto start = at + anchor.size();
  const auto end = md.find(' ', start);
  md.replace(start, end - start, "9999");
  std::size_t checked = 0;
  EXPECT_FALSE(check::compare_report(md, rows, checked).empty());
}

// One test, one run: ctest runs each test in its own process, and the run is the cost.
TEST_F(QuickRun, WritesAReportWhoseEveryRateIsTheRateOfItsCsvRows) {
  {
    SCOPED_TRACE("files");
    check_files(dir(), exit_code());
  }
  {
    SCOPED_TRACE("sections and tables");
    check_sections(dir(), exit_code());
  }
  {
    SCOPED_TRACE("csv");
    check_csv(dir(), exit_code());
  }
  {
    SCOPED_TRACE("rates");
    check_rates(dir(), exit_code());
  }
  {
    SCOPED_TRACE("tampered rate is caught");
    check_tamper(dir(), exit_code());
  }
}

}  // namespace

namespace {

// The full-size report kept in the repository: its rates against its own CSV.
TEST(CommittedReport, EveryRateIsTheRateOfItsCsvRows) {
  const fs::path dir = fs::path(PUNCTUAL_EXPERIMENTS_REPORT_DIR);
  ASSERT_TRUE(fs::exists(dir / "report.md")) << dir;
  ASSERT_TRUE(fs::exists(dir / "tasks.csv")) << dir;
  const auto rows = check::parse_csv(slurp(dir / "tasks.csv"));
  std::size_t checked = 0;
  const auto problems = check::compare_report(slurp(dir / "report.md"), rows, checked);
  EXPECT_GT(checked, 100u);
  for (const auto& p : problems) ADD_FAILURE() << p;
}

}  // namespace
