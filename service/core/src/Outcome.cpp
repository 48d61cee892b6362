#include <punctual/core/Outcome.hpp>

#include <cmath>
#include <stdexcept>
#include <string>

#include <punctual/core/Matching.hpp>

namespace punctual {

const char* to_string(EndReason reason) {
  switch (reason) {
    case EndReason::Completed: return "completed";
    case EndReason::Cancelled: return "cancelled";
    case EndReason::Aborted: return "aborted";
    case EndReason::Abandoned: return "abandoned";
  }
  return "invalid";
}

EndReason parse_end_reason(const std::string& name) {
  for (EndReason r : {EndReason::Completed, EndReason::Cancelled, EndReason::Aborted,
                      EndReason::Abandoned}) {
    if (name == to_string(r)) return r;
  }
  throw std::invalid_argument("unknown end reason '" + name +
                              "' (expected completed, cancelled, aborted or abandoned)");
}

namespace {

void require_time(double v, const char* field) {
  if (!std::isfinite(v)) throw std::invalid_argument(std::string(field) + " is not finite");
  if (v < 0.0) throw std::invalid_argument(std::string(field) + " is negative");
}

void require_count(int v, const char* field) {
  if (v < 0) throw std::invalid_argument(std::string(field) + " is negative");
}

}  // namespace

void validate_result(const TaskResult& r) {
  if (r.task_id.empty()) throw std::invalid_argument("task_id is empty");
  if (r.route.environment.empty()) throw std::invalid_argument("environment is empty");
  validate_station(r.route.home, "home");
  validate_station(r.route.goal, "goal");
  if (!std::isfinite(r.started_at_s)) throw std::invalid_argument("started_at_s is not finite");
  if (!std::isfinite(r.deadline_s) || !(r.deadline_s > 0.0)) {
    throw std::invalid_argument("deadline_s must be finite and > 0");
  }
  require_time(r.partial_time_s, "partial_time_s");
  require_time(r.total_time_s, "total_time_s");
  require_time(r.mean_velocity_mps, "mean_velocity_mps");
  require_count(r.fixed_unknown_outbound, "fixed_unknown_outbound");
  require_count(r.fixed_unknown_return, "fixed_unknown_return");
  require_count(r.moving_unknown_outbound, "moving_unknown_outbound");
  require_count(r.moving_unknown_return, "moving_unknown_return");
  if (r.end == EndReason::Completed && r.partial_time_s > r.total_time_s) {
    throw std::invalid_argument("partial_time_s is greater than total_time_s");
  }
  for (const Point& p : r.known_obstacles) {
    if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m)) {
      throw std::invalid_argument("known_obstacles: a position is not finite");
    }
  }
}

Bookkeeping book_outcome(const TaskResult& result, const std::optional<Prediction>& prediction) {
  validate_result(result);
  Bookkeeping b;
  if (result.end != EndReason::Completed) return b;

  b.deadline_met = result.total_time_s <= result.deadline_s;
  // Each count on its own (validated >= 0): their sum can overflow.
  const bool unknown_met = result.fixed_unknown_outbound > 0 || result.fixed_unknown_return > 0 ||
                           result.moving_unknown_outbound > 0 || result.moving_unknown_return > 0;
  if (!unknown_met) {
    HistoryRecord rec;
    rec.task_id = result.task_id;
    rec.route = result.route;
    rec.partial_time_s = result.partial_time_s;
    rec.total_time_s = result.total_time_s;
    rec.known_obstacle_count = static_cast<int>(result.known_obstacles.size());
    rec.mean_velocity_mps = result.mean_velocity_mps;
    rec.known_obstacles = result.known_obstacles;
    rec.started_at_s = result.started_at_s;
    b.main_record = std::move(rec);
  } else if (prediction && prediction->history_count > 0) {
    AuxiliaryRecord aux;
    aux.task_id = result.task_id;
    aux.environment = result.route.environment;
    aux.home = result.route.home;
    aux.goal = result.route.goal;
    aux.started_at_s = result.started_at_s;
    aux.dif_obstacles = result.fixed_unknown_return - result.fixed_unknown_outbound;
    aux.dif_time_s =
        (result.total_time_s - result.partial_time_s) - prediction->estimated_return_base_s;
    b.auxiliary_record = std::move(aux);
  }
  if (prediction && prediction->mode == Mode::Prediction) {
    const bool predicted_meet = prediction->verdict == Verdict::Meet;
    b.prediction_correct = predicted_meet == b.deadline_met;
  }
  return b;
}

}  // namespace punctual
