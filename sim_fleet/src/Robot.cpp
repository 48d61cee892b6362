#include <punctual/sim/Robot.hpp>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

namespace punctual::sim {
namespace {

double clamp(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }

/// The robot's frame at a pose: points into it with the heading's cosine and sine taken
/// once (a scan loop transforms hundreds of points at one pose).
struct LocalFrame {
  explicit LocalFrame(const Pose& pose)
      : origin(pose.position), c(std::cos(pose.heading_rad)), s(std::sin(pose.heading_rad)) {}
  Vec2 operator()(const Vec2& p) const {
    const Vec2 d = p - origin;
    return Vec2(c * d.x() + s * d.y(), -s * d.x() + c * d.y());
  }
  Vec2 origin;
  double c;
  double s;
};

Vec2 to_local(const Pose& pose, const Vec2& p) { return LocalFrame(pose)(p); }

}  // namespace

// --- DiffDrive -------------------------------------------------------------------------

DiffDrive::DiffDrive(const RobotDef& def, std::uint64_t seed) : def_(def), rng_(seed) {}

void DiffDrive::draw_speed_factor() {
  // bias_ is exactly 1 in the legacy preset, so the product is the legacy factor bit for bit.
  speed_factor_ = clamp(rng_.normal(1.0, def_.noise.leg_speed_sd), 0.5, 1.5) * bias_;
}

void DiffDrive::halt() {
  v_ = w_ = body_v_ = body_w_ = 0.0;
}

void DiffDrive::step(double v_cmd, double w_cmd, double dt) {
  // Acceleration limits (braking may be harder than speeding up).
  const bool braking = std::abs(v_cmd) < std::abs(v_) || v_cmd * v_ < 0.0;
  const double dv_max = (braking ? def_.max_decel_mps2 : def_.max_accel_mps2) * dt;
  v_ += clamp(v_cmd - v_, -dv_max, dv_max);
  const double dw_max = def_.max_turn_accel_rps2 * dt;
  w_ += clamp(w_cmd - w_, -dw_max, dw_max);
  w_ = clamp(w_, -def_.max_turn_rate_rps, def_.max_turn_rate_rps);
  // Wheel speeds, scaled together so that the curvature is kept at the wheel limit.
  const double half_b = 0.5 * def_.wheel_base_m;
  double vl = v_ - w_ * half_b;
  double vr = v_ + w_ * half_b;
  const double peak = std::max(std::abs(vl), std::abs(vr));
  if (peak > def_.max_wheel_speed_mps) {
    const double k = def_.max_wheel_speed_mps / peak;
    vl *= k;
    vr *= k;
    v_ = 0.5 * (vl + vr);
    w_ = (vr - vl) / def_.wheel_base_m;
  }
  // Slip: an Ornstein-Uhlenbeck process per wheel (correlated over slip_tau_s, so that it
  // does not average out within a task), plus white jitter on each wheel.
  const DriveNoise& n = def_.noise;
  if (n.slip_sd > 0.0) {
    const double a = std::min(1.0, dt / n.slip_tau_s);
    const double k = n.slip_sd * std::sqrt(2.0 * a);
    slip_l_ = slip_l_ * (1.0 - a) + k * rng_.normal(0.0, 1.0);
    slip_r_ = slip_r_ * (1.0 - a) + k * rng_.normal(0.0, 1.0);
  }
  double jl = 1.0;
  double jr = 1.0;
  if (n.jitter_sd > 0.0) {
    jl = 1.0 + rng_.normal(0.0, n.jitter_sd);
    jr = 1.0 + rng_.normal(0.0, n.jitter_sd);
  }
  const double lim = def_.max_wheel_speed_mps;
  const double bl = clamp(vl * speed_factor_ * (1.0 + slip_l_) * jl, -lim, lim);
  const double br = clamp(vr * speed_factor_ * (1.0 + slip_r_) * jr, -lim, lim);
  body_v_ = 0.5 * (bl + br);
  body_w_ = (br - bl) / def_.wheel_base_m;
}

// --- Navigator -------------------------------------------------------------------------

Navigator::Navigator(const NavigationConfig& config, const RobotDef& robot, GridPlanner& planner,
                     std::uint64_t seed)
    : config_(config), robot_(robot), planner_(planner), rng_(seed) {
  blocked_threshold_s_ = config_.blocked_replan_s + rng_.uniform(0.0, 1.0);
}

void Navigator::start(const Vec2& goal, double speed_mps, const Pose& pose,
                      const Perception& perception, double t_s) {
  goal_ = goal;
  speed_mps_ = speed_mps;
  state_ = State::Driving;
  blockers_.clear();
  blocked_s_ = 0.0;
  detour_ = false;
  detour_cause_ = 0;
  detour_tracks_.clear();
  nominal_seg_ = 0;
  auto nominal = planner_.plan(pose.position, goal);
  nominal_ = nominal ? *nominal : Path{pose.position, goal};
  last_replan_s_ = -1e9;
  backup_until_s_ = -1.0;
  progress_mark_ = pose.position;
  progress_time_s_ = t_s;
  replan(pose, perception, t_s);
}

void Navigator::collect_dynamic(const Perception& perception, double t_s, std::vector<Vec2>& pts,
                                std::vector<std::uint32_t>& ids) {
  pts.clear();
  ids.clear();
  perception.fixed_points(pts, &ids);
  blockers_.erase(std::remove_if(blockers_.begin(), blockers_.end(),
                                 [&](const Blocker& b) { return b.until_s <= t_s; }),
                  blockers_.end());
  for (const Blocker& b : blockers_) {
    // A blocker that perception still tracks moves with it.
    const Track* tr = b.track != 0 ? perception.find(b.track) : nullptr;
    const auto& src = tr != nullptr ? tr->points : b.points;
    for (const Vec2& p : src) {
      pts.push_back(p);
      ids.push_back(b.track);
    }
  }
}

bool Navigator::replan(const Pose& pose, const Perception& perception, double t_s) {
  last_replan_s_ = t_s;
  ++replans_;
  collect_dynamic(perception, t_s, scratch_pts_, scratch_ids_);
  auto plan = planner_.plan(pose.position, goal_, scratch_pts_, 0.0);
  if (!plan) {
    have_path_ = false;
    return false;
  }
  path_ = std::move(*plan);
  have_path_ = true;
  seg_ = 0;
  // A detour when the perceived obstacles touch the plan on the known map alone.
  detour_ = false;
  detour_cause_ = 0;
  detour_tracks_.clear();
  const double r = planner_.config().radius_m;
  for (std::size_t k = 0; k + 1 < nominal_.size() && !detour_; ++k) {
    for (std::size_t j = 0; j < scratch_pts_.size(); ++j) {
      if (point_segment_distance(scratch_pts_[j], nominal_[k], nominal_[k + 1]) < r) {
        detour_ = true;
        detour_cause_ = scratch_ids_[j];
        break;
      }
    }
  }
  for (std::uint32_t id : scratch_ids_) {
    if (std::find(detour_tracks_.begin(), detour_tracks_.end(), id) == detour_tracks_.end()) {
      detour_tracks_.push_back(id);
    }
  }
  return true;
}

double Navigator::progress(const Vec2& p) const {
  if (nominal_.size() < 2) return 0.0;
  double total = 0.0;
  double best_d = 1e300;
  double best_arc = 0.0;
  for (std::size_t i = 0; i + 1 < nominal_.size(); ++i) {
    const Vec2 a = nominal_[i];
    const Vec2 ab = nominal_[i + 1] - a;
    const double len = ab.norm();
    const double t = len > 0.0 ? std::clamp((p - a).dot(ab) / (len * len), 0.0, 1.0) : 0.0;
    const double d = (p - (a + t * ab)).norm();
    if (d < best_d) {
      best_d = d;
      best_arc = total + t * len;
    }
    total += len;
  }
  return total > 0.0 ? std::clamp(best_arc / total, 0.0, 1.0) : 0.0;
}

void Navigator::project(const Vec2& p) {
  if (path_.size() < 2) {
    seg_ = 0;
    return;
  }
  std::size_t best = seg_;
  double best_d = std::numeric_limits<double>::infinity();
  const std::size_t last = std::min(path_.size() - 2, seg_ + 12);
  for (std::size_t k = seg_; k <= last; ++k) {
    const double d = point_segment_distance(p, path_[k], path_[k + 1]);
    if (d < best_d - 1e-9) {
      best_d = d;
      best = k;
    }
  }
  seg_ = best;
}

void Navigator::path_ahead(double length_m, double step_m, std::vector<Vec2>& out) const {
  out.clear();
  if (path_.size() < 2) {
    return;
  }
  double travelled = 0.0;
  for (std::size_t k = seg_; k + 1 < path_.size() && travelled < length_m; ++k) {
    const Vec2 a = path_[k];
    const Vec2 b = path_[k + 1];
    const double len = (b - a).norm();
    for (double s = 0.0; s < len && travelled + s < length_m; s += step_m) {
      out.push_back(a + (b - a) * (s / std::max(len, 1e-9)));
    }
    travelled += len;
  }
  out.push_back(path_.back());
}

double Navigator::deviation(const Vec2& p) {
  if (nominal_.size() < 2) {
    return 0.0;
  }
  double best_d = std::numeric_limits<double>::infinity();
  std::size_t best = nominal_seg_;
  const std::size_t first = nominal_seg_ > 2 ? nominal_seg_ - 2 : 0;
  const std::size_t last = std::min(nominal_.size() - 2, nominal_seg_ + 25);
  for (std::size_t k = first; k <= last; ++k) {
    const double d = point_segment_distance(p, nominal_[k], nominal_[k + 1]);
    if (d < best_d) {
      best_d = d;
      best = k;
    }
  }
  nominal_seg_ = best;
  return best_d;
}

bool Navigator::path_blocked(const std::vector<Vec2>& pts, const std::vector<std::uint32_t>& ids,
                             std::uint32_t* cause) const {
  if (pts.empty()) {
    return false;
  }
  std::vector<Vec2> ahead;
  path_ahead(4.0, 0.1, ahead);
  const double r = planner_.config().radius_m;
  for (const Vec2& s : ahead) {
    for (std::size_t j = 0; j < pts.size(); ++j) {
      if ((pts[j] - s).squaredNorm() < r * r) {
        *cause = ids[j];
        return true;
      }
    }
  }
  return false;
}

NavOutput Navigator::update(const Pose& pose, const Scan* scan, const Perception& perception,
                            double t_s, double dt_s) {
  NavOutput out;
  if (state_ != State::Driving) {
    return out;
  }
  if ((goal_ - pose.position).norm() < config_.goal_tolerance_m) {
    state_ = State::Arrived;
    return out;
  }
  const bool may_replan = t_s - last_replan_s_ >= config_.replan_period_s;
  if (!have_path_) {
    if (may_replan) {
      replan(pose, perception, t_s);
    }
    if (!have_path_) {
      out.blocked = true;
      return out;
    }
  }
  project(pose.position);
  if (may_replan) {
    collect_dynamic(perception, t_s, scratch_pts_, scratch_ids_);
    std::uint32_t cause = 0;
    bool again = path_blocked(scratch_pts_, scratch_ids_, &cause);
    // Back to the shorter way once the obstacles that caused a detour are gone.
    if (!again && detour_) {
      for (std::uint32_t id : detour_tracks_) {
        const bool live = std::find(scratch_ids_.begin(), scratch_ids_.end(), id) != scratch_ids_.end();
        again = again || !live;
      }
    }
    if (again) {
      replan(pose, perception, t_s);
      if (!have_path_) {
        out.blocked = true;
        return out;
      }
      project(pose.position);
    }
  }

  // Remaining path length from the projection.
  const Vec2 a = path_[seg_];
  const Vec2 b = path_.size() > seg_ + 1 ? path_[seg_ + 1] : path_[seg_];
  const Vec2 ab = b - a;
  const double ab_len = ab.norm();
  double u = ab_len > 1e-9 ? clamp((pose.position - a).dot(ab) / (ab_len * ab_len), 0.0, 1.0) : 0.0;
  Vec2 proj = a + u * ab;
  double remaining = (b - proj).norm();
  for (std::size_t k = seg_ + 1; k + 1 < path_.size(); ++k) {
    remaining += (path_[k + 1] - path_[k]).norm();
  }
  // Lookahead point.
  double look = config_.lookahead_m;
  Vec2 target = path_.back();
  {
    double need = look;
    Vec2 from = proj;
    for (std::size_t k = seg_; k + 1 < path_.size(); ++k) {
      const Vec2 to = path_[k + 1];
      const double len = (to - from).norm();
      if (len >= need) {
        target = from + (to - from) * (need / std::max(len, 1e-9));
        break;
      }
      need -= len;
      from = to;
    }
  }
  const Vec2 local = to_local(pose, target);
  const double alpha = std::atan2(local.y(), local.x());
  double v_des = 0.0;
  double w_des = 0.0;
  const double w_max = robot_.max_turn_rate_rps;
  const bool turning_in_place = std::abs(alpha) > 0.9;
  if (turning_in_place) {
    w_des = std::copysign(std::min(w_max, 1.5 * std::abs(alpha)), alpha);
  } else {
    const double l2 = std::max(local.squaredNorm(), 1e-6);
    const double kappa = 2.0 * local.y() / l2;
    v_des = speed_mps_ * std::max(0.3, std::cos(alpha));
    if (std::abs(kappa) * v_des > 0.8 * w_max) {
      v_des = 0.8 * w_max / std::abs(kappa);
    }
    // Brake for the goal.
    const double stop_at = std::max(0.0, remaining - 0.5 * config_.goal_tolerance_m);
    v_des = std::min(v_des, std::sqrt(2.0 * 0.8 * robot_.max_decel_mps2 * stop_at) + 0.03);
    w_des = kappa * v_des;
  }

  // Recovery: stuck for long, back up a little, then plan again.
  if (t_s < backup_until_s_) {
    out.v_mps = -0.12;
    out.blocked = true;
    if (t_s + dt_s >= backup_until_s_) {
      replan(pose, perception, t_s);
    }
    return out;
  }
  if ((pose.position - progress_mark_).norm() > 0.15) {
    progress_mark_ = pose.position;
    progress_time_s_ = t_s;
  }

  // Obstacles in the swept corridor ahead along the commanded arc, from the latest scan
  // (every return, known or not).
  if (scan != nullptr && !turning_in_place) {
    const double half_len = 0.5 * robot_.footprint_m.x();
    const double half_w = 0.5 * robot_.footprint_m.y() + config_.side_margin_m;
    const double kappa = v_des > 1e-6 ? w_des / v_des : 0.0;
    const auto& pts = perception.beam_points();
    double free = std::numeric_limits<double>::infinity();
    std::size_t beam = 0;
    bool any = false;
    const LocalFrame frame(pose);
    for (std::size_t i = 0; i < scan->ranges.size() && i < pts.size(); ++i) {
      if (!scan->hit(i)) {
        continue;
      }
      const Vec2 l = frame(pts[i]);
      double along = l.x();
      double lateral = std::abs(l.y());
      if (std::abs(kappa) > 0.05) {
        const double r = 1.0 / kappa;  // signed radius; centre at (0, r)
        const Vec2 rel(l.x(), l.y() - r);
        lateral = std::abs(rel.norm() - std::abs(r));
        if (lateral > half_w) {
          continue;  // outside the corridor, wherever along it
        }
        // Angle travelled along the arc from the robot to the point's foot.
        double ang = std::atan2(rel.x(), r > 0.0 ? -rel.y() : rel.y());
        along = ang * std::abs(r);
      }
      if (along <= 0.0 || lateral > half_w) {
        continue;
      }
      const double f = along - half_len;
      if (f > remaining + 0.2) {
        continue;  // beyond the goal
      }
      if (f < free) {
        free = f;
        beam = i;
        any = true;
      }
    }
    if (any) {
      const double v_obs = std::sqrt(2.0 * robot_.max_decel_mps2 * std::max(0.0, free - config_.stop_distance_m));
      if (v_obs < v_des) {
        const std::uint32_t track = beam < perception.beam_tracks().size() ? perception.beam_tracks()[beam] : 0;
        if (v_des - v_obs > 0.02) {
          out.slowed_by = track;
        }
        if (v_obs < 0.03 && v_des > 0.05) {
          out.blocked = true;
        }
        const double k = v_obs / std::max(v_des, 1e-9);
        v_des = v_obs;
        w_des *= k;
        if (out.blocked && std::abs(alpha) > 0.25) {
          // Blocked, but the path turns away: turn towards it on the spot.
          w_des = std::copysign(std::min(w_max, 1.5 * std::abs(alpha)), alpha);
        }
      }
      if (out.blocked) {
        blocked_s_ += dt_s;
        if (blocked_s_ > blocked_threshold_s_) {
          // Stopped too long: treat the blocker as an obstacle for a while and go round it.
          Blocker blk;
          blk.track = out.slowed_by;
          blk.until_s = t_s + config_.blocked_memory_s;
          const Vec2 c = pts[beam];
          for (std::size_t i = 0; i < scan->ranges.size() && i < pts.size(); ++i) {
            if (scan->hit(i) && (pts[i] - c).norm() < 0.6) {
              blk.points.push_back(pts[i]);
            }
          }
          blockers_.push_back(std::move(blk));
          blocked_s_ = 0.0;
          blocked_threshold_s_ = config_.blocked_replan_s + rng_.uniform(0.0, 1.0);
          replan(pose, perception, t_s);
        }
      } else {
        blocked_s_ = 0.0;
      }
    } else {
      blocked_s_ = 0.0;
    }
  }
  if (t_s - progress_time_s_ > config_.recovery_after_s) {
    backup_until_s_ = t_s + 1.5;
    progress_time_s_ = t_s;
    progress_mark_ = pose.position;
  }
  out.v_mps = v_des;
  out.w_rps = w_des;
  return out;
}

// --- SimRobot --------------------------------------------------------------------------

const char* to_string(SimRobot::Phase phase) {
  switch (phase) {
    case SimRobot::Phase::Idle: return "idle";
    case SimRobot::Phase::Outbound: return "outbound";
    case SimRobot::Phase::AtGoal: return "at_goal";
    case SimRobot::Phase::Return: return "return";
    case SimRobot::Phase::Recover: return "recover";
  }
  return "idle";
}

SimRobot::SimRobot(const Scenario& scenario, std::size_t index, World& world, GridPlanner& planner,
                   AgentEventSink& sink, std::uint64_t seed)
    : scenario_(scenario),
      def_(scenario.robots.at(index)),
      world_(world),
      drive_(def_, mix_seed(seed, 1)),
      noise_(def_.noise, mix_seed(seed, 5), mix_seed(seed, 6)),
      laser_(def_.laser, mix_seed(seed, 2)),
      perception_(scenario.perception, world.known_map()),
      nav_(scenario.navigation, def_, planner, mix_seed(seed, 3)),
      agent_(def_.name, sink),
      rng_(mix_seed(seed, 4)) {
  const StationDef& home = scenario.station(def_.home);
  Pose start;
  start.position = home.position;
  start.heading_rad = home.heading_rad;
  entity_ = world.add_robot(def_, start);
  last_position_ = start.position;
  scan_period_s_ = 1.0 / def_.laser.rate_hz;
  // Spread the robots' scans over the scan period.
  const double dt = scenario.time_step_s;
  const auto slots = std::max(1L, std::lround(scan_period_s_ / dt));
  next_scan_s_ = static_cast<double>(static_cast<long>(index) % slots) * dt;
  next_poll_s_ = rng_.uniform(scenario.tasks.idle_min_s, scenario.tasks.idle_max_s);
}

Pose SimRobot::pose() const { return world_.pose(entity_); }

void SimRobot::reseed(std::uint64_t seed) {
  drive_.reseed(mix_seed(seed, 1));
  noise_.reseed(mix_seed(seed, 6));
  laser_.reseed(mix_seed(seed, 2));
  nav_.reseed(mix_seed(seed, 3));
  rng_ = Rng(mix_seed(seed, 4));
}

std::vector<TaskRecord> SimRobot::take_finished() {
  std::vector<TaskRecord> out;
  out.swap(finished_);
  return out;
}

void SimRobot::sense(double t_s) {
  if (t_s + 1e-9 < next_scan_s_) {
    return;
  }
  next_scan_s_ += scan_period_s_;
  if (next_scan_s_ < t_s) {
    next_scan_s_ = t_s + scan_period_s_;
  }
  laser_.scan(world_, pose(), entity_, t_s, scan_);
  have_scan_ = true;
  perception_.update(scan_, world_);
  resolve_retired();
  if (phase_ == Phase::Outbound || phase_ == Phase::AtGoal || phase_ == Phase::Return) {
    note_encounters(t_s);
    report(t_s, false);
  }
}

Encounter* SimRobot::encounter_for(std::uint32_t track, Leg leg, const Vec2& where, bool create) {
  const Track* tr = perception_.find(track);
  for (Encounter& e : encounters_) {
    if (e.leg != leg || e.frozen) {
      continue;
    }
    if (e.track == track) {
      return &e;
    }
    auto m = std::find(e.merged.begin(), e.merged.end(), track);
    if (m != e.merged.end()) {
      if (tr != nullptr && !e.moving && walked_off(*tr, e)) {
        e.merged.erase(m);  // it walked off: not the fixed obstacle after all
        break;
      }
      return &e;
    }
  }
  if (!create) {
    return nullptr;
  }
  // A track that has not walked away from where it was first seen may be a fixed obstacle
  // perceived again: its track lost behind the robot, or a second track on the same chair
  // seen from another side, whose centroid slides as the visible face changes and so looks
  // moving. It is the same obstacle: merge it with a fixed encounter of this leg that stood
  // right there (out of sight now, or touching it).
  const bool maybe_fixed = tr == nullptr || !Perception::is_moving(*tr) || !tr->left_origin;
  if (maybe_fixed) {
    const double merge = scenario_.perception.merge_distance_m;
    const double touch = scenario_.perception.same_obstacle_m;
    for (Encounter& e : encounters_) {
      if (e.leg != leg || e.frozen || e.moving) {
        continue;
      }
      const Track* old = perception_.find(e.track);
      double closest = std::numeric_limits<double>::infinity();
      if (old != nullptr && tr != nullptr) {
        for (const Vec2& p : old->points) {
          for (const Vec2& q : tr->points) {
            closest = std::min(closest, (p - q).norm());
          }
        }
      }
      bool same = false;
      if (old != nullptr && old->visible) {
        same = closest < touch;  // both seen at once: one obstacle only when they touch
      } else {
        same = std::min((e.position - where).norm(), closest + 0.5 * merge) < merge;
      }
      if (same) {
        e.merged.push_back(track);
        if ((e.final || old == nullptr) && (tr == nullptr || !Perception::is_moving(*tr))) {
          e.final = false;
          e.track = track;  // follow the live track from now on
        }
        return &e;
      }
    }
  }
  Encounter e;
  e.id = encounter_id(track, leg, where, maybe_fixed);
  e.leg = leg;
  e.track = track;
  e.position = where;
  encounters_.push_back(e);
  refresh_class(encounters_.back());
  if (met_log_.size() < kMaxPictureSamples) {
    met_log_.emplace_back(where, encounters_.back().moving);
  }
  return &encounters_.back();
}

std::uint32_t SimRobot::encounter_id(std::uint32_t track, Leg leg, const Vec2& where,
                                     bool maybe_fixed) {
  // On the way back an obstacle of the way out keeps its id, as a persistent obstacle
  // layer's tracker keeps it: its perception track (or one merged into it) lives on, or,
  // fixed, it stands where a fixed one of the way out stood. An id serves once per leg.
  if (leg == Leg::Return) {
    auto taken = [&](std::uint32_t id) {
      return std::any_of(encounters_.begin(), encounters_.end(),
                         [&](const Encounter& e) { return e.leg == Leg::Return && e.id == id; });
    };
    const Encounter* nearest = nullptr;
    double nearest_m = scenario_.perception.merge_distance_m;
    for (const Encounter& out : encounters_) {
      if (out.leg != Leg::Outbound || out.spurious || taken(out.id)) {
        continue;
      }
      if (out.track == track ||
          std::find(out.merged.begin(), out.merged.end(), track) != out.merged.end()) {
        return out.id;
      }
      const double d = (out.position - where).norm();
      if (maybe_fixed && !out.moving && d < nearest_m) {
        nearest = &out;
        nearest_m = d;
      }
    }
    if (nearest != nullptr) {
      return nearest->id;
    }
  }
  return next_encounter_id_++;
}

bool SimRobot::walked_off(const Track& track, const Encounter& e) const {
  return track.left_origin ||
         (track.position - e.position).norm() >
             scenario_.perception.merge_distance_m + scenario_.perception.moving_displacement_m;
}

void SimRobot::refresh_class(Encounter& e) const {
  if (e.final || e.frozen) {
    return;
  }
  const Track* tr = perception_.find(e.track);
  if (tr == nullptr) {
    return;
  }
  e.moving = Perception::is_moving(*tr);
  e.truth = truth_moving(*tr, world_);
  e.truth_entity = tr->truth_entity();
  e.observations = tr->observations;
  e.seen_s = tr->last_seen_s - tr->first_seen_s;
  e.speed_mps = tr->velocity.norm();
}

void SimRobot::resolve_retired() {
  std::vector<Track> gone = perception_.take_retired();
  for (Track& tr : gone) {
    for (Encounter& e : encounters_) {
      if (e.frozen || e.track != tr.id) {
        continue;
      }
      e.final = true;
      e.moving = Perception::is_moving(tr);
      e.spurious = tr.observations < 2 && e.merged.empty();
      e.truth = truth_moving(tr, world_);
      e.truth_entity = tr.truth_entity();
      e.observations = tr.observations;
      e.seen_s = tr.last_seen_s - tr.first_seen_s;
      e.speed_mps = tr.velocity.norm();
    }
  }
}

bool SimRobot::is_fleet_mate(const Track& track, double radius_m) const {
  const double near = radius_m + 3.0;  // no track is wider than this
  for (const Vec2& m : mates_) {
    if ((track.position - m).squaredNorm() > near * near) {
      continue;
    }
    int inside = 0;
    for (const Vec2& p : track.points) {
      inside += (p - m).squaredNorm() <= radius_m * radius_m ? 1 : 0;
    }
    if (!track.points.empty() && 2 * inside >= static_cast<int>(track.points.size())) {
      return true;
    }
  }
  return false;
}

void SimRobot::note_encounters(double t_s) {
  (void)t_s;
  const PerceptionConfig& pc = scenario_.perception;
  const Vec2 pos = pose().position;
  nav_.path_ahead(pc.path_lookahead_m, 0.25, ahead_);
  const Leg leg = counting_leg();
  if (pc.fleet_known) {
    // The fleet-mates' poses, as the fleet shares them.
    if (mate_ids_.empty()) {  // every robot exists once the simulation runs
      for (EntityId id = 1; id < world_.entity_count(); ++id) {
        const EntityInfo& info = world_.entity(id);
        if (info.kind == EntityKind::Robot && id != entity_ && info.body != nullptr) {
          mate_ids_.push_back(id);
        }
      }
    }
    mates_.clear();
    for (EntityId id : mate_ids_) {
      mates_.push_back(world_.pose(id).position);
    }
  }
  const double mate_r = 0.5 * std::hypot(def_.footprint_m.x(), def_.footprint_m.y()) + pc.fleet_margin_m;
  for (const Track& tr : perception_.tracks()) {
    if (!tr.visible || tr.observations < 2) {
      continue;
    }
    if (pc.fleet_known && is_fleet_mate(tr, mate_r)) {
      continue;
    }
    bool met = false;
    for (const Vec2& p : tr.points) {
      if ((p - pos).norm() < pc.met_distance_m) {
        met = true;
        break;
      }
    }
    if (!met && phase_ != Phase::AtGoal) {
      for (const Vec2& s : ahead_) {
        for (const Vec2& p : tr.points) {
          if ((p - s).squaredNorm() < pc.path_corridor_m * pc.path_corridor_m) {
            met = true;
            break;
          }
        }
        if (met) {
          break;
        }
      }
    }
    Encounter* e = encounter_for(tr.id, leg, tr.position, met);
    if (e != nullptr) {
      refresh_class(*e);
    }
  }
}

void SimRobot::report(double t_s, bool force) {
  for (Encounter& e : encounters_) {
    if (e.frozen || e.spurious) {
      continue;
    }
    const Track* tr = perception_.find(e.track);
    if (!e.final && (tr == nullptr || tr->observations < 2)) {
      continue;  // not yet sure it is more than a stray reading
    }
    const bool changed = e.reported_avoidance_s < 0.0 || e.moving != e.reported_moving ||
                         e.avoidance_s - e.reported_avoidance_s >= 0.25 ||
                         (force && e.avoidance_s != e.reported_avoidance_s);
    if (!changed) {
      continue;
    }
    UnknownObstacle o;
    o.id = e.id;
    o.moving = e.moving;
    o.leg = e.leg;
    o.position = Point{e.position.x(), e.position.y()};
    o.avoidance_time_s = e.avoidance_s;
    agent_.obstacle(o, epoch(t_s));
    e.reported_moving = e.moving;
    e.reported_avoidance_s = e.avoidance_s;
  }
}

void SimRobot::begin_task(const TaskOrder& order, double t_s) {
  order_ = order;
  task_start_s_ = t_s;
  distance_m_ = 0.0;
  distance_outbound_m_ = 0.0;
  encounters_.clear();
  next_encounter_id_ = 1;
  replans_at_start_ = nav_.replans();
  record_ = TaskRecord{};
  record_.task_id = order.task_id;
  record_.robot = def_.name;
  record_.home = order.home;
  record_.goal = order.goal;
  record_.start_sim_s = t_s;
  record_.started_at_s = epoch(t_s);
  record_.time_of_day_s = scenario_.time_of_day(t_s);
  record_.activity = scenario_.activity_factor(record_.time_of_day_s);
  record_.deadline_s = order.deadline_s;

  TaskAssignment a;
  a.task_id = order.task_id;
  a.route = scenario_.route_key(order.home, order.goal);
  a.known_obstacles = scenario_.known_obstacle_points();
  a.deadline_s = order.deadline_s;
  noise_.begin_task(order.unit);
  move_off_s_ = t_s + noise_.start_delay_s();
  drive_.set_bias(noise_.outbound_bias(t_s));
  drive_.draw_speed_factor();
  last_task_id_ = order.task_id;
  navigate(order.goal, def_.nav_speed_mps, pose(), t_s);
  phase_ = Phase::Outbound;
  next_progress_s_ = t_s;
  agent_.start(a, epoch(t_s));  // last: a sink sees the robot on its task
}

void SimRobot::end_leg(Leg leg, double t_s) {
  for (Encounter& e : encounters_) {
    if (e.leg == leg && !e.frozen) {
      refresh_class(e);
    }
  }
  report(t_s, true);
  int fixed = 0;
  int moving = 0;
  double fixed_s = 0.0;
  double moving_s = 0.0;
  int truth_fixed = 0;
  int truth_moving_n = 0;
  for (Encounter& e : encounters_) {
    if (e.leg != leg || e.frozen) {
      continue;
    }
    e.frozen = true;
    if (e.spurious || e.reported_avoidance_s < 0.0) {
      continue;  // never confirmed, never reported
    }
    if (e.moving) {
      ++moving;
      moving_s += e.avoidance_s;
    } else {
      ++fixed;
      fixed_s += e.avoidance_s;
    }
    if (e.truth == 1) {
      ++truth_moving_n;
    } else if (e.truth == 0) {
      ++truth_fixed;
    }
    if (e.truth >= 0 && (e.truth == 1) != e.moving) {
      ++record_.misclassified;
    }
    if (e.truth == 1) {
      ++(e.moving ? classifier_.moving_as_moving : classifier_.moving_as_fixed);
    } else if (e.truth == 0) {
      ++(e.moving ? classifier_.fixed_as_moving : classifier_.fixed_as_fixed);
    } else {
      ++classifier_.known_as_unknown;
    }
    UnknownObstacle o;
    o.id = e.id;
    o.moving = e.moving;
    o.leg = e.leg;
    o.position = Point{e.position.x(), e.position.y()};
    o.avoidance_time_s = e.avoidance_s;
    record_.obstacles.push_back(o);
    PerceivedObstacle po;
    po.obstacle = o;
    po.truth = e.truth;
    po.truth_kind = e.truth_entity != 0 ? world_.entity(e.truth_entity).kind : EntityKind::None;
    po.truth_entity = e.truth_entity;
    po.observations = e.observations;
    po.seen_s = e.seen_s;
    po.speed_mps = e.speed_mps;
    record_.perceived.push_back(po);
  }
  if (leg == Leg::Outbound) {
    record_.fixed_unknown_outbound = fixed;
    record_.moving_unknown_outbound = moving;
    record_.fixed_avoidance_outbound_s = fixed_s;
    record_.moving_avoidance_outbound_s = moving_s;
    record_.truth_fixed_outbound = truth_fixed;
    record_.truth_moving_outbound = truth_moving_n;
  } else {
    record_.fixed_unknown_return = fixed;
    record_.moving_unknown_return = moving;
    record_.fixed_avoidance_return_s = fixed_s;
    record_.moving_avoidance_return_s = moving_s;
    record_.truth_fixed_return = truth_fixed;
    record_.truth_moving_return = truth_moving_n;
  }
}

void SimRobot::finish_task(EndReason end, double t_s, Phase next) {
  const bool outbound = phase_ == Phase::Outbound;
  if (end != EndReason::Completed && outbound) {
    end_leg(Leg::Outbound, t_s);
  }
  end_leg(Leg::Return, t_s);
  record_.end = end;
  record_.total_time_s = t_s - task_start_s_;
  if (outbound) {
    record_.partial_time_s = record_.total_time_s;
  }
  record_.distance_m = distance_m_;
  record_.mean_velocity_mps = record_.total_time_s > 0.0 ? distance_m_ / record_.total_time_s : 0.0;
  record_.replans = nav_.replans() - replans_at_start_;
  record_.deadline_met = end == EndReason::Completed && record_.total_time_s <= record_.deadline_s;
  finished_.push_back(std::move(record_));
  record_ = TaskRecord{};
  encounters_.clear();
  order_.reset();
  phase_ = next;
  // Last: a sink that reads the robot sees it off its task.
  if (end == EndReason::Completed) {
    agent_.home_reached(epoch(t_s));
  } else if (end == EndReason::Aborted) {
    agent_.abort(epoch(t_s));
  } else {
    agent_.cancel(epoch(t_s));
  }
}

void SimRobot::navigate(const std::string& station, double speed_mps, const Pose& pose,
                        double t_s) {
  nav_station_ = station;
  const Vec2 goal = scenario_.station(station).position;
  best_distance_m_ = (goal - pose.position).norm();
  stall_since_s_ = t_s;
  nav_.start(goal, speed_mps, pose, perception_, t_s);
}

void SimRobot::check_progress(const Pose& pose, double t_s) {
  const double d = (scenario_.station(nav_station_).position - pose.position).norm();
  if (d < best_distance_m_ - kStuckProgressM) {
    best_distance_m_ = d;
    stall_since_s_ = t_s;
  }
  const double stalled = t_s - stall_since_s_;
  longest_stall_s_ = std::max(longest_stall_s_, stalled);
  if (stalled <= scenario_.tasks.stuck_after_s) {
    return;
  }
  const bool home = phase_ != Phase::Outbound;
  std::ostringstream what;
  what << std::fixed << std::setprecision(1) << "robot '" << def_.name << "' is stuck: no progress towards its "
       << (home ? "home" : "goal") << " '" << nav_station_ << "' for " << stalled
       << " s of simulated time (tasks.stuck_after_s " << scenario_.tasks.stuck_after_s << "); ";
  if (order_) {
    what << "task " << order_->task_id << " (" << to_string(phase_) << ")";
  } else {
    what << "no task (driving home after task " << (last_task_id_.empty() ? "-" : last_task_id_)
         << " was aborted or cancelled)";
  }
  what << ", at (" << pose.position.x() << ", " << pose.position.y() << "), " << d << " m from '"
       << nav_station_ << "', simulated time " << t_s << " s";
  throw StuckRobot(what.str());
}

bool SimRobot::cancel(double t_s) {
  if (!in_task()) {
    return false;
  }
  const std::string home = order_->home;
  finish_task(EndReason::Cancelled, t_s, Phase::Recover);
  navigate(home, def_.nav_speed_mps, pose(), t_s);
  cmd_v_ = 0.0;
  cmd_w_ = 0.0;
  return true;
}

void SimRobot::think(double t_s, double dt_s, TaskSource& tasks) {
  const Pose p = pose();
  const double step = (p.position - last_position_).norm();
  last_position_ = p.position;
  if (phase_ == Phase::Outbound || phase_ == Phase::AtGoal || phase_ == Phase::Return) {
    distance_m_ += step;
    if (phase_ == Phase::Outbound) {
      distance_outbound_m_ += step;
    }
  }
  if (t_s >= next_traj_s_ && trajectory_.size() < kMaxPictureSamples) {
    trajectory_.push_back(p.position);
    next_traj_s_ = t_s + 0.5;
  }
  const Scan* scan = have_scan_ ? &scan_ : nullptr;
  NavOutput cmd;
  switch (phase_) {
    case Phase::Idle: {
      // Docked: turn to the station's heading, so that every task starts the same way.
      const double err = wrap_angle(scenario_.station(def_.home).heading_rad - p.heading_rad);
      if (std::abs(err) > 0.03) {
        cmd.w_rps = std::copysign(std::min(def_.max_turn_rate_rps, 1.5 * std::abs(err)), err);
      }
      if (t_s >= next_poll_s_ && std::abs(err) <= 0.1) {
        if (auto order = tasks.next_task(def_.name, t_s)) {
          begin_task(*order, t_s);
          tasks.on_event(Redraw::TaskStart, t_s);
        } else {
          next_poll_s_ = t_s + 1.0;
        }
      }
      break;
    }
    case Phase::Outbound:
      if (t_s < move_off_s_) {
        cmd = NavOutput{};  // still localising and planning (NoiseModel::start_delay_s)
        break;
      }
      cmd = nav_.update(p, scan, perception_, t_s, dt_s);
      if (nav_.state() == Navigator::State::Arrived) {
        cmd = NavOutput{};
        goal_time_s_ = t_s;
        record_.partial_time_s = t_s - task_start_s_;
        record_.mean_velocity_outbound_mps =
            record_.partial_time_s > 0.0 ? distance_outbound_m_ / record_.partial_time_s : 0.0;
        end_leg(Leg::Outbound, t_s);
        phase_ = Phase::AtGoal;
        dwell_until_s_ = t_s + rng_.uniform(scenario_.tasks.dwell_min_s, scenario_.tasks.dwell_max_s);
        agent_.goal_reached(epoch(t_s));  // after the phase: a sink sees the robot at its goal
        tasks.on_event(Redraw::GoalReached, t_s);
      }
      break;
    case Phase::AtGoal:
      if (t_s >= dwell_until_s_) {
        agent_.leave_goal(epoch(t_s));
        const double speed = def_.loaded_speed_mps > 0.0 ? def_.loaded_speed_mps : def_.nav_speed_mps;
        noise_.begin_return();
        drive_.set_bias(noise_.return_bias(t_s));
        drive_.draw_speed_factor();  // floor, load and battery differ from leg to leg
        navigate(order_->home, speed, p, t_s);
        phase_ = Phase::Return;
      }
      break;
    case Phase::Return:
      cmd = nav_.update(p, scan, perception_, t_s, dt_s);
      if (nav_.state() == Navigator::State::Arrived) {
        cmd = NavOutput{};
        finish_task(EndReason::Completed, t_s, Phase::Idle);
        next_poll_s_ = t_s + rng_.uniform(scenario_.tasks.idle_min_s, scenario_.tasks.idle_max_s);
      }
      break;
    case Phase::Recover:
      cmd = nav_.update(p, scan, perception_, t_s, dt_s);
      if (nav_.state() == Navigator::State::Arrived) {
        cmd = NavOutput{};
        phase_ = Phase::Idle;
        next_poll_s_ = t_s + rng_.uniform(scenario_.tasks.idle_min_s, scenario_.tasks.idle_max_s);
      }
      break;
  }
  const bool in_task = phase_ == Phase::Outbound || phase_ == Phase::AtGoal || phase_ == Phase::Return;
  if (in_task && t_s - task_start_s_ > scenario_.tasks.abort_after_s) {
    const std::string home = order_->home;
    finish_task(EndReason::Aborted, t_s, Phase::Recover);
    navigate(home, def_.nav_speed_mps, p, t_s);
    cmd = NavOutput{};
  }
  if (phase_ == Phase::Outbound || phase_ == Phase::Return || phase_ == Phase::Recover) {
    check_progress(p, t_s);
  }
  if (phase_ == Phase::Outbound || phase_ == Phase::Return) {
    // Avoidance time: slowed or stopped by an unknown obstacle, or off the nominal path on a
    // detour around one.
    const Leg leg = counting_leg();
    std::uint32_t cause = cmd.slowed_by;
    if (cause == 0 && nav_.on_detour() && nav_.detour_cause() != 0 &&
        nav_.deviation(p.position) > scenario_.navigation.deviation_m) {
      cause = nav_.detour_cause();
    }
    const Track* cause_track = cause != 0 ? perception_.find(cause) : nullptr;
    if (cause_track != nullptr && scenario_.perception.fleet_known &&
        is_fleet_mate(*cause_track, 0.5 * std::hypot(def_.footprint_m.x(), def_.footprint_m.y()) +
                                        scenario_.perception.fleet_margin_m)) {
      cause = 0;  // a fleet-mate: known, not an unknown obstacle
    }
    if (cause != 0) {
      const Track* tr = cause_track;
      if (Encounter* e = encounter_for(cause, leg, tr != nullptr ? tr->position : p.position, true)) {
        e->avoidance_s += dt_s;
      }
    }
    if (t_s >= next_progress_s_) {
      agent_.pose(Point{p.position.x(), p.position.y()}, p.heading_rad, std::abs(drive_.body_v()), epoch(t_s),
                  nav_.progress(p.position));
      next_progress_s_ = t_s + scenario_.navigation.progress_period_s;
    }
  }
  cmd_v_ = cmd.v_mps;
  cmd_w_ = cmd.w_rps;
}

void SimRobot::act(double dt_s) {
  drive_.step(cmd_v_, cmd_w_, dt_s);
  const double heading = world_.pose(entity_).heading_rad;
  world_.set_velocity(entity_, drive_.body_v() * unit(heading), drive_.body_w());
}

}  // namespace punctual::sim
