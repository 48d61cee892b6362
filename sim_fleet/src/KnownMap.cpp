#include <punctual/sim/KnownMap.hpp>

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace punctual::sim {

const char* to_string(EntityKind kind) {
  switch (kind) {
    case EntityKind::None: return "none";
    case EntityKind::Wall: return "wall";
    case EntityKind::Shelf: return "shelf";
    case EntityKind::FixedUnknown: return "fixed_unknown";
    case EntityKind::Person: return "person";
    case EntityKind::Forklift: return "forklift";
    case EntityKind::Robot: return "robot";
  }
  return "none";
}

namespace {

/// One-dimensional squared distance transform of f (in place into d).
void dt_1d(const float* f, float* d, int n, std::vector<int>& v, std::vector<float>& z) {
  constexpr float kInf = std::numeric_limits<float>::infinity();
  int k = 0;
  v[0] = 0;
  z[0] = -kInf;
  z[1] = kInf;
  for (int q = 1; q < n; ++q) {
    if (f[q] == kInf) {
      continue;
    }
    if (f[v[static_cast<std::size_t>(k)]] == kInf) {
      v[static_cast<std::size_t>(k)] = q;
      continue;
    }
    float s = 0.0F;
    while (true) {
      const int p = v[static_cast<std::size_t>(k)];
      s = ((f[q] + static_cast<float>(q * q)) - (f[p] + static_cast<float>(p * p))) /
          static_cast<float>(2 * q - 2 * p);
      if (s <= z[static_cast<std::size_t>(k)] && k > 0) {
        --k;
        continue;
      }
      break;
    }
    ++k;
    v[static_cast<std::size_t>(k)] = q;
    z[static_cast<std::size_t>(k)] = s;
    z[static_cast<std::size_t>(k) + 1] = kInf;
  }
  if (f[v[0]] == kInf) {
    std::fill(d, d + n, kInf);
    return;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[static_cast<std::size_t>(k) + 1] < static_cast<float>(q)) {
      ++k;
    }
    const int p = v[static_cast<std::size_t>(k)];
    d[q] = static_cast<float>((q - p) * (q - p)) + f[p];
  }
}

}  // namespace

std::vector<float> squared_distance_transform(const std::vector<std::uint8_t>& occupied, int width,
                                              int height) {
  constexpr float kInf = std::numeric_limits<float>::infinity();
  const auto w = static_cast<std::size_t>(width);
  const auto h = static_cast<std::size_t>(height);
  std::vector<float> grid(w * h);
  for (std::size_t i = 0; i < grid.size(); ++i) {
    grid[i] = occupied[i] != 0 ? 0.0F : kInf;
  }
  const std::size_t n = std::max(w, h);
  std::vector<float> f(n);
  std::vector<float> d(n);
  std::vector<int> v(n);
  std::vector<float> z(n + 1);
  // Columns.
  for (std::size_t x = 0; x < w; ++x) {
    for (std::size_t y = 0; y < h; ++y) {
      f[y] = grid[y * w + x];
    }
    dt_1d(f.data(), d.data(), height, v, z);
    for (std::size_t y = 0; y < h; ++y) {
      grid[y * w + x] = d[y];
    }
  }
  // Rows.
  for (std::size_t y = 0; y < h; ++y) {
    dt_1d(&grid[y * w], d.data(), width, v, z);
    std::copy(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(w), grid.begin() + static_cast<std::ptrdiff_t>(y * w));
  }
  return grid;
}

KnownMap::KnownMap(std::vector<KnownShape> shapes, const Vec2& bounds_min, const Vec2& bounds_max,
                   double resolution_m)
    : shapes_(std::move(shapes)) {
  if (!(resolution_m > 0.0)) {
    throw std::invalid_argument("KnownMap: resolution_m must be > 0");
  }
  for (const auto& s : shapes_) {
    const auto c = s.rect.corners();
    for (std::size_t i = 0; i < 4; ++i) {
      Segment seg;
      seg.a = c[i];
      seg.b = c[(i + 1) % 4];
      const Vec2 e = seg.b - seg.a;
      // Corners run counter-clockwise: the outward normal is the edge turned clockwise.
      seg.normal = Vec2(e.y(), -e.x()).normalized();
      seg.entity = s.entity;
      segments_.push_back(seg);
    }
  }
  const double margin = 1.0;
  grid_.origin = bounds_min - Vec2(margin, margin);
  grid_.resolution_m = resolution_m;
  const Vec2 extent = bounds_max - bounds_min + Vec2(2 * margin, 2 * margin);
  grid_.width = static_cast<int>(std::ceil(extent.x() / resolution_m));
  grid_.height = static_cast<int>(std::ceil(extent.y() / resolution_m));
  std::vector<std::uint8_t> occupied(grid_.size(), 0);
  for (const auto& s : shapes_) {
    const double r = s.rect.bounding_radius();
    // Clipped to the grid before the conversion to int: a rectangle far larger than the map
    // (a wall to 1e52 m) covers the cells it crosses, and no cell index overflows.
    const auto cell = [](double index, int last) {
      if (!(index > 0.0)) return 0;
      return index >= last ? last : static_cast<int>(index);
    };
    const double ox = grid_.origin.x(), oy = grid_.origin.y(), cx = s.rect.center.x(),
                 cy = s.rect.center.y();
    const int x0 = cell(std::floor((cx - r - ox) / resolution_m), grid_.width - 1);
    const int x1 = cell(std::ceil((cx + r - ox) / resolution_m), grid_.width - 1);
    const int y0 = cell(std::floor((cy - r - oy) / resolution_m), grid_.height - 1);
    const int y1 = cell(std::ceil((cy + r - oy) / resolution_m), grid_.height - 1);
    // A cell is occupied when its centre is inside, or the rectangle is thinner than a cell
    // and crosses it (thin walls must not fall between cell centres).
    OrientedRect grown = s.rect;
    grown.size_m += Vec2(std::max(0.0, resolution_m - s.rect.size_m.x()),
                         std::max(0.0, resolution_m - s.rect.size_m.y()));
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        if (grown.contains(grid_.center(x, y))) {
          occupied[static_cast<std::size_t>(y) * static_cast<std::size_t>(grid_.width) + static_cast<std::size_t>(x)] = 1;
        }
      }
    }
  }
  const std::vector<float> d2 = squared_distance_transform(occupied, grid_.width, grid_.height);
  distance_.resize(d2.size());
  const auto half = static_cast<float>(0.5 * resolution_m);
  const auto res = static_cast<float>(resolution_m);
  for (std::size_t i = 0; i < d2.size(); ++i) {
    // Centre-to-centre distance overstates the distance to the boundary by about half a cell.
    distance_[i] = d2[i] == 0.0F ? 0.0F : std::max(0.0F, std::sqrt(d2[i]) * res - half);
  }
}

double KnownMap::exact_distance(const Vec2& p) const {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& s : shapes_) {
    if (s.rect.contains(p)) {
      return 0.0;
    }
  }
  for (const auto& seg : segments_) {
    best = std::min(best, point_segment_distance(p, seg.a, seg.b));
  }
  return best;
}

}  // namespace punctual::sim
