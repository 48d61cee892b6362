#include "Journal.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "JsonWriter.hpp"
#include "StoreText.hpp"

namespace punctual::store_detail {

namespace {

using Json = nlohmann::json;

// JSON has no NaN: a NaN (a term not known yet) travels as null (JsonWriter writes every
// non-finite number so).
double num_of(const Json& j) {
  return j.is_null() ? std::numeric_limits<double>::quiet_NaN() : j.get<double>();
}

Station station_of(const Json& j) {
  Station s;
  s.name = j.at("name").get<std::string>();
  s.position.x_m = num_of(j.at("x"));
  s.position.y_m = num_of(j.at("y"));
  return s;
}

RouteKey route_of(const Json& j) {
  RouteKey r;
  r.environment = j.at("environment").get<std::string>();
  r.home = station_of(j.at("home"));
  r.goal = station_of(j.at("goal"));
  r.obstacle_signature = j.at("signature").get<std::string>();
  return r;
}

std::vector<Point> points_of(const Json& j) {
  std::vector<Point> points;
  for (const Json& p : j) points.push_back(Point{num_of(p.at(0)), num_of(p.at(1))});
  return points;
}

HistoryRecord history_of(const Json& j) {
  HistoryRecord h;
  h.task_id = j.at("task_id").get<std::string>();
  h.route = route_of(j.at("route"));
  h.partial_time_s = num_of(j.at("pt"));
  h.total_time_s = num_of(j.at("tt"));
  h.known_obstacle_count = j.at("nko").get<int>();
  h.mean_velocity_mps = num_of(j.at("velocity"));
  h.known_obstacles = points_of(j.at("known"));
  h.started_at_s = num_of(j.at("started_at"));
  return h;
}

AuxiliaryRecord auxiliary_of(const Json& j) {
  AuxiliaryRecord a;
  a.task_id = j.at("task_id").get<std::string>();
  a.environment = j.at("environment").get<std::string>();
  a.home = station_of(j.at("home"));
  a.goal = station_of(j.at("goal"));
  a.started_at_s = num_of(j.at("started_at"));
  a.dif_obstacles = j.at("dif_obstacles").get<int>();
  a.dif_time_s = num_of(j.at("dif_time"));
  return a;
}

TaskStarted started_of(const Json& j) {
  TaskStarted s;
  s.task_id = j.at("task_id").get<std::string>();
  s.robot_id = j.at("robot_id").get<std::string>();
  s.route = route_of(j.at("route"));
  s.known_obstacles = points_of(j.at("known"));
  s.deadline_s = num_of(j.at("deadline"));
  s.started_at_s = num_of(j.at("started_at"));
  return s;
}

GoalReached goal_of(const Json& j) {
  GoalReached g;
  g.task_id = j.at("task_id").get<std::string>();
  g.robot_id = j.at("robot_id").get<std::string>();
  g.cet_s = num_of(j.at("cet"));
  g.fixed_unknown_outbound = j.at("fixed").get<int>();
  g.moving_unknown_outbound = j.at("moving").get<int>();
  g.fixed_avoidance_outbound_s = num_of(j.at("fixed_avoidance"));
  g.moving_avoidance_outbound_s = num_of(j.at("moving_avoidance"));
  g.mean_velocity_outbound_mps = num_of(j.at("velocity"));
  return g;
}

TaskResult result_of(const Json& j) {
  TaskResult r;
  r.task_id = j.at("task_id").get<std::string>();
  r.route = route_of(j.at("route"));
  r.started_at_s = num_of(j.at("started_at"));
  r.deadline_s = num_of(j.at("deadline"));
  r.partial_time_s = num_of(j.at("pt"));
  r.total_time_s = num_of(j.at("tt"));
  r.fixed_unknown_outbound = j.at("fixed_out").get<int>();
  r.fixed_unknown_return = j.at("fixed_ret").get<int>();
  r.moving_unknown_outbound = j.at("moving_out").get<int>();
  r.moving_unknown_return = j.at("moving_ret").get<int>();
  r.mean_velocity_mps = num_of(j.at("velocity"));
  r.known_obstacles = points_of(j.at("known"));
  r.end = parse_end_reason(j.at("end").get<std::string>());
  return r;
}

Bookkeeping booking_of(const Json& j) {
  Bookkeeping b;
  b.deadline_met = j.at("deadline_met").get<bool>();
  if (!j.at("main").is_null()) b.main_record = history_of(j.at("main"));
  if (!j.at("auxiliary").is_null()) b.auxiliary_record = auxiliary_of(j.at("auxiliary"));
  if (!j.at("correct").is_null()) b.prediction_correct = j.at("correct").get<bool>();
  return b;
}

// ---- writing (JsonWriter: one pass, no tree) ----

void write_station(JsonWriter& w, const Station& s) {
  w.begin_object().field("name", s.name).field("x", s.position.x_m).field("y", s.position.y_m);
  w.end_object();
}

void write_route(JsonWriter& w, const RouteKey& r) {
  w.begin_object().field("environment", r.environment);
  w.key("home");
  write_station(w, r.home);
  w.key("goal");
  write_station(w, r.goal);
  w.field("signature", r.obstacle_signature).end_object();
}

void write_points(JsonWriter& w, const std::vector<Point>& points) {
  w.begin_array();
  for (const Point& p : points) w.begin_array().value(p.x_m).value(p.y_m).end_array();
  w.end_array();
}

void write_history(JsonWriter& w, const HistoryRecord& h) {
  w.begin_object().field("task_id", h.task_id);
  w.key("route");
  write_route(w, h.route);
  w.field("pt", h.partial_time_s)
      .field("tt", h.total_time_s)
      .field("nko", h.known_obstacle_count)
      .field("velocity", h.mean_velocity_mps);
  w.key("known");
  write_points(w, h.known_obstacles);
  w.field("started_at", h.started_at_s).end_object();
}

void write_auxiliary(JsonWriter& w, const AuxiliaryRecord& a) {
  w.begin_object().field("task_id", a.task_id).field("environment", a.environment);
  w.key("home");
  write_station(w, a.home);
  w.key("goal");
  write_station(w, a.goal);
  w.field("started_at", a.started_at_s)
      .field("dif_obstacles", a.dif_obstacles)
      .field("dif_time", a.dif_time_s)
      .end_object();
}

void write_started(JsonWriter& w, const TaskStarted& s) {
  w.begin_object().field("task_id", s.task_id).field("robot_id", s.robot_id);
  w.key("route");
  write_route(w, s.route);
  w.key("known");
  write_points(w, s.known_obstacles);
  w.field("deadline", s.deadline_s).field("started_at", s.started_at_s).end_object();
}

void write_goal(JsonWriter& w, const GoalReached& g) {
  w.begin_object()
      .field("task_id", g.task_id)
      .field("robot_id", g.robot_id)
      .field("cet", g.cet_s)
      .field("fixed", g.fixed_unknown_outbound)
      .field("moving", g.moving_unknown_outbound)
      .field("fixed_avoidance", g.fixed_avoidance_outbound_s)
      .field("moving_avoidance", g.moving_avoidance_outbound_s)
      .field("velocity", g.mean_velocity_outbound_mps)
      .end_object();
}

void write_result(JsonWriter& w, const TaskResult& r) {
  w.begin_object().field("task_id", r.task_id);
  w.key("route");
  write_route(w, r.route);
  w.field("started_at", r.started_at_s)
      .field("deadline", r.deadline_s)
      .field("pt", r.partial_time_s)
      .field("tt", r.total_time_s)
      .field("fixed_out", r.fixed_unknown_outbound)
      .field("fixed_ret", r.fixed_unknown_return)
      .field("moving_out", r.moving_unknown_outbound)
      .field("moving_ret", r.moving_unknown_return)
      .field("velocity", r.mean_velocity_mps);
  w.key("known");
  write_points(w, r.known_obstacles);
  w.field("end", to_string(r.end)).end_object();
}

// The object `write` writes of the value, or null when there is none.
template <typename T, typename Write>
void write_or_null(JsonWriter& w, const std::optional<T>& maybe, Write write) {
  if (maybe) {
    write(w, *maybe);
  } else {
    w.null();
  }
}

void write_booking(JsonWriter& w, const Bookkeeping& b) {
  w.begin_object().field("deadline_met", b.deadline_met);
  w.key("main");
  write_or_null(w, b.main_record, write_history);
  w.key("auxiliary");
  write_or_null(w, b.auxiliary_record, write_auxiliary);
  w.field("correct", b.prediction_correct).end_object();
}

const JournalOp kOps[] = {JournalOp::PutEnvironment, JournalOp::SetRouteCapacity,
                          JournalOp::AddHistory,     JournalOp::AddAuxiliary,
                          JournalOp::StartTask,      JournalOp::RecordGoal,
                          JournalOp::FinishTask,     JournalOp::AbandonTask,
                          JournalOp::AuxiliaryRetention};

JournalOp op_of(const std::string& name) {
  for (JournalOp op : kOps) {
    if (name == to_string(op)) return op;
  }
  throw std::runtime_error("journal: unknown op '" + name + "'");
}

}  // namespace

const char* to_string(JournalOp op) {
  switch (op) {
    case JournalOp::PutEnvironment: return "put_environment";
    case JournalOp::SetRouteCapacity: return "set_route_capacity";
    case JournalOp::AddHistory: return "add_history";
    case JournalOp::AddAuxiliary: return "add_auxiliary";
    case JournalOp::StartTask: return "start_task";
    case JournalOp::RecordGoal: return "record_goal";
    case JournalOp::FinishTask: return "finish_task";
    case JournalOp::AbandonTask: return "abandon_task";
    case JournalOp::AuxiliaryRetention: return "auxiliary_retention";
  }
  return "invalid";
}

std::string encode(const JournalEntry& e) {
  JsonWriter w;
  w.begin_object().field("seq", e.seq).field("op", to_string(e.op));
  switch (e.op) {
    case JournalOp::PutEnvironment:
      w.key("environment")
          .begin_object()
          .field("id", e.environment.id)
          .field("time_zone", e.environment.time_zone)
          .field("capacity", e.environment.history_capacity)
          .end_object();
      break;
    case JournalOp::SetRouteCapacity:
      w.key("route");
      write_route(w, e.route);
      w.field("capacity", e.capacity).field("tolerance", e.rule.tolerance_m);
      break;
    case JournalOp::AddHistory:
      w.key("record");
      write_history(w, e.history);
      w.field("tolerance", e.rule.tolerance_m);
      break;
    case JournalOp::AddAuxiliary:
      w.key("record");
      write_auxiliary(w, e.auxiliary);
      w.field("tolerance", e.rule.tolerance_m);
      break;
    case JournalOp::StartTask:
      w.key("started");
      write_started(w, e.started);
      w.key("snapshot");
      write_or_null(w, e.snapshot, write_snapshot);
      break;
    case JournalOp::RecordGoal:
      w.key("goal");
      write_goal(w, e.goal);
      w.key("prediction");
      write_prediction(w, e.prediction);
      break;
    case JournalOp::FinishTask:
      w.key("result");
      write_result(w, e.result);
      w.key("booking");
      write_booking(w, e.booking);
      w.field("tolerance", e.rule.tolerance_m);
      break;
    case JournalOp::AbandonTask: w.field("task_id", e.task_id); break;
    case JournalOp::AuxiliaryRetention:
      w.field("cutoff_s", e.retention.cutoff_s)
          .field("max_per_trip", e.retention.max_per_trip)
          .field("environments", e.retention.environments);
      break;
  }
  w.end_object();
  return w.take();
}

JournalEntry decode(const std::string& line) {
  try {
    const Json j = Json::parse(line);
    JournalEntry e;
    e.seq = j.at("seq").get<std::uint64_t>();
    e.op = op_of(j.at("op").get<std::string>());
    if (j.contains("tolerance")) e.rule.tolerance_m = j.at("tolerance").get<double>();
    switch (e.op) {
      case JournalOp::PutEnvironment: {
        const Json& env = j.at("environment");
        e.environment.id = env.at("id").get<std::string>();
        e.environment.time_zone = env.at("time_zone").get<std::string>();
        e.environment.history_capacity = env.at("capacity").get<std::int64_t>();
        break;
      }
      case JournalOp::SetRouteCapacity:
        e.route = route_of(j.at("route"));
        if (!j.at("capacity").is_null()) e.capacity = j.at("capacity").get<std::int64_t>();
        break;
      case JournalOp::AddHistory: e.history = history_of(j.at("record")); break;
      case JournalOp::AddAuxiliary: e.auxiliary = auxiliary_of(j.at("record")); break;
      case JournalOp::StartTask:
        e.started = started_of(j.at("started"));
        if (!j.at("snapshot").is_null()) e.snapshot = snapshot_from_json(j.at("snapshot").dump());
        break;
      case JournalOp::RecordGoal:
        e.goal = goal_of(j.at("goal"));
        e.prediction = prediction_from_json(j.at("prediction").dump());
        break;
      case JournalOp::FinishTask:
        e.result = result_of(j.at("result"));
        e.booking = booking_of(j.at("booking"));
        break;
      case JournalOp::AbandonTask: e.task_id = j.at("task_id").get<std::string>(); break;
      case JournalOp::AuxiliaryRetention:
        if (!j.at("cutoff_s").is_null()) e.retention.cutoff_s = j.at("cutoff_s").get<double>();
        if (!j.at("max_per_trip").is_null()) {
          e.retention.max_per_trip = j.at("max_per_trip").get<std::int64_t>();
        }
        e.retention.environments = j.at("environments").get<std::vector<std::string>>();
        break;
    }
    return e;
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(std::string("journal: malformed entry: ") + e.what());
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(std::string("journal: malformed entry: ") + e.what());
  }
}

std::string task_of(const JournalEntry& e) {
  switch (e.op) {
    case JournalOp::StartTask: return e.started.task_id;
    case JournalOp::RecordGoal: return e.goal.task_id;
    case JournalOp::FinishTask: return e.result.task_id;
    case JournalOp::AbandonTask: return e.task_id;
    default: return std::string();
  }
}

bool apply(HistoryStore& store, const JournalEntry& e, FinishReport* report) {
  switch (e.op) {
    case JournalOp::PutEnvironment: store.put_environment(e.environment); return true;
    case JournalOp::SetRouteCapacity: store.set_route_capacity(e.route, e.rule, e.capacity); return true;
    case JournalOp::AddHistory: return store.add_history(e.history, e.rule);
    case JournalOp::AddAuxiliary: return store.add_auxiliary(e.auxiliary, e.rule);
    case JournalOp::StartTask: return store.start_task(e.started, e.snapshot);
    case JournalOp::RecordGoal: return store.record_goal(e.goal, e.prediction);
    case JournalOp::FinishTask:
      if (report != nullptr) {
        *report = store.finish_task_reporting(e.result, e.booking, e.rule);
        return report->written;
      }
      return store.finish_task(e.result, e.booking, e.rule);
    case JournalOp::AbandonTask: return store.abandon_task(e.task_id);
    case JournalOp::AuxiliaryRetention: store.apply_auxiliary_retention(e.retention); return true;
  }
  return false;
}

BatchOutcome apply_one(HistoryStore& store, const JournalEntry& entry) {
  try {
    apply(store, entry);
    return {};
  } catch (const StoreError& e) {
    return {BatchOutcome::Kind::Unavailable, e.what()};
  } catch (const std::exception& e) {
    return {BatchOutcome::Kind::Refused, e.what()};
  }
}

}  // namespace punctual::store_detail

namespace punctual {

std::vector<store_detail::BatchOutcome> HistoryStore::apply_batch(
    const std::vector<store_detail::JournalEntry>& entries) {
  std::vector<store_detail::BatchOutcome> outcomes;
  for (const store_detail::JournalEntry& entry : entries) {
    outcomes.push_back(store_detail::apply_one(*this, entry));
    if (outcomes.back().kind == store_detail::BatchOutcome::Kind::Unavailable) break;
  }
  return outcomes;
}

}  // namespace punctual
