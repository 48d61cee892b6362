#include <punctual/dashboard/Dashboard.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <nlohmann/json.hpp>

#include <punctual/core/Printable.hpp>

namespace punctual::dashboard {

using nlohmann::json;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::size_t kFinishedRemembered = 8;  // ended tasks per robot whose late samples are ignored

// A number, or null for NaN and infinities (JSON has neither).
json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json prediction_json(const PredictionMessage& m) {
  const Prediction& p = m.prediction;
  return json{{"verdict", to_string(p.verdict)},
              {"formula_verdict", to_string(p.formula_verdict)},
              {"mode", to_string(p.mode)},
              {"history_count", p.history_count},
              {"min_history", p.min_history},
              {"dl", num(p.deadline_s)},
              {"cet", num(p.cet_s)},
              {"pat", num(p.pat_s)},
              {"tat", num(p.tat_s)},
              {"tafo", num(p.tafo_s)},
              {"tafo_formula", num(p.tafo_formula_s)},
              {"tmo", num(p.tmo_s)},
              {"aux", num(p.auxiliary_correction_s)},
              {"criterion", to_string(p.criterion)},
              {"reduced", p.reduced},
              {"remaining", num(p.remaining_s)},
              {"estimated_return", num(p.estimated_return_s)},
              {"slack", num(p.slack_s)},
              {"p_miss", p.miss_probability >= 0.0 ? num(p.miss_probability) : json(nullptr)},
              {"predictor", p.predictor},
              {"made_at_s", num(m.made_at_s)}};
}

}  // namespace

struct Dashboard::TaskView {
  std::string id;
  Leg leg = Leg::Outbound;
  double elapsed_s = kNaN;
  double deadline_s = kNaN;
  double expected_total_s = kNaN;
  double sigma_s = kNaN;
  double p_miss = kNaN;
  bool warning = false;
  std::optional<Mode> mode;
  std::size_t history_count = 0;
  std::size_t min_history = 0;
  std::optional<PredictionMessage> prediction;
  std::int64_t since_ms = 0;
};

struct Dashboard::RobotView {
  std::string id;
  std::string environment;
  bool has_pose = false;
  double x = 0.0, y = 0.0, heading = 0.0, velocity = 0.0;
  std::int64_t seen_ms = 0;
  std::optional<TaskView> task;
  std::deque<std::string> finished;
};

struct Dashboard::EnvironmentView {
  std::string id;
  std::shared_ptr<const MapInfo> map;
  std::optional<EnvironmentSummary> summary;
  std::int64_t summary_ms = 0;
  std::deque<bool> window;     // latest judged outcomes, true = right
  std::deque<json> points;     // [t_ms, cumulative rate, judged, windowed rate]
  std::uint64_t last_point_judged = std::numeric_limits<std::uint64_t>::max();
  std::size_t thinning = 1;    // keep every n-th point once full
  std::size_t since_kept = 0;
};

const char* to_string(Risk risk) {
  switch (risk) {
    case Risk::Idle: return "idle";
    case Risk::Learning: return "learning";
    case Risk::Ok: return "ok";
    case Risk::Warning: return "warning";
    case Risk::Miss: return "miss";
  }
  return "idle";
}

void validate_limits(const DashboardLimits& l) {
  auto positive = [](std::size_t v, std::size_t max, const char* field) {
    if (v == 0 || v > max) {
      throw std::invalid_argument(std::string(field) + ": must be 1.." + std::to_string(max) +
                                  ", got " + std::to_string(v));
    }
  };
  positive(l.max_robots, 100000, "max_robots");
  positive(l.max_environments, 10000, "max_environments");
  positive(l.recent_outcomes, 10000, "recent_outcomes");
  positive(l.rate_points, 100000, "rate_points");
  positive(l.rate_window, 100000, "rate_window");
  positive(l.queue_capacity, 1000000, "queue_capacity");
  positive(l.max_clients, 1024, "max_clients");
  if (!(l.risk_probability > 0.0 && l.risk_probability <= 1.0)) {
    throw std::invalid_argument("risk_probability: must be in (0, 1]");
  }
}

Dashboard::Dashboard(DashboardLimits limits, Clock clock)
    : limits_(limits), clock_(std::move(clock)) {
  validate_limits(limits_);
  if (!clock_) throw std::invalid_argument("clock: must be given");
  // Sequence numbers start from the start time (a thousand a millisecond), so that every id
  // of a restarted dashboard is above any id of the one before: a browser that resumes across
  // a restart is sent the latest of every key.
  seq_ = static_cast<std::uint64_t>(std::max<std::int64_t>(0, clock_())) * 1000;
  first_seq_ = seq_;
}

