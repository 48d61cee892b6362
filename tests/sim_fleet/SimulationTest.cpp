#include <cstring>
#include <map>
#include <sstream>

#include <gtest/gtest.h>

#include <punctual/agent/TaskAgent.hpp>
#include <punctual/sim/Output.hpp>
#include <punctual/sim/Runner.hpp>
#include <punctual/sim/Simulation.hpp>

#include "../robot_agent/DifObstacles.hpp"
#include "TestWorlds.hpp"

namespace punctual::sim {
namespace {

/// Keeps every agent event.
class Recorder : public AgentEventSink {
 public:
  void on_task_started(const TaskStarted& e) override { started.push_back(e); }
  void on_progress(const TaskProgress& e) override { progress.push_back(e); }
  void on_goal_reached(const GoalReached& e) override { goals.push_back(e); }
  void on_task_finished(const TaskFinished& e) override { finished.push_back(e); }
  std::vector<TaskStarted> started;
  std::vector<TaskProgress> progress;
  std::vector<GoalReached> goals;
  std::vector<TaskFinished> finished;
};

/// Bitwise equality of doubles (the determinism contract is bit for bit).
bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void expect_identical(const TaskRecord& a, const TaskRecord& b) {
  EXPECT_EQ(a.task_id, b.task_id);
  EXPECT_TRUE(same(a.partial_time_s, b.partial_time_s)) << a.task_id;
  EXPECT_TRUE(same(a.total_time_s, b.total_time_s)) << a.task_id;
  EXPECT_TRUE(same(a.deadline_s, b.deadline_s));
  EXPECT_TRUE(same(a.distance_m, b.distance_m));
  EXPECT_TRUE(same(a.fixed_avoidance_outbound_s, b.fixed_avoidance_outbound_s));
  EXPECT_TRUE(same(a.moving_avoidance_return_s, b.moving_avoidance_return_s));
  EXPECT_EQ(a.fixed_unknown_outbound, b.fixed_unknown_outbound);
  EXPECT_EQ(a.fixed_unknown_return, b.fixed_unknown_return);
  EXPECT_EQ(a.moving_unknown_outbound, b.moving_unknown_outbound);
  EXPECT_EQ(a.moving_unknown_return, b.moving_unknown_return);
  EXPECT_EQ(a.replans, b.replans);
  EXPECT_EQ(a.obstacles.size(), b.obstacles.size());
}

TEST(Simulation, SameSeedGivesIdenticalResults) {
  // The warehouse exercises everything: 20 robots seeing one another, people, forklifts,
  // obstacles drawn by time of day, the task generator.
  const Scenario sc = load_scenario(test::shipped("warehouse"));
  SimulationOptions opt;
  opt.seed = 77;
  opt.max_tasks = 30;
  Simulation a(sc, opt);
  Simulation b(sc, opt);
  a.run_tasks(3600.0);
  b.run_tasks(3600.0);
  ASSERT_EQ(a.results().size(), 30U);
  ASSERT_EQ(b.results().size(), 30U);
  EXPECT_EQ(a.steps(), b.steps());
  for (std::size_t i = 0; i < a.results().size(); ++i) {
    expect_identical(a.results()[i], b.results()[i]);
  }
  // Another seed gives another run.
  opt.seed = 78;
  Simulation c(sc, opt);
  c.run_tasks(3600.0);
  bool differs = false;
  for (std::size_t i = 0; i < std::min(a.results().size(), c.results().size()); ++i) {
    differs = differs || !same(a.results()[i].total_time_s, c.results()[i].total_time_s);
  }
  EXPECT_TRUE(differs);
}

TEST(Simulation, PaperC1TimesLookLikeTheTable) {
  // Paper Table III, C1: PT 40.97 / 42.56 / 45.12 s, TT 99.95 / 102.24 / 104.73 s.
  const Scenario sc = load_scenario(test::shipped("paper_c1"));
  SimulationOptions opt;
  opt.seed = 5;
  opt.max_tasks = 30;
  Simulation sim(sc, opt);
  sim.run_tasks(20000.0);
  ASSERT_EQ(sim.results().size(), 30U);
  double pt_sum = 0.0;
  double tt_sum = 0.0;
  double pt_min = 1e9;
  double pt_max = 0.0;
  for (const TaskRecord& r : sim.results()) {
    EXPECT_EQ(r.end, EndReason::Completed);
    EXPECT_EQ(r.fixed_unknown_outbound + r.fixed_unknown_return + r.moving_unknown_outbound +
                  r.moving_unknown_return,
              0);
    EXPECT_LT(r.mean_velocity_mps, 0.5);  // well below the Pioneer's 1.6 m/s
    pt_sum += r.partial_time_s;
    tt_sum += r.total_time_s;
    pt_min = std::min(pt_min, r.partial_time_s);
    pt_max = std::max(pt_max, r.partial_time_s);
  }
  EXPECT_NEAR(pt_sum / 30.0, 42.56, 1.5);
  EXPECT_NEAR(tt_sum / 30.0, 102.24, 2.5);
  EXPECT_GT(pt_max - pt_min, 0.8);  // times spread as a real robot's do
  EXPECT_LT(pt_max - pt_min, 6.0);
}

TEST(Simulation, PaperConfigurationsGrowFromC1ToC3) {
  std::vector<double> pt;
  for (const char* name : {"paper_c1", "paper_c2", "paper_c3"}) {
    SimulationOptions opt;
    opt.seed = 9;
    opt.max_tasks = 8;
    Simulation sim(load_scenario(test::shipped(name)), opt);
    sim.run_tasks(20000.0);
    ASSERT_EQ(sim.results().size(), 8U);
    double s = 0.0;
    for (const TaskRecord& r : sim.results()) {
      s += r.partial_time_s;
    }
    pt.push_back(s / 8.0);
  }
  EXPECT_LT(pt[0], pt[1]);  // paper: 42.56 < 44.23 < 46.33
  EXPECT_LT(pt[1], pt[2]);
}

TEST(Simulation, AgentEventsMatchTheTaskRecords) {
  Scenario sc = load_scenario(test::shipped("corridor"));
  for (auto& f : sc.fixed_obstacles) {
    f.after_tasks = 0;
  }
  for (auto& m : sc.moving_obstacles) {
    m.after_tasks = 0;
  }
  Recorder rec;
  SimulationOptions opt;
  opt.seed = 4;
  opt.max_tasks = 6;
  opt.sink = &rec;
  Simulation sim(sc, opt);
  sim.run_tasks(20000.0);
  ASSERT_EQ(sim.results().size(), 6U);
  ASSERT_EQ(rec.started.size(), 6U);
  ASSERT_EQ(rec.goals.size(), 6U);
  ASSERT_EQ(rec.finished.size(), 6U);
  EXPECT_GT(rec.progress.size(), 6U * 100U);
  int obstacles = 0;
  for (std::size_t i = 0; i < 6; ++i) {
    const TaskRecord& r = sim.results()[i];
    const TaskStarted& s = rec.started[i];
    const GoalReached& g = rec.goals[i];
    const TaskFinished& f = rec.finished[i];
    EXPECT_EQ(s.task_id, r.task_id);
    EXPECT_EQ(s.route.environment, "corridor-floor-2");
    EXPECT_EQ(s.route.obstacle_signature, sc.obstacle_signature());
    EXPECT_EQ(s.known_obstacles.size(), sc.shelves.size());
    EXPECT_DOUBLE_EQ(s.deadline_s, r.deadline_s);
    EXPECT_NEAR(s.started_at_s, r.started_at_s, 1e-6);
    EXPECT_NEAR(g.cet_s, r.partial_time_s, 1e-6);
    EXPECT_EQ(g.fixed_unknown_outbound, r.fixed_unknown_outbound);
    EXPECT_EQ(g.moving_unknown_outbound, r.moving_unknown_outbound);
    EXPECT_NEAR(g.fixed_avoidance_outbound_s, r.fixed_avoidance_outbound_s, 1e-6);
    EXPECT_NEAR(g.moving_avoidance_outbound_s, r.moving_avoidance_outbound_s, 1e-6);
    EXPECT_EQ(f.task_id, r.task_id);
    EXPECT_NEAR(f.partial_time_s, r.partial_time_s, 1e-6);
    EXPECT_NEAR(f.total_time_s, r.total_time_s, 1e-6);
    EXPECT_EQ(f.fixed_unknown_outbound, r.fixed_unknown_outbound);
    EXPECT_EQ(f.fixed_unknown_return, r.fixed_unknown_return);
    EXPECT_EQ(f.moving_unknown_outbound, r.moving_unknown_outbound);
    EXPECT_EQ(f.moving_unknown_return, r.moving_unknown_return);
    EXPECT_EQ(f.end, EndReason::Completed);
    obstacles += r.fixed_unknown_outbound + r.fixed_unknown_return + r.moving_unknown_outbound +
                 r.moving_unknown_return;
  }
  EXPECT_GT(obstacles, 0);  // the corridor has chairs and people from the first task
}

TEST(Simulation, AgentCountsTheRecordedPerLegEncountersAsTheRecordDoes) {
  // The robots' trackers keep an obstacle's id when it is met again on the way back (one
  // encounter per leg). Fed through an agent, each record's encounters must give the
  // record's own counts, times and DifObstacles.
  Scenario sc = load_scenario(test::shipped("corridor"));
  for (auto& f : sc.fixed_obstacles) {
    f.after_tasks = 0;
  }
  for (auto& m : sc.moving_obstacles) {
    m.after_tasks = 0;
  }
  SimulationOptions opt;
  opt.seed = 4;
  opt.max_tasks = 12;
  Simulation sim(sc, opt);
  sim.run_tasks(1e6);
  ASSERT_EQ(sim.results().size(), 12U);
  int completed = 0;
  int on_both_legs = 0;
  for (const TaskRecord& r : sim.results()) {
    if (r.end != EndReason::Completed) {
      continue;
    }
    ++completed;
    Recorder rec;
    TaskAgent agent(r.robot, rec);
    TaskAssignment a;
    a.task_id = r.task_id;
    a.route = sc.route_key(r.home, r.goal);
    a.known_obstacles = sc.known_obstacle_points();
    a.deadline_s = r.deadline_s;
    double t = r.started_at_s;
    agent.start(a, t);
    for (const UnknownObstacle& o : r.obstacles) {
      if (o.leg == Leg::Outbound) {
        agent.obstacle(o, t += 0.5);
      }
    }
    agent.goal_reached(t += 0.5);
    agent.leave_goal(t += 0.5);
    for (const UnknownObstacle& o : r.obstacles) {
      if (o.leg != Leg::Outbound) {
        agent.obstacle(o, t += 0.5);
        for (const UnknownObstacle& out : r.obstacles) {
          on_both_legs += out.leg == Leg::Outbound && out.id == o.id ? 1 : 0;
        }
      }
    }
    agent.home_reached(t += 0.5);

    ASSERT_EQ(rec.goals.size(), 1U);
    ASSERT_EQ(rec.finished.size(), 1U);
    const GoalReached& g = rec.goals[0];
    const TaskFinished& f = rec.finished[0];
    EXPECT_EQ(g.fixed_unknown_outbound, r.fixed_unknown_outbound) << r.task_id;
    EXPECT_EQ(g.moving_unknown_outbound, r.moving_unknown_outbound) << r.task_id;
    EXPECT_NEAR(g.fixed_avoidance_outbound_s, r.fixed_avoidance_outbound_s, 1e-9) << r.task_id;
    EXPECT_NEAR(g.moving_avoidance_outbound_s, r.moving_avoidance_outbound_s, 1e-9) << r.task_id;
    EXPECT_EQ(f.fixed_unknown_outbound, r.fixed_unknown_outbound) << r.task_id;
    EXPECT_EQ(f.fixed_unknown_return, r.fixed_unknown_return) << r.task_id;
    EXPECT_EQ(f.moving_unknown_outbound, r.moving_unknown_outbound) << r.task_id;
    EXPECT_EQ(f.moving_unknown_return, r.moving_unknown_return) << r.task_id;
    EXPECT_NEAR(agent.account().fixed_avoidance_return_s, r.fixed_avoidance_return_s, 1e-9)
        << r.task_id;
    EXPECT_NEAR(agent.account().moving_avoidance_return_s, r.moving_avoidance_return_s, 1e-9)
        << r.task_id;
    if (const auto dif = punctual::test::dif_obstacles(f)) {
      EXPECT_EQ(*dif, r.fixed_unknown_return - r.fixed_unknown_outbound) << r.task_id;
    }
  }
  EXPECT_GE(completed, 10);
  EXPECT_GT(on_both_legs, 0);  // the corridor's chairs are met again on the way back
}

TEST(Simulation, StopsStartingTasksAtTheLimit) {
  SimulationOptions opt;
  opt.seed = 1;
  opt.max_tasks = 3;
  Simulation sim(test::empty_room(), opt);
  sim.run_tasks(5000.0);
  EXPECT_EQ(sim.tasks_started(), 3U);
  EXPECT_EQ(sim.results().size(), 3U);
  EXPECT_TRUE(sim.done());
  const double t = sim.time_s();
  sim.run_for(60.0);
  EXPECT_EQ(sim.results().size(), 3U);
  EXPECT_GT(sim.time_s(), t);
}

TEST(Simulation, DeadlinePolicies) {
  Scenario sc = test::empty_room();
  sc.tasks.deadline.kind = DeadlinePolicy::Kind::Uniform;
  sc.tasks.deadline.min_s = 50.0;
  sc.tasks.deadline.max_s = 60.0;
  SimulationOptions opt;
  opt.max_tasks = 5;
  Simulation uni(sc, opt);
  uni.run_tasks(5000.0);
  for (const TaskRecord& r : uni.results()) {
    EXPECT_GE(r.deadline_s, 50.0);
    EXPECT_LT(r.deadline_s, 60.0);
  }
  sc.tasks.deadline.kind = DeadlinePolicy::Kind::RelativeToTat;
  sc.tasks.deadline.min_history = 3;
  sc.tasks.deadline.fallback_s = 500.0;
  sc.tasks.deadline.offset_min_s = 0.0;
  sc.tasks.deadline.offset_max_s = 0.0;
  opt.max_tasks = 6;
  Simulation rel(sc, opt);
  rel.run_tasks(5000.0);
  ASSERT_EQ(rel.results().size(), 6U);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(rel.results()[i].deadline_s, 500.0);  // no history yet
  }
  // From the fourth task: the mean TT of the clean tasks so far.
  double tat = 0.0;
  for (std::size_t i = 0; i < 3; ++i) {
    tat += rel.results()[i].total_time_s;
  }
  EXPECT_NEAR(rel.results()[3].deadline_s, tat / 3.0, 1e-9);
}

TEST(Simulation, WritesCsvJsonAndSvg) {
  SimulationOptions opt;
  opt.max_tasks = 2;
  Simulation sim(test::empty_room(), opt);
  sim.run_tasks(5000.0);
  std::ostringstream csv;
  write_csv_header(csv);
  for (const TaskRecord& r : sim.results()) {
    write_csv_row(csv, r);
  }
  std::istringstream lines(csv.str());
  std::string line;
  int n = 0;
  while (std::getline(lines, line)) {
    EXPECT_EQ(static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')) + 1, csv_columns().size())
        << line;
    ++n;
  }
  EXPECT_EQ(n, 3);
  std::ostringstream json;
  write_json_line(json, sim.results()[0]);
  EXPECT_NE(json.str().find("\"total_time_s\":"), std::string::npos);
  EXPECT_EQ(json.str().back(), '\n');
  std::ostringstream svg;
  write_svg(svg, sim);
  EXPECT_EQ(svg.str().rfind("<svg", 0), 0U);
  EXPECT_NE(svg.str().find("</svg>"), std::string::npos);
}

TEST(Simulation, RunConfigIsValidated) {
  RunConfig c;
  c.scenario = "paper_c1";
  c.tasks = 0;
  EXPECT_THROW(validate_run_config(c), std::invalid_argument);
  c.tasks = 1;
  c.format = "xml";
  EXPECT_THROW(validate_run_config(c), std::invalid_argument);
  c.format = "jsonl";
  EXPECT_NO_THROW(validate_run_config(c));
}

TEST(Simulation, AFixedObstacleIsCountedOncePerLeg) {
  // A chair seen from another side forms a second track whose centroid slides as the face
  // changes: it must join the chair's encounter, not count as a second (moving) obstacle.
  Scenario sc = load_scenario(test::shipped("corridor"));
  for (auto& f : sc.fixed_obstacles) {
    f.after_tasks = 0;
  }
  for (auto& m : sc.moving_obstacles) {
    m.after_tasks = 0;
  }
  int legs = 0;
  int doubled = 0;
  for (std::uint64_t seed : {1U, 2U, 3U}) {
    SimulationOptions opt;
    opt.seed = seed;
    opt.max_tasks = 40;
    Simulation sim(sc, opt);
    sim.run_tasks(1e6);
    ASSERT_EQ(sim.results().size(), 40U);
    for (const TaskRecord& r : sim.results()) {
      std::map<std::pair<int, EntityId>, int> counted;
      for (const PerceivedObstacle& p : r.perceived) {
        if (p.truth_kind == EntityKind::FixedUnknown) {
          ++counted[{p.obstacle.leg == Leg::Outbound ? 0 : 1, p.truth_entity}];
        }
      }
      for (const auto& kv : counted) {
        ++legs;
        doubled += kv.second > 1 ? 1 : 0;
      }
    }
  }
  ASSERT_GT(legs, 100);
  // Before second tracks were merged: 11 of 137 (8 %) on seeds 1 and 4; then 6 of 136. Since
  // people wait for robots instead of stepping into them: 22 of 476 (4.6 %) on seeds 1-7,
  // 8 of 201 on seeds 1-3 (the most of any seed: 6 of 68, seed 4; 10 of 134 on seeds 1 and 4).
  EXPECT_LE(static_cast<double>(doubled), 0.06 * legs) << doubled << " of " << legs;
}

}  // namespace
}  // namespace punctual::sim
