#include <punctual/sim/FleetManager.hpp>

#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace punctual::sim {
namespace {

double parse_number(const std::string& text, const std::string& field) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || text.empty() || !std::isfinite(v)) {
    throw std::invalid_argument(field + ": '" + text + "' is not a number");
  }
  return v;
}

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::string part;
  std::istringstream in(text);
  while (std::getline(in, part, sep)) {
    out.push_back(part);
  }
  if (!text.empty() && text.back() == sep) {
    out.emplace_back();
  }
  return out;
}

}  // namespace

const char* to_string(CorrectiveAction action) {
  switch (action) {
    case CorrectiveAction::Log: return "log";
    case CorrectiveAction::Cancel: return "cancel";
    case CorrectiveAction::Reassign: return "reassign";
  }
  return "log";
}

CorrectiveAction parse_corrective_action(const std::string& name) {
  if (name == "log") {
    return CorrectiveAction::Log;
  }
  if (name == "cancel") {
    return CorrectiveAction::Cancel;
  }
  if (name == "reassign") {
    return CorrectiveAction::Reassign;
  }
  throw std::invalid_argument("action: must be log, cancel or reassign, got '" + name + "'");
}

DeadlinePolicy parse_deadline_policy(const std::string& text, const std::string& field) {
  const std::vector<std::string> p = split(text, ':');
  DeadlinePolicy d;
  const std::string usage =
      " (fixed:VALUE, uniform:MIN:MAX or tat:OFFSET_MIN:OFFSET_MAX[:MIN_HISTORY[:FALLBACK]])";
  if (p.empty()) {
    throw std::invalid_argument(field + ": empty" + usage);
  }
  if (p[0] == "fixed" && p.size() == 2) {
    d.kind = DeadlinePolicy::Kind::Fixed;
    d.value_s = parse_number(p[1], field);
    if (!(d.value_s > 0.0)) {
      throw std::invalid_argument(field + ": a fixed deadline must be > 0");
    }
  } else if (p[0] == "uniform" && p.size() == 3) {
    d.kind = DeadlinePolicy::Kind::Uniform;
    d.min_s = parse_number(p[1], field);
    d.max_s = parse_number(p[2], field);
    if (!(d.min_s > 0.0) || !(d.max_s >= d.min_s)) {
      throw std::invalid_argument(field + ": uniform needs 0 < MIN <= MAX");
    }
  } else if (p[0] == "tat" && p.size() >= 3 && p.size() <= 5) {
    d.kind = DeadlinePolicy::Kind::RelativeToTat;
    d.offset_min_s = parse_number(p[1], field);
    d.offset_max_s = parse_number(p[2], field);
    if (!(d.offset_max_s >= d.offset_min_s)) {
      throw std::invalid_argument(field + ": tat needs OFFSET_MIN <= OFFSET_MAX");
    }
    if (p.size() >= 4) {
      const double n = parse_number(p[3], field);
      if (n < 1.0 || n != std::floor(n)) {
        throw std::invalid_argument(field + ": MIN_HISTORY must be a whole number >= 1");
      }
      d.min_history = static_cast<std::size_t>(n);
    }
    if (p.size() == 5) {
      d.fallback_s = parse_number(p[4], field);
      if (!(d.fallback_s > 0.0)) {
        throw std::invalid_argument(field + ": FALLBACK must be > 0");
      }
    }
  } else {
    throw std::invalid_argument(field + ": cannot read '" + text + "'" + usage);
  }
  return d;
}

FleetManager::FleetManager(FleetConfig config, EstimateSource* estimates)
    : config_(std::move(config)),
      estimates_(estimates),
      rng_(mix_seed(config_.seed, hash_name("fleet-manager"))) {}

FleetManager::~FleetManager() = default;

void FleetManager::attach(Simulation* sim) { sim_ = sim; }

double FleetManager::deadline_for(const RouteKey& route, std::string& source) {
  const DeadlinePolicy& p =
      config_.deadline ? *config_.deadline : sim_->scenario().tasks.deadline;
  switch (p.kind) {
    case DeadlinePolicy::Kind::Fixed:
      source = "fixed";
      return p.value_s;
    case DeadlinePolicy::Kind::Uniform:
      source = "uniform";
      return rng_.uniform(p.min_s, p.max_s);
    case DeadlinePolicy::Kind::RelativeToTat: {
      // Drawn whether or not it is used, so that the stream does not depend on the answer.
      const double offset = rng_.uniform(p.offset_min_s, p.offset_max_s);
      std::optional<RouteStatistics> stats;
      if (estimates_ != nullptr) {
        stats = estimates_->estimate(route);
      }
      if (!stats || stats->count < p.min_history) {
        source = "fallback";
        return p.fallback_s;
      }
      source = "tat";
      return std::max(1.0, stats->tat_s + offset);
    }
  }
  source = "fixed";
  return p.value_s;
}

