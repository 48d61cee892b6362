#include "StoreValidation.hpp"

#include <punctual/core/Plausibility.hpp>

#include <cmath>
#include <stdexcept>
#include <optional>
#include <string>

namespace punctual::store_detail {

namespace {

// Values are bounded by the plausibility ceilings (core Plausibility.hpp): the largest any
// configuration of the service accepts. Within them no aggregate or distance the store
// computes can overflow (a sum of squares of 1e9 s over a billion rows stays below 1e27).
const PlausibilityBounds& ceilings() {
  static const PlausibilityBounds bounds = ceiling_bounds();
  return bounds;
}

[[noreturn]] void fail(const std::string& field, const std::string& what) {
  throw std::invalid_argument(field + " " + what);
}

void check(const std::optional<std::string>& why, const std::string& field) {
  if (why) fail(field, *why);
}

void require_finite(double v, const std::string& field) {
  if (!std::isfinite(v)) fail(field, "must be finite");
}

// A duration in [0, ceiling], seconds.
void require_non_negative(double v, const std::string& field) {
  check(check_duration(v, ceilings()), field);
}

void require_speed(double v, const std::string& field) {
  check(check_speed(v, ceilings()), field);
}

void require_count(int v, const std::string& field) {
  if (v < 0) fail(field, "must be >= 0");
  check(check_count(v, ceilings()), field);
}

void require_epoch(double v, const std::string& field) {
  if (!std::isfinite(v) || std::fabs(v) > kMaxEpochS) {
    fail(field, "must be finite seconds since the Unix epoch, within +-" +
                    format_number(kMaxEpochS) + ", got " + format_number(v));
  }
}

void require_points(const std::vector<Point>& points, const std::string& field) {
  for (const Point& p : points) {
    if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m)) fail(field, "must hold finite positions");
    check(check_position(p, ceilings()), field);
  }
}

void require_station(const Station& station, const std::string& field) {
  validate_station(station, field.c_str());
  if (station.has_position) check(check_position(station.position, ceilings()), field);
}

void require_route(const RouteKey& route, const std::string& prefix) {
  require_id(route.environment, (prefix + "environment").c_str());
  require_station(route.home, prefix + "home");
  require_station(route.goal, prefix + "goal");
}

}  // namespace

void require_id(const std::string& id, const char* field) {
  if (id.empty()) fail(field, "must not be empty");
}

void validate_environment(const Environment& environment) {
  require_id(environment.id, "environment.id");
  if (environment.history_capacity < 1) fail("environment.history_capacity", "must be >= 1");
  if (environment.history_capacity_scope != HistoryCapacityScope::Environment &&
      environment.history_capacity_scope != HistoryCapacityScope::Route) {
    fail("environment.history_capacity_scope", "must be environment or route");
  }
  try {
    (void)to_local_time(0.0, environment.time_zone);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("environment.time_zone: ") + e.what());
  }
}

void validate_route_key(const RouteKey& route) { require_route(route, "route."); }

void validate_capacity(const std::optional<std::int64_t>& capacity) {
  if (capacity && *capacity < 1) fail("route capacity", "must be >= 1");
}

void validate_history_record(const HistoryRecord& record) {
  require_id(record.task_id, "history.task_id");
  require_route(record.route, "history.route.");
  require_non_negative(record.partial_time_s, "history.partial_time_s");
  require_non_negative(record.total_time_s, "history.total_time_s");
  if (record.partial_time_s > record.total_time_s) {
    fail("history.partial_time_s", "must not exceed total_time_s");
  }
  require_count(record.known_obstacle_count, "history.known_obstacle_count");
  require_speed(record.mean_velocity_mps, "history.mean_velocity_mps");
  require_points(record.known_obstacles, "history.known_obstacles");
  require_epoch(record.started_at_s, "history.started_at_s");
}

void validate_auxiliary_record(const AuxiliaryRecord& record) {
  require_id(record.task_id, "auxiliary.task_id");
  require_id(record.environment, "auxiliary.environment");
  require_station(record.home, "auxiliary.home");
  require_station(record.goal, "auxiliary.goal");
  require_epoch(record.started_at_s, "auxiliary.started_at_s");
  require_finite(record.dif_time_s, "auxiliary.dif_time_s");
  if (std::fabs(record.dif_time_s) > kCeilingTimeS) {
    fail("auxiliary.dif_time_s", "must be within +-" + format_number(kCeilingTimeS) +
                                     " s, got " + format_number(record.dif_time_s));
  }
  if (record.dif_obstacles < -kCeilingCount || record.dif_obstacles > kCeilingCount) {
    fail("auxiliary.dif_obstacles", "must be within +-" + std::to_string(kCeilingCount));
  }
}

void validate_started(const TaskStarted& started) {
  require_id(started.task_id, "task.task_id");
  require_id(started.robot_id, "task.robot_id");
  require_route(started.route, "task.route.");
  require_points(started.known_obstacles, "task.known_obstacles");
  if (!std::isfinite(started.deadline_s) || !(started.deadline_s > 0.0)) {
    fail("task.deadline_s", "must be finite and > 0");
  }
  require_non_negative(started.deadline_s, "task.deadline_s");
  require_epoch(started.started_at_s, "task.started_at_s");
}

