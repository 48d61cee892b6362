#include <punctual/agent/TaskAgent.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

#include <punctual/core/Matching.hpp>

namespace punctual {

namespace {

bool finite_nonnegative(double v) { return std::isfinite(v) && v >= 0.0; }

// A number for an error message: 15 significant digits, never 300 (std::to_string(1e300)).
std::string shown(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.15g", v);
  return text;
}

void require_finite_time(double now_s) {
  if (!std::isfinite(now_s) || now_s < 0.0) {
    throw std::invalid_argument("now_s: must be finite and >= 0, got " + shown(now_s));
  }
}

// Longer than the wire carries: refused here, before anything is published or changed.
void require_length(const std::string& value, std::size_t limit, const char* field) {
  if (value.size() > limit) {
    throw std::invalid_argument(std::string(field) + ": is " + std::to_string(value.size()) +
                                " characters long, more than " + std::to_string(limit));
  }
}

void validate_assignment(const TaskAssignment& a) {
  if (a.task_id.empty()) throw std::invalid_argument("task_id: must not be empty");
  require_length(a.task_id, kWireMaxIdLength, "task_id");
  if (a.route.environment.empty()) {
    throw std::invalid_argument("route.environment: must not be empty");
  }
  require_length(a.route.environment, kWireMaxIdLength, "route.environment");
  require_length(a.route.home.name, kWireMaxIdLength, "route.home.name");
  require_length(a.route.goal.name, kWireMaxIdLength, "route.goal.name");
  require_length(a.route.obstacle_signature, kWireMaxSignatureLength, "route.obstacle_signature");
  if (a.known_obstacles.size() > kWireMaxKnownObstacles) {
    throw std::invalid_argument("known_obstacles: must be <= " +
                                std::to_string(kWireMaxKnownObstacles) + ", got " +
                                std::to_string(a.known_obstacles.size()) + " (the wire limit)");
  }
  validate_station(a.route.home, "route.home");
  validate_station(a.route.goal, "route.goal");
  if (!std::isfinite(a.deadline_s) || a.deadline_s <= 0.0) {
    throw std::invalid_argument("deadline_s: must be finite and > 0, got " +
                                shown(a.deadline_s));
  }
  for (const Point& p : a.known_obstacles) {
    if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m)) {
      throw std::invalid_argument("known_obstacles: coordinates must be finite");
    }
  }
}

}  // namespace

const char* to_string(TaskAgent::State state) {
  switch (state) {
    case TaskAgent::State::Idle: return "idle";
    case TaskAgent::State::Outbound: return "outbound";
    case TaskAgent::State::AtGoal: return "at_goal";
    case TaskAgent::State::Return: return "return";
    case TaskAgent::State::Done: return "done";
  }
  return "unknown";
}

TaskAgent::TaskAgent(std::string robot_id, AgentEventSink& sink, PlausibilityBounds bounds)
    : robot_id_(std::move(robot_id)), sink_(sink), bounds_(bounds) {
  if (robot_id_.empty()) throw std::invalid_argument("robot_id: must not be empty");
  require_length(robot_id_, kWireMaxIdLength, "robot_id");
  validate_bounds(bounds_, "bounds.");
}

template <typename Body>
void TaskAgent::atomically(Body&& body) {
  const State state = state_;
  const std::optional<TaskAssignment> assignment = assignment_;
  const TaskAccount account = account_;
  const std::optional<Point> last_pose = last_pose_;
  const double last_now_s = last_now_s_;
  try {
    body();
  } catch (...) {
    state_ = state;
    assignment_ = assignment;
    account_ = account;
    last_pose_ = last_pose;
    last_now_s_ = last_now_s;
    throw;
  }
}

template <typename Event, typename Publish>
void TaskAgent::publish(const Event& event, Publish&& to_sink) {
  if (auto bad = check_plausible(event, bounds_)) {
    throw std::invalid_argument(bad->field + ": " + bad->reason);
  }
  to_sink(event);
}

void TaskAgent::require(bool allowed, const char* action) const {
  if (!allowed) {
    throw InvalidTransition(std::string(action) + " is not allowed in state " +
                            to_string(state_));
  }
}

void TaskAgent::advance_clock(double now_s) {
  require_finite_time(now_s);
  if (now_s < last_now_s_) {
    throw std::invalid_argument("now_s: time went backwards (" + shown(now_s) +
                                " < " + shown(last_now_s_) + ")");
  }
  const bool running = state_ == State::Outbound || state_ == State::AtGoal || state_ == State::Return;
  if (running && now_s - account_.started_at_s > bounds_.max_time_s) {
    // The task's events would carry an elapsed time no service accepts: refuse the line
    // that says so, not the end of the task later.
    throw std::invalid_argument("now_s: the task would have run " +
                                shown(now_s - account_.started_at_s) + " s, more than " +
                                shown(bounds_.max_time_s) + " s");
  }
  last_now_s_ = now_s;
  account_.elapsed_s = now_s - account_.started_at_s;
}

