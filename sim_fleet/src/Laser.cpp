#include <punctual/sim/Laser.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <box2d/box2d.h>

namespace punctual::sim {
namespace {

b2Vec2 to_b2(const Vec2& v) { return b2Vec2(static_cast<float>(v.x()), static_cast<float>(v.y())); }

/// Collects the fixtures of the bodies the fast path must cast against.
class BodyQuery : public b2QueryCallback {
 public:
  BodyQuery(const World& world, EntityId self) : world_(world), self_(self) {}
  bool ReportFixture(b2Fixture* fixture) override {
    const EntityId id = World::entity_of(fixture);
    const EntityKind kind = world_.entity(id).kind;
    if (id != self_ && kind != EntityKind::Wall && kind != EntityKind::Shelf) {
      fixtures.push_back(fixture);
    }
    return true;
  }
  std::vector<b2Fixture*> fixtures;

 private:
  const World& world_;
  EntityId self_;
};

/// Closest hit of one ray over the whole world, ignoring `self`.
class ClosestHit : public b2RayCastCallback {
 public:
  explicit ClosestHit(EntityId self) : self_(self) {}
  float ReportFixture(b2Fixture* fixture, const b2Vec2& /*point*/, const b2Vec2& /*normal*/,
                      float fraction) override {
    const EntityId id = World::entity_of(fixture);
    if (id == self_) {
      return -1.0F;  // ignore and continue
    }
    if (fraction < best_fraction) {
      best_fraction = fraction;
      entity = id;
    }
    return fraction;  // clip the ray: only closer hits are reported from now on
  }
  float best_fraction = 2.0F;
  EntityId entity = 0;

 private:
  EntityId self_;
};

}  // namespace

Laser::Laser(const LaserConfig& config, std::uint64_t seed) : config_(config), rng_(seed) {
  if (config.beams < 2 || !(config.fov_rad > 0.0) || config.fov_rad > 2.0 * M_PI + 1e-9 ||
      !(config.range_m > 0.0) || !(config.rate_hz > 0.0) || config.noise_sd_m < 0.0) {
    throw std::invalid_argument("Laser: invalid configuration (beams, fov, range, rate or noise)");
  }
  const bool full = config.fov_rad >= 2.0 * M_PI - 1e-9;
  step_ = full ? config.fov_rad / config.beams : config.fov_rad / (config.beams - 1);
  angle_min_ = -0.5 * config.fov_rad;
  const auto n = static_cast<std::size_t>(config.beams);
  cos_.resize(n);
  sin_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double a = angle_min_ + step_ * static_cast<double>(i);
    cos_[i] = std::cos(a);
    sin_[i] = std::sin(a);
  }
  best_.resize(n);
}

template <typename F>
void Laser::for_beams_in(double lo, double span, F&& f) const {
  // Beams whose angle (relative to the heading) lies in [lo, lo + span]; the interval may
  // wrap around +-pi, so it is tried at its place and one turn earlier.
  const int n = config_.beams;
  double rel = std::fmod(lo - angle_min_, 2.0 * M_PI);
  if (rel < 0.0) {
    rel += 2.0 * M_PI;
  }
  for (double base : {rel, rel - 2.0 * M_PI}) {
    const int i0 = std::max(0, static_cast<int>(std::ceil(base / step_ - 1e-9)));
    const int i1 = std::min(n - 1, static_cast<int>(std::floor((base + span) / step_ + 1e-9)));
    for (int i = i0; i <= i1; ++i) {
      f(static_cast<std::size_t>(i));
    }
  }
}

void Laser::scan(const World& world, const Pose& sensor, EntityId self, double t_s, Scan& out) {
  const auto n = static_cast<std::size_t>(config_.beams);
  out.time_s = t_s;
  out.sensor = sensor;
  out.angle_min_rad = angle_min_;
  out.angle_step_rad = step_;
  // Stored as the float the ranges use, so that a no-return reading compares equal.
  out.range_max_m = static_cast<double>(static_cast<float>(config_.range_m));
  out.ranges.resize(n);
  out.truth.assign(n, 0);
  std::fill(best_.begin(), best_.end(), config_.range_m);
  if (config_.use_world_raycast) {
    cast_world(world, sensor, self, out);
  } else {
    cast_known(world.known_map(), sensor, out);
    cast_bodies(world, sensor, self, out);
  }
  const auto max_f = static_cast<float>(config_.range_m);
  for (std::size_t i = 0; i < n; ++i) {
    double r = best_[i];
    if (r >= config_.range_m) {
      out.ranges[i] = max_f;  // no return
      continue;
    }
    if (config_.noise_sd_m > 0.0) {
      r = std::max(0.0, rng_.normal(r, config_.noise_sd_m));
    }
    // A noisy reading must still count as a return.
    const auto fr = static_cast<float>(r);
    out.ranges[i] = fr < max_f ? fr : std::nextafter(max_f, 0.0F);
  }
}