Dashboard::~Dashboard() {
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& q : clients_) q->close();
}

void Dashboard::add_map(MapInfo map) {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::string id = map.environment;
  EnvironmentView* e = environment(id);
  if (e == nullptr) return;
  e->map = std::make_shared<const MapInfo>(std::move(map));
  emit_environment(*e, false);
}

std::shared_ptr<const MapInfo> Dashboard::map(const std::string& environment_id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = environments_.find(environment_id);
  return it == environments_.end() ? nullptr : it->second->map;
}

Dashboard::RobotView* Dashboard::robot(const std::string& id) {
  auto it = robots_.find(id);
  if (it != robots_.end()) return it->second.get();
  if (robots_.size() >= limits_.max_robots) {
    ++ignored_;
    return nullptr;
  }
  auto r = std::make_unique<RobotView>();
  r->id = id;
  return robots_.emplace(id, std::move(r)).first->second.get();
}

Dashboard::EnvironmentView* Dashboard::environment(const std::string& id) {
  auto it = environments_.find(id);
  if (it != environments_.end()) return it->second.get();
  if (environments_.size() >= limits_.max_environments) {
    ++ignored_;
    return nullptr;
  }
  auto e = std::make_unique<EnvironmentView>();
  e->id = id;
  EnvironmentView* raw = e.get();
  environments_.emplace(id, std::move(e));
  emit_environment(*raw, false);
  return raw;
}

// The robot's task `task_id`: the current one, or a new one replacing it; nullptr for a task
// that already ended (a late sample).
Dashboard::TaskView* Dashboard::task_of(RobotView& r, const std::string& task_id,
                                        const std::string& environment_id) {
  if (!environment_id.empty() && r.environment != environment_id) {
    if (environment(environment_id) != nullptr) r.environment = environment_id;
  }
  if (r.task && r.task->id == task_id) return &*r.task;
  if (std::find(r.finished.begin(), r.finished.end(), task_id) != r.finished.end()) return nullptr;
  r.task.emplace();
  r.task->id = task_id;
  r.task->since_ms = clock_();
  return &*r.task;
}

void Dashboard::on_progress(const TaskProgress& m) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++messages_;
  RobotView* r = robot(m.robot_id);
  if (r == nullptr) return;
  r->has_pose = true;
  r->x = m.pose.x_m;
  r->y = m.pose.y_m;
  r->heading = m.heading_rad;
  r->velocity = m.velocity_mps;
  r->seen_ms = clock_();
  if (m.leg != Leg::Done) {
    if (TaskView* t = task_of(*r, m.task_id, "")) {
      if (!(t->elapsed_s > m.elapsed_s)) {  // NaN or older
        t->elapsed_s = m.elapsed_s;
        t->leg = m.leg;
      }
    }
  }
  emit_robot(*r);
}

void Dashboard::on_task_accepted(const TaskAcceptedMessage& m) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++messages_;
  RobotView* r = robot(m.robot_id);
  if (r == nullptr) return;
  TaskView* t = task_of(*r, m.task_id, m.environment);
  if (t == nullptr) return;
  t->deadline_s = m.deadline_s;
  if (std::isnan(t->expected_total_s)) t->expected_total_s = m.expected_total_s;
  if (!t->prediction) t->mode = m.mode;
  t->history_count = m.history_count;
  t->min_history = m.min_history;
  if (std::isnan(t->elapsed_s)) t->elapsed_s = 0.0;
  emit_robot(*r);
}

void Dashboard::on_early_warning(const EarlyWarningMessage& m) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++messages_;
  RobotView* r = robot(m.robot_id);
  if (r == nullptr) return;
  TaskView* t = task_of(*r, m.task_id, m.environment);
  if (t == nullptr) return;
  t->deadline_s = m.deadline_s;
  t->expected_total_s = m.expected_total_s;
  t->sigma_s = m.sigma_s;
  t->warning = m.warning;
  if (!t->prediction || !(t->prediction->prediction.miss_probability >= 0.0)) {
    t->p_miss = m.miss_probability;
  }
  if (!(t->elapsed_s > m.elapsed_s)) {
    t->elapsed_s = m.elapsed_s;
    t->leg = m.leg;
  }
  emit_robot(*r);
}

