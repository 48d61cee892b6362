#pragma once
/// Laser range finder. Known geometry (walls, shelves) is cast analytically against the
/// known map's outward edges, beam by beam over each edge's angular span (a 1-D depth
/// buffer); every other body (unknown obstacles, people, forklifts, robots) is found with
/// a Box2D AABB query and cast with Box2D's own shape ray casts, only for the beams its
/// bounding circle covers. `LaserConfig::use_world_raycast` casts every beam with
/// b2World::RayCast instead (the slow reference the fast path is tested against).

#include <cstdint>
#include <vector>

#include <punctual/sim/Random.hpp>
#include <punctual/sim/World.hpp>

namespace punctual::sim {

/// One scan. Beam i points at heading + angle_min + i * angle_step.
struct Scan {
  double time_s = 0.0;          ///< simulation time, seconds
  Pose sensor;                  ///< sensor pose in the map frame
  double angle_min_rad = 0.0;   ///< first beam, relative to the heading, radians
  double angle_step_rad = 0.0;  ///< radians
  double range_max_m = 8.0;     ///< no return reads as range_max_m, metres
  std::vector<float> ranges;    ///< metres
  std::vector<EntityId> truth;  ///< what each beam hit (ground truth, for measuring only)

  /// True when beam i returned.
  bool hit(std::size_t i) const { return static_cast<double>(ranges[i]) < range_max_m; }
  /// Angle of beam i in the map frame, radians.
  double beam_angle(std::size_t i) const {
    return sensor.heading_rad + angle_min_rad + angle_step_rad * static_cast<double>(i);
  }
  /// Hit point of beam i in the map frame, metres.
  Vec2 point(std::size_t i) const {
    return sensor.position + static_cast<double>(ranges[i]) * unit(beam_angle(i));
  }
};

/// A laser range finder mounted at a robot's centre.
class Laser {
 public:
  /// @param seed seeds the range noise
  Laser(const LaserConfig& config, std::uint64_t seed);

  /// Scans from `sensor` at time `t_s`, ignoring the body of entity `self` (0: none).
  void scan(const World& world, const Pose& sensor, EntityId self, double t_s, Scan& out);
  /// The settings.
  const LaserConfig& config() const { return config_; }
  /// Replaces the range-noise stream with one seeded by `seed`.
  void reseed(std::uint64_t seed) { rng_ = Rng(seed); }

 private:
  void cast_known(const KnownMap& map, const Pose& sensor, Scan& out);
  void cast_bodies(const World& world, const Pose& sensor, EntityId self, Scan& out);
  void cast_world(const World& world, const Pose& sensor, EntityId self, Scan& out);
  template <typename F>
  void for_beams_in(double lo, double span, F&& f) const;

  LaserConfig config_;
  Rng rng_;
  double angle_min_ = 0.0;
  double step_ = 0.0;
  std::vector<double> cos_;  // beam directions in the sensor frame
  std::vector<double> sin_;
  std::vector<double> best_;
};

}  // namespace punctual::sim
