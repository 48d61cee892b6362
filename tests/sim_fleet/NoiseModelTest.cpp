// The drive-noise components (NoiseModel, DiffDrive's per-leg factor), their presets and
// their scenario keys.
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <punctual/sim/NoiseModel.hpp>
#include <punctual/sim/Robot.hpp>
#include <punctual/sim/Scenario.hpp>

namespace punctual::sim {
namespace {

double correlation(const std::vector<double>& a, const std::vector<double>& b) {
  double ma = 0, mb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ma += a[i];
    mb += b[i];
  }
  ma /= static_cast<double>(a.size());
  mb /= static_cast<double>(b.size());
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return sab / std::sqrt(saa * sbb);
}

/// The outbound and return legs' speed factors over `tasks` tasks, as SimRobot draws them.
std::pair<std::vector<double>, std::vector<double>> leg_factors(const DriveNoise& noise, int tasks) {
  RobotDef def;
  def.noise = noise;
  DiffDrive drive(def, 11);
  NoiseModel model(noise, 12, 13);
  std::vector<double> out, ret;
  for (int i = 0; i < tasks; ++i) {
    const double t = 120.0 * i;
    model.begin_task();
    drive.set_bias(model.outbound_bias(t));
    drive.draw_speed_factor();
    out.push_back(drive.speed_factor());
    model.begin_return();
    drive.set_bias(model.return_bias(t + 50.0));
    drive.draw_speed_factor();
    ret.push_back(drive.speed_factor());
  }
  return {out, ret};
}

TEST(NoiseModel, LegacyPresetIsTheOldDefaultAndAddsNothing) {
  const DriveNoise legacy = *noise_preset("legacy");
  const DriveNoise old;  // the defaults before the components were added
  EXPECT_EQ(legacy.slip_sd, 0.02);
  EXPECT_EQ(legacy.jitter_sd, 0.01);
  EXPECT_EQ(legacy.leg_speed_sd, 0.012);
  EXPECT_EQ(legacy.leg_speed_sd, old.leg_speed_sd);
  NoiseModel m(legacy, 1, 2);
  for (int i = 0; i < 50; ++i) {
    m.begin_task();
    EXPECT_EQ(m.outbound_bias(3600.0 * i), 1.0);  // exactly: the legacy factor is kept bit for bit
    EXPECT_EQ(m.start_delay_s(), 0.0);
    m.begin_return();
    EXPECT_EQ(m.return_bias(3600.0 * i), 1.0);
  }
  // The per-leg draw is the same sequence with the bias at 1 as without it.
  RobotDef def;
  DiffDrive a(def, 5), b(def, 5);
  b.set_bias(1.0);
  for (int i = 0; i < 20; ++i) {
    a.draw_speed_factor();
    b.draw_speed_factor();
    EXPECT_EQ(a.speed_factor(), b.speed_factor());
  }
  EXPECT_FALSE(noise_preset("nonsense").has_value());
  // The fleet variant is the calibrated robot with a persistent factor per robot.
  const DriveNoise cal = *noise_preset("calibrated"), fleet = *noise_preset("calibrated-fleet");
  EXPECT_EQ(cal.robot_speed_sd, 0.0);
  EXPECT_GT(fleet.robot_speed_sd, 0.0);
  EXPECT_EQ(fleet.start_delay_sd_s, cal.start_delay_sd_s);
  EXPECT_EQ(fleet.leg_speed_sd, cal.leg_speed_sd);
}

TEST(NoiseModel, LegsAreUncorrelatedUnderLegacyAndCorrelatedWithATaskFactor) {
  const auto [out0, ret0] = leg_factors(*noise_preset("legacy"), 4000);
  EXPECT_LT(std::abs(correlation(out0, ret0)), 0.05);
  DriveNoise shared = *noise_preset("legacy");
  shared.task_speed_sd = 0.012;  // as large as the per-leg factor: correlation about 0.5
  const auto [out1, ret1] = leg_factors(shared, 4000);
  EXPECT_GT(correlation(out1, ret1), 0.4);
  EXPECT_LT(correlation(out1, ret1), 0.6);
  // The calibrated preset's legs are at least not anti-correlated (its sizes come from the fit).
  const auto [out2, ret2] = leg_factors(*noise_preset("calibrated"), 4000);
  EXPECT_GT(correlation(out2, ret2), -0.05);
}

TEST(NoiseModel, RobotFactorIsFixedPerRobotAndDiffersBetweenRobots) {
  DriveNoise n;
  n.robot_speed_sd = 0.03;
  NoiseModel a(n, 100, 1), a_again(n, 100, 999), b(n, 101, 1);
  const double fa = a.robot_factor();
  EXPECT_NE(fa, 1.0);
  EXPECT_EQ(a_again.robot_factor(), fa);  // the per-task seed does not change it
  EXPECT_NE(b.robot_factor(), fa);
  for (int i = 0; i < 20; ++i) {
    a.begin_task();
    EXPECT_EQ(a.robot_factor(), fa);
    a.reseed(static_cast<std::uint64_t>(i));
    EXPECT_EQ(a.robot_factor(), fa);
  }
  // Fleet units sharing a body: each its own, fixed, factor.
  const double u0 = a.unit_factor(0), u1 = a.unit_factor(1);
  EXPECT_NE(u0, u1);
  a.begin_task(1);
  EXPECT_EQ(a.robot_factor(), u1);
  a.begin_task(0);
  EXPECT_EQ(a.robot_factor(), u0);
  a.begin_task(-1);
  EXPECT_EQ(a.robot_factor(), fa);
  // Spread over many robots about robot_speed_sd.
  std::vector<double> f;
  for (std::uint64_t s = 0; s < 2000; ++s) f.push_back(NoiseModel(n, s, 0).robot_factor());
  double m = 0, v = 0;
  for (double x : f) m += x;
  m /= static_cast<double>(f.size());
  for (double x : f) v += (x - m) * (x - m);
  EXPECT_NEAR(std::sqrt(v / static_cast<double>(f.size())), 0.03, 0.003);
  EXPECT_EQ(NoiseModel(DriveNoise{}, 7, 0).robot_factor(), 1.0);
  // Without a spread between robots every robot (and fleet unit) has the mean factor.
  DriveNoise same;
  same.robot_speed_mean = 1.04;
  EXPECT_EQ(NoiseModel(same, 7, 0).robot_factor(), 1.04);
  EXPECT_EQ(NoiseModel(same, 8, 0).unit_factor(3), 1.04);
}

TEST(NoiseModel, DriftFallsMonotonicallyOverAShiftAndStartsAgain) {
  DriveNoise n;
  n.drift_per_h = 0.01;
  n.shift_h = 8.0;
  NoiseModel m(n, 1, 2);
  double last = 2.0;
  for (double h = 0.0; h < 7.99; h += 0.25) {
    const double f = m.drift_factor(3600.0 * h);
    EXPECT_LT(f, last) << h;
    last = f;
  }
  EXPECT_NEAR(m.drift_factor(3600.0 * 7.99), 1.0 - 0.0799, 1e-9);
  EXPECT_DOUBLE_EQ(m.drift_factor(3600.0 * 8.0), 1.0);  // fresh battery
  EXPECT_NEAR(m.drift_factor(3600.0 * 9.0), 0.99, 1e-12);
  n.drift_per_h = 0.0;
  EXPECT_EQ(NoiseModel(n, 1, 2).drift_factor(3600.0 * 5), 1.0);
}

TEST(NoiseModel, PayloadSlowsTheReturnLegOnlyAndTheDelayIsNeverNegative) {
  DriveNoise n;
  n.payload_mean = 0.05;
  n.payload_sd = 0.02;
  n.start_delay_sd_s = 1.0;
  NoiseModel m(n, 1, 2);
  double delay_sum = 0.0;
  for (int i = 0; i < 500; ++i) {
    m.begin_task();
    EXPECT_EQ(m.outbound_bias(0.0), 1.0);
    EXPECT_GE(m.start_delay_s(), 0.0);
    delay_sum += m.start_delay_s();
    m.begin_return();
    EXPECT_LE(m.return_bias(0.0), 1.0);
    EXPECT_GE(m.return_bias(0.0), 0.5);
    EXPECT_EQ(m.outbound_bias(0.0), 1.0);
  }
  // N(0, sd) cut at 0 (half the tasks do not wait): mean sd/√(2π) ≈ 0.40 s.
  EXPECT_NEAR(delay_sum / 500.0, 0.40, 0.06);
}

TEST(NoiseModel, ReseedChangesTheDrawsButKeepsTheCurrentTask) {
  DriveNoise n;
  n.task_speed_sd = 0.05;
  NoiseModel a(n, 1, 2), b(n, 1, 2);
  a.begin_task();
  b.begin_task();
  EXPECT_EQ(a.task_factor(), b.task_factor());
  b.reseed(77);
  EXPECT_EQ(b.task_factor(), a.task_factor());  // the task in progress keeps its factor
  a.begin_task();
  b.begin_task();
  EXPECT_NE(a.task_factor(), b.task_factor());
}

// ---- scenario keys ----

const char* kRoom = R"(name: t
environment: e
bounds: {min: [0, 0], max: [10, 10]}
stations:
  - {name: a, position: [2, 2]}
  - {name: b, position: [8, 8]}
robot_defaults:
  noise: NOISE
robots:
  - {name: r1, home: a}
tasks:
  routes:
    - {home: a, goal: b}
  deadline: {policy: fixed, value_s: 60}
)";