void Dashboard::on_prediction(const PredictionMessage& m) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++messages_;
  RobotView* r = robot(m.robot_id);
  if (r == nullptr) return;
  TaskView* t = task_of(*r, m.task_id, m.environment);
  if (t == nullptr) return;
  t->prediction = m;
  t->mode = m.prediction.mode;
  t->deadline_s = m.prediction.deadline_s;
  t->history_count = m.prediction.history_count;
  t->min_history = m.prediction.min_history;
  if (m.prediction.miss_probability >= 0.0) t->p_miss = m.prediction.miss_probability;
  if (std::isfinite(m.prediction.estimated_return_s)) {
    t->expected_total_s = m.prediction.cet_s + m.prediction.estimated_return_s;
  }
  if (!(t->elapsed_s > m.prediction.cet_s)) {
    t->elapsed_s = m.prediction.cet_s;
    t->leg = Leg::AtGoal;
  }
  emit_robot(*r);
}

void Dashboard::on_outcome(const OutcomeMessage& m) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++messages_;
  const std::int64_t now = clock_();
  EnvironmentView* e = m.environment.empty() ? nullptr : environment(m.environment);
  json o{{"task", m.task_id},
         {"robot", m.robot_id},
         {"environment", m.environment},
         {"mode", to_string(m.mode)},
         {"verdict", to_string(m.verdict)},
         {"deadline_met", m.deadline_met},
         {"judged", m.has_correctness},
         {"correct", m.prediction_correct},
         {"deadline_s", num(m.deadline_s)},
         {"total_time_s", num(m.total_time_s)},
         {"end", to_string(m.end)},
         {"at_ms", now}};
  if (RobotView* r = robot(m.robot_id)) {
    if (r->task && r->task->id == m.task_id) r->task.reset();
    if (std::find(r->finished.begin(), r->finished.end(), m.task_id) == r->finished.end()) {
      r->finished.push_back(m.task_id);
      if (r->finished.size() > kFinishedRemembered) r->finished.pop_front();
    }
    if (!m.environment.empty() && e != nullptr) r->environment = m.environment;
    emit_robot(*r);
  }
  const std::string key = "outcome/" + m.task_id;
  outcomes_.erase(std::remove_if(outcomes_.begin(), outcomes_.end(),
                                 [&](const auto& kv) { return kv.first == key; }),
                  outcomes_.end());
  std::string data = o.dump();
  outcomes_.emplace_front(key, data);
  while (outcomes_.size() > limits_.recent_outcomes) {
    latest_.erase(outcomes_.back().first);
    outcomes_.pop_back();
  }
  emit("outcome", key, std::move(data));
  if (e != nullptr && m.has_correctness) {
    e->window.push_back(m.prediction_correct);
    if (e->window.size() > limits_.rate_window) e->window.pop_front();
  }
}

void Dashboard::on_summary(const EnvironmentSummary& s) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++messages_;
  EnvironmentView* e = environment(s.environment);
  if (e == nullptr) return;
  e->summary = s;
  e->summary_ms = clock_();
  bool with_point = false;
  if (s.judged > 0 && s.judged != e->last_point_judged) {
    e->last_point_judged = s.judged;
    double window_rate = kNaN;
    if (!e->window.empty()) {
      window_rate = static_cast<double>(std::count(e->window.begin(), e->window.end(), true)) /
                    static_cast<double>(e->window.size());
    }
    json point = json::array({e->summary_ms, num(s.correct_rate), s.judged, num(window_rate)});
    // Past rate_points, keep every other point, and from then on every thinning-th one:
    // the chart covers the whole run at a bounded size.
    if (++e->since_kept >= e->thinning) {
      e->since_kept = 0;
      e->points.push_back(point);
      if (e->points.size() > limits_.rate_points) {
        std::deque<json> kept;
        for (std::size_t i = 0; i < e->points.size(); i += 2) kept.push_back(e->points[i]);
        e->points = std::move(kept);
        e->thinning *= 2;
      }
    }
    with_point = true;
    // The latest point goes out with the event even when thinned from the history.
    json data = json::parse(environment_json(*e, false, false));
    data["point"] = point;
    emit("environment", "env/" + e->id, data.dump());
    return;
  }
  emit_environment(*e, with_point);
}

void Dashboard::on_rejected(const std::string& reason) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++rejected_;
  last_rejected_ = printable(reason.substr(0, 300));
  emit_counters();
}

