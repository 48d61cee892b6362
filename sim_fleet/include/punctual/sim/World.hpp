#pragma once
/// The physical world: a Box2D world holding the known map (static), unknown fixed
/// obstacles (static, enabled when present), people and forklifts (kinematic) and robots
/// (dynamic, driven by wheel-speed commands). Every fixture carries its entity id.

#include <memory>
#include <string>
#include <vector>

#include <punctual/sim/KnownMap.hpp>
#include <punctual/sim/Scenario.hpp>

class b2Body;
class b2Fixture;
class b2World;

namespace punctual::sim {

/// Ground truth about one body.
struct EntityInfo {
  EntityKind kind = EntityKind::None;
  std::string name;
  b2Body* body = nullptr;     ///< nullptr for the known map's entities
  double odometer_m = 0.0;    ///< distance travelled so far, metres
  bool enabled = true;
};

/// The Box2D world and its entities.
class World {
 public:
  /// Builds the known map from the scenario's walls and shelves.
  explicit World(const Scenario& scenario);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  /// Adds a robot body (dynamic box of the footprint) at `pose`.
  EntityId add_robot(const RobotDef& def, const Pose& pose);
  /// Adds an unknown fixed obstacle (static box), initially absent.
  EntityId add_fixed_obstacle(const std::string& name, const Vec2& size_m);
  /// Adds a person (kinematic disc), initially disabled.
  EntityId add_person(const std::string& name, double radius_m);
  /// Adds a forklift (kinematic box), initially disabled.
  EntityId add_forklift(const std::string& name, const Vec2& size_m);

  /// Moves an entity (teleport) and enables it.
  void place(EntityId id, const Pose& pose);
  /// Enables or disables an entity's body (disabled bodies are not hit or touched).
  void set_enabled(EntityId id, bool enabled);
  /// Sets an entity's velocity: `v` m/s in the map frame, `w` rad/s.
  void set_velocity(EntityId id, const Vec2& v, double w);
  /// Current pose of an entity with a body.
  Pose pose(EntityId id) const;
  /// Current linear velocity, m/s.
  Vec2 velocity(EntityId id) const;

  /// Advances the physics by `dt_s` (fixed; this should not vary).
  void step(double dt_s);

  /// Ground truth of an entity; id must be valid.
  const EntityInfo& entity(EntityId id) const { return entities_[id]; }
  /// Number of entities + 1 (ids run from 1).
  std::size_t entity_count() const { return entities_.size(); }
  /// Entity of a fixture (0 when none).
  static EntityId entity_of(const b2Fixture* fixture);
  /// The known map.
  const KnownMap& known_map() const { return *known_; }
  /// The Box2D world.
  b2World& physics() { return *physics_; }
  /// The Box2D world.
  const b2World& physics() const { return *physics_; }

 private:
  EntityId add_entity(EntityKind kind, const std::string& name, b2Body* body);

  std::unique_ptr<b2World> physics_;
  std::unique_ptr<KnownMap> known_;
  std::vector<EntityInfo> entities_;  // index 0 unused
  std::vector<Vec2> last_position_;
};

}  // namespace punctual::sim
