#include <punctual/core/Predictors.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

namespace punctual {
namespace {

RouteStatistics clean_stats() {
  RouteStatistics s;
  s.count = 100;
  s.pat_s = 42.0;
  s.tat_s = 102.0;
  s.pt_stddev_s = 1.0;
  s.tt_stddev_s = 2.0;
  s.rt_stddev_s = 1.5;
  s.pt_rt_covariance_s2 = 0.0;
  return s;
}

PredictionConfig formula_config() {
  PredictionConfig c;
  c.min_history = 10;
  return c;
}

TEST(MissProbability, HalfAtTheExpectedTotal) {
  const RouteStatistics s = clean_stats();
  GoalState g;
  g.current_execution_time_s = 42.0;
  g.deadline_s = 102.0;  // exactly CET + expected return
  const Prediction paper = predict(g, s, formula_config());
  const MissRisk r = miss_probability_at_goal(g, &s, paper, ProbabilityConfig{});
  ASSERT_TRUE(r.valid);
  EXPECT_NEAR(r.probability, 0.5, 1e-9);
  EXPECT_NEAR(r.expected_total_s, 102.0, 1e-9);
  EXPECT_NEAR(r.sigma_s, 1.5 * std::sqrt(1.01), 1e-9);
}

TEST(MissProbability, MonotoneInTheDeadline) {
  const RouteStatistics s = clean_stats();
  GoalState g;
  g.current_execution_time_s = 42.0;
  double last = 1.0;
  for (double dl = 95.0; dl <= 110.0; dl += 1.0) {
    g.deadline_s = dl;
    const MissRisk r =
        miss_probability_at_goal(g, &s, predict(g, s, formula_config()), ProbabilityConfig{});
    EXPECT_LE(r.probability, last);
    last = r.probability;
  }
  EXPECT_LT(last, 0.001);
}

TEST(MissProbability, ConditionsOnASlowOutboundLeg) {
  RouteStatistics s = clean_stats();
  s.pt_rt_covariance_s2 = 1.2;  // slow out, slow back (beta = 1.2)
  GoalState g;
  g.current_execution_time_s = 44.0;  // 2 s slower than PAT
  g.deadline_s = 104.5;
  const Prediction paper = predict(g, s, formula_config());
  EXPECT_EQ(paper.verdict, Verdict::Meet);  // 60.5 >= 60
  ProbabilityConfig cond;
  const MissRisk r = miss_probability_at_goal(g, &s, paper, cond);
  EXPECT_NEAR(r.expected_total_s, 44.0 + 60.0 + 1.2 * 2.0, 1e-9);
  EXPECT_GT(r.probability, 0.5);  // the regression expects 106.4 > 104.5
  ProbabilityConfig plain;
  plain.condition_on_outbound = false;
  EXPECT_LT(miss_probability_at_goal(g, &s, paper, plain).probability, 0.5);
}

TEST(MissProbability, ConditionsOnTheOutboundVelocityWhenObstaclesWereMet) {
  RouteStatistics s = clean_stats();
  s.mean_velocity_mps = 0.8;
  GoalState g;
  g.current_execution_time_s = 50.0;
  g.deadline_s = 120.0;
  g.fixed_unknown_outbound = 1;
  g.mean_velocity_outbound_mps = 0.64;  // 0.8 / 0.64 = 1.25: a slow robot
  const Prediction paper = predict(g, s, formula_config());
  ProbabilityConfig with;
  with.condition_on_velocity = true;
  const MissRisk off = miss_probability_at_goal(g, &s, paper, ProbabilityConfig{});
  const MissRisk on = miss_probability_at_goal(g, &s, paper, with);
  // The return leg (TAT - PAT = 60 s) a quarter longer.
  EXPECT_NEAR(on.expected_total_s - off.expected_total_s, 0.25 * 60.0, 1e-9);
  EXPECT_GT(on.probability, off.probability);
  // Clamped to 3/2 for a robot that crawled out.
  g.mean_velocity_outbound_mps = 0.1;
  EXPECT_NEAR(miss_probability_at_goal(g, &s, paper, with).expected_total_s - off.expected_total_s,
              0.5 * 60.0, 1e-9);
  // Unknown velocity, or no obstacle met (the outbound time itself is then the pace): no change.
  g.mean_velocity_outbound_mps = 0.0;
  EXPECT_NEAR(miss_probability_at_goal(g, &s, paper, with).expected_total_s, off.expected_total_s, 1e-12);
  GoalState clean;
  clean.current_execution_time_s = 42.0;
  clean.deadline_s = 102.0;
  clean.mean_velocity_outbound_mps = 0.4;
  const Prediction p2 = predict(clean, s, formula_config());
  EXPECT_NEAR(miss_probability_at_goal(clean, &s, p2, with).expected_total_s,
              miss_probability_at_goal(clean, &s, p2, ProbabilityConfig{}).expected_total_s, 1e-12);
  // A negative velocity is bad input.
  g.mean_velocity_outbound_mps = -1.0;
  EXPECT_THROW(miss_probability_at_goal(g, &s, paper, with), std::invalid_argument);
}

TEST(MissProbability, InvalidWithoutHistory) {
  GoalState g;
  g.current_execution_time_s = 42.0;
  g.deadline_s = 100.0;
  const Prediction paper = predict(g, std::nullopt, formula_config());
  EXPECT_FALSE(miss_probability_at_goal(g, nullptr, paper, ProbabilityConfig{}).valid);
}

// Calibration on synthetic data drawn from the model's own assumptions: the predicted
// probabilities must match observed frequencies.
TEST(MissProbability, CalibratedOnGaussianRuns) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> pt(42.0, 1.0), rt(60.0, 1.5);
  std::vector<double> p_hist, t_hist, v_hist;
  for (int i = 0; i < 500; ++i) {
    const double a = pt(rng);
    p_hist.push_back(a);
    t_hist.push_back(a + rt(rng));
    v_hist.push_back(0.5);
  }
  const RouteStatistics s = *compute_statistics(p_hist, t_hist, v_hist);
  std::uniform_real_distribution<double> dl(98.0, 106.0);
  double predicted = 0.0;
  int missed = 0;
  const int n = 4000;
  for (int i = 0; i < n; ++i) {
    GoalState g;
    g.current_execution_time_s = pt(rng);
    g.deadline_s = dl(rng);
    const double total = g.current_execution_time_s + rt(rng);
    const MissRisk r =
        miss_probability_at_goal(g, &s, predict(g, s, formula_config()), ProbabilityConfig{});
    predicted += r.probability;
    missed += total > g.deadline_s ? 1 : 0;
  }
  EXPECT_NEAR(predicted / n, static_cast<double>(missed) / n, 0.03);
}

TEST(EarlyWarning, RiskFallsAsAFastRobotProgresses) {
  const RouteStatistics s = clean_stats();
  ProgressState p;
  p.deadline_s = 101.0;
  p.elapsed_s = 0.0;
  const MissRisk at_start = early_miss_probability(p, s, ProbabilityConfig{});
  EXPECT_NEAR(at_start.expected_total_s, 102.0, 1e-9);
  EXPECT_GT(at_start.probability, 0.5);
  // A tenth of the way after 4 s (turning and accelerating): the reference. Half the way
  // out after only 19 s: this robot is fast.
  PaceReference pace;
  p.elapsed_s = 4.0;
  p.leg_elapsed_s = 4.0;
  p.leg_fraction = 0.1;
  apply_pace_reference(p, pace);
  EXPECT_DOUBLE_EQ(p.ref_fraction, 0.1);
  EXPECT_NEAR(early_miss_probability(p, s, ProbabilityConfig{}).expected_total_s, 102.0, 1e-9);
  p.elapsed_s = 19.0;
  p.leg_elapsed_s = 19.0;
  p.leg_fraction = 0.5;
  apply_pace_reference(p, pace);
  EXPECT_DOUBLE_EQ(p.ref_fraction, 0.1);  // kept
  EXPECT_DOUBLE_EQ(p.ref_leg_elapsed_s, 4.0);
  const MissRisk half = early_miss_probability(p, s, ProbabilityConfig{});
  // Pace since the reference: 15 s for 0.4 of the leg, so 37.5 s per leg; 19 + 0.5 * 37.5 =
  // 37.75 s to the goal, weighted 0.4 / 0.9 against the history's 42 s.
  const double w = 0.4 / 0.9;
  EXPECT_NEAR(half.expected_total_s, (1.0 - w) * 42.0 + w * 37.75 + 60.0, 1e-9);
  EXPECT_LT(half.probability, at_start.probability);
}

TEST(EarlyWarning, TheStartUpOfALegIsNotTakenForSlowness) {
  const RouteStatistics s = clean_stats();
  ProgressState p;
  p.deadline_s = 102.0;  // DL = TAT: an on-time robot is a coin toss, never a warning
  PaceReference pace;
  // 3 s to turn on the spot and speed up cover 6 % of the leg: before the reference, the
  // history alone speaks.
  p.elapsed_s = p.leg_elapsed_s = 3.0;
  p.leg_fraction = 0.06;
  apply_pace_reference(p, pace);
  EXPECT_LT(p.ref_fraction, 0.0);
  EXPECT_NEAR(early_miss_probability(p, s, ProbabilityConfig{}).probability, 0.5, 1e-9);
  // Then at the usual cruising pace (39 s for the rest of the way out): no rise at all.
  for (double f = 0.1; f <= 0.95; f += 0.05) {
    p.leg_fraction = f;
    p.elapsed_s = p.leg_elapsed_s = 3.0 + (f - 0.06) / 0.94 * 39.0;
    apply_pace_reference(p, pace);
    EXPECT_NEAR(early_miss_probability(p, s, ProbabilityConfig{}).expected_total_s, 102.0, 1e-6) << f;
  }
  // A new leg takes a new reference.
  p.returning = true;
  p.elapsed_s = 50.0;
  p.leg_elapsed_s = 8.0;
  p.leg_fraction = 0.12;
  apply_pace_reference(p, pace);
  EXPECT_TRUE(pace.returning);
  EXPECT_DOUBLE_EQ(p.ref_fraction, 0.12);
  EXPECT_DOUBLE_EQ(p.ref_leg_elapsed_s, 8.0);
}

TEST(EarlyWarning, StraightLineFractionBetweenTheStations) {
  const Point home{0.0, 0.0}, goal{30.0, 40.0};  // 50 m apart
  EXPECT_DOUBLE_EQ(straight_line_fraction(home, goal, home), 0.0);
  EXPECT_DOUBLE_EQ(straight_line_fraction(home, goal, goal), 1.0);
  EXPECT_NEAR(straight_line_fraction(home, goal, Point{15.0, 20.0}), 0.5, 1e-12);
  // Farther from the goal than the start (a detour the other way): clamped at 0.
  EXPECT_DOUBLE_EQ(straight_line_fraction(home, goal, Point{-30.0, -40.0}), 0.0);
  // 10 m from the goal, off the line: 1 - 10 / 50.
  EXPECT_NEAR(straight_line_fraction(home, goal, Point{30.0, 30.0}), 0.8, 1e-12);
  // Stations without distinct coordinates: nothing to measure against.
  EXPECT_DOUBLE_EQ(straight_line_fraction(home, home, goal), 0.0);
}

TEST(EarlyWarning, TheRobotsOwnProgressWinsOverTheStraightLine) {
  RouteKey route;
  route.home = Station{"dock", Point{0.0, 0.0}};
  route.goal = Station{"shelf", Point{50.0, 0.0}};
  TaskProgress p;
  p.pose = Point{10.0, 0.0};
  p.leg = Leg::Outbound;
  EXPECT_NEAR(leg_fraction_of(p, route), 0.2, 1e-12);  // not reported: the straight line
  p.leg_progress = 0.35;                                // the path winds: the robot knows
  EXPECT_DOUBLE_EQ(leg_fraction_of(p, route), 0.35);
  p.leg = Leg::Return;
  p.leg_progress = -1.0;
  EXPECT_NEAR(leg_fraction_of(p, route), 0.8, 1e-12);  // 40 m of 50 back home done
  p.leg = Leg::AtGoal;
  p.leg_progress = 0.9;
  EXPECT_DOUBLE_EQ(leg_fraction_of(p, route), 0.0);
}

TEST(EarlyWarning, StatesFromTheAgentsEvents) {
  RouteKey route;
  route.home = Station{"dock", Point{0.0, 0.0}};
  route.goal = Station{"shelf", Point{40.0, 0.0}};
  GoalReached g;
  g.cet_s = 44.0;
  g.fixed_unknown_outbound = 1;
  g.moving_unknown_outbound = 2;
  g.moving_avoidance_outbound_s = 3.5;
  g.mean_velocity_outbound_mps = 0.9;
  const GoalState gs = goal_state_of(g, 110.0);
  EXPECT_DOUBLE_EQ(gs.deadline_s, 110.0);
  EXPECT_DOUBLE_EQ(gs.current_execution_time_s, 44.0);
  EXPECT_EQ(gs.fixed_unknown_outbound, 1);
  EXPECT_EQ(gs.moving_unknown_outbound, 2);
  EXPECT_DOUBLE_EQ(gs.moving_avoidance_outbound_s, 3.5);
  EXPECT_DOUBLE_EQ(gs.mean_velocity_outbound_mps, 0.9);

  TaskProgress p;
  p.pose = Point{30.0, 0.0};
  p.elapsed_s = 60.0;
  p.leg = Leg::Return;
  p.obstacles.resize(2);
  EXPECT_FALSE(progress_state_of(p, route, 110.0, -1.0));  // overtook its GoalReached
  const auto back = progress_state_of(p, route, 110.0, 44.0);
  ASSERT_TRUE(back);
  EXPECT_TRUE(back->returning);
  EXPECT_DOUBLE_EQ(back->leg_elapsed_s, 16.0);
  EXPECT_NEAR(back->leg_fraction, 0.25, 1e-12);  // 10 m of 40 back
  EXPECT_EQ(back->unknown_obstacles, 2);
  EXPECT_DOUBLE_EQ(back->deadline_s, 110.0);
  p.leg = Leg::Outbound;
  p.elapsed_s = 20.0;
  const auto out = progress_state_of(p, route, 110.0, -1.0);
  ASSERT_TRUE(out);
  EXPECT_FALSE(out->returning);
  EXPECT_DOUBLE_EQ(out->leg_elapsed_s, 20.0);
  EXPECT_NEAR(out->leg_fraction, 0.75, 1e-12);
  p.leg = Leg::Done;
  EXPECT_FALSE(progress_state_of(p, route, 110.0, 44.0));
}

TEST(EarlyWarning, ReturningLegOnly) {
  const RouteStatistics s = clean_stats();
  ProgressState p;
  p.deadline_s = 110.0;
  p.elapsed_s = 72.0;  // 30 s into the return leg, halfway
  p.returning = true;
  p.leg_elapsed_s = 30.0;
  p.leg_fraction = 0.5;
  const MissRisk r = early_miss_probability(p, s, ProbabilityConfig{});
  EXPECT_NEAR(r.expected_total_s, 72.0 + 30.0, 1e-9);
  EXPECT_LT(r.probability, 0.01);
}

TEST(EarlyWarning, BadProgressIsRejected) {
  const RouteStatistics s = clean_stats();
  ProgressState p;
  p.deadline_s = 100.0;
  p.leg_fraction = 1.5;
  EXPECT_THROW(early_miss_probability(p, s, ProbabilityConfig{}), std::invalid_argument);
  p.leg_fraction = 0.5;
  p.elapsed_s = 1.0;
  p.leg_elapsed_s = 2.0;
  EXPECT_THROW(early_miss_probability(p, s, ProbabilityConfig{}), std::invalid_argument);
  p.leg_elapsed_s = 1.0;
  p.deadline_s = 0.0;
  EXPECT_THROW(early_miss_probability(p, s, ProbabilityConfig{}), std::invalid_argument);
  p.deadline_s = 100.0;
  p.ref_fraction = 0.7;  // beyond the share done
  EXPECT_THROW(early_miss_probability(p, s, ProbabilityConfig{}), std::invalid_argument);
  p.ref_fraction = 0.2;
  p.ref_leg_elapsed_s = 5.0;  // more than the seconds on the leg
  EXPECT_THROW(early_miss_probability(p, s, ProbabilityConfig{}), std::invalid_argument);
}

std::vector<CandidateVerdict> verdicts(const AutoAuxiliary& a, bool off, bool latest, bool all) {
  std::vector<CandidateVerdict> v;
  const auto& o = a.options();
  v.push_back({o[0], off});
  v.push_back({o[1], latest});
  v.push_back({o[2], all});
  return v;
}

TEST(AutoAuxiliary, TurnsOnPicksTheBestAndTurnsOff) {
  AutoAuxiliaryConfig c;
  c.window = 10;
  c.enable_after_wrong = 3;
  AutoAuxiliary a(c);
  ASSERT_EQ(a.options().size(), 3U);
  for (int i = 0; i < 10; ++i) a.observe(verdicts(a, true, true, true));
  EXPECT_FALSE(a.enabled());
  // The environment changes: the formula alone goes wrong, latest-5 would be right.
  a.observe(verdicts(a, false, true, false));
  a.observe(verdicts(a, false, true, false));
  EXPECT_FALSE(a.enabled());  // two wrong: not yet
  a.observe(verdicts(a, false, true, false));
  ASSERT_TRUE(a.enabled());
  EXPECT_EQ(a.current().kind, CriterionKind::LatestN);
  // Back to normal, and the correction now hurts: it turns itself off.
  for (int i = 0; i < 10; ++i) a.observe(verdicts(a, true, false, false));
  EXPECT_FALSE(a.enabled());
}

TEST(AutoAuxiliary, DoesNotTurnOnWhenNoCriterionHelps) {
  AutoAuxiliary a(AutoAuxiliaryConfig{});
  for (int i = 0; i < 30; ++i) a.observe(verdicts(a, i % 2 == 0, i % 2 == 0, i % 2 == 0));
  EXPECT_FALSE(a.enabled());
}

TEST(AutoAuxiliary, RejectsMissingVerdictsAndBadConfig) {
  AutoAuxiliary a(AutoAuxiliaryConfig{});
  std::vector<CandidateVerdict> partial = {{a.options()[0], true}};
  EXPECT_THROW(a.observe(partial), std::invalid_argument);
  AutoAuxiliaryConfig bad;
  bad.window = 0;
  EXPECT_THROW(AutoAuxiliary{bad}, std::invalid_argument);
  bad = AutoAuxiliaryConfig{};
  bad.candidates = {AuxiliaryCriterion{}};
  EXPECT_THROW(AutoAuxiliary{bad}, std::invalid_argument);
}

}  // namespace
}  // namespace punctual
