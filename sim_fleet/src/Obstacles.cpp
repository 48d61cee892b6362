#include <punctual/sim/Obstacles.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace punctual::sim {
namespace {

bool in_day_window(double from_s, double to_s, double tod) {
  return from_s <= to_s ? (tod >= from_s && tod < to_s) : (tod >= from_s || tod < to_s);
}

double max_activity(const Scenario& sc) {
  double m = 1.0;
  for (const auto& p : sc.activity) {
    m = std::max(m, p.factor);
  }
  return m;
}

}  // namespace

ObstacleField::ObstacleField(const Scenario& scenario, World& world, std::uint64_t seed)
    : scenario_(scenario), world_(world), rng_(seed) {
  for (std::size_t i = 0; i < scenario.fixed_obstacles.size(); ++i) {
    const FixedObstacleDef& def = scenario.fixed_obstacles[i];
    Fixed f;
    f.def = &def;
    f.entity = world.add_fixed_obstacle(def.name, def.size_m);
    f.next_draw_s = 0.0;
    fixed_.push_back(f);
  }
  const double peak = max_activity(scenario);
  for (std::size_t g = 0; g < scenario.moving_obstacles.size(); ++g) {
    const MovingObstacleDef& def = scenario.moving_obstacles[g];
    const int bodies = static_cast<int>(std::ceil(def.count * peak - 1e-9));
    for (int k = 0; k < bodies; ++k) {
      Walker w;
      w.group = g;
      const std::string name = def.name + "-" + std::to_string(k + 1);
      w.entity = def.kind == MovingKind::Person ? world.add_person(name, def.radius_m)
                                                : world.add_forklift(name, def.size_m);
      walkers_.push_back(std::move(w));
      walker_tracks_.emplace_back();
    }
    group_planners_.emplace_back();
  }
  reseed(seed);
}

ObstacleField::~ObstacleField() = default;

void ObstacleField::reseed(std::uint64_t seed) {
  rng_ = Rng(seed);
  for (std::size_t i = 0; i < fixed_.size(); ++i) {
    fixed_[i].rng = Rng(mix_seed(seed, 1000 + i));
  }
  std::size_t w = 0;
  for (std::size_t g = 0; g < scenario_.moving_obstacles.size(); ++g) {
    for (std::size_t k = 0; w < walkers_.size() && walkers_[w].group == g; ++k, ++w) {
      walkers_[w].rng = Rng(mix_seed(seed, 100000 + g * 1000 + k));
    }
  }
}

GridPlanner& ObstacleField::planner_for(std::size_t group) {
  auto& p = group_planners_[group];
  if (!p) {
    const MovingObstacleDef& def = scenario_.moving_obstacles[group];
    PlannerConfig pc;
    pc.resolution_m = scenario_.navigation.planner_resolution_m;
    pc.radius_m = (def.kind == MovingKind::Person ? def.radius_m : 0.5 * def.size_m.y()) + 0.05;
    pc.cost_distance_m = 0.4;
    pc.cost_weight = 2.0;
    p = std::make_unique<GridPlanner>(world_.known_map(), scenario_.bounds_min, scenario_.bounds_max, pc);
  }
  return *p;
}

std::size_t ObstacleField::fixed_present() const {
  return static_cast<std::size_t>(std::count_if(fixed_.begin(), fixed_.end(), [](const Fixed& f) { return f.present; }));
}

std::size_t ObstacleField::moving_active() const {
  return static_cast<std::size_t>(std::count_if(walkers_.begin(), walkers_.end(), [](const Walker& w) { return w.active; }));
}

void ObstacleField::remove(Fixed& f, double t_s) {
  if (!f.present) {
    return;
  }
  world_.set_enabled(f.entity, false);
  f.present = false;
  placements_[f.placement].to_s = t_s;
}

void ObstacleField::draw(Fixed& f, double t_s, const std::vector<Pose>& robots,
                         std::optional<double> time_of_day_s) {
  const FixedObstacleDef& def = *f.def;
  const double tod = time_of_day_s ? *time_of_day_s : scenario_.time_of_day(t_s);
  const double p = std::min(1.0, def.probability * scenario_.activity_factor(tod));
  f.want = in_day_window(def.appear_at_s, def.disappear_at_s, tod) && f.rng.bernoulli(p) &&
           tasks_started_ > def.after_tasks;
  f.candidate = f.rng.index(def.candidates.size());
  remove(f, t_s);
  f.retry_s = -1.0;
  try_place(f, t_s, robots);
}

