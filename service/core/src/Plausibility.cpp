#include <punctual/core/Plausibility.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <utility>

namespace punctual {

namespace {

// "must be finite" only for NaN and infinities; a finite value out of range is told so.
std::optional<std::string> range(double value, double low, double high, const char* unit) {
  if (!std::isfinite(value)) return "must be finite, got " + format_number(value);
  if (value < low) {
    return "must be >= " + format_number(low) + " " + unit + ", got " + format_number(value);
  }
  if (value > high) {
    return "must be <= " + format_number(high) + " " + unit + ", got " + format_number(value);
  }
  return std::nullopt;
}

void bound(double value, double ceiling, const std::string& field) {
  if (!std::isfinite(value) || !(value > 0.0) || value > ceiling) {
    throw std::invalid_argument(field + ": must be > 0 and <= " + format_number(ceiling) +
                                ", got " + format_number(value));
  }
}

}  // namespace

std::string format_number(double value) {
  char buffer[64];
  // Whole numbers below 1e7 in full ("1000000"); otherwise the shortest text that reads
  // back exactly, or 6 significant digits when that is longer than 12 characters.
  if (std::isfinite(value) && std::fabs(value) < 1e7 && value == std::trunc(value)) {
    std::snprintf(buffer, sizeof buffer, "%.0f", value);
    return buffer;
  }
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(buffer, sizeof buffer, "%.*g", precision, value);
    if (!std::isfinite(value) || std::strtod(buffer, nullptr) == value) break;
  }
  std::string exact(buffer);
  if (exact.size() <= 12) return exact;
  std::snprintf(buffer, sizeof buffer, "%.6g", value);
  return buffer;
}

void validate_bounds(const PlausibilityBounds& b, const std::string& prefix) {
  bound(b.max_time_s, kCeilingTimeS, prefix + "max_time_s");
  bound(b.max_abs_coordinate_m, kCeilingCoordinateM, prefix + "max_abs_coordinate_m");
  bound(b.max_speed_mps, kCeilingSpeedMps, prefix + "max_speed_mps");
  if (b.max_obstacle_count < 1 || b.max_obstacle_count > kCeilingCount) {
    throw std::invalid_argument(prefix + "max_obstacle_count: must be >= 1 and <= " +
                                std::to_string(kCeilingCount) + ", got " +
                                std::to_string(b.max_obstacle_count));
  }
}

std::optional<std::string> check_duration(double seconds, const PlausibilityBounds& b) {
  return range(seconds, 0.0, b.max_time_s, "s");
}

std::optional<std::string> check_position(const Point& p, const PlausibilityBounds& b) {
  if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m)) {
    return "coordinates must be finite, got (" + format_number(p.x_m) + ", " +
           format_number(p.y_m) + ")";
  }
  if (std::fabs(p.x_m) > b.max_abs_coordinate_m || std::fabs(p.y_m) > b.max_abs_coordinate_m) {
    return "coordinates must be within +-" + format_number(b.max_abs_coordinate_m) +
           " m, got (" + format_number(p.x_m) + ", " + format_number(p.y_m) + ")";
  }
  return std::nullopt;
}

std::optional<std::string> check_speed(double mps, const PlausibilityBounds& b) {
  return range(mps, 0.0, b.max_speed_mps, "m/s");
}

std::optional<std::string> check_count(long long count, const PlausibilityBounds& b) {
  if (count < 0) return "must be >= 0, got " + std::to_string(count);
  if (count > b.max_obstacle_count) {
    return "must be <= " + std::to_string(b.max_obstacle_count) + ", got " +
           std::to_string(count);
  }
  return std::nullopt;
}

std::optional<std::string> check_epoch(double seconds) {
  return range(seconds, 0.0, kMaxEpochS, "s since the Unix epoch");
}

namespace {

using Found = std::optional<Implausible>;

Found at(const char* field, std::optional<std::string> reason) {
  if (!reason) return std::nullopt;
  return Implausible{field, std::move(*reason)};
}

Found station(const Station& s, const char* field, const PlausibilityBounds& b) {
  if (!s.has_position) return std::nullopt;
  return at(field, check_position(s.position, b));
}

#define PUNCTUAL_PLAUSIBLE(expr)     \
  do {                               \
    if (Found f_ = (expr)) return f_; \
  } while (false)

}  // namespace

