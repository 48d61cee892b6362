#include <punctual/sim/Simulation.hpp>

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <punctual/core/Statistics.hpp>

namespace punctual::sim {
namespace {

/// Drops every event (a run without a service).
class NullSink : public AgentEventSink {
 public:
  void on_task_started(const TaskStarted& /*event*/) override {}
  void on_progress(const TaskProgress& /*event*/) override {}
  void on_goal_reached(const GoalReached& /*event*/) override {}
  void on_task_finished(const TaskFinished& /*event*/) override {}
};

std::string route_name(const std::string& home, const std::string& goal) { return home + "->" + goal; }

}  // namespace

Simulation::Simulation(Scenario scenario, SimulationOptions options)
    : scenario_(std::move(scenario)),
      options_(options),
      null_sink_(std::make_unique<NullSink>()),
      task_rng_(mix_seed(options.seed, hash_name("tasks"))) {
  if (!(scenario_.time_step_s > 0.0)) {
    throw std::invalid_argument("time_step_s must be > 0");
  }
  {
    std::map<std::string, int> homes;
    for (const RobotDef& r : scenario_.robots) {
      if (++homes[r.home] > 1) {
        throw std::invalid_argument("robots: two robots share the home station '" + r.home + "'");
      }
    }
  }
  for (const double resolution :
       {scenario_.navigation.map_resolution_m, scenario_.navigation.planner_resolution_m}) {
    // The same limit parse_scenario() applies, for scenarios built in code.
    const std::size_t cells = grid_cells(scenario_.bounds_min - Vec2(1.0, 1.0),
                                         scenario_.bounds_max + Vec2(1.0, 1.0), resolution);
    if (cells > kMaxGridCells) {
      throw std::invalid_argument("navigation: " + std::to_string(resolution) + " m cells over the bounds make " +
                                  std::to_string(cells) + " cells; at most " +
                                  std::to_string(kMaxGridCells) + " are supported");
    }
  }
  if (scenario_.robots.size() > kMaxRobots) {
    throw std::invalid_argument("robots: " + std::to_string(scenario_.robots.size()) +
                                " robots; at most " + std::to_string(kMaxRobots) + " are supported");
  }
  world_ = std::make_unique<World>(scenario_);
  AgentEventSink& sink = options_.sink != nullptr ? *options_.sink : *null_sink_;
  std::vector<double> radii;
  for (std::size_t i = 0; i < scenario_.robots.size(); ++i) {
    const RobotDef& def = scenario_.robots[i];
    // Robots of one size share a planner (the grid is the expensive part).
    std::size_t k = 0;
    while (k < radii.size() && radii[k] != def.radius_m) {
      ++k;
    }
    if (k == radii.size()) {
      PlannerConfig pc;
      pc.resolution_m = scenario_.navigation.planner_resolution_m;
      pc.radius_m = def.radius_m + scenario_.navigation.inflation_margin_m;
      pc.cost_distance_m = scenario_.navigation.cost_distance_m;
      pc.cost_weight = scenario_.navigation.cost_weight;
      planners_.push_back(std::make_unique<GridPlanner>(world_->known_map(), scenario_.bounds_min,
                                                        scenario_.bounds_max, pc));
      radii.push_back(def.radius_m);
    }
    robots_.push_back(std::make_unique<SimRobot>(scenario_, i, *world_, *planners_[k], sink,
                                                 mix_seed(options_.seed, hash_name(def.name))));
  }
  obstacles_ = std::make_unique<ObstacleField>(scenario_, *world_, mix_seed(options_.seed, hash_name("obstacles")));
}

Simulation::~Simulation() = default;

void Simulation::seed_streams(std::uint64_t seed) {
  task_rng_ = Rng(mix_seed(seed, hash_name("tasks")));
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    robots_[i]->reseed(mix_seed(seed, hash_name(scenario_.robots[i].name)));
  }
  obstacles_->reseed(mix_seed(seed, hash_name("obstacles")));
}

void Simulation::reseed_noise(std::uint64_t salt) {
  if (in_step_) {
    throw std::logic_error("Simulation::reseed_noise called from inside step()");
  }
  seed_streams(mix_seed(mix_seed(options_.seed, hash_name("reseed")), salt));
}

std::vector<Pose> Simulation::robot_poses() const {
  std::vector<Pose> out;
  out.reserve(robots_.size());
  for (const auto& r : robots_) {
    out.push_back(r->pose());
  }
  return out;
}

