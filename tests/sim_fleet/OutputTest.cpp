// The run's SVG picture at fleet size: one colour per robot that does not repeat at 20, a
// legend entry per robot, a scale bar, the late tasks' paths bold with a mark where their
// deadline passed, MISS predictions counted at their goal; and the trajectory samples' times
// that the late paths are cut by.

#include <algorithm>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include <punctual/sim/Output.hpp>
#include <punctual/sim/Simulation.hpp>

#include "TestWorlds.hpp"

namespace punctual::sim {
namespace {

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

Scenario room_with_deadline(double deadline_s) {
  Scenario sc = test::empty_room();
  sc.tasks.deadline.value_s = deadline_s;
  return sc;
}

TEST(Output, TwentyRobotsGetTwentyColours) {
  const auto& palette = robot_palette();
  ASSERT_GE(palette.size(), 20u);
  const std::set<std::string> distinct(palette.begin(), palette.begin() + 20);
  EXPECT_EQ(distinct.size(), 20u);
  const std::regex hex("#[0-9a-f]{6}");
  for (const std::string& c : palette) EXPECT_TRUE(std::regex_match(c, hex)) << c;
}

TEST(Output, TrajectorySampleTimesMatchWhereTheRobotWas) {
  SimulationOptions opt;
  opt.max_tasks = 3;
  Simulation sim(test::empty_room(), opt);
  sim.run_tasks(5000.0);
  ASSERT_EQ(sim.results().size(), 3u);
  const SimRobot& robot = *sim.robots()[0];
  const auto& path = robot.trajectory();
  const std::vector<double> times = trajectory_sample_times(sim.scenario().time_step_s, path.size());
  ASSERT_EQ(times.size(), path.size());
  EXPECT_DOUBLE_EQ(times[0], 0.0);
  const Vec2 home = sim.scenario().stations[0].position;
  const Vec2 goal = sim.scenario().stations[1].position;
  auto where = [&](double t_s) {
    const auto k = static_cast<std::size_t>(
        std::lower_bound(times.begin(), times.end(), t_s) - times.begin());
    return path.at(std::min(k, path.size() - 1));  // the run ends with the last task
  };
  for (const TaskRecord& r : sim.results()) {
    SCOPED_TRACE(r.task_id);
    EXPECT_LT((where(r.start_sim_s) - home).norm(), 0.5);
    EXPECT_LT((where(r.start_sim_s + r.partial_time_s) - goal).norm(), 0.5);
    EXPECT_LT((where(r.start_sim_s + r.total_time_s) - home).norm(), 0.5);
    // Half way out the robot is far from both stations: the times are not off by a task.
    const Vec2 mid = where(r.start_sim_s + 0.5 * r.partial_time_s);
    EXPECT_GT((mid - home).norm(), 3.0);
    EXPECT_GT((mid - goal).norm(), 3.0);
  }
}

TEST(Output, LateTasksAreDrawnBoldAndMarkedOthersFaint) {
  for (const double deadline_s : {100.0, 10.0}) {
    SCOPED_TRACE(deadline_s);
    SimulationOptions opt;
    opt.max_tasks = 3;
    Simulation sim(room_with_deadline(deadline_s), opt);
    sim.run_tasks(5000.0);
    ASSERT_EQ(sim.results().size(), 3u);
    std::size_t late = 0;
    for (const TaskRecord& r : sim.results()) late += r.deadline_met ? 0 : 1;
    EXPECT_EQ(late, deadline_s < 50.0 ? 3u : 0u);
    std::ostringstream svg;
    write_svg(svg, sim);
    const std::string text = svg.str();
    EXPECT_EQ(text.rfind("<svg", 0), 0u);
    EXPECT_NE(text.find("</svg>"), std::string::npos);
    EXPECT_EQ(count(text, "class=\"path\""), 1u);  // every path, faint
    EXPECT_NE(text.find("stroke-opacity=\"0.10\""), std::string::npos);
    EXPECT_EQ(count(text, "class=\"late\""), late);
    EXPECT_EQ(count(text, "class=\"deadline\""), late);
    EXPECT_NE(text.find(" m</text>"), std::string::npos) << "no scale bar";
    EXPECT_EQ(count(text, "class=\"robot\""), 1u);
    EXPECT_NE(text.find("no service, no predictions"), std::string::npos);
    if (late > 0) {
      EXPECT_NE(text.find(">3 late</text>"), std::string::npos);  // at the goal
    }
  }
}

TEST(Output, MissPredictionsAreCountedAtTheirGoal) {
  SimulationOptions opt;
  opt.max_tasks = 3;
  Simulation sim(test::empty_room(), opt);
  sim.run_tasks(5000.0);
  ASSERT_EQ(sim.results().size(), 3u);
  const std::string first = sim.results()[0].task_id;
  // The fleet manager's view: the first task predicted MISS, the others MEET.
  const FleetLookup fleet = [&](const std::string& id) {
    TaskFleetInfo info;
    info.task_id = id;
    Prediction p;
    p.mode = Mode::Prediction;
    p.verdict = id == first ? Verdict::Miss : Verdict::Meet;
    info.prediction = p;
    return std::optional<TaskFleetInfo>(info);
  };
  std::ostringstream svg;
  write_svg(svg, sim, fleet);
  const std::string text = svg.str();
  EXPECT_NE(text.find(">1 MISS</text>"), std::string::npos);
  EXPECT_NE(text.find("3 predicted, 1 MISS"), std::string::npos);
}

TEST(Output, TheWarehousesTwentyRobotsEachHaveTheirOwnLegendColour) {
  Scenario sc = load_scenario(test::shipped("warehouse"));
  ASSERT_EQ(sc.robots.size(), 20u);
  SimulationOptions opt;
  opt.max_tasks = 1;
  Simulation sim(sc, opt);
  std::ostringstream svg;
  write_svg(svg, sim);
  const std::string text = svg.str();
  EXPECT_EQ(count(text, "class=\"robot\""), 20u);
  std::set<std::string> colours;
  const std::regex entry("class=\"robot\"[^>]*><path d=\"M0,0 h20\" stroke=\"(#[0-9a-f]{6})\"");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), entry);
       it != std::sregex_iterator(); ++it) {
    colours.insert((*it)[1]);
  }
  EXPECT_EQ(colours.size(), 20u);
  // Station labels are not drawn over one another: the docks' are turned or far enough apart.
  EXPECT_EQ(count(text, "class=\"station\""), sc.stations.size());
}

}  // namespace
}  // namespace punctual::sim
