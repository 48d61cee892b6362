// People give way to robots without ever stepping into one, and a redraw made as at another
// time of day records what it takes away at the simulation's own clock.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include <punctual/sim/Obstacles.hpp>
#include <punctual/sim/World.hpp>

#include "TestWorlds.hpp"

namespace punctual::sim {
namespace {

/// The corridor's 2.4 m wing with one chair at (22.8, 6.5), where the calibrated auxiliary
/// run stalled, and one person walking between a point down the wing and the door at
/// (22.1, 6.0) by the chair.
Scenario wing_with_chair_and_door() {
  Scenario sc = load_scenario(test::shipped("corridor"));
  FixedObstacleDef chair = sc.fixed_obstacles.at(1);
  chair.candidates = {Pose{Vec2(22.8, 6.5), 0.0}};
  chair.probability = 1.0;
  chair.after_tasks = 0;
  chair.redraw = Redraw::TaskStart;
  sc.fixed_obstacles = {chair};
  MovingObstacleDef student = sc.moving_obstacles.at(0);
  student.points = {Vec2(22.3, 3.0), Vec2(22.1, 6.0)};
  student.speed_min_mps = student.speed_max_mps = 1.2;
  student.pause_min_s = student.pause_max_s = 0.0;
  student.after_tasks = 0;
  sc.moving_obstacles = {student};
  sc.activity.clear();
  return sc;
}

/// Gap between a disc and a robot's footprint (negative: they overlap), metres.
double gap_to_footprint(const Vec2& centre, double radius_m, const Pose& robot, const Vec2& footprint_m) {
  const Vec2 d = centre - robot.position;
  const double c = std::cos(robot.heading_rad);
  const double s = std::sin(robot.heading_rad);
  const double lx = std::abs(c * d.x() + s * d.y()) - 0.5 * footprint_m.x();
  const double ly = std::abs(-s * d.x() + c * d.y()) - 0.5 * footprint_m.y();
  const double outside = std::hypot(std::max(lx, 0.0), std::max(ly, 0.0));
  return (outside > 0.0 ? outside : std::max(lx, ly)) - radius_m;
}

EntityId person_of(const World& world) {
  for (EntityId id = 1; id < world.entity_count(); ++id) {
    if (world.entity(id).kind == EntityKind::Person) return id;
  }
  return 0;
}

TEST(Obstacles, APersonHeadingForADoorBehindARobotWaitsInsteadOfShovingItIntoAChair) {
  // The stall of the calibrated auxiliary run, task 200: the robot stood beside the chair,
  // turning on the spot to go round it, when the person came up the wing behind it to the
  // door. Stepping round the robot, the wall on one side, the person turned to the other,
  // into the robot, and (a kinematic body) pushed it against the chair, where it stayed
  // pinned, unable to turn, for good.
  const Scenario sc = wing_with_chair_and_door();
  World world(sc);
  const Pose start{Vec2(22.45, 5.95), 60.0 * M_PI / 180.0};
  const EntityId robot = world.add_robot(sc.robots.at(0), start);
  ObstacleField field(sc, world, 7);
  field.on_event(Redraw::TaskStart, 0.0, {}, 1);  // the chair was there before the robot came
  ASSERT_EQ(field.fixed_present(), 1U);
  const EntityId person = person_of(world);
  ASSERT_NE(person, 0U);
  const double radius = sc.moving_obstacles[0].radius_m;
  const Vec2 footprint = sc.robots[0].footprint_m;

  double min_gap = 1e9;
  double max_shift = 0.0;
  bool came = false;
  bool went_on = false;
  const double dt = sc.time_step_s;
  for (int i = 0; i < static_cast<int>(60.0 / dt); ++i) {
    const double t = i * dt;
    const Pose here = world.pose(robot);
    field.update(t, dt, {here}, 1);
    world.set_velocity(robot, Vec2::Zero(), 0.0);  // the robot waits where it is
    world.step(dt);
    max_shift = std::max(max_shift, (world.pose(robot).position - start.position).norm());
    if (!world.entity(person).enabled) continue;
    const Vec2 p = world.pose(person).position;
    min_gap = std::min(min_gap, gap_to_footprint(p, radius, world.pose(robot), footprint));
    const double d = (p - start.position).norm();
    came = came || d < 1.0;
    went_on = went_on || (came && d > 2.0);
  }
  ASSERT_TRUE(came) << "the person never came up to the robot";
  EXPECT_GT(min_gap, 0.0) << "the person stepped into the robot";
  EXPECT_LT(max_shift, 0.01) << "the robot was shoved " << max_shift << " m";
  EXPECT_TRUE(went_on) << "the person waited for the robot for good";
}

TEST(Obstacles, APersonDodgingBesideARobotAtTheirDoorWithoutGettingNearerGoesElsewhere) {
  // Task 153 of the calibrated corridor run: driving home beside the chair at (22.6, 9.0), the
  // robot stopped at (22.93, 9.90), with no plan past the chair but through the 1 m between it
  // and the east wall, where the person stood 0.2 m short of the door at (23.5, 9.5). The
  // robot beside them (0.66 m), they turned away from it into the wall, so turned the other
  // way, back towards it, and away again: 3 cm to and fro every step, never stopped (so never
  // held up) and never at the door, for the 2,600 s until the run stopped.
  Scenario sc = wing_with_chair_and_door();
  sc.fixed_obstacles.at(0).candidates = {Pose{Vec2(22.6, 9.0), 30.0 * M_PI / 180.0}};
  MovingObstacleDef& student = sc.moving_obstacles.at(0);
  student.points = {Vec2(23.2, 7.0), Vec2(23.5, 9.5)};  // enters at the first (the door is by the robot)
  World world(sc);
  const Pose at{Vec2(22.931, 9.903), -69.5 * M_PI / 180.0};
  const EntityId robot = world.add_robot(sc.robots.at(0), at);
  ObstacleField field(sc, world, 7);
  field.on_event(Redraw::TaskStart, 0.0, {}, 1);
  ASSERT_EQ(field.fixed_present(), 1U);
  const EntityId person = person_of(world);
  ASSERT_NE(person, 0U);
  const Vec2 door = student.points[1];
  const Vec2 gap(23.35, 9.37);  // where they were caught, between the chair and the wall
  double came_s = -1.0;
  double left_s = -1.0;
  const double dt = sc.time_step_s;
  for (int i = 0; i < static_cast<int>(120.0 / dt) && left_s < 0.0; ++i) {
    const double t = i * dt;
    field.update(t, dt, {world.pose(robot)}, 1);
    world.set_velocity(robot, Vec2::Zero(), 0.0);  // the robot has no plan: it stays
    world.step(dt);
    if (!world.entity(person).enabled) continue;
    const Vec2 p = world.pose(person).position;
    if (came_s < 0.0 && (p - gap).norm() < 0.15) came_s = t;
    if (came_s >= 0.0 && (p - gap).norm() > 1.0 && (p - door).norm() > 1.0) left_s = t;
  }
  ASSERT_GE(came_s, 0.0) << "the person never came to the gap beside the robot";
  ASSERT_GE(left_s, 0.0) << "the person stayed in the gap beside the robot (" << 120.0 - came_s << " s)";
  EXPECT_LT(left_s - came_s, kGiveUpWaitingS + 10.0);
}

TEST(Obstacles, ARedrawAsAtAnotherTimeOfDayRecordsTheRemovalAtTheClock) {
  // A box put down at a goal, taken away at the next task start by a redraw made as at a
  // time of day outside its appear window (04:59:30 at 08:00): the removal is recorded at
  // the task start, not at that time of day's distance from the clock (10,830 s earlier).
  Scenario sc = test::empty_room();
  FixedObstacleDef box;
  box.name = "return-box";
  box.size_m = Vec2(0.6, 0.4);
  box.candidates = {Pose{Vec2(10.0, 5.0), 0.0}};
  box.probability = 1.0;
  box.redraw = Redraw::GoalReached;
  box.appear_at_s = 5 * 3600.0;
  box.disappear_at_s = 5 * 3600.0 - 60.0;
  sc.fixed_obstacles.push_back(box);
  ASSERT_DOUBLE_EQ(sc.time_of_day(0.0), 8 * 3600.0);
  World world(sc);
  ObstacleField field(sc, world, 3);
  field.on_event(Redraw::GoalReached, 100.0, {}, 1);
  ASSERT_EQ(field.fixed_present(), 1U);
  field.on_event(Redraw::GoalReached, 160.0, {}, 1, 4 * 3600.0 + 59 * 60.0 + 30.0);
  EXPECT_EQ(field.fixed_present(), 0U);
  ASSERT_EQ(field.placements().size(), 1U);
  EXPECT_EQ(field.placements()[0].from_s, 100.0);
  EXPECT_EQ(field.placements()[0].to_s, 160.0);
  // The same redraw at the clock's own time of day (inside the window) puts it back.
  field.on_event(Redraw::GoalReached, 200.0, {}, 1);
  EXPECT_EQ(field.fixed_present(), 1U);
}

}  // namespace
}  // namespace punctual::sim
