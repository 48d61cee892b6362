#pragma once
/// Global planner: A* on an 8-connected, inflated, cost-aware occupancy grid of the known
/// map, with a dynamic layer of perceived obstacles, and path smoothing.

#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include <punctual/sim/KnownMap.hpp>

namespace punctual::sim {

/// Planner settings.
struct PlannerConfig {
  double resolution_m = 0.1;     ///< cell size, metres
  double radius_m = 0.32;        ///< inflation: cells closer than this to obstacles are lethal
  double cost_distance_m = 0.8;  ///< cells within this of the lethal zone cost more, metres
  double cost_weight = 4.0;      ///< extra cost at the lethal edge (quadratic fall-off)
  double max_segment_m = 5.0;    ///< smoothing: longest straight segment, metres
};

/// A planned path: waypoints from start to goal, metres.
using Path = std::vector<Vec2>;

/// Length of a path, metres.
double path_length(const Path& path);

/// A* planner on the known map plus a dynamic layer. Not thread-safe (scratch buffers).
class GridPlanner {
 public:
  /// @param map the known map; must outlive the planner
  GridPlanner(const KnownMap& map, const Vec2& bounds_min, const Vec2& bounds_max,
              const PlannerConfig& config);

  /// Plans from `start` to `goal`, avoiding the known map and discs of `radius_m` (plus the
  /// inflation) around each of `dynamic_points`. nullopt when the goal cannot be reached.
  std::optional<Path> plan(const Vec2& start, const Vec2& goal,
                           const std::vector<Vec2>& dynamic_points = {},
                           double dynamic_radius_m = 0.0);

  /// True when `p` is in the static lethal zone (or off the grid).
  bool lethal(const Vec2& p) const;
  /// True when the straight segment a-b stays out of the lethal zone of the known map and
  /// of the last plan's dynamic layer.
  bool segment_free(const Vec2& a, const Vec2& b) const;
  /// Labels of the connected regions of the known map's free cells (no dynamic layer), one
  /// per cell; -1 for lethal cells. plan() finds a path between two cells of one label only.
  std::vector<int> static_regions() const;
  /// The label in `regions` (from static_regions()) of the cell of `p`; -1 when lethal or off
  /// the grid.
  int region_of(const std::vector<int>& regions, const Vec2& p) const;
  /// Cells expanded by the last plan().
  std::size_t last_expansions() const { return expansions_; }
  /// The grid.
  const GridGeometry& grid() const { return grid_; }
  /// The settings.
  const PlannerConfig& config() const { return config_; }

 private:
  float cell_cost(int i) const;  // < 0: lethal
  bool line_ok(const Vec2& a, const Vec2& b, float max_cost) const;
  void stamp_dynamic(const std::vector<Vec2>& points, double radius_m);
  void clear_dynamic();
  int escape(int start) const;

  PlannerConfig config_;
  GridGeometry grid_;
  std::vector<float> static_cost_;   // < 0 lethal
  std::vector<std::uint8_t> dynamic_;  // 0 free, 1 halo, 2 lethal
  std::vector<int> dynamic_touched_;
  /// One cell's search state, together so that a neighbour costs one cache line, not three.
  struct SearchNode {
    float g = 0.0F;              ///< cost from the start (valid when stamp is this search's)
    int parent = -1;             ///< previous cell on the best way found
    std::uint32_t stamp = 0;     ///< search generation that last touched the cell
  };
  std::vector<SearchNode> nodes_;
  /// The search's open list (a binary min-heap of (f, cell)), kept between plans so that a
  /// search does not allocate it again.
  std::vector<std::pair<float, int>> open_;
  std::uint32_t generation_ = 0;
  std::size_t expansions_ = 0;
};

}  // namespace punctual::sim
