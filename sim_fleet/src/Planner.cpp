#include <punctual/sim/Planner.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <functional>
#include <stdexcept>

namespace punctual::sim {

double path_length(const Path& path) {
  double len = 0.0;
  for (std::size_t i = 1; i < path.size(); ++i) {
    len += (path[i] - path[i - 1]).norm();
  }
  return len;
}

GridPlanner::GridPlanner(const KnownMap& map, const Vec2& bounds_min, const Vec2& bounds_max,
                         const PlannerConfig& config)
    : config_(config) {
  if (!(config.resolution_m > 0.0) || !(config.radius_m >= 0.0)) {
    throw std::invalid_argument("GridPlanner: resolution_m must be > 0 and radius_m >= 0");
  }
  grid_.origin = bounds_min;
  grid_.resolution_m = config.resolution_m;
  grid_.width = static_cast<int>(std::ceil((bounds_max.x() - bounds_min.x()) / config.resolution_m));
  grid_.height = static_cast<int>(std::ceil((bounds_max.y() - bounds_min.y()) / config.resolution_m));
  static_cost_.resize(grid_.size());
  for (int y = 0; y < grid_.height; ++y) {
    for (int x = 0; x < grid_.width; ++x) {
      const double d = map.distance(grid_.center(x, y));
      float c = -1.0F;
      if (d >= config.radius_m) {
        const double over = d - config.radius_m;
        double extra = 0.0;
        if (config.cost_distance_m > 0.0 && over < config.cost_distance_m) {
          const double f = (config.cost_distance_m - over) / config.cost_distance_m;
          extra = config.cost_weight * f * f;
        }
        c = static_cast<float>(1.0 + extra);
      }
      static_cost_[static_cast<std::size_t>(y * grid_.width + x)] = c;
    }
  }
  dynamic_.assign(grid_.size(), 0);
  nodes_.assign(grid_.size(), SearchNode{});
}

float GridPlanner::cell_cost(int i) const {
  const auto u = static_cast<std::size_t>(i);
  const float c = static_cost_[u];
  if (c < 0.0F || dynamic_[u] == 2) {
    return -1.0F;
  }
  return dynamic_[u] == 1 ? c + static_cast<float>(config_.cost_weight) : c;
}

bool GridPlanner::lethal(const Vec2& p) const {
  const int i = grid_.index(p);
  return i < 0 || static_cost_[static_cast<std::size_t>(i)] < 0.0F;
}

void GridPlanner::clear_dynamic() {
  for (int i : dynamic_touched_) {
    dynamic_[static_cast<std::size_t>(i)] = 0;
  }
  dynamic_touched_.clear();
}

void GridPlanner::stamp_dynamic(const std::vector<Vec2>& points, double radius_m) {
  clear_dynamic();
  const double lethal_r = radius_m + config_.radius_m;
  const double halo_r = lethal_r + 0.3;
  const double res = grid_.resolution_m;
  const int reach = static_cast<int>(std::ceil(halo_r / res));
  for (const Vec2& p : points) {
    const int cx = static_cast<int>(std::floor((p.x() - grid_.origin.x()) / res));
    const int cy = static_cast<int>(std::floor((p.y() - grid_.origin.y()) / res));
    for (int y = std::max(0, cy - reach); y <= std::min(grid_.height - 1, cy + reach); ++y) {
      for (int x = std::max(0, cx - reach); x <= std::min(grid_.width - 1, cx + reach); ++x) {
        const double d = (grid_.center(x, y) - p).norm();
        std::uint8_t v = 0;
        if (d <= lethal_r) {
          v = 2;
        } else if (d <= halo_r) {
          v = 1;
        }
        if (v == 0) {
          continue;
        }
        const int i = y * grid_.width + x;
        auto& cell = dynamic_[static_cast<std::size_t>(i)];
        if (cell == 0) {
          dynamic_touched_.push_back(i);
        }
        cell = std::max(cell, v);
      }
    }
  }
}

int GridPlanner::escape(int start) const {
  // Breadth-first search for the nearest cell that is not lethal (the robot may stand in
  // the inflation zone after an avoidance manoeuvre). Bounded to about 2 m.
  const int limit = static_cast<int>(std::ceil(2.0 / grid_.resolution_m));
  std::vector<int> frontier{start};
  std::vector<std::uint8_t> seen(grid_.size(), 0);
  seen[static_cast<std::size_t>(start)] = 1;
  const int sx = start % grid_.width;
  const int sy = start / grid_.width;
  for (std::size_t k = 0; k < frontier.size(); ++k) {
    const int i = frontier[k];
    if (cell_cost(i) >= 0.0F) {
      return i;
    }
    const int x = i % grid_.width;
    const int y = i / grid_.width;
    const int nx[4] = {x + 1, x - 1, x, x};
    const int ny[4] = {y, y, y + 1, y - 1};
    for (int d = 0; d < 4; ++d) {
      if (nx[d] < 0 || ny[d] < 0 || nx[d] >= grid_.width || ny[d] >= grid_.height ||
          std::abs(nx[d] - sx) > limit || std::abs(ny[d] - sy) > limit) {
        continue;
      }
      const int j = ny[d] * grid_.width + nx[d];
      if (seen[static_cast<std::size_t>(j)] == 0) {
        seen[static_cast<std::size_t>(j)] = 1;
        frontier.push_back(j);
      }
    }
  }
  return -1;
}

std::vector<int> GridPlanner::static_regions() const {
  // Without corner cutting, a diagonal step needs both of its side cells free, so 4-connected
  // regions are what A* can join.
  std::vector<int> label(grid_.size(), -1);
  std::vector<int> frontier;
  int next = 0;
  for (std::size_t seed = 0; seed < grid_.size(); ++seed) {
    if (label[seed] >= 0 || static_cost_[seed] < 0.0F) {
      continue;
    }
    label[seed] = next;
    frontier.assign(1, static_cast<int>(seed));
    while (!frontier.empty()) {
      const int i = frontier.back();
      frontier.pop_back();
      const int x = i % grid_.width;
      const int y = i / grid_.width;
      const int nx[4] = {x + 1, x - 1, x, x};
      const int ny[4] = {y, y, y + 1, y - 1};
      for (int d = 0; d < 4; ++d) {
        if (nx[d] < 0 || ny[d] < 0 || nx[d] >= grid_.width || ny[d] >= grid_.height) {
          continue;
        }
        const auto j = static_cast<std::size_t>(ny[d] * grid_.width + nx[d]);
        if (label[j] < 0 && static_cost_[j] >= 0.0F) {
          label[j] = next;
          frontier.push_back(static_cast<int>(j));
        }
      }
    }
    ++next;
  }
  return label;
}

int GridPlanner::region_of(const std::vector<int>& regions, const Vec2& p) const {
  const int i = grid_.index(p);
  return i < 0 || static_cast<std::size_t>(i) >= regions.size() ? -1
                                                                 : regions[static_cast<std::size_t>(i)];
}

bool GridPlanner::line_ok(const Vec2& a, const Vec2& b, float max_cost) const {
  const double len = (b - a).norm();
  const int steps = std::max(1, static_cast<int>(std::ceil(len / (0.5 * grid_.resolution_m))));
  for (int k = 0; k <= steps; ++k) {
    const Vec2 p = a + (b - a) * (static_cast<double>(k) / steps);
    const int i = grid_.index(p);
    if (i < 0) {
      return false;
    }
    const float c = cell_cost(i);
    if (c < 0.0F || c > max_cost) {
      return false;
    }
  }
  return true;
}

bool GridPlanner::segment_free(const Vec2& a, const Vec2& b) const {
  return line_ok(a, b, std::numeric_limits<float>::max());
}

std::optional<Path> GridPlanner::plan(const Vec2& start, const Vec2& goal,
                                      const std::vector<Vec2>& dynamic_points,
                                      double dynamic_radius_m) {
  expansions_ = 0;
  stamp_dynamic(dynamic_points, dynamic_radius_m);
  const int s_raw = grid_.index(start);
  const int goal_i = grid_.index(goal);
  if (s_raw < 0 || goal_i < 0 || cell_cost(goal_i) < 0.0F) {
    return std::nullopt;
  }
  const int start_i = escape(s_raw);
  if (start_i < 0) {
    return std::nullopt;
  }
  if (++generation_ == 0) {
    for (SearchNode& n : nodes_) n.stamp = 0U;
    generation_ = 1;
  }
  const int w = grid_.width;
  const int gx = goal_i % w;
  const int gy = goal_i / w;
  auto heuristic = [&](int i) {
    const int dx = std::abs(i % w - gx);
    const int dy = std::abs(i / w - gy);
    const int mn = std::min(dx, dy);
    const int mx = std::max(dx, dy);
    return static_cast<float>((mx - mn) + 1.41421356 * mn);
  };
  // A min-heap on f, as std::priority_queue<Entry, std::vector<Entry>, std::greater<>> keeps
  // it, in a vector that keeps its capacity between plans.
  std::vector<std::pair<float, int>>& open = open_;
  open.clear();
  const std::greater<> later;
  auto push = [&](float f, int i) {
    open.emplace_back(f, i);
    std::push_heap(open.begin(), open.end(), later);
  };
  auto touch = [&](int i) {
    const auto u = static_cast<std::size_t>(i);
    SearchNode& n = nodes_[u];
    if (n.stamp != generation_) {
      n.stamp = generation_;
      n.g = std::numeric_limits<float>::infinity();
      n.parent = -1;
    }
  };
  touch(start_i);
  nodes_[static_cast<std::size_t>(start_i)].g = 0.0F;
  push(heuristic(start_i), start_i);
  static constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
  static constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};
  static constexpr float kLen[8] = {1, 1, 1, 1, 1.41421356F, 1.41421356F, 1.41421356F, 1.41421356F};
  bool found = false;
  while (!open.empty()) {
    std::pop_heap(open.begin(), open.end(), later);
    const auto [f, i] = open.back();
    open.pop_back();
    const auto ui = static_cast<std::size_t>(i);
    const float gi = nodes_[ui].g;
    if (f > gi + heuristic(i) + 1e-4F) {
      continue;  // stale entry
    }
    ++expansions_;
    if (i == goal_i) {
      found = true;
      break;
    }
    const int x = i % w;
    const int y = i / w;
    const float ci = cell_cost(i);
    for (int d = 0; d < 8; ++d) {
      const int nx = x + kDx[d];
      const int ny = y + kDy[d];
      if (nx < 0 || ny < 0 || nx >= w || ny >= grid_.height) {
        continue;
      }
      const int j = ny * w + nx;
      const float cj = cell_cost(j);
      if (cj < 0.0F) {
        continue;
      }
      if (d >= 4 && (cell_cost(y * w + nx) < 0.0F || cell_cost(ny * w + x) < 0.0F)) {
        continue;  // no corner cutting
      }
      touch(j);
      const float ng = gi + kLen[d] * 0.5F * (std::max(ci, 1.0F) + cj);
      const auto uj = static_cast<std::size_t>(j);
      SearchNode& nj = nodes_[uj];
      if (ng < nj.g) {
        nj.g = ng;
        nj.parent = i;
        push(ng + heuristic(j), j);
      }
    }
  }
  if (!found) {
    return std::nullopt;
  }
  std::vector<int> cells;
  for (int i = goal_i; i >= 0; i = nodes_[static_cast<std::size_t>(i)].parent) {
    cells.push_back(i);
    if (i == start_i) {
      break;
    }
  }
  std::reverse(cells.begin(), cells.end());
  std::vector<Vec2> raw;
  raw.reserve(cells.size() + 2);
  raw.push_back(start);
  const bool escaped = s_raw != start_i;
  if (escaped) {
    raw.push_back(grid_.center(start_i % w, start_i / w));
  }
  for (std::size_t k = 1; k + 1 < cells.size(); ++k) {
    raw.push_back(grid_.center(cells[k] % w, cells[k] / w));
  }
  raw.push_back(goal);
  std::vector<float> raw_cost(raw.size(), 1.0F);
  for (std::size_t k = 0; k < raw.size(); ++k) {
    const int i = grid_.index(raw[k]);
    raw_cost[k] = i < 0 ? 1.0F : std::max(1.0F, cell_cost(i));
  }
  // Smoothing: from each anchor, reach as far along the raw path as a straight line allows
  // without entering the lethal zone or cells dearer than those the raw path crossed.
  Path out{raw.front()};
  std::size_t anchor = 0;
  const double max_seg = config_.max_segment_m;
  if (escaped && raw.size() > 2) {
    out.push_back(raw[1]);  // leave the inflation zone first, the way the search did
    anchor = 1;
  }
  while (anchor + 1 < raw.size()) {
    std::size_t best = anchor + 1;
    float max_cost = std::max(raw_cost[anchor], raw_cost[best]);
    for (std::size_t j = anchor + 2; j < raw.size(); ++j) {
      if ((raw[j] - raw[anchor]).norm() > max_seg) {
        break;
      }
      max_cost = std::max(max_cost, raw_cost[j]);
      if (!line_ok(raw[anchor], raw[j], max_cost + 1e-3F)) {
        break;
      }
      best = j;
    }
    out.push_back(raw[best]);
    anchor = best;
  }
  return out;
}

}  // namespace punctual::sim
