#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include <punctual/sim/Robot.hpp>
#include <punctual/sim/World.hpp>

#include "TestWorlds.hpp"

namespace punctual::sim {
namespace {

constexpr double kDt = 0.05;

RobotDef quiet_robot() {
  RobotDef r;
  r.name = "r";
  r.noise = DriveNoise{0.0, 1.0, 0.0, 0.0};
  return r;
}

TEST(Kinematics, AccelerationIsLimited) {
  RobotDef def = quiet_robot();
  def.max_accel_mps2 = 0.3;
  DiffDrive drive(def, 1);
  drive.step(1.0, 0.0, kDt);
  EXPECT_NEAR(drive.v(), 0.3 * kDt, 1e-12);
  for (int i = 1; i < 20; ++i) {
    drive.step(1.0, 0.0, kDt);
  }
  EXPECT_NEAR(drive.v(), 0.3, 1e-9);  // 1 s at 0.3 m/s^2
  // Braking uses the (harder) deceleration limit.
  const double v0 = drive.v();
  drive.step(0.0, 0.0, kDt);
  EXPECT_NEAR(drive.v(), v0 - def.max_decel_mps2 * kDt, 1e-12);
}

TEST(Kinematics, WheelSpeedLimitHoldsAndKeepsCurvature) {
  RobotDef def = quiet_robot();
  def.max_accel_mps2 = 100.0;
  def.max_turn_accel_rps2 = 1000.0;
  def.max_turn_rate_rps = 10.0;
  DiffDrive drive(def, 1);
  for (int i = 0; i < 10; ++i) {
    drive.step(5.0, 2.0, kDt);  // asks far beyond the 1.6 m/s wheels
  }
  const double vl = drive.v() - drive.w() * 0.5 * def.wheel_base_m;
  const double vr = drive.v() + drive.w() * 0.5 * def.wheel_base_m;
  EXPECT_LE(std::max(std::abs(vl), std::abs(vr)), def.max_wheel_speed_mps + 1e-9);
  EXPECT_NEAR(std::max(std::abs(vl), std::abs(vr)), def.max_wheel_speed_mps, 1e-9);
  EXPECT_NEAR(drive.w() / drive.v(), 2.0 / 5.0, 1e-9);  // same curvature as asked
}

TEST(Kinematics, TurnRateIsLimited) {
  RobotDef def = quiet_robot();
  def.max_turn_rate_rps = 1.0;
  def.max_turn_accel_rps2 = 2.0;
  DiffDrive drive(def, 1);
  drive.step(0.0, 5.0, kDt);
  EXPECT_NEAR(drive.w(), 2.0 * kDt, 1e-12);
  for (int i = 0; i < 40; ++i) {
    drive.step(0.0, 5.0, kDt);
  }
  EXPECT_NEAR(drive.w(), 1.0, 1e-12);
}

TEST(Kinematics, NoiseChangesTheBodySpeedButNotTheCommand) {
  RobotDef def = quiet_robot();
  def.noise = DriveNoise{0.03, 2.0, 0.02, 0.0};
  DiffDrive a(def, 1);
  DiffDrive b(def, 2);
  double diff = 0.0;
  for (int i = 0; i < 200; ++i) {
    a.step(0.4, 0.0, kDt);
    b.step(0.4, 0.0, kDt);
    diff = std::max(diff, std::abs(a.body_v() - b.body_v()));
    EXPECT_EQ(a.v(), b.v());
  }
  EXPECT_GT(diff, 0.001);
  EXPECT_LT(std::abs(a.body_v() - 0.4), 0.1);
}

/// A robot body in an empty room driven by a constant command.
struct Driven {
  Scenario sc = test::empty_room();
  World world{sc};
  RobotDef def = quiet_robot();
  EntityId id = 0;
  DiffDrive drive{def, 1};

  Driven() { id = world.add_robot(def, Pose{Vec2(2.0, 5.0), 0.0}); }
  void run(double v, double w, double seconds) {
    const int steps = static_cast<int>(std::lround(seconds / kDt));
    for (int i = 0; i < steps; ++i) {
      drive.step(v, w, kDt);
      world.set_velocity(id, drive.body_v() * unit(world.pose(id).heading_rad), drive.body_w());
      world.step(kDt);
    }
  }
};

TEST(Kinematics, StraightLineInTheWorld) {
  Driven d;
  d.run(0.4, 0.0, 10.0);
  const Pose p = d.world.pose(d.id);
  // 10 s at 0.4 m/s minus the ramp-up (0.4 / 0.3 s at half speed).
  const double ramp = 0.4 / d.def.max_accel_mps2;
  EXPECT_NEAR(p.position.x() - 2.0, 0.4 * (10.0 - 0.5 * ramp), 0.02);
  EXPECT_NEAR(p.position.y(), 5.0, 1e-3);
  EXPECT_NEAR(p.heading_rad, 0.0, 1e-3);
  EXPECT_NEAR(d.world.entity(d.id).odometer_m, p.position.x() - 2.0, 1e-3);
}

TEST(Kinematics, TurnOnTheSpotInTheWorld) {
  Driven d;
  d.run(0.0, 0.5, 2.0);  // ramp 0.25 s to 0.5 rad/s
  const Pose p = d.world.pose(d.id);
  // Each step applies the rate after that step's acceleration: 0.1, 0.2, ... 0.5 rad/s.
  double expected = 0.0;
  for (int k = 1; k <= 40; ++k) {
    expected += std::min(0.5, 2.0 * kDt * k) * kDt;
  }
  EXPECT_NEAR(p.heading_rad, expected, 1e-4);
  EXPECT_NEAR((p.position - Vec2(2.0, 5.0)).norm(), 0.0, 1e-3);
}

TEST(Kinematics, ArcHasTheCommandedRadius) {
  Driven d;
  d.run(0.3, 0.3, 5.0);  // settle: radius v / w = 1 m
  std::vector<Vec2> circle;
  for (int i = 0; i < 420; ++i) {  // one turn, 2 pi / 0.3 s
    d.run(0.3, 0.3, kDt);
    circle.push_back(d.world.pose(d.id).position);
  }
  Vec2 centre = Vec2::Zero();
  for (const Vec2& p : circle) {
    centre += p;
  }
  centre /= static_cast<double>(circle.size());
  for (const Vec2& p : circle) {
    EXPECT_NEAR((p - centre).norm(), 1.0, 0.01);
  }
}

TEST(Kinematics, RobotStopsAtAWall) {
  Driven d;
  d.run(0.5, 0.0, 60.0);  // would drive 30 m; the room is 20 m long
  const Pose p = d.world.pose(d.id);
  EXPECT_LT(p.position.x(), 20.0 - 0.05 - 0.5 * d.def.footprint_m.x() + 0.02);
  EXPECT_GT(p.position.x(), 19.0);
}

}  // namespace
}  // namespace punctual::sim
