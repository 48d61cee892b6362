#pragma once
/// The unknown obstacles of a scenario over time: fixed ones (boxes, chairs) drawn at their
/// candidate places by probability and time of day, and moving ones (people, forklifts)
/// walking between points along planned paths and giving way to robots.

#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include <punctual/sim/Planner.hpp>
#include <punctual/sim/Random.hpp>
#include <punctual/sim/World.hpp>

namespace punctual::sim {

/// Where an unknown fixed obstacle was put, and from when to when (for pictures).
struct Placement {
  OrientedRect rect;       ///< metres, radians
  double from_s = 0.0;     ///< simulation time, seconds
  double to_s = -1.0;      ///< simulation time, seconds; < 0 while still there
};

/// A person gives way to a robot with this much space between their bodies, metres.
constexpr double kGiveWayMarginM = 0.1;
/// A person held up by a robot for longer than this (waiting, or stepping round it without
/// coming kGiveWayProgressM nearer to the end of their path) heads for another of their
/// points, seconds.
constexpr double kGiveUpWaitingS = 10.0;
/// Progress that counts while stepping round a robot, metres.
constexpr double kGiveWayProgressM = 0.1;

/// Drives the unknown obstacles of a scenario.
class ObstacleField {
 public:
  /// @param scenario, world must outlive the field
  ObstacleField(const Scenario& scenario, World& world, std::uint64_t seed);
  ~ObstacleField();

  /// Advances the obstacles to time `t_s` (before the physics step of length `dt_s`).
  /// @param robots current robot poses (obstacles appear clear of them; people give way)
  /// @param tasks_started tasks started so far in the run (for `after_tasks`)
  void update(double t_s, double dt_s, const std::vector<Pose>& robots, std::size_t tasks_started);
  /// A redraw event: fixed obstacles with this redraw policy are drawn again, as at the
  /// local time of day `time_of_day_s` when given (else that of `t_s`); what is put down or
  /// taken away is recorded at `t_s`.
  void on_event(Redraw event, double t_s, const std::vector<Pose>& robots, std::size_t tasks_started,
                std::optional<double> time_of_day_s = std::nullopt);

  /// Re-seeds every stream of the field (fixed obstacles' draws, each walker's motion and
  /// pauses, arrivals) from `seed`, derived exactly as at construction; where every obstacle
  /// is, and what it is doing, is kept.
  void reseed(std::uint64_t seed);

  /// Every placement of a fixed obstacle so far.
  const std::vector<Placement>& placements() const { return placements_; }
  /// Fixed obstacles present now.
  std::size_t fixed_present() const;
  /// Moving obstacles active now.
  std::size_t moving_active() const;
  /// Sampled paths of the moving obstacles (every ~1 s), metres.
  const std::vector<std::vector<Vec2>>& walker_tracks() const { return walker_tracks_; }

 private:
  struct Fixed {
    EntityId entity = 0;
    const FixedObstacleDef* def = nullptr;
    bool present = false;
    bool want = false;
    std::size_t candidate = 0;
    double next_draw_s = 0.0;
    double retry_s = -1.0;
    std::size_t placement = 0;
    Rng rng{0};
  };
  struct Walker {
    EntityId entity = 0;
    std::size_t group = 0;
    bool active = false;
    bool leaving = false;
    Path path;
    std::size_t waypoint = 0;
    std::size_t target = 0;
    double speed_mps = 1.2;
    double pause_until_s = 0.0;
    double next_sample_s = 0.0;
    double held_s = 0.0;  // waiting for a robot to move off, or dodging it in vain, seconds
    double held_best_m = std::numeric_limits<double>::infinity();  // nearest to the path's end meanwhile
    Rng rng{0};
  };
  void draw(Fixed& f, double t_s, const std::vector<Pose>& robots, std::optional<double> time_of_day_s);
  void try_place(Fixed& f, double t_s, const std::vector<Pose>& robots);
  void remove(Fixed& f, double t_s);
  void schedule_walkers(double t_s, const std::vector<Pose>& robots);
  void move_walker(Walker& w, double t_s, double dt_s, const std::vector<Pose>& robots);
  bool route_walker(Walker& w, const Vec2& from);
  GridPlanner& planner_for(std::size_t group);

  const Scenario& scenario_;
  World& world_;
  Rng rng_;
  std::vector<Fixed> fixed_;
  std::vector<Walker> walkers_;
  std::vector<std::unique_ptr<GridPlanner>> group_planners_;
  std::vector<Placement> placements_;
  std::vector<std::vector<Vec2>> walker_tracks_;
  double next_schedule_s_ = 0.0;
  std::size_t tasks_started_ = 0;
};

}  // namespace punctual::sim