void validate_goal(const GoalReached& goal) {
  require_id(goal.task_id, "goal.task_id");
  require_non_negative(goal.cet_s, "goal.cet_s");
  require_count(goal.fixed_unknown_outbound, "goal.fixed_unknown_outbound");
  require_count(goal.moving_unknown_outbound, "goal.moving_unknown_outbound");
  require_non_negative(goal.fixed_avoidance_outbound_s, "goal.fixed_avoidance_outbound_s");
  require_non_negative(goal.moving_avoidance_outbound_s, "goal.moving_avoidance_outbound_s");
  require_speed(goal.mean_velocity_outbound_mps, "goal.mean_velocity_outbound_mps");
}

void validate_prediction(const Prediction& p) {
  // Terms that a LEARNING prediction may leave unknown (NaN; Formula.hpp); never infinite.
  const bool may_be_unknown = p.mode == Mode::Learning;
  const std::pair<double, const char*> known[] = {
      {p.deadline_s, "deadline_s"},
      {p.cet_s, "cet_s"},
      {p.tmo_s, "tmo_s"},
      {p.auxiliary_correction_s, "auxiliary_correction_s"},
      {p.remaining_s, "remaining_s"},
  };
  for (const auto& [value, name] : known) require_finite(value, std::string("prediction.") + name);
  const std::pair<double, const char*> terms[] = {
      {p.pat_s, "pat_s"},
      {p.tat_s, "tat_s"},
      {p.tafo_s, "tafo_s"},
      {p.tafo_formula_s, "tafo_formula_s"},
      {p.estimated_return_s, "estimated_return_s"},
      {p.estimated_return_base_s, "estimated_return_base_s"},
      {p.slack_s, "slack_s"},
  };
  for (const auto& [value, name] : terms) {
    if (may_be_unknown && std::isnan(value)) continue;
    require_finite(value, std::string("prediction.") + name +
                              (may_be_unknown ? " (NaN: not known)" : ""));
  }
}

void validate_snapshot(const HistorySnapshot& snapshot) {
  if (const auto& st = snapshot.statistics) {
    const std::pair<double, const char*> values[] = {
        {st->pat_s, "pat_s"},
        {st->tat_s, "tat_s"},
        {st->pt_stddev_s, "pt_stddev_s"},
        {st->tt_stddev_s, "tt_stddev_s"},
        {st->rt_stddev_s, "rt_stddev_s"},
        {st->pt_rt_covariance_s2, "pt_rt_covariance_s2"},
        {st->pt_min_s, "pt_min_s"},
        {st->pt_max_s, "pt_max_s"},
        {st->tt_min_s, "tt_min_s"},
        {st->tt_max_s, "tt_max_s"},
        {st->mean_velocity_mps, "mean_velocity_mps"},
    };
    for (const auto& [value, name] : values) {
      require_finite(value, std::string("snapshot.statistics.") + name);
    }
    if (st->count == 0) fail("snapshot.statistics.count", "must be >= 1");
  }
  if (snapshot.auxiliary_enabled) {
    try {
      validate_criterion(snapshot.criterion);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("snapshot.criterion: ") + e.what());
    }
  }
  require_finite(snapshot.correction.correction_s, "snapshot.correction.correction_s");
  for (const AuxiliaryCorrection& c : snapshot.option_corrections) {
    require_finite(c.correction_s, "snapshot.option_corrections.correction_s");
  }
}

void validate_booking(const TaskResult& result, const Bookkeeping& booking) {
  validate_result(result);
  require_epoch(result.started_at_s, "result.started_at_s");
  require_route(result.route, "result.route.");
  require_non_negative(result.deadline_s, "result.deadline_s");
  require_non_negative(result.partial_time_s, "result.partial_time_s");
  require_non_negative(result.total_time_s, "result.total_time_s");
  require_speed(result.mean_velocity_mps, "result.mean_velocity_mps");
  require_count(result.fixed_unknown_outbound, "result.fixed_unknown_outbound");
  require_count(result.fixed_unknown_return, "result.fixed_unknown_return");
  require_count(result.moving_unknown_outbound, "result.moving_unknown_outbound");
  require_count(result.moving_unknown_return, "result.moving_unknown_return");
  require_points(result.known_obstacles, "result.known_obstacles");
  if (booking.main_record) {
    validate_history_record(*booking.main_record);
    if (booking.main_record->task_id != result.task_id) {
      fail("booking.main_record.task_id", "must be the result's task id");
    }
  }
  if (booking.auxiliary_record) {
    validate_auxiliary_record(*booking.auxiliary_record);
    if (booking.auxiliary_record->task_id != result.task_id) {
      fail("booking.auxiliary_record.task_id", "must be the result's task id");
    }
  }
}

void check_auxiliary_retention(const AuxiliaryRetention& retention) {
  if (retention.cutoff_s) require_epoch(*retention.cutoff_s, "cutoff_s");
  // PostgreSQL takes it as an integer (int4).
  if (retention.max_per_trip &&
      (*retention.max_per_trip < 1 || *retention.max_per_trip > 2147483647)) {
    throw std::invalid_argument("max_per_trip: must be within 1..2147483647, got " +
                                std::to_string(*retention.max_per_trip));
  }
  for (const std::string& id : retention.environments) require_id(id, "environments");
}

}  // namespace punctual::store_detail

namespace punctual {

void validate_auxiliary_retention(const AuxiliaryRetention& retention) {
  store_detail::check_auxiliary_retention(retention);
}

}  // namespace punctual
