#pragma once
/// Perception from the laser alone: hits the known map does not explain are clustered,
/// tracked from scan to scan (nearest-neighbour association) and classified fixed or
/// moving from their velocity over a window. What each beam really hit (Scan::truth) is
/// carried beside the tracks only to measure the classifier; it never drives a decision.

#include <cstdint>
#include <deque>
#include <utility>
#include <vector>

#include <punctual/sim/Laser.hpp>

namespace punctual::sim {

/// An unknown obstacle as perception sees it.
struct Track {
  std::uint32_t id = 0;             ///< unique within the perception instance, from 1
  Vec2 position = Vec2::Zero();     ///< latest centroid, metres
  Vec2 velocity = Vec2::Zero();     ///< least-squares velocity over the window, m/s
  Vec2 first_position = Vec2::Zero();  ///< metres
  double first_seen_s = 0.0;        ///< seconds
  double last_seen_s = 0.0;         ///< seconds
  int observations = 0;             ///< scans it was seen in
  bool visible = false;             ///< seen in the latest scan
  bool classified = false;          ///< enough observations to be classified
  bool moving = false;              ///< current class (valid when classified)
  int moving_votes = 0;             ///< classified scans with a speed above the threshold
  int class_votes = 0;              ///< classified scans
  bool left_origin = false;         ///< moved away from where it was first seen
  Vec2 anchor = Vec2::Zero();       ///< where a fixed track stands (slow average), metres
  std::vector<Vec2> points;         ///< latest cluster points, metres
  std::deque<std::pair<double, Vec2>> history;  ///< (time, centroid) over the window

  // Ground truth, for measuring the classifier only.
  std::vector<std::pair<EntityId, int>> truth_votes;  ///< beams per entity
  /// Per entity hit: first and last time it was hit and its odometer then.
  struct TruthSpan {
    EntityId entity = 0;
    double t0_s = 0.0;
    double odometer0_m = 0.0;
    double t1_s = 0.0;
    double odometer1_m = 0.0;
  };
  std::vector<TruthSpan> truth_spans;
  /// The entity most of its beams hit (0 when none).
  EntityId truth_entity() const;
};

/// Classifier figures against ground truth.
struct ClassifierStats {
  std::uint64_t moving_as_moving = 0;
  std::uint64_t moving_as_fixed = 0;
  std::uint64_t fixed_as_fixed = 0;
  std::uint64_t fixed_as_moving = 0;
  std::uint64_t known_as_unknown = 0;  ///< tracks that were really walls or shelves
  /// Correct / judged (0 when nothing judged).
  double accuracy() const;
  /// Judged tracks.
  std::uint64_t judged() const {
    return moving_as_moving + moving_as_fixed + fixed_as_fixed + fixed_as_moving;
  }
  /// Adds another set of figures.
  void add(const ClassifierStats& other);
};

/// Ground-truth class of a retired track: +1 moving, 0 fixed, -1 known geometry or nothing.
/// "Moving" means the entity really moved (faster than `min_speed_mps` on average) while
/// the track observed it.
int truth_moving(const Track& track, const World& world, double min_speed_mps = 0.1);

/// Laser-based unknown obstacle detection and tracking for one robot.
class Perception {
 public:
  /// @param map the known map; must outlive this object
  Perception(const PerceptionConfig& config, const KnownMap& map);

  /// Processes one scan. `world` is used only for ground-truth bookkeeping (odometers).
  void update(const Scan& scan, const World& world);

  /// Live tracks (visible, or fixed and remembered out of sight).
  const std::vector<Track>& tracks() const { return tracks_; }
  /// The live track with `id`, or nullptr.
  const Track* find(std::uint32_t id) const;
  /// Track id of each beam of the latest scan (0: explained by the known map, or no return).
  const std::vector<std::uint32_t>& beam_tracks() const { return beam_track_; }
  /// Map-frame hit point of each beam of the latest scan (valid where the beam returned).
  const std::vector<Vec2>& beam_points() const { return beam_point_; }
  /// Moves out the tracks retired since the last call (timed out or seen free). A track
  /// retired before it could be classified gets its class from its first and last sighting.
  std::vector<Track> take_retired();
  /// Obstacle points the planner must avoid: fixed tracks, visible or remembered.
  void fixed_points(std::vector<Vec2>& out, std::vector<std::uint32_t>* ids = nullptr) const;
  /// True when the track is (currently) classified moving, or unclassified but fast.
  static bool is_moving(const Track& t);
  /// The settings.
  const PerceptionConfig& config() const { return config_; }

 private:
  struct Cluster {
    std::vector<Vec2> points;
    std::vector<std::size_t> beams;
    Vec2 centroid = Vec2::Zero();
    EntityId truth = 0;
  };
  void cluster(const Scan& scan);
  void associate(double t);
  void classify(Track& track, double t) const;
  void retire_unseen(const Scan& scan);

  PerceptionConfig config_;
  const KnownMap& map_;
  std::vector<Track> tracks_;
  std::vector<Track> retired_;
  std::vector<Cluster> clusters_;
  std::vector<std::uint32_t> beam_track_;
  std::vector<Vec2> beam_point_;
  std::uint32_t next_id_ = 1;
  double last_time_s_ = 0.0;
  const World* world_ = nullptr;
};

}  // namespace punctual::sim
