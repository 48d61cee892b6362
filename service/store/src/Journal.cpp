#include "Journal.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "StoreText.hpp"

namespace punctual::store_detail {

namespace {

using Json = nlohmann::json;

// JSON has no NaN: a NaN (a term not known yet) travels as null.
Json num(double v) { return std::isnan(v) ? Json(nullptr) : Json(v); }

double num_of(const Json& j) {
  return j.is_null() ? std::numeric_limits<double>::quiet_NaN() : j.get<double>();
}

Json station_json(const Station& s) {
  return {{"name", s.name}, {"x", num(s.position.x_m)}, {"y", num(s.position.y_m)}};
}

Station station_of(const Json& j) {
  Station s;
  s.name = j.at("name").get<std::string>();
  s.position.x_m = num_of(j.at("x"));
  s.position.y_m = num_of(j.at("y"));
  return s;
}

Json route_json(const RouteKey& r) {
  return {{"environment", r.environment},
          {"home", station_json(r.home)},
          {"goal", station_json(r.goal)},
          {"signature", r.obstacle_signature}};
}

RouteKey route_of(const Json& j) {
  RouteKey r;
  r.environment = j.at("environment").get<std::string>();
  r.home = station_of(j.at("home"));
  r.goal = station_of(j.at("goal"));
  r.obstacle_signature = j.at("signature").get<std::string>();
  return r;
}

Json points_json(const std::vector<Point>& points) {
  Json a = Json::array();
  for (const Point& p : points) a.push_back({num(p.x_m), num(p.y_m)});
  return a;
}

std::vector<Point> points_of(const Json& j) {
  std::vector<Point> points;
  for (const Json& p : j) points.push_back(Point{num_of(p.at(0)), num_of(p.at(1))});
  return points;
}

Json history_json(const HistoryRecord& h) {
  return {{"task_id", h.task_id},
          {"route", route_json(h.route)},
          {"pt", num(h.partial_time_s)},
          {"tt", num(h.total_time_s)},
          {"nko", h.known_obstacle_count},
          {"velocity", num(h.mean_velocity_mps)},
          {"known", points_json(h.known_obstacles)},
          {"started_at", num(h.started_at_s)}};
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

Json auxiliary_json(const AuxiliaryRecord& a) {
  return {{"task_id", a.task_id},         {"environment", a.environment},
          {"home", station_json(a.home)}, {"goal", station_json(a.goal)},
          {"started_at", num(a.started_at_s)}, {"dif_obstacles", a.dif_obstacles},
          {"dif_time", num(a.dif_time_s)}};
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

Json started_json(const TaskStarted& s) {
  return {{"task_id", s.task_id},
          {"robot_id", s.robot_id},
          {"route", route_json(s.route)},
          {"known", points_json(s.known_obstacles)},
          {"deadline", num(s.deadline_s)},
          {"started_at", num(s.started_at_s)}};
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

Json goal_json(const GoalReached& g) {
  return {{"task_id", g.task_id},
          {"robot_id", g.robot_id},
          {"cet", num(g.cet_s)},
          {"fixed", g.fixed_unknown_outbound},
          {"moving", g.moving_unknown_outbound},
          {"fixed_avoidance", num(g.fixed_avoidance_outbound_s)},
          {"moving_avoidance", num(g.moving_avoidance_outbound_s)},
          {"velocity", num(g.mean_velocity_outbound_mps)}};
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

Json result_json(const TaskResult& r) {
  return {{"task_id", r.task_id},
          {"route", route_json(r.route)},
          {"started_at", num(r.started_at_s)},
          {"deadline", num(r.deadline_s)},
          {"pt", num(r.partial_time_s)},
          {"tt", num(r.total_time_s)},
          {"fixed_out", r.fixed_unknown_outbound},
          {"fixed_ret", r.fixed_unknown_return},
          {"moving_out", r.moving_unknown_outbound},
          {"moving_ret", r.moving_unknown_return},
          {"velocity", num(r.mean_velocity_mps)},
          {"known", points_json(r.known_obstacles)},
          {"end", to_string(r.end)}};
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

Json booking_json(const Bookkeeping& b) {
  Json j;
  j["deadline_met"] = b.deadline_met;
  j["main"] = b.main_record ? history_json(*b.main_record) : Json(nullptr);
  j["auxiliary"] = b.auxiliary_record ? auxiliary_json(*b.auxiliary_record) : Json(nullptr);
  j["correct"] = b.prediction_correct ? Json(*b.prediction_correct) : Json(nullptr);
  return j;
}

Bookkeeping booking_of(const Json& j) {
  Bookkeeping b;
  b.deadline_met = j.at("deadline_met").get<bool>();
  if (!j.at("main").is_null()) b.main_record = history_of(j.at("main"));
  if (!j.at("auxiliary").is_null()) b.auxiliary_record = auxiliary_of(j.at("auxiliary"));
  if (!j.at("correct").is_null()) b.prediction_correct = j.at("correct").get<bool>();
  return b;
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
  Json j;
  j["seq"] = e.seq;
  j["op"] = to_string(e.op);
  switch (e.op) {
    case JournalOp::PutEnvironment:
      j["environment"] = {{"id", e.environment.id},
                          {"time_zone", e.environment.time_zone},
                          {"capacity", e.environment.history_capacity}};
      break;
    case JournalOp::SetRouteCapacity:
      j["route"] = route_json(e.route);
      j["capacity"] = e.capacity ? Json(*e.capacity) : Json(nullptr);
      j["tolerance"] = e.rule.tolerance_m;
      break;
    case JournalOp::AddHistory:
      j["record"] = history_json(e.history);
      j["tolerance"] = e.rule.tolerance_m;
      break;
    case JournalOp::AddAuxiliary:
      j["record"] = auxiliary_json(e.auxiliary);
      j["tolerance"] = e.rule.tolerance_m;
      break;
    case JournalOp::StartTask:
      j["started"] = started_json(e.started);
      j["snapshot"] = e.snapshot ? Json::parse(snapshot_to_json(*e.snapshot)) : Json(nullptr);
      break;
    case JournalOp::RecordGoal:
      j["goal"] = goal_json(e.goal);
      j["prediction"] = Json::parse(prediction_to_json(e.prediction));
      break;
    case JournalOp::FinishTask:
      j["result"] = result_json(e.result);
      j["booking"] = booking_json(e.booking);
      j["tolerance"] = e.rule.tolerance_m;
      break;
    case JournalOp::AbandonTask:
      j["task_id"] = e.task_id;
      break;
    case JournalOp::AuxiliaryRetention:
      j["cutoff_s"] = e.retention.cutoff_s ? Json(*e.retention.cutoff_s) : Json(nullptr);
      j["max_per_trip"] =
          e.retention.max_per_trip ? Json(*e.retention.max_per_trip) : Json(nullptr);
      j["environments"] = e.retention.environments;
      break;
  }
  return j.dump();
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
