#include "InputChecks.hpp"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include <punctual/core/Auxiliary.hpp>
#include <punctual/core/Matching.hpp>

namespace punctual::engine_detail {

namespace {

std::optional<Problem> id(const std::string& value, const char* field, std::size_t max_length) {
  if (value.empty()) return Problem{field, "must not be empty"};
  if (value.size() > max_length) {
    return Problem{field, fmt::format("is {} characters long, more than {}", value.size(),
                                      max_length)};
  }
  return std::nullopt;
}

std::optional<Problem> finite(double value, const char* field) {
  if (!std::isfinite(value)) return Problem{field, fmt::format("must be finite, got {}", value)};
  return std::nullopt;
}

std::optional<Problem> non_negative(double value, const char* field) {
  if (auto p = finite(value, field)) return p;
  if (value < 0.0) return Problem{field, fmt::format("must be >= 0, got {}", value)};
  return std::nullopt;
}

std::optional<Problem> count(int value, const char* field) {
  if (value < 0) return Problem{field, fmt::format("must be >= 0, got {}", value)};
  return std::nullopt;
}

std::optional<Problem> point(const Point& p, const char* field) {
  if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m)) {
    return Problem{field, fmt::format("coordinates must be finite, got ({}, {})", p.x_m, p.y_m)};
  }
  return std::nullopt;
}

std::optional<Problem> station(const Station& s, const char* field, std::size_t max_length) {
  if (s.name.size() > max_length) {
    return Problem{std::string(field) + ".name",
                   fmt::format("is {} characters long, more than {}", s.name.size(), max_length)};
  }
  try {
    validate_station(s, field);
  } catch (const std::invalid_argument& e) {
    return Problem{field, e.what()};
  }
  return point(s.position, field);
}

std::optional<Problem> route(const RouteKey& r, std::size_t max_length) {
  if (auto p = id(r.environment, "route.environment", max_length)) return p;
  if (auto p = station(r.home, "route.home", max_length)) return p;
  if (auto p = station(r.goal, "route.goal", max_length)) return p;
  if (r.obstacle_signature.size() > max_length) {
    return Problem{"route.obstacle_signature",
                   fmt::format("is {} characters long, more than {}",
                               r.obstacle_signature.size(), max_length)};
  }
  return std::nullopt;
}

#define PUNCTUAL_CHECK(expr) \
  do {                       \
    if (auto p_ = (expr)) return p_; \
  } while (false)

}  // namespace

bool usable_id(const std::string& name, std::size_t max_length) {
  return !name.empty() && name.size() <= max_length;
}

std::optional<Problem> check(const TaskStarted& e, std::size_t max_length) {
  PUNCTUAL_CHECK(id(e.task_id, "task_id", max_length));
  PUNCTUAL_CHECK(id(e.robot_id, "robot_id", max_length));
  PUNCTUAL_CHECK(route(e.route, max_length));
  for (const Point& o : e.known_obstacles) PUNCTUAL_CHECK(point(o, "known_obstacles"));
  PUNCTUAL_CHECK(finite(e.deadline_s, "deadline_s"));
  if (e.deadline_s <= 0.0) {
    return Problem{"deadline_s", fmt::format("must be > 0, got {}", e.deadline_s)};
  }
  PUNCTUAL_CHECK(non_negative(e.started_at_s, "started_at_s"));
  if (e.started_at_s > 1e15) {  // to_local_time()'s limit: auxiliary windows need a local time
    return Problem{"started_at_s", fmt::format("must be <= 1e15 (epoch seconds), got {}",
                                               e.started_at_s)};
  }
  return std::nullopt;
}

std::optional<Problem> check(const TaskProgress& e, std::size_t max_length) {
  PUNCTUAL_CHECK(id(e.task_id, "task_id", max_length));
  PUNCTUAL_CHECK(id(e.robot_id, "robot_id", max_length));
  PUNCTUAL_CHECK(point(e.pose, "pose"));
  PUNCTUAL_CHECK(finite(e.heading_rad, "heading_rad"));
  PUNCTUAL_CHECK(non_negative(e.velocity_mps, "velocity_mps"));
  PUNCTUAL_CHECK(non_negative(e.elapsed_s, "elapsed_s"));
  PUNCTUAL_CHECK(finite(e.leg_progress, "leg_progress"));
  if (e.leg_progress > 1.0) return Problem{"leg_progress", "must be <= 1 (negative: not reported)"};
  if (e.leg > Leg::Done) return Problem{"leg", "unknown value"};
  for (const UnknownObstacle& o : e.obstacles) {
    PUNCTUAL_CHECK(point(o.position, "obstacles.position"));
    PUNCTUAL_CHECK(non_negative(o.avoidance_time_s, "obstacles.avoidance_time_s"));
  }
  return std::nullopt;
}