Scenario with_noise(const std::string& noise) {
  std::string s = kRoom;
  s.replace(s.find("NOISE"), 5, noise);
  return parse_scenario(s, "noise.yaml");
}

std::string rejection(const std::string& noise) {
  try {
    with_noise(noise);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(NoiseScenario, EveryComponentIsASettingAndAPresetIsAppliedFirst) {
  const DriveNoise d = with_noise(
                           "{preset: calibrated, robot_speed_mean: 1.02, robot_speed_sd: 0.03, task_speed_sd: 0.01, leg_speed_sd: 0.002, "
                           "drift_per_h: 0.004, shift_h: 6, payload_mean: 0.02, payload_sd: 0.01, "
                           "start_delay_mean_s: 0.5, start_delay_sd_s: 0.7, slip_sd: 0.01, slip_tau_s: 3, jitter_sd: 0.005}")
                           .robots[0]
                           .noise;
  EXPECT_EQ(d.robot_speed_mean, 1.02);
  EXPECT_EQ(d.robot_speed_sd, 0.03);
  EXPECT_EQ(d.task_speed_sd, 0.01);
  EXPECT_EQ(d.leg_speed_sd, 0.002);
  EXPECT_EQ(d.drift_per_h, 0.004);
  EXPECT_EQ(d.shift_h, 6.0);
  EXPECT_EQ(d.payload_mean, 0.02);
  EXPECT_EQ(d.payload_sd, 0.01);
  EXPECT_EQ(d.start_delay_mean_s, 0.5);
  EXPECT_EQ(d.start_delay_sd_s, 0.7);
  EXPECT_EQ(d.slip_sd, 0.01);
  EXPECT_EQ(d.slip_tau_s, 3.0);
  EXPECT_EQ(d.jitter_sd, 0.005);
  // A preset alone gives the preset; overrides change one component of it.
  const DriveNoise cal = *noise_preset("calibrated");
  const DriveNoise p = with_noise("{preset: calibrated}").robots[0].noise;
  EXPECT_EQ(p.start_delay_sd_s, cal.start_delay_sd_s);
  EXPECT_EQ(p.robot_speed_sd, cal.robot_speed_sd);
  const DriveNoise q = with_noise("{preset: calibrated, leg_speed_sd: 0.05}").robots[0].noise;
  EXPECT_EQ(q.leg_speed_sd, 0.05);
  EXPECT_EQ(q.task_speed_sd, cal.task_speed_sd);
  EXPECT_EQ(with_noise("{preset: legacy}").robots[0].noise.leg_speed_sd, 0.012);
}

TEST(NoiseScenario, RejectsUnknownPresetsKeysAndOutOfRangeSizes) {
  const std::string unknown = rejection("{preset: wobbly}");
  EXPECT_NE(unknown.find("noise.yaml:8:"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("robot_defaults.noise.preset"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("unknown preset 'wobbly' (known: legacy, calibrated, calibrated-fleet)"), std::string::npos) << unknown;
  const std::string typo = rejection("{task_sped_sd: 0.01}");
  EXPECT_NE(typo.find("robot_defaults.noise.task_sped_sd: unknown field"), std::string::npos) << typo;
  for (const char* bad : {"{robot_speed_sd: -0.1}", "{task_speed_sd: 0.9}", "{drift_per_h: 0.5}", "{shift_h: 0}",
                          "{payload_sd: -1}", "{robot_speed_mean: 0.2}", "{payload_mean: 0.7}", "{start_delay_sd_s: -2}", "{start_delay_mean_s: 100}"}) {
    const std::string msg = rejection(bad);
    EXPECT_NE(msg.find("must be"), std::string::npos) << bad << ": " << msg;
  }
  EXPECT_NE(rejection("{preset: [a]}").find("must be a string"), std::string::npos);
}

}  // namespace
}  // namespace punctual::sim
