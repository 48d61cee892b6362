#include <gtest/gtest.h>

#include <punctual/sim/Perception.hpp>
#include <punctual/sim/Simulation.hpp>

#include "TestWorlds.hpp"

namespace punctual::sim {
namespace {

/// A stationary robot watching a room for `seconds`, scanning at 10 Hz.
struct Watcher {
  Scenario sc = test::empty_room(20.0, 10.0);
  World world{sc};
  PerceptionConfig pc;
  Perception perception{pc, world.known_map()};
  Laser laser{LaserConfig{}, 5};
  Scan scan;
  Pose sensor{Vec2(2.0, 5.0), 0.0};
  double t = 0.0;

  void watch(double seconds, const std::function<void(double)>& move = {}) {
    const int steps = static_cast<int>(std::lround(seconds / 0.05));
    for (int i = 0; i < steps; ++i) {
      if (move) {
        move(t);
      }
      world.step(0.05);
      t += 0.05;
      if (i % 2 == 1) {
        laser.scan(world, sensor, 0, t, scan);
        perception.update(scan, world);
      }
    }
  }
};

TEST(Perception, KnownWallsMakeNoTracks) {
  Watcher w;
  w.watch(2.0);
  EXPECT_TRUE(w.perception.tracks().empty());
  EXPECT_TRUE(w.perception.take_retired().empty());
}

TEST(Perception, BoxIsFixedAndPersonIsMoving) {
  Watcher w;
  const EntityId box = w.world.add_fixed_obstacle("box", Vec2(0.5, 0.5));
  w.world.place(box, Pose{Vec2(6.0, 3.5), 0.3});
  const EntityId person = w.world.add_person("p", 0.25);
  w.world.place(person, Pose{Vec2(9.0, 9.0), 0.0});
  w.watch(4.0, [&](double) { w.world.set_velocity(person, Vec2(0.0, -1.2), 0.0); });
  const Track* fixed = nullptr;
  const Track* moving = nullptr;
  for (const Track& t : w.perception.tracks()) {
    if (t.truth_entity() == box) {
      fixed = &t;
    } else if (t.truth_entity() == person) {
      moving = &t;
    }
  }
  ASSERT_NE(fixed, nullptr);
  ASSERT_NE(moving, nullptr);
  EXPECT_TRUE(fixed->classified);
  EXPECT_FALSE(fixed->moving);
  EXPECT_NEAR((fixed->position - Vec2(6.0, 3.5)).norm(), 0.0, 0.35);
  EXPECT_TRUE(moving->classified);
  EXPECT_TRUE(moving->moving);
  EXPECT_NEAR(moving->velocity.y(), -1.2, 0.25);
  EXPECT_EQ(truth_moving(*fixed, w.world), 0);
  EXPECT_EQ(truth_moving(*moving, w.world), 1);
}

TEST(Perception, FixedObstacleIsForgottenWhenSeenFree) {
  Watcher w;
  const EntityId box = w.world.add_fixed_obstacle("box", Vec2(0.5, 0.5));
  w.world.place(box, Pose{Vec2(6.0, 5.0), 0.0});
  w.watch(2.0);
  ASSERT_EQ(w.perception.tracks().size(), 1U);
  std::vector<Vec2> pts;
  w.perception.fixed_points(pts);
  EXPECT_FALSE(pts.empty());
  w.world.set_enabled(box, false);  // someone takes the box away
  w.watch(1.0);
  EXPECT_TRUE(w.perception.tracks().empty());
  ASSERT_EQ(w.perception.take_retired().size(), 1U);
}

TEST(Perception, FixedObstacleIsRememberedOutOfSight) {
  Watcher w;
  const EntityId box = w.world.add_fixed_obstacle("box", Vec2(0.5, 0.5));
  w.world.place(box, Pose{Vec2(6.0, 5.0), 0.0});
  w.watch(2.0);
  w.sensor.heading_rad = M_PI;  // turn away: the box is behind the laser
  w.watch(3.0);
  ASSERT_EQ(w.perception.tracks().size(), 1U);
  EXPECT_FALSE(w.perception.tracks()[0].visible);
}

// The classifier against ground truth over whole tasks in the corridor, people walking and
// chairs on the way from the first task on. Measured over five seeds of 60 tasks each
// (about 350 obstacles per seed): accuracy 0.913 to 0.940. The errors are people who stood
// still for most of the time they were watched (at a door) and chairs whose first sightings
// merged with a passer-by. 0.85 leaves about four standard deviations of sampling spread
// below the worst seed measured for the ~150 obstacles of this run.
TEST(Perception, ClassifierAccuracyInTheCorridor) {
  Scenario sc = load_scenario(test::shipped("corridor"));
  for (auto& f : sc.fixed_obstacles) {
    f.after_tasks = 0;
  }
  for (auto& m : sc.moving_obstacles) {
    m.after_tasks = 0;
  }
  SimulationOptions opt;
  opt.seed = 21;
  opt.max_tasks = 25;
  Simulation sim(sc, opt);
  sim.run_tasks(20000.0);
  ASSERT_EQ(sim.results().size(), 25U);
  const ClassifierStats cs = sim.classifier();
  ASSERT_GT(cs.judged(), 80U);
  EXPECT_GE(cs.accuracy(), 0.85) << "moving as moving " << cs.moving_as_moving << ", moving as fixed "
                                 << cs.moving_as_fixed << ", fixed as fixed " << cs.fixed_as_fixed
                                 << ", fixed as moving " << cs.fixed_as_moving;
  const double moving_recall = static_cast<double>(cs.moving_as_moving) /
                               static_cast<double>(cs.moving_as_moving + cs.moving_as_fixed);
  const double fixed_recall = static_cast<double>(cs.fixed_as_fixed) /
                              static_cast<double>(cs.fixed_as_fixed + cs.fixed_as_moving);
  EXPECT_GE(moving_recall, 0.8);
  EXPECT_GE(fixed_recall, 0.8);
  EXPECT_EQ(cs.known_as_unknown, 0U);
  // Per task, the counts agree with the classifier's view of each obstacle.
  for (const TaskRecord& r : sim.results()) {
    int fixed = 0;
    int moving = 0;
    for (const PerceivedObstacle& p : r.perceived) {
      (p.obstacle.moving ? moving : fixed) += 1;
    }
    EXPECT_EQ(fixed, r.fixed_unknown_outbound + r.fixed_unknown_return);
    EXPECT_EQ(moving, r.moving_unknown_outbound + r.moving_unknown_return);
  }
}

}  // namespace
}  // namespace punctual::sim
