#pragma once
/// Plain value types shared by the prediction core, the store and the adapters.
/// Units: positions in metres, times in seconds, velocities in metres per second.

#include <cstdint>
#include <string>
#include <vector>

namespace punctual {

/// A position in an environment's map frame, in metres.
struct Point {
  double x_m = 0.0;  ///< metres
  double y_m = 0.0;  ///< metres
};

/// A place a task starts from or goes to: a named station, a bare coordinate, or both.
struct Station {
  std::string name;  ///< station name; empty when the task gives coordinates only
  Point position;    ///< metres
};

/// What identifies "the same task" in the main history (paper III-B): same environment,
/// same home, same goal, same arrangement of known obstacles.
struct RouteKey {
  std::string environment;         ///< environment id
  Station home;                    ///< where the task starts and ends
  Station goal;                    ///< the halfway point
  std::string obstacle_signature;  ///< see obstacle_signature() in Matching.hpp
};

/// An environment (a mapped building) and the settings the history keeps per environment.
struct Environment {
  std::string id;                    ///< environment id, e.g. "warehouse-a"
  std::string time_zone = "UTC";     ///< IANA time zone name; peak hours are local
  std::int64_t history_capacity = 1000;  ///< main-history records kept for the environment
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