void ObstacleField::try_place(Fixed& f, double t_s, const std::vector<Pose>& robots) {
  f.retry_s = -1.0;
  if (!f.want || f.present) {
    return;
  }
  const Pose& at = f.def->candidates[f.candidate];
  OrientedRect rect;
  rect.center = at.position;
  rect.size_m = f.def->size_m;
  rect.yaw_rad = at.heading_rad;
  // Never drop an obstacle onto a robot: try again a little later.
  for (const Pose& r : robots) {
    if ((r.position - rect.center).norm() < rect.bounding_radius() + 0.45) {
      f.retry_s = t_s + 2.0;
      return;
    }
  }
  world_.place(f.entity, at);
  f.present = true;
  f.placement = placements_.size();
  placements_.push_back(Placement{rect, t_s, -1.0});
}

void ObstacleField::on_event(Redraw event, double t_s, const std::vector<Pose>& robots,
                             std::size_t tasks_started, std::optional<double> time_of_day_s) {
  tasks_started_ = tasks_started;
  for (Fixed& f : fixed_) {
    if (f.def->redraw == event) {
      draw(f, t_s, robots, time_of_day_s);
    }
  }
}

bool ObstacleField::route_walker(Walker& w, const Vec2& from) {
  const MovingObstacleDef& def = scenario_.moving_obstacles[w.group];
  const std::size_t n = def.points.size();
  if (def.loop) {
    w.target = (w.target + 1) % n;
  } else {
    std::size_t next = w.rng.index(n - 1);
    if (next >= w.target) {
      ++next;
    }
    w.target = next;
  }
  auto path = planner_for(w.group).plan(from, def.points[w.target]);
  if (!path) {
    return false;
  }
  w.path = std::move(*path);
  w.waypoint = 1;
  w.speed_mps = w.rng.uniform(def.speed_min_mps, def.speed_max_mps);
  return true;
}

void ObstacleField::schedule_walkers(double t_s, const std::vector<Pose>& robots) {
  const double tod = scenario_.time_of_day(t_s);
  const double factor = scenario_.activity_factor(tod);
  for (std::size_t g = 0; g < scenario_.moving_obstacles.size(); ++g) {
    const MovingObstacleDef& def = scenario_.moving_obstacles[g];
    const int want = in_day_window(def.active_from_s, def.active_to_s, tod) &&
                             tasks_started_ > def.after_tasks
                         ? static_cast<int>(std::lround(def.count * factor))
                         : 0;
    int active = 0;
    for (const Walker& w : walkers_) {
      active += (w.group == g && w.active && !w.leaving) ? 1 : 0;
    }
    for (Walker& w : walkers_) {
      if (w.group != g) {
        continue;
      }
      if (active < want && !w.active) {
        // Enter at one of the group's points, away from robots.
        const std::size_t start = w.rng.index(def.points.size());
        const Vec2 at = def.points[start];
        bool clear = true;
        for (const Pose& r : robots) {
          clear = clear && (r.position - at).norm() > 2.0;
        }
        if (!clear) {
          continue;
        }
        w.target = start;
        if (!route_walker(w, at)) {
          continue;
        }
        Pose p;
        p.position = at;
        p.heading_rad = w.path.size() > 1 ? std::atan2(w.path[1].y() - at.y(), w.path[1].x() - at.x()) : 0.0;
        world_.place(w.entity, p);
        w.active = true;
        w.leaving = false;
        w.pause_until_s = t_s + w.rng.uniform(def.pause_min_s, def.pause_max_s);
        ++active;
      } else if (active > want && w.active && !w.leaving) {
        w.leaving = true;  // walks off at its next point
        --active;
      }
    }
  }
}