void Laser::cast_known(const KnownMap& map, const Pose& sensor, Scan& out) {
  const double c = std::cos(sensor.heading_rad);
  const double s = std::sin(sensor.heading_rad);
  const double range = config_.range_m;
  for (const Segment& seg : map.segments()) {
    // Back faces cannot be the first hit from outside a rectangle.
    if (seg.normal.dot(sensor.position - seg.a) <= 0.0) {
      continue;
    }
    if (point_segment_distance(sensor.position, seg.a, seg.b) >= range) {
      continue;
    }
    // Into the sensor frame.
    const Vec2 da = seg.a - sensor.position;
    const Vec2 db = seg.b - sensor.position;
    const Vec2 p0(c * da.x() + s * da.y(), -s * da.x() + c * da.y());
    const Vec2 p1(c * db.x() + s * db.y(), -s * db.x() + c * db.y());
    const double a0 = std::atan2(p0.y(), p0.x());
    const double a1 = std::atan2(p1.y(), p1.x());
    double lo = a0;
    double span = wrap_angle(a1 - a0);
    if (span < 0.0) {
      lo = a1;
      span = -span;
    }
    const Vec2 e = p1 - p0;
    const double num = cross2(p0, e);
    for_beams_in(lo, span, [&](std::size_t i) {
      const double den = cos_[i] * e.y() - sin_[i] * e.x();
      if (std::abs(den) < 1e-12) {
        return;
      }
      const double t = num / den;
      if (t > 0.0 && t < best_[i]) {
        best_[i] = t;
        out.truth[i] = seg.entity;
      }
    });
  }
}

void Laser::cast_bodies(const World& world, const Pose& sensor, EntityId self, Scan& out) {
  const double range = config_.range_m;
  BodyQuery query(world, self);
  b2AABB box;
  box.lowerBound = to_b2(sensor.position - Vec2(range, range));
  box.upperBound = to_b2(sensor.position + Vec2(range, range));
  world.physics().QueryAABB(&query, box);
  const b2Vec2 origin = to_b2(sensor.position);
  for (const b2Fixture* f : query.fixtures) {
    const b2AABB& aabb = f->GetAABB(0);
    const Vec2 center(0.5 * (static_cast<double>(aabb.lowerBound.x) + static_cast<double>(aabb.upperBound.x)),
                      0.5 * (static_cast<double>(aabb.lowerBound.y) + static_cast<double>(aabb.upperBound.y)));
    const double radius = 0.5 * std::hypot(static_cast<double>(aabb.upperBound.x - aabb.lowerBound.x),
                                           static_cast<double>(aabb.upperBound.y - aabb.lowerBound.y));
    const Vec2 d = center - sensor.position;
    const double dist = d.norm();
    if (dist - radius >= range) {
      continue;
    }
    double lo = -M_PI;
    double span = 2.0 * M_PI;
    if (dist > radius) {
      const double half = std::asin(radius / dist);
      lo = std::atan2(d.y(), d.x()) - sensor.heading_rad - half;
      span = 2.0 * half;
    }
    const EntityId id = World::entity_of(f);
    for_beams_in(lo, span, [&](std::size_t i) {
      const double a = sensor.heading_rad + angle_min_ + step_ * static_cast<double>(i);
      b2RayCastInput in;
      in.p1 = origin;
      in.p2 = to_b2(sensor.position + range * unit(a));
      in.maxFraction = static_cast<float>(best_[i] / range);
      b2RayCastOutput hit;
      if (f->RayCast(&hit, in, 0)) {
        const double t = static_cast<double>(hit.fraction) * range;
        if (t < best_[i]) {
          best_[i] = t;
          out.truth[i] = id;
        }
      }
    });
  }
}

void Laser::cast_world(const World& world, const Pose& sensor, EntityId self, Scan& out) {
  const double range = config_.range_m;
  const b2Vec2 origin = to_b2(sensor.position);
  for (std::size_t i = 0; i < best_.size(); ++i) {
    const double a = sensor.heading_rad + angle_min_ + step_ * static_cast<double>(i);
    ClosestHit cb(self);
    world.physics().RayCast(&cb, origin, to_b2(sensor.position + range * unit(a)));
    if (cb.best_fraction <= 1.0F) {
      best_[i] = static_cast<double>(cb.best_fraction) * range;
      out.truth[i] = cb.entity;
    }
  }
}

}  // namespace punctual::sim
