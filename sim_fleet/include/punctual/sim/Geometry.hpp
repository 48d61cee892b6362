#pragma once
/// Small planar geometry helpers. Units: metres and radians; angles counter-clockwise
/// from the map's x axis.

#include <array>
#include <cmath>

#include <Eigen/Core>

namespace punctual::sim {

/// A point or vector in the map frame, metres.
using Vec2 = Eigen::Vector2d;

/// z component of the cross product of two planar vectors.
inline double cross2(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

/// Unit vector at angle `a`, radians.
inline Vec2 unit(double a) { return Vec2(std::cos(a), std::sin(a)); }

/// `a` wrapped to [-pi, pi), radians.
inline double wrap_angle(double a) {
  a = std::fmod(a + M_PI, 2.0 * M_PI);
  if (a < 0.0) {
    a += 2.0 * M_PI;
  }
  return a - M_PI;
}

/// A position and heading in the map frame.
struct Pose {
  Vec2 position = Vec2::Zero();  ///< metres
  double heading_rad = 0.0;      ///< radians
};

/// A rectangle of size `size_m` centred on `center`, rotated by `yaw_rad`.
struct OrientedRect {
  Vec2 center = Vec2::Zero();  ///< metres
  Vec2 size_m = Vec2(1.0, 1.0);  ///< full extent along its own x and y, metres
  double yaw_rad = 0.0;        ///< radians

  /// The four corners, counter-clockwise, metres.
  std::array<Vec2, 4> corners() const {
    const Vec2 ux = unit(yaw_rad) * (0.5 * size_m.x());
    const Vec2 uy = unit(yaw_rad + 0.5 * M_PI) * (0.5 * size_m.y());
    return {center - ux - uy, center + ux - uy, center + ux + uy, center - ux + uy};
  }
  /// True when `p` lies inside (or on) the rectangle.
  bool contains(const Vec2& p) const {
    const Vec2 d = p - center;
    const double c = std::cos(yaw_rad);
    const double s = std::sin(yaw_rad);
    const double lx = c * d.x() + s * d.y();
    const double ly = -s * d.x() + c * d.y();
    return std::abs(lx) <= 0.5 * size_m.x() && std::abs(ly) <= 0.5 * size_m.y();
  }
  /// Radius of the circumscribed circle, metres.
  double bounding_radius() const { return 0.5 * size_m.norm(); }
};

/// Distance from `p` to the segment [a, b], metres.
inline double point_segment_distance(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double len2 = ab.squaredNorm();
  double t = len2 > 0.0 ? (p - a).dot(ab) / len2 : 0.0;
  t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
  return (p - (a + t * ab)).norm();
}

}  // namespace punctual::sim