void Simulation::step() {
  if (in_step_) {
    throw std::logic_error("Simulation::step called from inside step() (from a sink or task source)");
  }
  struct Guard {
    bool& flag;
    explicit Guard(bool& f) : flag(f) { flag = true; }
    ~Guard() { flag = false; }
    Guard(const Guard&) = delete;
    Guard& operator=(const Guard&) = delete;
  } guard(in_step_);
  const double dt = scenario_.time_step_s;
  const double t = time_s_;
  // Every order handed out is counted here, whoever makes it, and none is handed out past
  // max_tasks.
  class Counting : public TaskSource {
   public:
    Counting(Simulation& sim, TaskSource& inner) : sim_(sim), inner_(inner) {}
    std::optional<TaskOrder> next_task(const std::string& robot, double t_s) override {
      if (sim_.options_.max_tasks > 0 && sim_.tasks_started_ >= sim_.options_.max_tasks) {
        return std::nullopt;
      }
      auto order = inner_.next_task(robot, t_s);
      if (order) {
        ++sim_.tasks_started_;
      }
      return order;
    }
    void on_event(Redraw event, double t_s) override { inner_.on_event(event, t_s); }

   private:
    Simulation& sim_;
    TaskSource& inner_;
  };
  Counting source(*this, options_.task_source != nullptr ? *options_.task_source : *this);
  poses_ = robot_poses();
  obstacles_->update(t, dt, poses_, tasks_started_);
  for (auto& r : robots_) {
    r->sense(t);
  }
  for (auto& r : robots_) {
    r->think(t, dt, source);
  }
  for (auto& r : robots_) {
    r->act(dt);
  }
  world_->step(dt);
  ++steps_;
  time_s_ = static_cast<double>(steps_) * dt;  // no accumulated rounding
  for (auto& r : robots_) {
    for (TaskRecord& rec : r->take_finished()) {
      if (rec.end == EndReason::Completed && rec.fixed_unknown_outbound + rec.fixed_unknown_return +
                                                     rec.moving_unknown_outbound + rec.moving_unknown_return ==
                                                 0) {
        auto& h = clean_tt_[route_name(rec.home, rec.goal)];
        h.push_back(rec.total_time_s);
        if (h.size() > 1000) {
          h.pop_front();
        }
      }
      results_.push_back(std::move(rec));
    }
  }
}

void Simulation::run_for(double seconds) {
  const auto n = static_cast<std::uint64_t>(std::llround(seconds / scenario_.time_step_s));
  for (std::uint64_t i = 0; i < n; ++i) {
    step();
  }
}

void Simulation::run_tasks(double max_sim_s, const std::function<void(const Simulation&)>& progress,
                           std::uint64_t progress_every_steps) {
  while (!done() && time_s_ < max_sim_s) {
    step();
    if (progress && steps_ % progress_every_steps == 0) {
      progress(*this);
    }
  }
  if (progress) {
    progress(*this);
  }
}

SimRobot* Simulation::find_robot(const std::string& name) {
  for (auto& r : robots_) {
    if (r->name() == name) {
      return r.get();
    }
  }
  return nullptr;
}

std::pair<std::string, double> Simulation::longest_stall() const {
  std::pair<std::string, double> out{"", 0.0};
  for (const auto& r : robots_) {
    if (r->longest_stall_s() > out.second) {
      out = {r->name(), r->longest_stall_s()};
    }
  }
  return out;
}

ClassifierStats Simulation::classifier() const {
  ClassifierStats s;
  for (const auto& r : robots_) {
    s.add(r->classifier());
  }
  return s;
}

double Simulation::deadline_for(const std::string& route, double t_s) {
  (void)t_s;
  const DeadlinePolicy& p = scenario_.tasks.deadline;
  switch (p.kind) {
    case DeadlinePolicy::Kind::Fixed:
      return p.value_s;
    case DeadlinePolicy::Kind::Uniform:
      return task_rng_.uniform(p.min_s, p.max_s);
    case DeadlinePolicy::Kind::RelativeToTat: {
      const auto it = clean_tt_.find(route);
      if (it == clean_tt_.end() || it->second.size() < p.min_history) {
        return p.fallback_s;
      }
      const std::vector<double> tt(it->second.begin(), it->second.end());
      const auto stats = compute_statistics(tt, tt, std::vector<double>(tt.size(), 0.0));
      return std::max(1.0, stats->tat_s + task_rng_.uniform(p.offset_min_s, p.offset_max_s));
    }
  }
  return p.value_s;
}

std::optional<TaskOrder> Simulation::next_task(const std::string& robot, double t_s) {
  if (options_.max_tasks > 0 && tasks_started_ >= options_.max_tasks) {
    return std::nullopt;
  }
  const RobotDef* def = nullptr;
  for (const RobotDef& r : scenario_.robots) {
    if (r.name == robot) {
      def = &r;
    }
  }
  if (def == nullptr) {
    return std::nullopt;
  }
  double total = 0.0;
  for (const RouteDef& r : scenario_.tasks.routes) {
    total += r.home == def->home ? r.weight : 0.0;
  }
  if (!(total > 0.0)) {
    return std::nullopt;
  }
  double pick = task_rng_.uniform(0.0, total);
  const RouteDef* chosen = nullptr;
  for (const RouteDef& r : scenario_.tasks.routes) {
    if (r.home != def->home) {
      continue;
    }
    chosen = &r;
    pick -= r.weight;
    if (pick < 0.0) {
      break;
    }
  }
  TaskOrder order;
  const std::size_t seq = ++task_seq_[robot];
  char id[32];
  std::snprintf(id, sizeof id, "%06zu", seq);
  order.task_id = scenario_.name + "-" + robot + "-" + id;
  order.home = chosen->home;
  order.goal = chosen->goal;
  order.deadline_s = deadline_for(route_name(order.home, order.goal), t_s);
  return order;
}

void Simulation::on_event(Redraw event, double t_s) {
  obstacles_->on_event(event, t_s, poses_, tasks_started_);
}

void Simulation::redraw_at_time_of_day(Redraw event, double t_s, double time_of_day_s) {
  obstacles_->on_event(event, t_s, poses_, tasks_started_, time_of_day_s);
}

}  // namespace punctual::sim
