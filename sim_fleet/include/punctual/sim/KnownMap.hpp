#pragma once
/// The known map: walls and shelves as rectangles, their edges as segments (for the
/// laser's fast path) and a distance field (for perception and the planner).

#include <cstdint>
#include <vector>

#include <punctual/sim/Geometry.hpp>

namespace punctual::sim {

/// Identifies a simulated body; 0 means "nothing".
using EntityId = std::uint32_t;

/// What a body is (ground truth, never seen by perception).
enum class EntityKind : std::uint8_t { None, Wall, Shelf, FixedUnknown, Person, Forklift, Robot };

/// "none" / "wall" / "shelf" / "fixed_unknown" / "person" / "forklift" / "robot".
const char* to_string(EntityKind kind);

/// An edge of a known rectangle, facing outwards.
struct Segment {
  Vec2 a = Vec2::Zero();       ///< metres
  Vec2 b = Vec2::Zero();       ///< metres
  Vec2 normal = Vec2::Zero();  ///< outward unit normal
  EntityId entity = 0;         ///< the wall or shelf it belongs to
};

/// A rectangle of the known map with its entity.
struct KnownShape {
  OrientedRect rect;
  EntityId entity = 0;
};

/// A regular grid over a rectangle of the map.
struct GridGeometry {
  Vec2 origin = Vec2::Zero();  ///< lower-left corner, metres
  double resolution_m = 0.1;   ///< cell size, metres
  int width = 0;               ///< cells along x
  int height = 0;              ///< cells along y

  /// Cell index of `p`, or -1 outside.
  int index(const Vec2& p) const {
    const int cx = static_cast<int>(std::floor((p.x() - origin.x()) / resolution_m));
    const int cy = static_cast<int>(std::floor((p.y() - origin.y()) / resolution_m));
    if (cx < 0 || cy < 0 || cx >= width || cy >= height) {
      return -1;
    }
    return cy * width + cx;
  }
  /// Centre of cell (cx, cy), metres.
  Vec2 center(int cx, int cy) const {
    return origin + Vec2((cx + 0.5) * resolution_m, (cy + 0.5) * resolution_m);
  }
  /// Number of cells.
  std::size_t size() const { return static_cast<std::size_t>(width) * static_cast<std::size_t>(height); }
};

/// The known geometry, queried by the laser, perception and the planner.
class KnownMap {
 public:
  /// @param shapes the walls and shelves
  /// @param bounds_min, bounds_max the map's extent, metres (a margin is added)
  /// @param resolution_m distance-field cell size, metres; > 0
  KnownMap(std::vector<KnownShape> shapes, const Vec2& bounds_min, const Vec2& bounds_max,
           double resolution_m);

  /// Distance from `p` to the nearest known geometry, metres (0 inside it or off the grid).
  /// Accurate to about half a cell.
  double distance(const Vec2& p) const {
    const int i = grid_.index(p);
    return i < 0 ? 0.0 : static_cast<double>(distance_[static_cast<std::size_t>(i)]);
  }
  /// Exact distance from `p` to the nearest known rectangle, metres (slow: for tests).
  double exact_distance(const Vec2& p) const;
  /// Outward-facing edges of every known rectangle.
  const std::vector<Segment>& segments() const { return segments_; }
  /// The rectangles.
  const std::vector<KnownShape>& shapes() const { return shapes_; }
  /// The distance field's grid.
  const GridGeometry& grid() const { return grid_; }

 private:
  std::vector<KnownShape> shapes_;
  std::vector<Segment> segments_;
  GridGeometry grid_;
  std::vector<float> distance_;
};

/// Squared Euclidean distance transform of a binary grid (Felzenszwalb and Huttenlocher):
/// for each cell, the squared distance in cells to the nearest cell with occupied != 0.
std::vector<float> squared_distance_transform(const std::vector<std::uint8_t>& occupied, int width,
                                              int height);

}  // namespace punctual::sim
