#include <punctual/core/Matching.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace punctual {

namespace {

bool finite_point(const Point& p) { return std::isfinite(p.x_m) && std::isfinite(p.y_m); }

double distance(const Point& a, const Point& b) { return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m); }

}  // namespace

bool station_matches(const Station& query, const Station& candidate, const MatchingRule& rule) {
  if (!query.name.empty() && !candidate.name.empty()) {
    return query.name == candidate.name;
  }
  // A name on one side at most: coordinates decide, and a name-only station has none.
  if (!query.has_position || !candidate.has_position) return false;
  return distance(query.position, candidate.position) <= rule.tolerance_m;
}

bool route_matches(const RouteKey& query, const RouteKey& candidate, const MatchingRule& rule) {
  return query.environment == candidate.environment &&
         query.obstacle_signature == candidate.obstacle_signature &&
         station_matches(query.home, candidate.home, rule) &&
         station_matches(query.goal, candidate.goal, rule);
}

bool auxiliary_matches(const RouteKey& query, const AuxiliaryRecord& candidate,
                       const MatchingRule& rule) {
  return query.environment == candidate.environment &&
         station_matches(query.home, candidate.home, rule) &&
         station_matches(query.goal, candidate.goal, rule);
}

std::string obstacle_signature(std::vector<Point> obstacles, double quantum_m) {
  if (!(quantum_m > 0.0) || !std::isfinite(quantum_m)) {
    throw std::invalid_argument("obstacle_signature: quantum_m must be finite and > 0");
  }
  std::vector<std::pair<std::int64_t, std::int64_t>> cells;
  cells.reserve(obstacles.size());
  for (const Point& p : obstacles) {
    if (!finite_point(p)) {
      throw std::invalid_argument("obstacle_signature: obstacle position is not finite");
    }
    cells.emplace_back(static_cast<std::int64_t>(std::llround(p.x_m / quantum_m)),
                       static_cast<std::int64_t>(std::llround(p.y_m / quantum_m)));
  }
  std::sort(cells.begin(), cells.end());
  std::uint64_t hash = 1469598103934665603ULL;  // FNV-1a 64 offset basis
  auto mix = [&hash](std::int64_t v) {
    auto u = static_cast<std::uint64_t>(v);
    for (int i = 0; i < 8; ++i) {
      hash ^= (u >> (8 * i)) & 0xFFU;
      hash *= 1099511628211ULL;
    }
  };
  mix(static_cast<std::int64_t>(cells.size()));
  for (const auto& c : cells) {
    mix(c.first);
    mix(c.second);
  }
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(hash));
  return std::string(text);
}

void validate_station(const Station& station, const char* field) {
  if (!station.has_position) {
    if (station.name.empty()) {
      throw std::invalid_argument(std::string(field) + ": needs a name or coordinates");
    }
    return;
  }
  if (!finite_point(station.position)) {
    throw std::invalid_argument(std::string(field) + ": coordinates must be finite");
  }
}

void validate_rule(const MatchingRule& rule) {
  if (!std::isfinite(rule.tolerance_m) || !(rule.tolerance_m > 0.0)) {
    throw std::invalid_argument("matching.tolerance_m must be finite and > 0");
  }
}

}  // namespace punctual
