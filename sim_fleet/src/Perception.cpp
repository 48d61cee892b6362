#include <punctual/sim/Perception.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace punctual::sim {

EntityId Track::truth_entity() const {
  EntityId best = 0;
  int votes = -1;
  for (const auto& [entity, n] : truth_votes) {
    if (n > votes) {
      best = entity;
      votes = n;
    }
  }
  return best;
}

double ClassifierStats::accuracy() const {
  const std::uint64_t n = judged();
  return n == 0 ? 0.0
                : static_cast<double>(moving_as_moving + fixed_as_fixed) / static_cast<double>(n);
}

void ClassifierStats::add(const ClassifierStats& o) {
  moving_as_moving += o.moving_as_moving;
  moving_as_fixed += o.moving_as_fixed;
  fixed_as_fixed += o.fixed_as_fixed;
  fixed_as_moving += o.fixed_as_moving;
  known_as_unknown += o.known_as_unknown;
}

int truth_moving(const Track& track, const World& world, double min_speed_mps) {
  const EntityId id = track.truth_entity();
  if (id == 0) {
    return -1;
  }
  const EntityInfo& e = world.entity(id);
  if (e.kind == EntityKind::Wall || e.kind == EntityKind::Shelf || e.kind == EntityKind::None) {
    return -1;
  }
  if (e.kind == EntityKind::FixedUnknown) {
    return 0;
  }
  for (const auto& span : track.truth_spans) {
    if (span.entity != id) {
      continue;
    }
    const double dt = span.t1_s - span.t0_s;
    if (dt < 0.15) {
      // Seen too briefly to measure: people and forklifts walk, robots may stand.
      return e.kind == EntityKind::Robot ? 0 : 1;
    }
    return (span.odometer1_m - span.odometer0_m) / dt > min_speed_mps ? 1 : 0;
  }
  return -1;
}

Perception::Perception(const PerceptionConfig& config, const KnownMap& map)
    : config_(config), map_(map) {}

bool Perception::is_moving(const Track& t) { return t.classified && t.moving; }

const Track* Perception::find(std::uint32_t id) const {
  for (const Track& t : tracks_) {
    if (t.id == id) {
      return &t;
    }
  }
  return nullptr;
}

std::vector<Track> Perception::take_retired() {
  std::vector<Track> out;
  out.swap(retired_);
  return out;
}

void Perception::fixed_points(std::vector<Vec2>& out, std::vector<std::uint32_t>* ids) const {
  for (const Track& t : tracks_) {
    if (t.classified && !t.moving) {
      for (const Vec2& p : t.points) {
        out.push_back(p);
        if (ids != nullptr) {
          ids->push_back(t.id);
        }
      }
    }
  }
}

void Perception::update(const Scan& scan, const World& world) {
  world_ = &world;
  cluster(scan);
  associate(scan.time_s);
  retire_unseen(scan);
  last_time_s_ = scan.time_s;
}

void Perception::cluster(const Scan& scan) {
  const std::size_t n = scan.ranges.size();
  beam_track_.assign(n, 0);
  beam_point_.resize(n);
  clusters_.clear();
  // Beam directions by incremental rotation: one sin/cos per scan instead of per beam.
  const double a0 = scan.sensor.heading_rad + scan.angle_min_rad;
  Vec2 dir = unit(a0);
  const double cs = std::cos(scan.angle_step_rad);
  const double sn = std::sin(scan.angle_step_rad);
  Cluster current;
  std::size_t last_beam = 0;
  auto flush = [&]() {
    if (static_cast<int>(current.points.size()) >= config_.min_cluster_points) {
      Vec2 sum = Vec2::Zero();
      for (const Vec2& p : current.points) {
        sum += p;
      }
      current.centroid = sum / static_cast<double>(current.points.size());
      clusters_.push_back(std::move(current));
    }
    current = Cluster{};
  };
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0) {
      dir = Vec2(cs * dir.x() - sn * dir.y(), sn * dir.x() + cs * dir.y());
    }
    if (!scan.hit(i)) {
      continue;
    }
    const Vec2 p = scan.sensor.position + static_cast<double>(scan.ranges[i]) * dir;
    beam_point_[i] = p;
    if (map_.distance(p) <= config_.known_threshold_m) {
      continue;  // explained by the known map
    }
    if (!current.points.empty() &&
        ((p - current.points.back()).norm() > config_.cluster_gap_m || i > last_beam + 2)) {
      flush();
    }
    current.points.push_back(p);
    current.beams.push_back(i);
    last_beam = i;
  }
  flush();
  // Ground truth of each cluster: the entity most of its beams hit.
  for (Cluster& c : clusters_) {
    EntityId best = 0;
    std::size_t votes = 0;
    for (std::size_t k = 0; k < c.beams.size(); ++k) {
      const EntityId e = scan.truth[c.beams[k]];
      std::size_t cnt = 0;
      for (std::size_t b : c.beams) {
        cnt += scan.truth[b] == e ? 1U : 0U;
      }
      if (cnt > votes) {
        votes = cnt;
        best = e;
      }
    }
    c.truth = best;
  }
}