void ObstacleField::move_walker(Walker& w, double t_s, double dt_s, const std::vector<Pose>& robots) {
  const MovingObstacleDef& def = scenario_.moving_obstacles[w.group];
  const Pose me = world_.pose(w.entity);
  auto& track = walker_tracks_[static_cast<std::size_t>(&w - walkers_.data())];
  if (t_s >= w.next_sample_s && track.size() < 20000) {
    track.push_back(me.position);
    w.next_sample_s = t_s + 1.0;
  }
  if (t_s < w.pause_until_s) {
    world_.set_velocity(w.entity, Vec2::Zero(), 0.0);
    return;
  }
  while (w.waypoint < w.path.size() && (w.path[w.waypoint] - me.position).norm() < 0.15) {
    ++w.waypoint;
  }
  if (w.waypoint >= w.path.size()) {
    // At a point: leave the floor, or pause and head for the next one.
    if (w.leaving) {
      world_.set_enabled(w.entity, false);
      w.active = false;
      w.leaving = false;
      if (track.size() < 20000) {
        track.push_back(Vec2(NAN, NAN));  // a break in the picture's line
      }
      return;
    }
    w.pause_until_s = t_s + w.rng.uniform(def.pause_min_s, def.pause_max_s);
    if (!route_walker(w, me.position)) {
      w.pause_until_s = t_s + 1.0;
      w.path.clear();
    }
    world_.set_velocity(w.entity, Vec2::Zero(), 0.0);
    return;
  }
  Vec2 dir = (w.path[w.waypoint] - me.position).normalized();
  double speed = w.speed_mps;
  // Give way to robots ahead. People walk round them, turning away harder the closer they
  // are; forklift drivers stop and wait. Nobody walks into a wall or shelf, nor into a
  // robot: a body is kinematic, so a step into a robot would shove it (into a chair, say,
  // pinning it there, its turn on the spot held by the person behind it).
  const bool person = def.kind == MovingKind::Person;
  const double look = person ? 1.6 : 3.0;
  const double lateral_reach = person ? 0.8 : 1.4;
  const double body = person ? def.radius_m : 0.5 * def.size_m.y();
  bool held = false;
  bool yielding = false;
  for (std::size_t k = 0; k < robots.size(); ++k) {
    const Vec2 rel = robots[k].position - me.position;
    const double ahead = rel.dot(dir);
    const double lateral = cross2(dir, rel);
    if (ahead <= -0.2 || ahead > look || std::abs(lateral) > lateral_reach) {
      continue;
    }
    yielding = true;
    if (!person) {
      speed = 0.0;
      break;
    }
    const double closeness = 1.0 - std::max(0.0, ahead) / look;
    const double magnitude = 0.5 + 1.0 * closeness;  // up to about 85 degrees
    const double side = lateral >= 0.0 ? -1.0 : 1.0;  // away from the robot
    // Within this of the robot's centre, a step with any part towards it ends in contact.
    const Vec2 footprint = k < scenario_.robots.size() ? scenario_.robots[k].footprint_m : RobotDef{}.footprint_m;
    const double touch = body + 0.5 * footprint.norm() + kGiveWayMarginM;
    const bool close = rel.norm() < touch;
    const KnownMap& map = world_.known_map();
    Vec2 chosen = Vec2::Zero();
    bool found = false;
    for (double sgn : {side, -side}) {
      const double turn = sgn * magnitude;
      const Vec2 d(std::cos(turn) * dir.x() - std::sin(turn) * dir.y(),
                   std::sin(turn) * dir.x() + std::cos(turn) * dir.y());
      if (map.distance(me.position + 0.4 * d) > body + 0.05 && !(close && d.dot(rel) > 0.0)) {
        chosen = d;
        found = true;
        break;
      }
    }
    if (found) {
      dir = chosen;
      speed *= 0.6;
    } else {
      speed = 0.0;  // cornered: wait for the robot to move
      held = true;
    }
    break;
  }
  // Someone kept waiting for a robot that does not move off (it may be waiting for them), or
  // stepping round it without getting any nearer to where they are going (beside it, a step
  // away that meets the wall turns into one back towards it, and the next one away again),
  // goes somewhere else.
  if (!yielding) {
    w.held_s = 0.0;
    w.held_best_m = std::numeric_limits<double>::infinity();
  } else {
    const double to_go = (w.path.back() - me.position).norm();
    if (!held && to_go < w.held_best_m - kGiveWayProgressM) {
      w.held_best_m = to_go;
      w.held_s = 0.0;
    } else {
      w.held_s += dt_s;
    }
  }
  if (w.held_s > kGiveUpWaitingS) {
    w.held_s = 0.0;
    w.held_best_m = std::numeric_limits<double>::infinity();
    if (!route_walker(w, me.position)) {
      w.pause_until_s = t_s + 1.0;
      w.path.clear();
    }
    world_.set_velocity(w.entity, Vec2::Zero(), 0.0);
    return;
  }
  double w_rps = 0.0;
  if (!person && speed > 0.0) {
    w_rps = 3.0 * wrap_angle(std::atan2(dir.y(), dir.x()) - me.heading_rad);
  }
  world_.set_velocity(w.entity, speed * dir, w_rps);
}

void ObstacleField::update(double t_s, double dt_s, const std::vector<Pose>& robots,
                           std::size_t tasks_started) {
  tasks_started_ = tasks_started;
  const double tod = scenario_.time_of_day(t_s);
  for (Fixed& f : fixed_) {
    const FixedObstacleDef& def = *f.def;
    if (f.present && !in_day_window(def.appear_at_s, def.disappear_at_s, tod)) {
      remove(f, t_s);
    }
    if (def.redraw == Redraw::Interval && t_s >= f.next_draw_s) {
      draw(f, t_s, robots, std::nullopt);
      f.next_draw_s = t_s + def.redraw_every_s;
    } else if (f.retry_s >= 0.0 && t_s >= f.retry_s) {
      try_place(f, t_s, robots);
    }
  }
  if (t_s >= next_schedule_s_) {
    schedule_walkers(t_s, robots);
    next_schedule_s_ = t_s + 1.0;
  }
  for (Walker& w : walkers_) {
    if (w.active) {
      move_walker(w, t_s, dt_s, robots);
    }
  }
}

}  // namespace punctual::sim