void Dashboard::emit(const std::string& type, const std::string& key, std::string data) {
  auto event = std::make_shared<Event>();
  event->seq = ++seq_;
  event->type = type;
  event->key = key;
  event->data = std::move(data);
  EventPtr shared = event;
  latest_[key] = shared;
  for (const auto& q : clients_) dropped_ += q->push(shared);
}

void Dashboard::emit_robot(const RobotView& r) { emit("robot", "robot/" + r.id, robot_json(r)); }

void Dashboard::emit_environment(const EnvironmentView& e, bool with_point) {
  emit("environment", "env/" + e.id, environment_json(e, false, with_point));
}

void Dashboard::emit_counters() {
  json c{{"rejected_samples", rejected_}, {"last_rejected", last_rejected_}, {"ignored", ignored_}};
  emit("counters", "counters", c.dump());
}

std::string Dashboard::robot_json(const RobotView& r) const {
  json j{{"robot", r.id},
         {"environment", r.environment},
         {"seen_ms", r.seen_ms}};
  if (r.has_pose) {
    j["pose"] = {{"x", num(r.x)}, {"y", num(r.y)}, {"heading", num(r.heading)},
                 {"velocity", num(r.velocity)}};
  } else {
    j["pose"] = nullptr;
  }
  Risk risk = Risk::Idle;
  if (r.task) {
    const TaskView& t = *r.task;
    json task{{"id", t.id},
              {"leg", to_string(t.leg)},
              {"elapsed_s", num(t.elapsed_s)},
              {"deadline_s", num(t.deadline_s)},
              {"expected_total_s", num(t.expected_total_s)},
              {"sigma_s", num(t.sigma_s)},
              {"p_miss", num(t.p_miss)},
              {"warning", t.warning},
              {"mode", t.mode ? json(to_string(*t.mode)) : json(nullptr)},
              {"history_count", t.history_count},
              {"min_history", t.min_history},
              {"since_ms", t.since_ms}};
    task["prediction"] = t.prediction ? prediction_json(*t.prediction) : json(nullptr);
    j["task"] = task;
    const bool predicted = t.prediction && t.prediction->prediction.mode == Mode::Prediction;
    if (predicted && t.prediction->prediction.verdict == Verdict::Miss) {
      risk = Risk::Miss;
    } else if (t.warning || (t.p_miss >= limits_.risk_probability)) {
      risk = Risk::Warning;
    } else if (t.mode == Mode::Learning) {
      risk = Risk::Learning;
    } else {
      risk = Risk::Ok;
    }
  } else {
    j["task"] = nullptr;
  }
  j["risk"] = to_string(risk);
  return j.dump();
}

std::string Dashboard::environment_json(const EnvironmentView& e, bool full, bool with_point) const {
  json j{{"id", e.id}};
  if (e.map) {
    const MapInfo& m = *e.map;
    json stations = json::array();
    for (const MapStation& s : m.stations) stations.push_back({{"name", s.name}, {"x", s.x_m}, {"y", s.y_m}});
    j["map"] = {{"resolution", m.resolution_m},
                {"origin", json::array({m.origin_x_m, m.origin_y_m, m.origin_yaw_rad})},
                {"width", m.occupancy.width},
                {"height", m.occupancy.height},
                {"stations", stations}};
  } else {
    j["map"] = nullptr;
  }
  if (e.summary) {
    const EnvironmentSummary& s = *e.summary;
    j["summary"] = {{"tasks_started", s.tasks_started}, {"tasks_finished", s.tasks_finished},
                    {"predictions", s.predictions},     {"learning", s.learning},
                    {"judged", s.judged},               {"correct", s.correct},
                    {"correct_rate", s.judged > 0 ? num(s.correct_rate) : json(nullptr)},
                    {"rejected_messages", s.rejected_messages},
                    {"abandoned", s.abandoned},         {"at_ms", e.summary_ms}};
  } else {
    j["summary"] = nullptr;
  }
  if (!e.window.empty()) {
    j["window_rate"] = static_cast<double>(std::count(e.window.begin(), e.window.end(), true)) /
                       static_cast<double>(e.window.size());
    j["window_size"] = e.window.size();
  } else {
    j["window_rate"] = nullptr;
    j["window_size"] = 0;
  }
  if (full) j["rate_history"] = json(std::vector<json>(e.points.begin(), e.points.end()));
  if (with_point && !e.points.empty()) j["point"] = e.points.back();
  return j.dump();
}