Leg TaskAgent::leg() const {
  switch (state_) {
    case State::Outbound: return Leg::Outbound;
    case State::AtGoal: return Leg::AtGoal;
    case State::Return: return Leg::Return;
    case State::Idle:
    case State::Done: break;
  }
  return Leg::Done;
}

void TaskAgent::start(const TaskAssignment& assignment, double now_s) {
  atomically([&] {
    require(state_ == State::Idle || state_ == State::Done, "start");
    validate_assignment(assignment);
    require_finite_time(now_s);

    TaskAssignment a = assignment;
    if (a.route.obstacle_signature.empty()) {
      a.route.obstacle_signature = obstacle_signature(a.known_obstacles);
    }
    assignment_ = a;
    account_ = TaskAccount{};
    account_.task_id = a.task_id;
    account_.started_at_s = now_s;
    last_now_s_ = now_s;
    last_pose_.reset();
    state_ = State::Outbound;

    TaskStarted event;
    event.task_id = a.task_id;
    event.robot_id = robot_id_;
    event.route = a.route;
    event.known_obstacles = a.known_obstacles;
    event.deadline_s = a.deadline_s;
    event.started_at_s = now_s;
    publish(event, [&](const TaskStarted& e) { sink_.on_task_started(e); });
  });
}

void TaskAgent::pose(const Point& pose, double heading_rad, double velocity_mps, double now_s,
                     double leg_progress) {
  atomically([&] {
    require(state_ == State::Outbound || state_ == State::AtGoal || state_ == State::Return,
            "pose");
    if (!std::isfinite(pose.x_m) || !std::isfinite(pose.y_m)) {
      throw std::invalid_argument("pose: coordinates must be finite");
    }
    if (!std::isfinite(heading_rad)) throw std::invalid_argument("heading_rad: must be finite");
    if (!finite_nonnegative(velocity_mps)) {
      throw std::invalid_argument("velocity_mps: must be finite and >= 0");
    }
    if (std::isnan(leg_progress) || leg_progress > 1.0) {
      throw std::invalid_argument("leg_progress: must be in 0..1 (or negative: not known)");
    }
    const double previous_s = last_now_s_;
    advance_clock(now_s);

    if (last_pose_) {
      // Counted travel is at most what the top speed allows since the last pose: a longer
      // jump is the localisation's, not the robot's, and would make the task's mean speed
      // one that no service accepts.
      const double step =
          std::min(std::hypot(pose.x_m - last_pose_->x_m, pose.y_m - last_pose_->y_m),
                   bounds_.max_speed_mps * std::max(0.0, now_s - previous_s));
      account_.total_distance_m += step;
      if (state_ == State::Outbound) account_.outbound_distance_m += step;
    }
    last_pose_ = pose;

    TaskProgress event;
    event.task_id = account_.task_id;
    event.robot_id = robot_id_;
    event.pose = pose;
    event.heading_rad = heading_rad;
    event.velocity_mps = velocity_mps;
    event.leg = leg();
    event.elapsed_s = account_.elapsed_s;
    event.obstacles = account_.obstacles;
    event.leg_progress = leg_progress < 0.0 ? -1.0 : leg_progress;
    publish(event, [&](const TaskProgress& e) { sink_.on_progress(e); });
  });
}

void TaskAgent::obstacle(const UnknownObstacle& obstacle, double now_s) {
  atomically([&] {
    require(state_ == State::Outbound || state_ == State::AtGoal || state_ == State::Return,
            "obstacle");
    if (!finite_nonnegative(obstacle.avoidance_time_s)) {
      throw std::invalid_argument("avoidance_time_s: must be finite and >= 0");
    }
    if (!std::isfinite(obstacle.position.x_m) || !std::isfinite(obstacle.position.y_m)) {
      throw std::invalid_argument("obstacle position: coordinates must be finite");
    }
    if (auto why = check_position(obstacle.position, bounds_)) {
      throw std::invalid_argument("obstacle position: " + *why);
    }
    if (auto why = check_duration(obstacle.avoidance_time_s, bounds_)) {
      throw std::invalid_argument("avoidance_time_s: " + *why);
    }
    advance_clock(now_s);

    // One entry per tracker id and side of the goal: a box met on the way out and again on
    // the way back counts on both legs, each with its own avoidance time. The goal belongs to
    // the way back (its sightings come after the prediction).
    const Leg here = leg();
    const bool outbound = here == Leg::Outbound;
    auto it = std::find_if(account_.obstacles.begin(), account_.obstacles.end(),
                           [&](const UnknownObstacle& o) {
                             return o.id == obstacle.id && (o.leg == Leg::Outbound) == outbound;
                           });
    if (it == account_.obstacles.end()) {
      // The wire carries at most this many entries per task: one more would make every
      // later TaskProgress unpublishable, so this obstacle is refused and the task goes on.
      if (account_.obstacles.size() >= kWireMaxUnknownObstacles) {
        throw std::invalid_argument(
            "obstacle id " + std::to_string(obstacle.id) + ": the task already has " +
            std::to_string(kWireMaxUnknownObstacles) +
            " unknown-obstacle entries, the wire limit; refused (the task goes on)");
      }
      UnknownObstacle o = obstacle;
      o.leg = here;
      account_.obstacles.push_back(o);
    } else {
      // The first sighting on this side stays (leg, position); classification and avoidance
      // time are the tracker's latest word on the obstacle for this leg.
      it->moving = obstacle.moving;
      it->avoidance_time_s = obstacle.avoidance_time_s;
    }
    tally();
  });
}