std::optional<TaskOrder> FleetManager::next_task(const std::string& robot, double t_s) {
  if (sim_ == nullptr) {
    throw std::logic_error("FleetManager::next_task before attach()");
  }
  std::optional<TaskOrder> order;
  auto promised = takeovers_.find(robot);
  if (promised != takeovers_.end() && !promised->second.empty()) {
    order = promised->second.front();
    promised->second.pop_front();
  } else {
    order = sim_->next_task(robot, t_s);  // the scenario's generator: route and id
    if (order && !config_.run_id.empty()) {
      order->task_id = config_.run_id + "-" + order->task_id;
    }
  }
  if (!order) {
    return std::nullopt;
  }
  std::string source;
  order->deadline_s = deadline_for(sim_->scenario().route_key(order->home, order->goal), source);
  TaskFleetInfo info;
  info.task_id = order->task_id;
  info.robot = robot;
  info.deadline_s = order->deadline_s;
  info.deadline_source = source;
  std::lock_guard<std::mutex> lock(mutex_);
  auto known = tasks_.find(order->task_id);
  if (known != tasks_.end()) {
    info.action = known->second.action;  // "takeover:<task>", set when it was promised
  }
  tasks_[order->task_id] = info;
  if (known == tasks_.end()) {
    order_.push_back(order->task_id);
  }
  ++stats_.assigned;
  return order;
}

void FleetManager::on_event(Redraw event, double t_s) {
  if (sim_ != nullptr) {
    sim_->on_event(event, t_s);
  }
}

void FleetManager::publish_prediction(const PredictionMessage& message) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = tasks_.find(message.task_id);
  if (it == tasks_.end() || it->second.prediction) {
    return;  // not ours, or a republished one
  }
  it->second.prediction = message.prediction;
  ++stats_.predictions;
  if (message.prediction.mode == Mode::Prediction) {
    ++stats_.prediction_mode;
  }
  if (message.prediction.verdict == Verdict::Miss) {
    ++stats_.predicted_miss;
    pending_.push_back(Pending{message.task_id, it->second.robot});
  }
}

void FleetManager::publish_outcome(const OutcomeMessage& message) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = tasks_.find(message.task_id);
  if (it == tasks_.end() || it->second.outcome) {
    return;
  }
  it->second.outcome = message;
  ++stats_.outcomes;
  if (message.has_correctness) {
    ++stats_.judged;
    stats_.correct += message.prediction_correct ? 1U : 0U;
  }
}

void FleetManager::publish_summary(const EnvironmentSummary& /*summary*/) {}

void FleetManager::publish_estimate(const EstimateReply& /*reply*/) {}

void FleetManager::after_step() {
  std::vector<Pending> todo;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    todo.swap(pending_);
  }
  for (const Pending& p : todo) {
    std::string action;
    switch (config_.action) {
      case CorrectiveAction::Log:
        action = "log";
        break;
      case CorrectiveAction::Cancel: {
        SimRobot* robot = sim_->find_robot(p.robot);
        const bool ours = robot != nullptr && robot->order() && robot->order()->task_id == p.task_id;
        if (ours && robot->cancel(sim_->time_s())) {
          action = "cancel";
          std::lock_guard<std::mutex> lock(mutex_);
          ++stats_.cancelled;
        } else {
          action = "log";  // the task is over already: nothing to cancel
        }
        break;
      }
      case CorrectiveAction::Reassign:
        reassign(p);
        continue;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    tasks_[p.task_id].action = action;
  }
}

void FleetManager::reassign(const Pending& p) {
  SimRobot* robot = sim_->find_robot(p.robot);
  if (robot == nullptr || !robot->order() || robot->order()->task_id != p.task_id) {
    std::lock_guard<std::mutex> lock(mutex_);
    tasks_[p.task_id].action = "log";
    return;
  }
  const std::string goal = robot->order()->goal;
  const Vec2 where = sim_->scenario().station(goal).position;
  SimRobot* best = nullptr;
  double best_d = std::numeric_limits<double>::infinity();
  for (const auto& r : sim_->robots()) {
    if (r.get() == robot || r->phase() != SimRobot::Phase::Idle) {
      continue;
    }
    auto promised = takeovers_.find(r->name());
    if (promised != takeovers_.end() && !promised->second.empty()) {
      continue;
    }
    const double d = (r->pose().position - where).norm();
    if (d < best_d) {
      best_d = d;
      best = r.get();
    }
  }
  if (best == nullptr) {
    std::lock_guard<std::mutex> lock(mutex_);
    tasks_[p.task_id].action = "reassign-none";
    return;
  }
  const RobotDef* def = nullptr;
  for (const RobotDef& d : sim_->scenario().robots) {
    if (d.name == best->name()) {
      def = &d;
    }
  }
  TaskOrder takeover;
  char id[32];
  std::snprintf(id, sizeof id, "t%04zu", ++takeover_seq_);
  takeover.task_id = (config_.run_id.empty() ? "" : config_.run_id + "-") +
                     sim_->scenario().name + "-" + best->name() + "-" + id;
  takeover.home = def->home;
  takeover.goal = goal;
  takeovers_[best->name()].push_back(takeover);
  robot->cancel(sim_->time_s());
  std::lock_guard<std::mutex> lock(mutex_);
  tasks_[p.task_id].action = "reassign:" + best->name();
  TaskFleetInfo promised;
  promised.task_id = takeover.task_id;
  promised.robot = best->name();
  promised.action = "takeover:" + p.task_id;
  tasks_[takeover.task_id] = promised;
  order_.push_back(takeover.task_id);
  ++stats_.reassigned;
}

std::optional<TaskFleetInfo> FleetManager::info(const std::string& task_id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = tasks_.find(task_id);
  if (it == tasks_.end()) {
    return std::nullopt;
  }
  return it->second;
}

std::vector<TaskFleetInfo> FleetManager::tasks() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<TaskFleetInfo> out;
  out.reserve(order_.size());
  for (const std::string& id : order_) {
    out.push_back(tasks_.at(id));
  }
  return out;
}

FleetStats FleetManager::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

}  // namespace punctual::sim