void Perception::associate(double t) {
  const double dt = std::max(0.0, t - last_time_s_);
  // Candidate pairs by the closest distance between the cluster's points and the track's
  // predicted points (centroids alone split large bodies seen from changing sides).
  struct Pair {
    double d;
    std::size_t track;
    std::size_t cluster;
  };
  std::vector<Pair> pairs;
  for (std::size_t ti = 0; ti < tracks_.size(); ++ti) {
    const Track& tr = tracks_[ti];
    const Vec2 shift = tr.classified && tr.moving ? Vec2(tr.velocity * dt) : Vec2(Vec2::Zero());
    const double gate = config_.gate_m + (tr.classified && tr.moving ? 0.5 * tr.velocity.norm() * dt : 0.0) +
                        (tr.visible ? 0.0 : 0.2);
    for (std::size_t ci = 0; ci < clusters_.size(); ++ci) {
      const Cluster& c = clusters_[ci];
      if ((c.centroid - (tr.position + shift)).norm() > gate + 3.0) {
        continue;
      }
      double best = std::numeric_limits<double>::infinity();
      const std::size_t step_c = std::max<std::size_t>(1, c.points.size() / 12);
      const std::size_t step_t = std::max<std::size_t>(1, tr.points.size() / 12);
      for (std::size_t a = 0; a < c.points.size(); a += step_c) {
        for (std::size_t b = 0; b < tr.points.size(); b += step_t) {
          best = std::min(best, (c.points[a] - (tr.points[b] + shift)).squaredNorm());
        }
      }
      best = std::sqrt(best);
      best = std::min(best, (c.centroid - (tr.position + shift)).norm());
      if (tr.classified && !tr.moving) {
        // A fixed obstacle does not move: match it by where it has been standing (centroid
        // near its anchor, or points touching its last points when seen from another side),
        // so that a passer-by whose cluster touched it cannot drag it away.
        const double anchor_d = (c.centroid - tr.anchor).norm();
        const bool touching = best < 0.2 && anchor_d < 0.8;
        if (anchor_d > std::min(config_.gate_m, 0.5) && !touching) {
          continue;
        }
        best = std::min(anchor_d, best);
      }
      if (best <= gate) {
        pairs.push_back(Pair{best, ti, ci});
      }
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
    return a.d < b.d || (a.d == b.d && (a.track < b.track || (a.track == b.track && a.cluster < b.cluster)));
  });
  std::vector<char> track_used(tracks_.size(), 0);
  std::vector<long> cluster_track(clusters_.size(), -1);
  for (const Pair& p : pairs) {
    if (track_used[p.track] != 0 || cluster_track[p.cluster] >= 0) {
      continue;
    }
    track_used[p.track] = 1;
    cluster_track[p.cluster] = static_cast<long>(p.track);
  }
  for (Track& tr : tracks_) {
    tr.visible = false;
  }
  for (std::size_t ci = 0; ci < clusters_.size(); ++ci) {
    Cluster& c = clusters_[ci];
    Track* tr = nullptr;
    if (cluster_track[ci] >= 0) {
      tr = &tracks_[static_cast<std::size_t>(cluster_track[ci])];
    } else {
      Track fresh;
      fresh.id = next_id_++;
      fresh.first_position = c.centroid;
      fresh.first_seen_s = t;
      tracks_.push_back(std::move(fresh));
      tr = &tracks_.back();
    }
    tr->position = c.centroid;
    tr->points = c.points;
    tr->last_seen_s = t;
    tr->visible = true;
    ++tr->observations;
    tr->history.emplace_back(t, c.centroid);
    while (!tr->history.empty() && tr->history.front().first < t - config_.window_s - 1e-9) {
      tr->history.pop_front();
    }
    for (std::size_t b : c.beams) {
      beam_track_[b] = tr->id;
    }
    // Ground-truth bookkeeping.
    bool found = false;
    for (auto& [entity, n] : tr->truth_votes) {
      if (entity == c.truth) {
        n += static_cast<int>(c.points.size());
        found = true;
      }
    }
    const double odo = c.truth != 0 ? world_->entity(c.truth).odometer_m : 0.0;
    if (!found) {
      tr->truth_votes.emplace_back(c.truth, static_cast<int>(c.points.size()));
      tr->truth_spans.push_back(Track::TruthSpan{c.truth, t, odo, t, odo});
    } else {
      for (auto& span : tr->truth_spans) {
        if (span.entity == c.truth) {
          span.t1_s = t;
          span.odometer1_m = odo;
        }
      }
    }
    classify(*tr, t);
  }
}