void TaskAgent::tally() {
  account_.fixed_outbound = account_.moving_outbound = 0;
  account_.fixed_return = account_.moving_return = 0;
  account_.fixed_avoidance_outbound_s = account_.moving_avoidance_outbound_s = 0.0;
  account_.fixed_avoidance_return_s = account_.moving_avoidance_return_s = 0.0;
  for (const UnknownObstacle& o : account_.obstacles) {
    const bool outbound = o.leg == Leg::Outbound;
    if (o.moving) {
      (outbound ? account_.moving_outbound : account_.moving_return) += 1;
      (outbound ? account_.moving_avoidance_outbound_s : account_.moving_avoidance_return_s) +=
          o.avoidance_time_s;
    } else {
      (outbound ? account_.fixed_outbound : account_.fixed_return) += 1;
      (outbound ? account_.fixed_avoidance_outbound_s : account_.fixed_avoidance_return_s) +=
          o.avoidance_time_s;
    }
  }
}

void TaskAgent::goal_reached(double now_s) {
  atomically([&] {
    require(state_ == State::Outbound, "goal_reached");
    advance_clock(now_s);
    account_.partial_time_s = account_.elapsed_s;
    state_ = State::AtGoal;

    GoalReached event;
    event.task_id = account_.task_id;
    event.robot_id = robot_id_;
    event.cet_s = account_.partial_time_s;
    event.fixed_unknown_outbound = account_.fixed_outbound;
    event.moving_unknown_outbound = account_.moving_outbound;
    event.fixed_avoidance_outbound_s = account_.fixed_avoidance_outbound_s;
    event.moving_avoidance_outbound_s = account_.moving_avoidance_outbound_s;
    event.mean_velocity_outbound_mps =
        account_.partial_time_s > 0.0 ? account_.outbound_distance_m / account_.partial_time_s
                                      : 0.0;
    publish(event, [&](const GoalReached& e) { sink_.on_goal_reached(e); });
  });
}

void TaskAgent::leave_goal(double now_s) {
  atomically([&] {
    require(state_ == State::AtGoal, "leave_goal");
    advance_clock(now_s);
    state_ = State::Return;
  });
}

void TaskAgent::home_reached(double now_s) {
  require(state_ == State::AtGoal || state_ == State::Return, "home_reached");
  finish(EndReason::Completed, now_s);
}

void TaskAgent::cancel(double now_s) {
  require(state_ == State::Outbound || state_ == State::AtGoal || state_ == State::Return,
          "cancel");
  finish(EndReason::Cancelled, now_s);
}

void TaskAgent::abort(double now_s) {
  require(state_ == State::Outbound || state_ == State::AtGoal || state_ == State::Return,
          "abort");
  finish(EndReason::Aborted, now_s);
}

void TaskAgent::abandon() {
  require(in_flight(), "abandon");
  finish(EndReason::Abandoned, last_now_s_);
}

void TaskAgent::finish(EndReason end, double now_s) {
  atomically([&] {
    advance_clock(now_s);
    // A task that never reached its goal spent all its time on the way out.
    if (state_ == State::Outbound) account_.partial_time_s = account_.elapsed_s;
    state_ = State::Done;

    TaskFinished event;
    event.task_id = account_.task_id;
    event.robot_id = robot_id_;
    event.partial_time_s = account_.partial_time_s;
    event.total_time_s = account_.elapsed_s;
    event.fixed_unknown_outbound = account_.fixed_outbound;
    event.fixed_unknown_return = account_.fixed_return;
    event.moving_unknown_outbound = account_.moving_outbound;
    event.moving_unknown_return = account_.moving_return;
    event.mean_velocity_mps =
        account_.elapsed_s > 0.0 ? account_.total_distance_m / account_.elapsed_s : 0.0;
    event.end = end;
    publish(event, [&](const TaskFinished& e) { sink_.on_task_finished(e); });
  });
}

}  // namespace punctual