std::string Dashboard::snapshot_locked() const {
  json j;
  j["seq"] = seq_;
  j["server_time_ms"] = clock_();
  j["risk_probability"] = limits_.risk_probability;
  json envs = json::array();
  for (const auto& [id, e] : environments_) envs.push_back(json::parse(environment_json(*e, true, false)));
  j["environments"] = envs;
  json robots = json::array();
  for (const auto& [id, r] : robots_) robots.push_back(json::parse(robot_json(*r)));
  j["robots"] = robots;
  json outcomes = json::array();
  for (const auto& [key, data] : outcomes_) outcomes.push_back(json::parse(data));
  j["outcomes"] = outcomes;
  j["counters"] = {{"rejected_samples", rejected_}, {"last_rejected", last_rejected_}, {"ignored", ignored_}};
  return j.dump();
}

std::string Dashboard::snapshot_json() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return snapshot_locked();
}

EventPtr Dashboard::snapshot_event() const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto e = std::make_shared<Event>();
  e->seq = seq_;
  e->type = "snapshot";
  e->key = "snapshot";
  e->data = snapshot_locked();
  return e;
}

std::shared_ptr<ClientQueue> Dashboard::subscribe(std::optional<std::uint64_t> last_event_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (clients_.size() >= limits_.max_clients) {
    ++refused_clients_;
    return nullptr;
  }
  auto q = std::make_shared<ClientQueue>(limits_.queue_capacity);
  if (!last_event_id || *last_event_id > seq_) {
    q->request_resync();
  } else {
    std::vector<EventPtr> newer;
    for (const auto& [key, event] : latest_) {
      if (event->seq > *last_event_id) newer.push_back(event);
    }
    std::sort(newer.begin(), newer.end(), [](const EventPtr& a, const EventPtr& b) { return a->seq < b->seq; });
    for (EventPtr& e : newer) dropped_ += q->push(std::move(e));
  }
  clients_.insert(q);
  return q;
}

void Dashboard::unsubscribe(const std::shared_ptr<ClientQueue>& queue) {
  std::lock_guard<std::mutex> lock(mutex_);
  queue->close();
  clients_.erase(queue);
}

void Dashboard::count_resync() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++resyncs_;
}

DashboardStats Dashboard::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  DashboardStats s;
  s.clients = clients_.size();
  s.events = seq_ - first_seq_;
  s.dropped = dropped_;
  for (const auto& q : clients_) s.queued += q->size();
  s.resyncs = resyncs_;
  s.robots = robots_.size();
  s.environments = environments_.size();
  s.messages = messages_;
  s.rejected_samples = rejected_;
  s.ignored = ignored_;
  s.refused_clients = refused_clients_;
  return s;
}

std::uint64_t Dashboard::seq() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return seq_;
}

std::string prometheus_text(const DashboardStats& s) {
  std::ostringstream o;
  auto metric = [&](const char* name, const char* type, const char* help, auto value) {
    o << "# HELP " << name << ' ' << help << "\n# TYPE " << name << ' ' << type << '\n'
      << name << ' ' << value << '\n';
  };
  metric("punctual_dashboard_clients", "gauge", "Event-stream (SSE) clients connected.", s.clients);
  metric("punctual_dashboard_events_total", "counter", "Events produced for the stream.", s.events);
  metric("punctual_dashboard_events_dropped_total", "counter",
         "Events dropped from clients' queues: superseded by a newer one of the same key, or cleared when a queue overflowed.",
         s.dropped);
  metric("punctual_dashboard_queued_events", "gauge", "Events queued over all clients.", s.queued);
  metric("punctual_dashboard_resyncs_total", "counter",
         "Snapshots sent to clients that fell behind or resumed from an unknown id.", s.resyncs);
  metric("punctual_dashboard_refused_clients_total", "counter",
         "Event-stream clients refused because max_clients were connected.", s.refused_clients);
  metric("punctual_dashboard_robots", "gauge", "Robots tracked.", s.robots);
  metric("punctual_dashboard_environments", "gauge", "Environments tracked.", s.environments);
  metric("punctual_dashboard_messages_total", "counter", "DDS messages taken in.", s.messages);
  metric("punctual_dashboard_rejected_samples_total", "counter", "DDS samples that could not be read.",
         s.rejected_samples);
  metric("punctual_dashboard_ignored_total", "counter",
         "Messages ignored past max_robots or max_environments.", s.ignored);
  return o.str();
}

}  // namespace punctual::dashboard
