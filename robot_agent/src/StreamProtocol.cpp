#include <punctual/agent/StreamProtocol.hpp>

#include <cmath>
#include <istream>
#include <limits>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

namespace punctual {

namespace {

using nlohmann::json;

[[noreturn]] void fail(const std::string& field, const std::string& why) {
  throw std::invalid_argument("field '" + field + "': " + why);
}

const json& member(const json& object, const char* name, const std::string& path) {
  auto it = object.find(name);
  if (it == object.end()) fail(path + name, "missing");
  return *it;
}

double number(const json& value, const std::string& field) {
  if (!value.is_number()) fail(field, "must be a number");
  const double v = value.get<double>();
  if (!std::isfinite(v)) fail(field, "must be finite");
  return v;
}

double required_number(const json& object, const char* name, const std::string& path = "") {
  return number(member(object, name, path), path + name);
}

double optional_number(const json& object, const char* name, double fallback,
                       const std::string& path = "") {
  auto it = object.find(name);
  if (it == object.end()) return fallback;
  return number(*it, path + name);
}

std::string required_string(const json& object, const char* name) {
  const json& v = member(object, name, "");
  if (!v.is_string()) fail(name, "must be a string");
  std::string s = v.get<std::string>();
  if (s.empty()) fail(name, "must not be empty");
  return s;
}

Point point(const json& value, const std::string& field) {
  if (!value.is_object()) fail(field, "must be an object with x and y");
  return Point{required_number(value, "x", field + "."), required_number(value, "y", field + ".")};
}

Station station(const json& object, const char* name) {
  const std::string field = name;
  const json& v = member(object, name, "");
  if (!v.is_object()) fail(field, "must be an object");
  Station s;
  if (auto it = v.find("name"); it != v.end()) {
    if (!it->is_string()) fail(field + ".name", "must be a string");
    s.name = it->get<std::string>();
  }
  const bool has_x = v.contains("x");
  const bool has_y = v.contains("y");
  if (has_x != has_y) fail(field, "give both x and y, or neither");
  if (has_x) {
    s.position = point(v, field);
  } else if (s.name.empty()) {
    fail(field, "needs a name or coordinates");
  } else {
    s.has_position = false;  // by name only: never matched by coordinates
  }
  return s;
}

StreamTask parse_task(const json& j) {
  StreamTask t;
  TaskAssignment& a = t.assignment;
  a.task_id = required_string(j, "task_id");
  a.route.environment = required_string(j, "environment");
  a.route.home = station(j, "home");
  a.route.goal = station(j, "goal");
  a.deadline_s = required_number(j, "deadline_s");
  if (a.deadline_s <= 0.0) fail("deadline_s", "must be > 0");
  if (auto it = j.find("known_obstacles"); it != j.end()) {
    if (!it->is_array()) fail("known_obstacles", "must be an array of {x, y}");
    for (std::size_t i = 0; i < it->size(); ++i) {
      a.known_obstacles.push_back(point((*it)[i], "known_obstacles[" + std::to_string(i) + "]"));
    }
  }
  if (auto it = j.find("obstacle_signature"); it != j.end()) {
    if (!it->is_string()) fail("obstacle_signature", "must be a string");
    a.route.obstacle_signature = it->get<std::string>();
  }
  return t;
}

StreamPose parse_pose(const json& j) {
  StreamPose p;
  p.pose = Point{required_number(j, "x"), required_number(j, "y")};
  p.heading_rad = optional_number(j, "heading", 0.0);
  p.velocity_mps = optional_number(j, "velocity", 0.0);
  if (p.velocity_mps < 0.0) fail("velocity", "must be >= 0");
  if (j.contains("progress")) {
    p.leg_progress = required_number(j, "progress");
    if (p.leg_progress < 0.0 || p.leg_progress > 1.0) fail("progress", "must be in 0..1");
  }
  return p;
}

StreamStatus parse_status(const json& j) {
  const std::string s = required_string(j, "status");
  StreamStatus st;
  if (s == "goal_reached") {
    st.kind = StreamStatus::Kind::GoalReached;
  } else if (s == "leaving_goal") {
    st.kind = StreamStatus::Kind::LeavingGoal;
  } else if (s == "home_reached") {
    st.kind = StreamStatus::Kind::HomeReached;
  } else if (s == "cancelled") {
    st.kind = StreamStatus::Kind::Cancelled;
  } else if (s == "aborted") {
    st.kind = StreamStatus::Kind::Aborted;
  } else {
    fail("status", "unknown value '" + s +
                       "' (goal_reached, leaving_goal, home_reached, cancelled, aborted)");
  }
  return st;
}

StreamObstacle parse_obstacle(const json& j) {
  StreamObstacle o;
  const json& id = member(j, "id", "");
  if (!id.is_number_integer() || id.get<std::int64_t>() < 0 ||
      id.get<std::int64_t>() > std::numeric_limits<std::uint32_t>::max()) {
    fail("id", "must be an integer in 0..4294967295");
  }
  o.obstacle.id = static_cast<std::uint32_t>(id.get<std::int64_t>());
  const json& moving = member(j, "moving", "");
  if (!moving.is_boolean()) fail("moving", "must be true or false");
  o.obstacle.moving = moving.get<bool>();
  o.obstacle.position = Point{optional_number(j, "x", 0.0), optional_number(j, "y", 0.0)};
  o.obstacle.avoidance_time_s = optional_number(j, "avoidance_time_s", 0.0);
  if (o.obstacle.avoidance_time_s < 0.0) fail("avoidance_time_s", "must be >= 0");
  return o;
}

}  // namespace

std::optional<StreamLine> parse_stream_line(const std::string& line) {
  const auto first = line.find_first_not_of(" \t\r\n");
  if (first == std::string::npos || line[first] == '#') return std::nullopt;

  json j;
  try {
    j = json::parse(line);
  } catch (const json::exception& e) {
    throw std::invalid_argument(std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object()) throw std::invalid_argument("not a JSON object");

  StreamLine out;
  out.time_s = required_number(j, "time");
  if (out.time_s < 0.0) fail("time", "must be >= 0");
  const std::string type = required_string(j, "type");
  if (type == "task") {
    out.command = parse_task(j);
  } else if (type == "pose") {
    out.command = parse_pose(j);
  } else if (type == "status") {
    out.command = parse_status(j);
  } else if (type == "obstacle") {
    out.command = parse_obstacle(j);
  } else {
    fail("type", "unknown value '" + type + "' (task, pose, status, obstacle)");
  }
  return out;
}

StreamAgent::StreamAgent(TaskAgent& agent, ErrorHandler on_error)
    : agent_(agent), on_error_(std::move(on_error)) {}

bool StreamAgent::apply_line(const std::string& line, std::size_t line_number) {
  ++stats_.lines;
  try {
    const std::optional<StreamLine> parsed = parse_stream_line(line);
    if (!parsed) return true;
    const double t = parsed->time_s;
    struct Visitor {
      TaskAgent& agent;
      double t;
      void operator()(const StreamTask& c) const { agent.start(c.assignment, t); }
      void operator()(const StreamPose& c) const {
        agent.pose(c.pose, c.heading_rad, c.velocity_mps, t, c.leg_progress);
      }
      void operator()(const StreamObstacle& c) const { agent.obstacle(c.obstacle, t); }
      void operator()(const StreamStatus& c) const {
        switch (c.kind) {
          case StreamStatus::Kind::GoalReached: agent.goal_reached(t); break;
          case StreamStatus::Kind::LeavingGoal: agent.leave_goal(t); break;
          case StreamStatus::Kind::HomeReached: agent.home_reached(t); break;
          case StreamStatus::Kind::Cancelled: agent.cancel(t); break;
          case StreamStatus::Kind::Aborted: agent.abort(t); break;
        }
      }
    };
    std::visit(Visitor{agent_, t}, parsed->command);
    ++stats_.applied;
    return true;
  } catch (const std::exception& e) {
    // invalid_argument (malformed line) and InvalidTransition (wrong state) alike: the
    // robot stack gets told which line, and the agent keeps its state.
    ++stats_.errors;
    if (on_error_) on_error_("line " + std::to_string(line_number) + ": " + e.what());
    return false;
  }
}

void StreamAgent::reject_line(std::size_t line_number, const std::string& reason) {
  ++stats_.lines;
  ++stats_.errors;
  if (on_error_) on_error_("line " + std::to_string(line_number) + ": " + reason);
}

StreamStats StreamAgent::run(std::istream& in) {
  std::string line;
  while (std::getline(in, line)) {
    apply_line(line, stats_.lines + 1);
  }
  return stats_;
}

}  // namespace punctual
