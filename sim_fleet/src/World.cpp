#include <punctual/sim/World.hpp>

#include <stdexcept>

#include <box2d/box2d.h>

namespace punctual::sim {
namespace {

b2Vec2 to_b2(const Vec2& v) { return b2Vec2(static_cast<float>(v.x()), static_cast<float>(v.y())); }
Vec2 from_b2(const b2Vec2& v) { return Vec2(static_cast<double>(v.x), static_cast<double>(v.y)); }

}  // namespace

World::World(const Scenario& scenario)
    : physics_(std::make_unique<b2World>(b2Vec2(0.0F, 0.0F))), entities_(1), last_position_(1) {
  b2BodyDef def;
  def.type = b2_staticBody;
  b2Body* map_body = physics_->CreateBody(&def);
  std::vector<KnownShape> shapes;
  auto add_known = [&](const KnownRect& k, EntityKind kind) {
    const EntityId id = add_entity(kind, k.name, nullptr);
    b2PolygonShape box;
    box.SetAsBox(static_cast<float>(0.5 * k.rect.size_m.x()), static_cast<float>(0.5 * k.rect.size_m.y()),
                 to_b2(k.rect.center), static_cast<float>(k.rect.yaw_rad));
    b2FixtureDef fd;
    fd.shape = &box;
    fd.userData.pointer = id;
    map_body->CreateFixture(&fd);
    shapes.push_back(KnownShape{k.rect, id});
  };
  for (const auto& w : scenario.walls) {
    add_known(w, EntityKind::Wall);
  }
  for (const auto& s : scenario.shelves) {
    add_known(s, EntityKind::Shelf);
  }
  known_ = std::make_unique<KnownMap>(std::move(shapes), scenario.bounds_min, scenario.bounds_max,
                                      scenario.navigation.map_resolution_m);
}

World::~World() = default;

EntityId World::add_entity(EntityKind kind, const std::string& name, b2Body* body) {
  const auto id = static_cast<EntityId>(entities_.size());
  EntityInfo info;
  info.kind = kind;
  info.name = name;
  info.body = body;
  entities_.push_back(info);
  last_position_.push_back(body != nullptr ? from_b2(body->GetPosition()) : Vec2::Zero());
  return id;
}

EntityId World::add_robot(const RobotDef& def, const Pose& pose) {
  b2BodyDef bd;
  bd.type = b2_dynamicBody;
  bd.position = to_b2(pose.position);
  bd.angle = static_cast<float>(pose.heading_rad);
  bd.bullet = false;
  b2Body* body = physics_->CreateBody(&bd);
  b2PolygonShape box;
  box.SetAsBox(static_cast<float>(0.5 * def.footprint_m.x()), static_cast<float>(0.5 * def.footprint_m.y()));
  b2FixtureDef fd;
  fd.shape = &box;
  fd.density = 60.0F;  // about 9 kg over the footprint; only contacts care
  fd.friction = 0.3F;
  const EntityId id = add_entity(EntityKind::Robot, def.name, body);
  fd.userData.pointer = id;
  body->CreateFixture(&fd);
  return id;
}

EntityId World::add_fixed_obstacle(const std::string& name, const Vec2& size_m) {
  b2BodyDef bd;
  bd.type = b2_staticBody;
  bd.enabled = false;
  b2Body* body = physics_->CreateBody(&bd);
  b2PolygonShape box;
  box.SetAsBox(static_cast<float>(0.5 * size_m.x()), static_cast<float>(0.5 * size_m.y()));
  b2FixtureDef fd;
  fd.shape = &box;
  const EntityId id = add_entity(EntityKind::FixedUnknown, name, body);
  entities_[id].enabled = false;
  fd.userData.pointer = id;
  body->CreateFixture(&fd);
  return id;
}

EntityId World::add_person(const std::string& name, double radius_m) {
  b2BodyDef bd;
  bd.type = b2_kinematicBody;
  bd.enabled = false;
  b2Body* body = physics_->CreateBody(&bd);
  b2CircleShape circle;
  circle.m_radius = static_cast<float>(radius_m);
  b2FixtureDef fd;
  fd.shape = &circle;
  const EntityId id = add_entity(EntityKind::Person, name, body);
  entities_[id].enabled = false;
  fd.userData.pointer = id;
  body->CreateFixture(&fd);
  return id;
}

EntityId World::add_forklift(const std::string& name, const Vec2& size_m) {
  b2BodyDef bd;
  bd.type = b2_kinematicBody;
  bd.enabled = false;
  b2Body* body = physics_->CreateBody(&bd);
  b2PolygonShape box;
  box.SetAsBox(static_cast<float>(0.5 * size_m.x()), static_cast<float>(0.5 * size_m.y()));
  b2FixtureDef fd;
  fd.shape = &box;
  const EntityId id = add_entity(EntityKind::Forklift, name, body);
  entities_[id].enabled = false;
  fd.userData.pointer = id;
  body->CreateFixture(&fd);
  return id;
}

void World::place(EntityId id, const Pose& pose) {
  EntityInfo& e = entities_.at(id);
  if (e.body == nullptr) {
    throw std::invalid_argument("World::place: entity has no body");
  }
  e.body->SetTransform(to_b2(pose.position), static_cast<float>(pose.heading_rad));
  last_position_[id] = pose.position;
  set_enabled(id, true);
}

void World::set_enabled(EntityId id, bool enabled) {
  EntityInfo& e = entities_.at(id);
  if (e.body != nullptr && e.enabled != enabled) {
    e.body->SetEnabled(enabled);
    if (!enabled) {
      e.body->SetLinearVelocity(b2Vec2(0.0F, 0.0F));
      e.body->SetAngularVelocity(0.0F);
    }
  }
  e.enabled = enabled;
}

void World::set_velocity(EntityId id, const Vec2& v, double w) {
  b2Body* body = entities_[id].body;
  body->SetLinearVelocity(to_b2(v));
  body->SetAngularVelocity(static_cast<float>(w));
}

Pose World::pose(EntityId id) const {
  const b2Body* body = entities_[id].body;
  Pose p;
  p.position = from_b2(body->GetPosition());
  p.heading_rad = wrap_angle(static_cast<double>(body->GetAngle()));
  return p;
}

Vec2 World::velocity(EntityId id) const { return from_b2(entities_[id].body->GetLinearVelocity()); }

void World::step(double dt_s) {
  physics_->Step(static_cast<float>(dt_s), 8, 3);
  for (std::size_t i = 1; i < entities_.size(); ++i) {
    EntityInfo& e = entities_[i];
    if (e.body == nullptr || e.body->GetType() == b2_staticBody) {
      continue;
    }
    const Vec2 p = from_b2(e.body->GetPosition());
    if (e.enabled) {
      e.odometer_m += (p - last_position_[i]).norm();
    }
    last_position_[i] = p;
  }
}

EntityId World::entity_of(const b2Fixture* fixture) {
  return fixture == nullptr ? 0 : static_cast<EntityId>(const_cast<b2Fixture*>(fixture)->GetUserData().pointer);
}

}  // namespace punctual::sim
