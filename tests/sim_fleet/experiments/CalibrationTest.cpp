// The calibration's fit (Calibration.hpp) on small made-up cases, the plan's calibrated
// reruns, and the legacy preset reproducing the committed report's rows.
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <punctual/experiments/Calibration.hpp>
#include <punctual/experiments/ExperimentRow.hpp>
#include <punctual/experiments/Harness.hpp>
#include <punctual/experiments/Plan.hpp>
#include <punctual/sim/Random.hpp>

#include "ReportCheck.hpp"

namespace punctual::experiments {
namespace {

std::vector<BaseTask> made_up_base(std::uint64_t seed, double pt, double rt) {
  sim::Rng rng(seed);
  std::vector<BaseTask> base;
  for (int i = 0; i < 200; ++i) base.push_back({pt + rng.normal(0.0, 0.2), rt + rng.normal(0.0, 0.3)});
  return base;
}

TEST(Calibration, TheFitFindsTheSizesThatMadeTheTargets) {
  // Targets made by the surrogate itself at known sizes: the fit must find them again.
  const NoiseSizes truth{0.6, 1.2, 0.0, 0.008, 0.004};
  std::vector<std::vector<BaseTask>> bases = {made_up_base(1, 40.0, 58.0), made_up_base(2, 44.0, 60.0)};
  std::vector<TableThreeRow> targets;
  for (std::size_t i = 0; i < bases.size(); ++i) {
    const TimeStats t = surrogate_stats(bases[i], truth, 99 + i, 20, 100);
    targets.push_back({"c" + std::to_string(i), t.pt, t.tt});
  }
  CalibrationGrid grid;
  grid.start_delay_sd_s = {0.0, 0.3, 0.6, 0.9, 1.2};
  grid.start_delay_mean_ratio = {0.0, 1.0, 2.0};
  grid.task_speed_sd = {0.0, 0.004, 0.008};
  grid.leg_speed_sd = {0.0, 0.004, 0.008, 0.012};
  grid.payload_sd = {0.0, 0.004, 0.008};
  const CalibrationFit fit = fit_noise(bases, targets, grid, 5, 20, 100);
  EXPECT_NEAR(fit.sizes.start_delay_sd_s, truth.start_delay_sd_s, 0.31);
  EXPECT_NEAR(fit.sizes.leg_speed_sd, truth.leg_speed_sd, 0.0041);
  EXPECT_LT(fit.rms_s, 0.15);
  ASSERT_EQ(fit.per_config.size(), 2u);
  EXPECT_GT(fit.evaluated, grid.start_delay_sd_s.size() * 3 * 3 * 4 * 3 - 1);
  // The same sizes without any noise would be far off.
  std::vector<TimeStats> none;
  for (std::size_t i = 0; i < bases.size(); ++i) none.push_back(surrogate_stats(bases[i], NoiseSizes{}, 5, 20, 100));
  EXPECT_GT(spread_rms(none, targets), 3.0 * fit.rms_s);
}

TEST(Calibration, SpreadsGrowWithTheComponentsAndADelayAddsToPtOnly) {
  const std::vector<BaseTask> base = made_up_base(3, 42.0, 58.0);
  const TimeStats quiet = surrogate_stats(base, NoiseSizes{}, 7, 10, 100);
  NoiseSizes delay;
  delay.start_delay_sd_s = 1.0;
  delay.start_delay_mean_s = 3.0;
  const TimeStats d = surrogate_stats(base, delay, 7, 10, 100);
  EXPECT_NEAR(d.pt.mean_s - quiet.pt.mean_s, 3.0, 0.2);
  EXPECT_NEAR((d.tt.mean_s - d.pt.mean_s) - (quiet.tt.mean_s - quiet.pt.mean_s), 0.0, 1e-9);  // the return leg is untouched
  EXPECT_GT(d.pt.max_s - d.pt.min_s, quiet.pt.max_s - quiet.pt.min_s + 2.0);
  NoiseSizes task;
  task.task_speed_sd = 0.01;
  const TimeStats t = surrogate_stats(base, task, 7, 10, 100);
  // A shared factor stretches TT more than PT (both legs, the return one longer).
  EXPECT_GT(t.tt.max_s - t.tt.min_s, t.pt.max_s - t.pt.min_s);
  EXPECT_EQ(paper_table_three().size(), 3u);
  EXPECT_DOUBLE_EQ(paper_table_three()[0].pt.min_s, 40.97);
  EXPECT_DOUBLE_EQ(paper_table_three()[2].tt.max_s, 110.97);
}

TEST(Calibration, RefusesMismatchedOrEmptyInput) {
  const std::vector<BaseTask> base = made_up_base(4, 42.0, 58.0);
  CalibrationGrid grid{{0.0}, {0.0}, {0.0}, {0.0}, {0.0}};
  EXPECT_THROW(fit_noise({base}, {}, grid, 1, 2, 10), std::invalid_argument);
  EXPECT_THROW(fit_noise({{}}, {paper_table_three()[0]}, grid, 1, 2, 10), std::invalid_argument);
  CalibrationGrid empty = grid;
  empty.leg_speed_sd.clear();
  EXPECT_THROW(fit_noise({base}, {paper_table_three()[0]}, empty, 1, 2, 10), std::invalid_argument);
  CalibrationGrid negative = grid;
  negative.payload_sd = {-0.1};
  EXPECT_THROW(fit_noise({base}, {paper_table_three()[0]}, negative, 1, 2, 10), std::invalid_argument);
  EXPECT_THROW(surrogate_stats({}, NoiseSizes{}, 1, 1, 1), std::invalid_argument);
}

TEST(Plan, EveryStaticCorridorAndAuxRunAlsoRunsCalibrated) {
  const std::vector<JobSpec> plan = make_plan(full_sizes(), 1);
  std::map<std::string, const JobSpec*> by_name;
  for (const JobSpec& j : plan) by_name[j.name] = &j;
  for (const char* legacy : {"static-c1-1000", "static-c3-50", "corridor", "aux-return"}) {
    ASSERT_TRUE(by_name.count(legacy)) << legacy;
    EXPECT_EQ(by_name[legacy]->noise_preset, "") << legacy;  // the scenario's own: legacy
  }
  for (const char* cal : {"static-cal-c1-1000", "static-cal-c3-50", "corridor-cal", "aux-return-cal"}) {
    ASSERT_TRUE(by_name.count(cal)) << cal;
    EXPECT_EQ(by_name[cal]->noise_preset, "calibrated") << cal;
  }
  EXPECT_EQ(by_name["static-cal-c2-1000"]->experiment, "static-cal");
  EXPECT_GT(by_name["static-cal-c2-1000"]->limit_branches, 0u);  // the limit under both presets
  EXPECT_EQ(by_name["warehouse"]->noise_preset, "calibrated-fleet");
  ASSERT_TRUE(by_name.count("shared-route"));
  EXPECT_GT(by_name["shared-route"]->fleet_robots, 1u);
  JobSpec bad = *by_name["corridor"];
  bad.noise_preset = "wobbly";
  EXPECT_THROW(validate_job(bad), std::invalid_argument);
}

// The legacy preset is today's robot bit for bit: a run of the committed plan gives the
// committed report's rows (every column the CSV prints) for the same seed.
TEST(LegacyPreset, ReproducesTheCommittedRowsOfARun) {
  const std::vector<check::Row> committed = [] {
    const auto rows = check::parse_csv(check::slurp(std::string(PUNCTUAL_EXPERIMENTS_REPORT_DIR) + "/tasks.csv"));
    std::vector<check::Row> mine;
    for (const auto& r : rows) {
      if (r.at("task_id").rfind("static-c1-50-", 0) == 0) mine.push_back(r);
    }
    return mine;
  }();
  ASSERT_GT(committed.size(), 100u);
  JobSpec job;
  for (const JobSpec& j : make_plan(full_sizes(), 1)) {
    if (j.name == "static-c1-50") job = j;
  }
  ASSERT_EQ(job.name, "static-c1-50");
  JobSummary summary;
  const std::vector<ExperimentRow> rows = run_job(job, summary, {}, std::nullopt);
  ASSERT_EQ(rows.size(), committed.size());
  std::ostringstream csv;
  write_csv_header(csv);
  for (const ExperimentRow& r : rows) write_csv_row(csv, r);
  const auto fresh = check::parse_csv(csv.str());
  std::size_t compared = 0;
  for (std::size_t i = 0; i < fresh.size(); ++i) {
    for (const auto& [column, value] : committed[i]) {
      if (column == "#cells") continue;  // the CSV may have gained columns since
      EXPECT_EQ(fresh[i].at(column), value) << committed[i].at("task_id") << " " << column;
      ++compared;
    }
  }
  EXPECT_GT(compared, 100u * 40u);
}

}  // namespace
}  // namespace punctual::experiments
