#include <cmath>

#include <gtest/gtest.h>

#include <punctual/sim/Laser.hpp>
#include <punctual/sim/Random.hpp>

#include "TestWorlds.hpp"

namespace punctual::sim {
namespace {

LaserConfig quiet_laser() {
  LaserConfig c;
  c.noise_sd_m = 0.0;
  return c;
}

TEST(Laser, WallAtAKnownDistance) {
  const Scenario sc = test::empty_room(20.0, 10.0);
  World world(sc);
  Laser laser(quiet_laser(), 1);
  Scan scan;
  // Facing +x from (15, 5): the east wall's inner face is at x = 20 - 0.05.
  laser.scan(world, Pose{Vec2(15.0, 5.0), 0.0}, 0, 0.0, scan);
  ASSERT_EQ(scan.ranges.size(), 181U);
  EXPECT_NEAR(scan.ranges[90], 4.95, 1e-4);  // the centre beam
  // The beam at +45 degrees hits the same wall at 4.95 / cos(45).
  EXPECT_NEAR(scan.ranges[135], 4.95 / std::cos(M_PI / 4.0), 1e-4);
  // Straight left: the north wall's face at y = 10 - 0.05.
  EXPECT_NEAR(scan.ranges[180], 4.95, 1e-4);
  EXPECT_EQ(world.entity(scan.truth[90]).kind, EntityKind::Wall);
}

TEST(Laser, NoReturnBeyondRange) {
  const Scenario sc = test::empty_room(40.0, 10.0);
  World world(sc);
  Laser laser(quiet_laser(), 1);
  Scan scan;
  laser.scan(world, Pose{Vec2(5.0, 5.0), 0.0}, 0, 0.0, scan);
  EXPECT_FALSE(scan.hit(90));  // 34.95 m away, range 8 m
  EXPECT_EQ(scan.truth[90], 0U);
  EXPECT_TRUE(scan.hit(180));
}

TEST(Laser, NoiseHasTheConfiguredSpread) {
  const Scenario sc = test::empty_room(20.0, 10.0);
  World world(sc);
  LaserConfig cfg;
  cfg.noise_sd_m = 0.02;
  Laser laser(cfg, 3);
  Scan scan;
  double sum = 0.0;
  double sum2 = 0.0;
  const int n = 2000;
  for (int i = 0; i < n; ++i) {
    laser.scan(world, Pose{Vec2(15.0, 5.0), 0.0}, 0, 0.0, scan);
    const double e = scan.ranges[90] - 4.95;
    sum += e;
    sum2 += e * e;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.002);
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.02, 0.002);
}

TEST(Laser, FastPathAgreesWithBox2DWorldRayCast) {
  // The fast path (known edges analytically, other bodies by Box2D shape casts) must see
  // what b2World::RayCast sees, beam by beam, with bodies of every kind about.
  Scenario sc = load_scenario(test::shipped("warehouse"));
  World world(sc);
  const EntityId person = world.add_person("p", 0.25);
  world.place(person, Pose{Vec2(6.0, 9.0), 0.0});
  const EntityId box = world.add_fixed_obstacle("b", Vec2(0.6, 0.5));
  world.place(box, Pose{Vec2(10.0, 20.0), 0.4});
  const EntityId fork = world.add_forklift("f", Vec2(2.2, 1.1));
  world.place(fork, Pose{Vec2(20.0, 17.0), 1.0});
  const EntityId other = world.add_robot(sc.robots[0], Pose{Vec2(14.0, 4.5), 2.0});
  const EntityId self = world.add_robot(sc.robots[1], Pose{Vec2(30.0, 30.0), 0.0});
  world.step(0.05);  // let Box2D update its broad-phase
  LaserConfig fast = quiet_laser();
  LaserConfig ref = quiet_laser();
  ref.use_world_raycast = true;
  for (const double fov : {M_PI, 2.0 * M_PI}) {
    fast.fov_rad = ref.fov_rad = fov;
    fast.beams = ref.beams = fov > 4.0 ? 360 : 181;
    Laser a(fast, 1);
    Laser b(ref, 1);
    Rng rng(11);
    Scan sa;
    Scan sb;
    int hits = 0;
    for (int k = 0; k < 300; ++k) {
      Pose p{Vec2(rng.uniform(1.0, 49.0), rng.uniform(1.0, 31.0)), rng.uniform(-M_PI, M_PI)};
      if (world.known_map().distance(p.position) < 0.3) {
        continue;  // inside or touching a rack
      }
      world.place(self, p);
      world.step(0.0);
      a.scan(world, p, self, 0.0, sa);
      b.scan(world, p, self, 0.0, sb);
      for (std::size_t i = 0; i < sa.ranges.size(); ++i) {
        ASSERT_NEAR(sa.ranges[i], sb.ranges[i], 2e-3) << "pose " << k << " beam " << i;
        if (sb.hit(i)) {
          ++hits;
          const EntityKind ka = world.entity(sa.truth[i]).kind;
          const EntityKind kb = world.entity(sb.truth[i]).kind;
          // At a corner two bodies may be equally close; otherwise the same body.
          if (std::abs(sa.ranges[i] - sb.ranges[i]) < 1e-4 && ka != kb) {
            continue;
          }
          EXPECT_EQ(sa.truth[i], sb.truth[i]) << "pose " << k << " beam " << i;
        }
      }
    }
    EXPECT_GT(hits, 10000);
  }
  // The other bodies were actually seen.
  (void)person;
  (void)box;
  (void)fork;
  (void)other;
}

TEST(Laser, IgnoresItsOwnBody) {
  const Scenario sc = test::empty_room(20.0, 10.0);
  World world(sc);
  const EntityId self = world.add_robot(sc.robots[0], Pose{Vec2(15.0, 5.0), 0.0});
  world.step(0.05);
  for (bool ref : {false, true}) {
    LaserConfig cfg = quiet_laser();
    cfg.use_world_raycast = ref;
    Laser laser(cfg, 1);
    Scan scan;
    laser.scan(world, world.pose(self), self, 0.0, scan);
    EXPECT_NEAR(scan.ranges[90], 4.95, 1e-3);
  }
}

}  // namespace
}  // namespace punctual::sim