Found check_plausible(const RouteKey& r, const PlausibilityBounds& b) {
  PUNCTUAL_PLAUSIBLE(station(r.home, "route.home", b));
  PUNCTUAL_PLAUSIBLE(station(r.goal, "route.goal", b));
  return std::nullopt;
}

Found check_plausible(const TaskStarted& e, const PlausibilityBounds& b) {
  PUNCTUAL_PLAUSIBLE(check_plausible(e.route, b));
  PUNCTUAL_PLAUSIBLE(at("known_obstacles",
                        check_count(static_cast<long long>(e.known_obstacles.size()), b)));
  for (const Point& p : e.known_obstacles) {
    PUNCTUAL_PLAUSIBLE(at("known_obstacles", check_position(p, b)));
  }
  PUNCTUAL_PLAUSIBLE(at("deadline_s", check_duration(e.deadline_s, b)));
  PUNCTUAL_PLAUSIBLE(at("started_at_s", check_epoch(e.started_at_s)));
  return std::nullopt;
}

Found check_plausible(const TaskProgress& e, const PlausibilityBounds& b) {
  PUNCTUAL_PLAUSIBLE(at("pose", check_position(e.pose, b)));
  PUNCTUAL_PLAUSIBLE(at("velocity_mps", check_speed(e.velocity_mps, b)));
  PUNCTUAL_PLAUSIBLE(at("elapsed_s", check_duration(e.elapsed_s, b)));
  PUNCTUAL_PLAUSIBLE(at("obstacles", check_count(static_cast<long long>(e.obstacles.size()), b)));
  for (const UnknownObstacle& o : e.obstacles) {
    PUNCTUAL_PLAUSIBLE(at("obstacles.position", check_position(o.position, b)));
    PUNCTUAL_PLAUSIBLE(at("obstacles.avoidance_time_s", check_duration(o.avoidance_time_s, b)));
  }
  return std::nullopt;
}

Found check_plausible(const GoalReached& e, const PlausibilityBounds& b) {
  PUNCTUAL_PLAUSIBLE(at("cet_s", check_duration(e.cet_s, b)));
  PUNCTUAL_PLAUSIBLE(at("fixed_unknown_outbound", check_count(e.fixed_unknown_outbound, b)));
  PUNCTUAL_PLAUSIBLE(at("moving_unknown_outbound", check_count(e.moving_unknown_outbound, b)));
  PUNCTUAL_PLAUSIBLE(
      at("fixed_avoidance_outbound_s", check_duration(e.fixed_avoidance_outbound_s, b)));
  PUNCTUAL_PLAUSIBLE(
      at("moving_avoidance_outbound_s", check_duration(e.moving_avoidance_outbound_s, b)));
  PUNCTUAL_PLAUSIBLE(
      at("mean_velocity_outbound_mps", check_speed(e.mean_velocity_outbound_mps, b)));
  return std::nullopt;
}

Found check_plausible(const TaskFinished& e, const PlausibilityBounds& b) {
  PUNCTUAL_PLAUSIBLE(at("partial_time_s", check_duration(e.partial_time_s, b)));
  PUNCTUAL_PLAUSIBLE(at("total_time_s", check_duration(e.total_time_s, b)));
  PUNCTUAL_PLAUSIBLE(at("fixed_unknown_outbound", check_count(e.fixed_unknown_outbound, b)));
  PUNCTUAL_PLAUSIBLE(at("fixed_unknown_return", check_count(e.fixed_unknown_return, b)));
  PUNCTUAL_PLAUSIBLE(at("moving_unknown_outbound", check_count(e.moving_unknown_outbound, b)));
  PUNCTUAL_PLAUSIBLE(at("moving_unknown_return", check_count(e.moving_unknown_return, b)));
  PUNCTUAL_PLAUSIBLE(at("mean_velocity_mps", check_speed(e.mean_velocity_mps, b)));
  return std::nullopt;
}

#undef PUNCTUAL_PLAUSIBLE

PlausibilityBounds ceiling_bounds() {
  PlausibilityBounds b;
  b.max_time_s = kCeilingTimeS;
  b.max_abs_coordinate_m = kCeilingCoordinateM;
  b.max_speed_mps = kCeilingSpeedMps;
  b.max_obstacle_count = kCeilingCount;
  return b;
}

}  // namespace punctual
