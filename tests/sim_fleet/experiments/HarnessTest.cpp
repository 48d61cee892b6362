// The harness's protocol for the auxiliary run: the boxes put on the way back at a goal are
// taken away at the next task start, and that is when the simulation records it.
#include <optional>
#include <vector>

#include <gtest/gtest.h>

#include <punctual/experiments/Harness.hpp>
#include <punctual/experiments/Plan.hpp>
#include <punctual/sim/Simulation.hpp>

namespace punctual::experiments {
namespace {

TEST(Harness, ReturnBoxesAreTakenAwayAtATaskStartOnTheSimulationsClock) {
  JobSpec job;
  for (const JobSpec& j : make_plan(quick_sizes(), 1)) {
    if (j.name == "aux-return") job = j;
  }
  ASSERT_TRUE(job.clear_return_obstacles);
  job.limit_branches = 0;
  std::vector<sim::Placement> placements;
  std::vector<double> starts;
  double end_s = 0.0;
  JobSummary summary;
  run_job(job, summary, {}, std::nullopt, [&](const sim::Simulation& s) {
    placements = s.obstacles().placements();
    for (const sim::TaskRecord& r : s.results()) starts.push_back(r.start_sim_s);
    end_s = s.time_s();
  });
  ASSERT_EQ(summary.stuck_at_s, 0.0);
  std::size_t taken_away = 0;
  for (const sim::Placement& p : placements) {
    EXPECT_GE(p.from_s, 0.0);
    if (p.to_s < 0.0) continue;  // still there at the end
    EXPECT_GE(p.to_s, p.from_s) << "put down at " << p.from_s << " s";
    EXPECT_LE(p.to_s, end_s);
    // Chairs and boxes alike go at a task start (the chairs' redraw, the boxes' clearing).
    bool at_a_start = false;
    for (double t : starts) at_a_start = at_a_start || t == p.to_s;
    EXPECT_TRUE(at_a_start) << "taken away at " << p.to_s << " s, put down at " << p.from_s << " s";
    ++taken_away;
  }
  EXPECT_GT(taken_away, 5U);
}

}  // namespace
}  // namespace punctual::experiments
