#pragma once
// Small worlds built in code for the simulation tests.

#include <string>

#include <punctual/sim/Scenario.hpp>

namespace punctual::sim::test {

/// An empty room of `w` x `h` metres with walls 0.1 m thick along its sides and one robot
/// at `home` (heading +x). No noise unless asked for.
inline Scenario empty_room(double w = 20.0, double h = 10.0, Vec2 home = Vec2(2.0, 5.0)) {
  Scenario sc;
  sc.name = "test-room";
  sc.source = "<test>";
  sc.environment = "test-room";
  sc.bounds_min = Vec2(0, 0);
  sc.bounds_max = Vec2(w, h);
  auto wall = [&](Vec2 a, Vec2 b) {
    KnownRect r;
    r.rect.center = 0.5 * (a + b);
    r.rect.size_m = Vec2((b - a).norm() + 0.1, 0.1);
    r.rect.yaw_rad = std::atan2(b.y() - a.y(), b.x() - a.x());
    sc.walls.push_back(r);
  };
  wall(Vec2(0, 0), Vec2(w, 0));
  wall(Vec2(w, 0), Vec2(w, h));
  wall(Vec2(w, h), Vec2(0, h));
  wall(Vec2(0, h), Vec2(0, 0));
  sc.stations.push_back(StationDef{"home", home, 0.0});
  sc.stations.push_back(StationDef{"goal", Vec2(w - 2.0, h / 2.0), 0.0});
  RobotDef r;
  r.name = "r1";
  r.home = "home";
  r.noise = DriveNoise{0.0, 1.0, 0.0, 0.0};
  r.laser.noise_sd_m = 0.0;
  sc.robots.push_back(r);
  sc.tasks.routes.push_back(RouteDef{"home", "goal", 1.0});
  sc.tasks.deadline.kind = DeadlinePolicy::Kind::Fixed;
  sc.tasks.deadline.value_s = 100.0;
  return sc;
}

/// Path of a shipped scenario file.
inline std::string shipped(const std::string& name) {
  return std::string(PUNCTUAL_SIM_TEST_SCENARIOS) + "/" + name + ".yaml";
}

}  // namespace punctual::sim::test
