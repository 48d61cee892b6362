// punctual-experiments as a user meets it: an unknown run name, a report folder that cannot
// be written, a run of one experiment only (no empty pictures beside its report).
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "../RunBinary.hpp"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using punctual::sim::test::run_binary;
using punctual::sim::test::RunResult;

const std::string kBin = PUNCTUAL_EXPERIMENTS_BIN;

fs::path scratch(const std::string& name) {
  return fs::path(::testing::TempDir()) / ("punctual-exp-cli-" + std::to_string(::getpid()) + "-" + name);
}

TEST(ExperimentsCommandLine, AnUnknownRunNameListsTheValidOnes) {
  const RunResult r = run_binary({kBin, "--out", scratch("unknown").string(), "--only", "corridorr"}, 30s);
  ASSERT_NE(r.exit_code, -1);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("only: unknown run 'corridorr'; the runs are: warehouse, aux-return, aux-return-cal, corridor, corridor-cal, static-c1-1000, static-cal-c1-1000"),
            std::string::npos)
      << r.err;
  fs::remove_all(scratch("unknown"));
}

TEST(ExperimentsCommandLine, HelpListsTheRunsAndShowsTheDefaults) {
  const RunResult r = run_binary({kBin, "--help"}, 30s);
  ASSERT_EQ(r.exit_code, 0);
  for (const char* shown : {"corridor-cal, static-c1-1000", "shared-route", "--calibrate", "(with --quick: ", "-j,--jobs UINT:UINT in [1 - 64]=2",
                            "--seed UINT=1"}) {
    EXPECT_NE(r.out.find(shown), std::string::npos) << shown << "\n" << r.out;
  }
}

TEST(ExperimentsCommandLine, AReportFolderThatCannotBeMadeIsRefusedBeforeAnyRun) {
  const fs::path file = scratch("a-file");
  std::ofstream(file) << "x";
  const RunResult r = run_binary({kBin, "--quick", "--no-progress", "--only", "corridor", "--out", (file / "sub").string()}, 60s);
  ASSERT_NE(r.exit_code, -1);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("out: cannot create"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("runs ("), std::string::npos) << "it started running:\n" << r.err;
  fs::remove(file);
}

TEST(ExperimentsCommandLine, OneExperimentOnlyLeavesNoEmptyPictures) {
  const fs::path out = scratch("only-corridor");
  fs::create_directories(out);
  std::ofstream(out / "aux_phases.png") << "";  // left by an earlier run: must not stay
  const RunResult r = run_binary({kBin, "--quick", "--no-progress", "--only", "corridor", "--out", out.string()}, 300s);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::size_t pictures = 0;
  for (const auto& entry : fs::directory_iterator(out)) {
    if (entry.path().extension() != ".png") continue;
    ++pictures;
    EXPECT_GT(fs::file_size(entry.path()), 100U) << entry.path();
  }
  EXPECT_GE(pictures, 1U);
  EXPECT_TRUE(fs::exists(out / "corridor_predictors.png"));
  for (const char* absent : {"fig5_static_rate_per_config.png", "fig6_rate_vs_history.png", "aux_phases.png",
                             "warehouse_criteria.png"}) {
    EXPECT_FALSE(fs::exists(out / absent)) << absent;
  }
  EXPECT_NE(r.err.find("report: not drawn (no run of their experiment in this report): fig5_static_rate_per_config.png"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("regenerate with: punctual-experiments --out " + out.string() + " --seed 1 --quick --only corridor"),
            std::string::npos)
      << r.err;
  fs::remove_all(out);
}

}  // namespace