std::optional<Problem> check(const GoalReached& e, std::size_t max_length) {
  PUNCTUAL_CHECK(id(e.task_id, "task_id", max_length));
  PUNCTUAL_CHECK(id(e.robot_id, "robot_id", max_length));
  PUNCTUAL_CHECK(non_negative(e.cet_s, "cet_s"));
  PUNCTUAL_CHECK(count(e.fixed_unknown_outbound, "fixed_unknown_outbound"));
  PUNCTUAL_CHECK(count(e.moving_unknown_outbound, "moving_unknown_outbound"));
  PUNCTUAL_CHECK(non_negative(e.fixed_avoidance_outbound_s, "fixed_avoidance_outbound_s"));
  PUNCTUAL_CHECK(non_negative(e.moving_avoidance_outbound_s, "moving_avoidance_outbound_s"));
  PUNCTUAL_CHECK(non_negative(e.mean_velocity_outbound_mps, "mean_velocity_outbound_mps"));
  return std::nullopt;
}

std::optional<Problem> check(const TaskFinished& e, std::size_t max_length) {
  PUNCTUAL_CHECK(id(e.task_id, "task_id", max_length));
  PUNCTUAL_CHECK(id(e.robot_id, "robot_id", max_length));
  PUNCTUAL_CHECK(non_negative(e.partial_time_s, "partial_time_s"));
  PUNCTUAL_CHECK(non_negative(e.total_time_s, "total_time_s"));
  if (e.partial_time_s > e.total_time_s) {
    return Problem{"partial_time_s", fmt::format("{} is more than total_time_s {}",
                                                 e.partial_time_s, e.total_time_s)};
  }
  PUNCTUAL_CHECK(count(e.fixed_unknown_outbound, "fixed_unknown_outbound"));
  PUNCTUAL_CHECK(count(e.fixed_unknown_return, "fixed_unknown_return"));
  PUNCTUAL_CHECK(count(e.moving_unknown_outbound, "moving_unknown_outbound"));
  PUNCTUAL_CHECK(count(e.moving_unknown_return, "moving_unknown_return"));
  PUNCTUAL_CHECK(non_negative(e.mean_velocity_mps, "mean_velocity_mps"));
  if (e.end > EndReason::Abandoned) return Problem{"end", "unknown value"};
  return std::nullopt;
}

std::optional<Problem> check(const AuxiliaryCommand& c, std::size_t max_length) {
  PUNCTUAL_CHECK(id(c.environment, "environment", max_length));
  if (c.enabled) {
    if (c.criterion.kind == CriterionKind::None) {
      return Problem{"criterion.kind", "must not be none when enabled"};
    }
    try {
      validate_criterion(c.criterion);
    } catch (const std::invalid_argument& e) {
      return Problem{"criterion", e.what()};
    }
  }
  return std::nullopt;
}

std::optional<Problem> check(const EstimateRequest& r, std::size_t max_length) {
  PUNCTUAL_CHECK(id(r.request_id, "request_id", max_length));
  PUNCTUAL_CHECK(route(r.route, max_length));
  return std::nullopt;
}

std::string route_key(const RouteKey& r) {
  // Strings are length-prefixed (no separator can be confused with content) and %a
  // prints a double exactly.
  return fmt::format("{}:{}|{}:{}|{:a}|{:a}|{}:{}|{:a}|{:a}|{}:{}", r.environment.size(),
                     r.environment, r.home.name.size(), r.home.name, r.home.position.x_m,
                     r.home.position.y_m, r.goal.name.size(), r.goal.name, r.goal.position.x_m,
                     r.goal.position.y_m, r.obstacle_signature.size(), r.obstacle_signature);
}

}  // namespace punctual::engine_detail
