#pragma once
/// Builders for store tests: routes, records, tasks and UTC instants.

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include <punctual/store/HistoryStore.hpp>

namespace punctual::test {

/// A new empty directory under the temporary folder, removed when the test program exits.
inline std::string scratch_dir(const std::string& prefix) {
  struct Scratch {
    std::mutex mutex;
    std::vector<std::string> dirs;
    ~Scratch() {
      std::error_code ignored;
      for (const std::string& d : dirs) std::filesystem::remove_all(d, ignored);
    }
  };
  static Scratch scratch;
  std::string pattern = (std::filesystem::temp_directory_path() / (prefix + "-XXXXXX")).string();
  if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp " + pattern);
  std::lock_guard<std::mutex> lock(scratch.mutex);
  scratch.dirs.push_back(pattern);
  return pattern;
}

/// Seconds since the epoch of a UTC calendar instant (proleptic Gregorian).
inline double epoch_utc(int year, int month, int day, int hour = 0, int minute = 0,
                        double second = 0.0) {
  // Days from civil (H. Hinnant's algorithm).
  const int y = year - (month <= 2 ? 1 : 0);
  const int era = (y >= 0 ? y : y - 399) / 400;
  const int yoe = y - era * 400;
  const int mp = (month + 9) % 12;
  const int doy = (153 * mp + 2) / 5 + day - 1;
  const int doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  const std::int64_t days = static_cast<std::int64_t>(era) * 146097 + doe - 719468;
  return static_cast<double>(days) * 86400.0 + hour * 3600.0 + minute * 60.0 + second;
}

/// A station without a name.
inline Station at(double x_m, double y_m) { return Station{"", Point{x_m, y_m}}; }

/// A named station.
inline Station named(const std::string& name, double x_m, double y_m) {
  return Station{name, Point{x_m, y_m}};
}

/// A route of environment `env`.
inline RouteKey route(const std::string& env, const Station& home, const Station& goal,
                      const std::string& signature = "sig-a") {
  return RouteKey{env, home, goal, signature};
}

/// A main-history record.
inline HistoryRecord history(const std::string& task_id, const RouteKey& key, double pt_s,
                             double tt_s, double started_at_s, double velocity_mps = 0.8) {
  HistoryRecord r;
  r.task_id = task_id;
  r.route = key;
  r.partial_time_s = pt_s;
  r.total_time_s = tt_s;
  r.known_obstacle_count = 2;
  r.mean_velocity_mps = velocity_mps;
  r.known_obstacles = {Point{1.5, -2.25}, Point{3.125, 4.0}};
  r.started_at_s = started_at_s;
  return r;
}

/// An auxiliary record.
inline AuxiliaryRecord auxiliary(const std::string& task_id, const std::string& env,
                                 const Station& home, const Station& goal, double started_at_s,
                                 int dif_obstacles, double dif_time_s) {
  AuxiliaryRecord a;
  a.task_id = task_id;
  a.environment = env;
  a.home = home;
  a.goal = goal;
  a.started_at_s = started_at_s;
  a.dif_obstacles = dif_obstacles;
  a.dif_time_s = dif_time_s;
  return a;
}

/// A started task.
inline TaskStarted started(const std::string& task_id, const RouteKey& key, double started_at_s,
                           double deadline_s = 120.0) {
  TaskStarted s;
  s.task_id = task_id;
  s.robot_id = "robot-1";
  s.route = key;
  s.known_obstacles = {Point{1.5, -2.25}, Point{3.125, 4.0}};
  s.deadline_s = deadline_s;
  s.started_at_s = started_at_s;
  return s;
}

/// A result for a started task, completed without unknown obstacles.
inline TaskResult result_of(const TaskStarted& s, double pt_s, double tt_s) {
  TaskResult r;
  r.task_id = s.task_id;
  r.route = s.route;
  r.started_at_s = s.started_at_s;
  r.deadline_s = s.deadline_s;
  r.partial_time_s = pt_s;
  r.total_time_s = tt_s;
  r.mean_velocity_mps = 0.9;
  r.known_obstacles = s.known_obstacles;
  r.end = EndReason::Completed;
  return r;
}

/// Task ids of records, in order.
template <typename Record>
std::vector<std::string> ids(const std::vector<Record>& records) {
  std::vector<std::string> out;
  for (const Record& r : records) out.push_back(r.task_id);
  return out;
}

}  // namespace punctual::test
