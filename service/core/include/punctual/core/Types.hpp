#pragma once
/// Plain value types shared by the prediction core, the store and the adapters.
/// Units: positions in metres, times in seconds, velocities in metres per second.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace punctual {

/// A position in an environment's map frame, in metres.
struct Point {
  double x_m = 0.0;  ///< metres
  double y_m = 0.0;  ///< metres
};

/// A place a task starts from or goes to: a named station, a bare coordinate, or both.
/// A station given by name only has `has_position` false: it then never matches by
/// coordinates, and `position` is unused (kept at (0, 0)).
struct Station {
  std::string name;  ///< station name; empty when the task gives coordinates only
  Point position;    ///< metres; meaningful only when has_position
  bool has_position = true;  ///< false: given by name only (name must not be empty)
};

/// A station given by name only (no coordinates).
inline Station station_by_name(std::string name) {
  Station s;
  s.name = std::move(name);
  s.has_position = false;
  return s;
}

/// What identifies "the same task" in the main history (paper III-B): same environment,
/// same home, same goal, same arrangement of known obstacles.
struct RouteKey {
  std::string environment;         ///< environment id
  Station home;                    ///< where the task starts and ends
  Station goal;                    ///< the halfway point
  std::string obstacle_signature;  ///< see obstacle_signature() in Matching.hpp
};

/// What an environment's history_capacity bounds.
enum class HistoryCapacityScope : std::uint8_t {
  Environment = 0,  ///< all its routes together (the paper's single history): a busy
                    ///< route evicts the oldest record of any route
  Route = 1,        ///< each route on its own: a route evicts only its own oldest record
};

/// "environment" / "route".
inline const char* to_string(HistoryCapacityScope scope) {
  return scope == HistoryCapacityScope::Route ? "route" : "environment";
}

/// Parses a name produced by to_string(); throws std::invalid_argument otherwise.
inline HistoryCapacityScope parse_history_capacity_scope(const std::string& name) {
  if (name == "environment") return HistoryCapacityScope::Environment;
  if (name == "route") return HistoryCapacityScope::Route;
  throw std::invalid_argument("must be environment or route, got '" + name + "'");
}

/// An environment (a mapped building) and the settings the history keeps per environment.
struct Environment {
  std::string id;                    ///< environment id, e.g. "warehouse-a"
  std::string time_zone = "UTC";     ///< IANA time zone name; peak hours are local
  /// Main-history records kept: for the whole environment, or for each of its routes
  /// (history_capacity_scope).
  std::int64_t history_capacity = 1000;
  /// What history_capacity bounds; the environment (the paper's) unless set.
  HistoryCapacityScope history_capacity_scope = HistoryCapacityScope::Environment;
};

/// One record of the main history (paper Table I): a task that met no unknown obstacle.
struct HistoryRecord {
  std::string task_id;             ///< the task this record came from (unique)
  RouteKey route;                  ///< environment, home, goal, known-obstacle signature
  double partial_time_s = 0.0;     ///< PT: start to goal, seconds
  double total_time_s = 0.0;       ///< TT: start to home again, seconds
  int known_obstacle_count = 0;    ///< NKO
  double mean_velocity_mps = 0.0;  ///< mean speed over the task, m/s
  std::vector<Point> known_obstacles;  ///< positions of the known obstacles, metres
  double started_at_s = 0.0;       ///< task start, seconds since the Unix epoch (UTC)
};

/// One record of the auxiliary history (paper Table II): a task that met unknown obstacles.
struct AuxiliaryRecord {
  std::string task_id;         ///< the task this record came from (unique)
  std::string environment;     ///< environment id
  Station home;                ///< home of the task
  Station goal;                ///< goal of the task
  double started_at_s = 0.0;   ///< task start, seconds since the Unix epoch (UTC)
  int dif_obstacles = 0;       ///< fixed unknown obstacles on the way back minus on the way out
  double dif_time_s = 0.0;     ///< actual return time minus estimated return time, seconds
};

}  // namespace punctual