void Perception::classify(Track& tr, double t) const {
  const auto& h = tr.history;
  if (h.size() < 3) {
    return;
  }
  const double span = h.back().first - h.front().first;
  if (span < std::min(config_.classify_after_s, config_.window_s) - 1e-9 ||
      t - tr.first_seen_s < config_.classify_after_s - 1e-9) {
    return;
  }
  // Least-squares slope of the centroid over the window.
  double tm = 0.0;
  Vec2 pm = Vec2::Zero();
  for (const auto& [ht, hp] : h) {
    tm += ht;
    pm += hp;
  }
  tm /= static_cast<double>(h.size());
  pm /= static_cast<double>(h.size());
  double stt = 0.0;
  Vec2 stp = Vec2::Zero();
  for (const auto& [ht, hp] : h) {
    stt += (ht - tm) * (ht - tm);
    stp += (ht - tm) * (hp - pm);
  }
  if (stt <= 0.0) {
    return;
  }
  tr.velocity = stp / stt;
  tr.classified = true;
  ++tr.class_votes;
  if (tr.velocity.norm() > config_.moving_speed_mps) {
    ++tr.moving_votes;
  }
  // Something that walked away from where it was first seen is moving for good (a person
  // who stood, then left, will not be there on the way back). Otherwise a majority over the
  // track's life: a chair briefly merged with a passer-by stays fixed.
  if (tr.velocity.norm() > config_.moving_speed_mps &&
      (tr.position - tr.first_position).norm() > config_.moving_displacement_m) {
    tr.left_origin = true;
  }
  const bool was_fixed = tr.class_votes > 1 && !tr.moving;
  tr.moving = tr.left_origin || 2 * tr.moving_votes > tr.class_votes;
  if (!tr.moving) {
    tr.anchor = was_fixed ? Vec2(tr.anchor + 0.1 * (tr.position - tr.anchor)) : tr.position;
  }
}

void Perception::retire_unseen(const Scan& scan) {
  const double t = scan.time_s;
  auto retire = [&](std::size_t i) {
    Track& r = tracks_[i];
    if (!r.classified && r.history.size() >= 2) {
      const double dt = r.history.back().first - r.history.front().first;
      if (dt > 0.0) {
        r.velocity = (r.history.back().second - r.history.front().second) / dt;
        r.classified = true;
        r.moving = r.velocity.norm() > config_.moving_speed_mps;
      }
    }
    retired_.push_back(std::move(r));
    tracks_.erase(tracks_.begin() + static_cast<std::ptrdiff_t>(i));
  };
  for (std::size_t i = tracks_.size(); i-- > 0;) {
    Track& tr = tracks_[i];
    if (tr.visible) {
      continue;
    }
    const bool fixed = tr.classified && !tr.moving;
    if (!fixed) {
      if (t - tr.last_seen_s > config_.track_timeout_s) {
        retire(i);
      }
      continue;
    }
    if (t - tr.last_seen_s > config_.memory_s) {
      retire(i);
      continue;
    }
    // A remembered fixed obstacle is cleared when the laser sees through where it was.
    const Vec2 d = tr.position - scan.sensor.position;
    const double dist = d.norm();
    if (dist < 0.4 || dist > scan.range_max_m - 0.3) {
      continue;
    }
    const double rel = wrap_angle(std::atan2(d.y(), d.x()) - scan.sensor.heading_rad - scan.angle_min_rad);
    const double rel_pos = rel < 0.0 ? rel + 2.0 * M_PI : rel;
    const double fi = rel_pos / scan.angle_step_rad;
    const auto n = static_cast<long>(scan.ranges.size());
    const long c = std::lround(fi);
    if (c < 1 || c > n - 2) {
      continue;  // not in the field of view
    }
    bool through = true;
    for (long k = c - 1; k <= c + 1; ++k) {
      through = through && static_cast<double>(scan.ranges[static_cast<std::size_t>(k)]) > dist + 0.3;
    }
    if (through) {
      retire(i);
    }
  }
}

}  // namespace punctual::sim
