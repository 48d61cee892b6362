// punctual-sim as a first-time or careless user meets it: counts that are not counts, a
// picture into a missing folder, no service running, a terminal instead of a file, a robot
// that can never dock again.
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "RunBinary.hpp"

namespace punctual::sim {
namespace {

using namespace std::chrono_literals;
using test::run_binary;
using test::RunResult;

const std::string kSim = PUNCTUAL_SIM_BIN;

std::string scenario(const std::string& name) {
  return std::string(PUNCTUAL_SIM_TEST_SCENARIOS) + "/" + name + ".yaml";
}

std::string scratch(const std::string& name) {
  return ::testing::TempDir() + "punctual-sim-cli-" + std::to_string(::getpid()) + "-" + name;
}

std::string test_domain() {
  const char* d = std::getenv("PUNCTUAL_TEST_DOMAIN");
  return d != nullptr ? d : "143";
}

TEST(SimCommandLine, ANegativeTaskCountIsRefusedNotWrapped) {
  const RunResult r = run_binary({kSim, scenario("paper_c1"), "-n", "-5", "--no-service"}, 10s);
  ASSERT_NE(r.exit_code, -1) << "still running after 10 s: -5 was taken for 2^64 - 5 tasks";
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--tasks"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("not in range 1 to 100000000"), std::string::npos) << r.err;
}

TEST(SimCommandLine, ARangeErrorShowsReadableLimits) {
  for (const char* flag : {"--max-sim-hours", "--service-timeout", "--stuck-after"}) {
    SCOPED_TRACE(flag);
    const RunResult r = run_binary({kSim, scenario("paper_c1"), flag, "1e300", "--no-service"}, 10s);
    ASSERT_NE(r.exit_code, -1);
    EXPECT_NE(r.exit_code, 0);
    const std::string first = r.err.substr(0, r.err.find('\n'));
    EXPECT_NE(first.find(std::string(flag) + ": Value 1e300 not in range"), std::string::npos) << r.err;
    EXPECT_LT(first.size(), 100U) << first;
  }
}

TEST(SimCommandLine, HelpShowsTheDefaults) {
  const RunResult r = run_binary({kSim, "--help"}, 10s);
  ASSERT_EQ(r.exit_code, 0);
  for (const char* shown : {"-n,--tasks INT:INT in [1 - 100000000]=10", "-s,--seed UINT=1", "=auto",
                            "--connect-timeout FLOAT:FLOAT in [0.001 - 86400]=30", "--stuck-after"}) {
    EXPECT_NE(r.out.find(shown), std::string::npos) << shown << "\n" << r.out;
  }
}

TEST(SimCommandLine, AnSvgIntoAMissingFolderIsRefusedBeforeTheRun) {
  const RunResult r = run_binary(
      {kSim, scenario("paper_c1"), "-n", "40", "--no-service", "--no-progress", "--svg", "/nonexistent-folder/w.svg"},
      60s);
  ASSERT_NE(r.exit_code, -1);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("svg: folder '/nonexistent-folder' of '/nonexistent-folder/w.svg' does not exist"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(r.out.find("paper_c1-pioneer-1-000001"), std::string::npos) << "it ran before refusing:\n" << r.out;
}

TEST(SimCommandLine, AnOutputIntoAMissingFolderIsRefusedBeforeTheRun) {
  const RunResult r = run_binary(
      {kSim, scenario("paper_c1"), "-n", "2", "--no-progress", "--connect-timeout", "5", "-o", "/nonexistent-folder/r.csv"},
      30s);
  ASSERT_NE(r.exit_code, -1);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("output: folder '/nonexistent-folder'"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("waiting"), std::string::npos) << "it waited for a service first:\n" << r.err;
}

TEST(SimCommandLine, WaitingForTheServiceSaysSoAtOnce) {
  const std::string partition = "sim-cli-" + std::to_string(::getpid());
  const RunResult r = run_binary({kSim, scenario("paper_c1"), "-n", "1", "--no-progress", "--connect-timeout",
                                  "3", "--domain", test_domain(), "--partition", partition},
                                 30s);
  ASSERT_NE(r.exit_code, -1);
  EXPECT_NE(r.exit_code, 0) << "no service runs on this partition";
  const std::string first_line = r.err.substr(0, r.err.find('\n'));
  EXPECT_NE(first_line.find("waiting up to 3 s for punctual-service on DDS domain " + test_domain() +
                            ", partition '" + partition + "'"),
            std::string::npos)
      << r.err;
  EXPECT_NE(first_line.find("--in-process"), std::string::npos) << r.err;
  EXPECT_GE(r.first_err_s, 0.0);
  EXPECT_LT(r.first_err_s, 2.5) << "the first word came only after the wait";
}

TEST(SimCommandLine, OnATerminalEachTaskIsAReadableLine) {
  const RunResult r =
      run_binary({kSim, scenario("paper_c1"), "-n", "2", "--in-process", "--no-progress"}, 60s, true);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.find("task_id,robot"), std::string::npos) << "CSV on a terminal:\n" << r.out;
  EXPECT_NE(r.out.find("paper_c1-pioneer-1-000001  pioneer-1 home -> goal  TT "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("LEARNING (0 records of the route)"), std::string::npos) << r.out;
}

TEST(SimCommandLine, IntoAPipeTheRowsStayCsv) {
  const RunResult r = run_binary({kSim, scenario("paper_c1"), "-n", "1", "--in-process", "--no-progress"}, 60s);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("task_id,robot,home,goal,", 0), 0U) << r.out;
}

TEST(SimCommandLine, ARobotThatCanNeverDockAgainStopsTheRunWithItsName) {
  // A box lands on the home station while the robot is at its goal: it can never dock.
  std::ifstream in(scenario("paper_c1"));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  text += "fixed_obstacles:\n"
          "  - {name: box-on-home, size: [0.6, 0.6], candidates: [[1.2, 1.2]], probability: 1.0, "
          "redraw: goal_reached}\n";
  const std::string path = scratch("box-on-home.yaml");
  std::ofstream(path) << text;
  const RunResult r = run_binary({kSim, path, "-n", "3", "--no-service", "--no-progress", "-o", "/dev/null"}, 60s);
  ::unlink(path.c_str());
  ASSERT_NE(r.exit_code, -1) << "still running after 60 s of wall time";
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("robot 'pioneer-1' is stuck: no progress towards its home 'home' for 1800"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("paper_c1-pioneer-1-000001"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(", at ("), std::string::npos) << r.err;
}

}  // namespace
}  // namespace punctual::sim
