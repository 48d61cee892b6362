#pragma once
/// A scenario: the building (walls, shelves), stations, robots, unknown obstacles, the
/// activity over the day and the task generator. Loaded from YAML (sim_fleet/scenarios/,
/// format in sim_fleet/README.md) and validated once; a bad file is rejected with the file,
/// the line and the field.
///
/// Walls are the building; shelves are the route's known obstacles (NKO, their positions
/// and the known-obstacle signature come from the shelves). Both are in the known map.

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <punctual/core/Types.hpp>
#include <punctual/sim/Geometry.hpp>

namespace punctual::sim {

/// A scenario file that cannot be used: the message reads "file:line:column: field: what".
class ScenarioError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Limits a scenario is checked against at load (sim_fleet/README.md, "Limits").
/// Box2D computes in float32: beyond this distance from the origin, metres, a robot's motion
/// in one step is no longer resolved well (at 5e6 m a float's step is 0.5 m).
constexpr double kMaxCoordinateM = 1000.0;
/// Most cells of one grid (the known map's distance field, a planner's grid): a distance-field
/// cell costs about 13 bytes while it is built, a planner cell about 18.
constexpr std::size_t kMaxGridCells = 25'000'000;
/// Most robots in one scenario (measured real-time factors in sim_fleet/README.md).
constexpr std::size_t kMaxRobots = 1000;
/// Progress that resets a robot's stuck timer: it came this much closer to its goal, metres.
constexpr double kStuckProgressM = 0.25;

/// Cells of a grid of `resolution_m` over the bounds (rounded up per axis; saturates).
std::size_t grid_cells(const Vec2& bounds_min, const Vec2& bounds_max, double resolution_m);

/// A known rectangle of the map (a wall or a shelf).
struct KnownRect {
  std::string name;     ///< optional name
  OrientedRect rect;    ///< metres, radians
};

/// A named station.
struct StationDef {
  std::string name;
  Vec2 position = Vec2::Zero();  ///< metres
  double heading_rad = 0.0;      ///< radians
};

/// Laser range finder settings.
struct LaserConfig {
  double fov_rad = M_PI;       ///< field of view, radians, centred on the heading; (0, 2 pi]
  int beams = 181;             ///< beams over the field of view; >= 2
  double rate_hz = 10.0;       ///< scans per second; > 0
  double range_m = 8.0;        ///< maximum range, metres; > 0
  double noise_sd_m = 0.01;    ///< Gaussian range noise, metres; >= 0
  bool use_world_raycast = false;  ///< true: every beam by b2World::RayCast (slow reference)
};

/// Drive noise: why two runs of one route never take the same time. Each component is
/// named after what it stands for on a real robot; sim_fleet/README.md ("Drive noise")
/// describes them and the presets. The speed factors multiply: the wheels get
/// command x robot x task x leg x drift x payload (return leg) x (1 + slip) x jitter.
/// The defaults are the "legacy" preset (slip, jitter and the per-leg factor only).
struct DriveNoise {
  double slip_sd = 0.02;        ///< wheel slip (fraction of wheel speed), stationary s.d.
  double slip_tau_s = 2.0;      ///< correlation time of the slip, seconds; > 0
  double jitter_sd = 0.01;      ///< per-step speed jitter, fraction of the command
  double leg_speed_sd = 0.012;  ///< per-leg speed factor s.d., drawn at each leg's start
  /// Per-robot persistent factor (wheel radius, motor): drawn once per robot and seed from
  /// N(robot_speed_mean, robot_speed_sd); with s.d. 0 every robot has the mean.
  double robot_speed_mean = 1.0;
  double robot_speed_sd = 0.0;  ///< s.d. of the per-robot factor
  double task_speed_sd = 0.0;   ///< per-task factor s.d., shared by both legs of a task
  double drift_per_h = 0.0;     ///< speed lost per hour into the battery shift, fraction/h
  double shift_h = 8.0;         ///< battery shift, hours: the drift starts again; > 0
  double payload_mean = 0.0;    ///< return-leg slowdown by the payload, mean fraction
  double payload_sd = 0.0;      ///< per-task s.d. of the return-leg slowdown
  /// Wait before moving off (localisation, planning), mean seconds (outbound leg only).
  double start_delay_mean_s = 0.0;
  double start_delay_sd_s = 0.0;  ///< s.d. of that wait, seconds (cut at 0)
};

/// Names of the drive-noise presets ("legacy", "calibrated").
const std::vector<std::string>& noise_preset_names();
/// The preset called `name`; nullopt for an unknown name.
std::optional<DriveNoise> noise_preset(const std::string& name);

/// One robot (Pioneer 3-DX-like differential drive).
struct RobotDef {
  std::string name;
  std::string home;                 ///< station name
  Vec2 footprint_m = Vec2(0.455, 0.381);  ///< length x width, metres
  double radius_m = 0.26;           ///< planning radius, metres
  double wheel_base_m = 0.33;       ///< distance between the wheels, metres
  double max_wheel_speed_mps = 1.6; ///< hardware limit, m/s
  double nav_speed_mps = 0.4;       ///< navigation speed, m/s; <= max_wheel_speed
  double loaded_speed_mps = 0.0;    ///< speed on the way back (loaded); 0 = nav_speed
  double max_accel_mps2 = 0.3;      ///< m/s^2
  double max_decel_mps2 = 0.5;      ///< m/s^2
  double max_turn_rate_rps = 1.0;   ///< rad/s
  double max_turn_accel_rps2 = 2.0; ///< rad/s^2
  LaserConfig laser;
  DriveNoise noise;
};

/// When an unknown fixed obstacle is drawn again.
enum class Redraw : std::uint8_t { Interval = 0, TaskStart = 1, GoalReached = 2 };

/// An unknown fixed obstacle (box, chair, pallet): appears at one of its candidate places.
struct FixedObstacleDef {
  std::string name;
  Vec2 size_m = Vec2(0.5, 0.5);     ///< box, metres
  std::vector<Pose> candidates;     ///< candidate places (heading = yaw), metres, radians
  double probability = 0.5;         ///< chance to be present at a draw (times activity)
  double appear_at_s = 0.0;         ///< time of day it may appear from, seconds after 00:00
  double disappear_at_s = 86400.0;  ///< time of day it is gone at, seconds after 00:00
  Redraw redraw = Redraw::Interval;
  double redraw_every_s = 600.0;    ///< for Redraw::Interval, seconds
  std::size_t after_tasks = 0;      ///< absent until this many tasks have started (learning)
};

/// Kind of moving obstacle.
enum class MovingKind : std::uint8_t { Person = 0, Forklift = 1 };

/// A group of moving obstacles walking (driving) between points.
struct MovingObstacleDef {
  std::string name;
  MovingKind kind = MovingKind::Person;
  int count = 1;                    ///< active at activity factor 1
  std::vector<Vec2> points;         ///< where they walk between, metres
  bool loop = false;                ///< true: visit points in order; false: random next
  double speed_min_mps = 1.0;       ///< m/s
  double speed_max_mps = 1.4;       ///< m/s
  double pause_min_s = 0.0;         ///< pause at each point, seconds
  double pause_max_s = 5.0;         ///< seconds
  double radius_m = 0.25;           ///< person: body radius, metres
  Vec2 size_m = Vec2(2.2, 1.1);     ///< forklift: length x width, metres
  double active_from_s = 0.0;       ///< time of day, seconds after 00:00
  double active_to_s = 86400.0;     ///< time of day, seconds after 00:00
  std::size_t after_tasks = 0;      ///< absent until this many tasks have started (learning)
};

/// A period of the day with more (or fewer) obstacles.
struct ActivityPeriod {
  double from_s = 0.0;   ///< time of day, seconds after 00:00
  double to_s = 0.0;     ///< time of day, seconds after 00:00 (wraps when < from)
  double factor = 1.0;   ///< multiplies obstacle probabilities and people counts; >= 0
};

/// A route a task may take (a YAML entry with lists of homes and goals gives one per pair).
struct RouteDef {
  std::string home;             ///< station name
  std::string goal;             ///< station name
  double weight = 1.0;          ///< relative choice weight; > 0
};

/// How a task's deadline is chosen.
struct DeadlinePolicy {
  /// Fixed: `value_s`. RelativeToTat: TAT of the route's clean history + U[offset_min,
  /// offset_max] (fallback until `min_history` clean tasks). Uniform: U[min, max].
  enum class Kind : std::uint8_t { Fixed = 0, RelativeToTat = 1, Uniform = 2 };
  Kind kind = Kind::Fixed;
  double value_s = 120.0;        ///< Fixed, seconds
  double offset_min_s = -30.0;   ///< RelativeToTat, seconds
  double offset_max_s = 30.0;    ///< RelativeToTat, seconds
  std::size_t min_history = 10;  ///< RelativeToTat: clean tasks needed
  double fallback_s = 120.0;     ///< RelativeToTat before min_history, seconds
  double min_s = 90.0;           ///< Uniform, seconds
  double max_s = 130.0;          ///< Uniform, seconds
};

/// The task generator.
struct TaskGenDef {
  std::vector<RouteDef> routes;
  double idle_min_s = 1.0;        ///< wait at home before a task, seconds
  double idle_max_s = 3.0;        ///< seconds
  double dwell_min_s = 2.0;       ///< time at the goal (load/unload), seconds
  double dwell_max_s = 4.0;       ///< seconds
  DeadlinePolicy deadline;
  double abort_after_s = 900.0;   ///< a task not done by then is aborted, seconds
  /// A robot driving towards its goal or home that comes no closer to it (by
  /// kStuckProgressM) for this long stops the run with a StuckRobot error, seconds; > 0.
  /// In a file it defaults to twice abort_after_s.
  double stuck_after_s = 1800.0;
};

/// Perception (laser-based unknown obstacle detection and tracking).
struct PerceptionConfig {
  double known_threshold_m = 0.15;   ///< hits farther than this from the known map are unknown
  double cluster_gap_m = 0.30;       ///< neighbouring hits closer than this join a cluster
  int min_cluster_points = 2;        ///< smaller clusters are noise
  double gate_m = 0.6;               ///< association gate around the predicted position
  double track_timeout_s = 1.0;      ///< an unseen track is retired after this, seconds
  double window_s = 1.0;             ///< velocity window, seconds
  double classify_after_s = 0.5;     ///< observation span needed to classify, seconds
  double moving_speed_mps = 0.2;     ///< faster over the window: moving
  double moving_displacement_m = 0.8;  ///< moved this far from its first sighting: moving
  double met_distance_m = 1.2;       ///< met: came this close to the robot, metres
  double path_corridor_m = 0.45;     ///< met: lies this close to the path ahead, metres
  double path_lookahead_m = 3.0;     ///< how far ahead along the path that is checked
  double merge_distance_m = 0.6;     ///< fixed obstacles met again this close are the same
  /// A second track whose points come this close to a visible fixed obstacle's, and that has
  /// not walked away, is the same obstacle seen from another side, metres.
  double same_obstacle_m = 0.35;
  double memory_s = 120.0;           ///< fixed obstacles out of sight are kept this long
  /// Fleet robots share their poses (as a fleet manager's traffic layer does): a track
  /// within `fleet_margin_m` of a fleet-mate's body is that fleet-mate, not an unknown
  /// obstacle, and is never counted or reported (it is still seen and avoided). Off by
  /// default: robots then count one another as unknown obstacles.
  bool fleet_known = false;
  double fleet_margin_m = 0.35;      ///< around a fleet-mate's bounding circle, metres
};

/// Navigation (global planner and local controller).
struct NavigationConfig {
  double map_resolution_m = 0.05;      ///< known-map distance field cell, metres
  double planner_resolution_m = 0.10;  ///< planner grid cell, metres
  double inflation_margin_m = 0.06;    ///< added to the robot radius for lethal cells
  double cost_distance_m = 0.8;        ///< cells closer than this to obstacles cost more
  double cost_weight = 4.0;            ///< extra cost at the inflation edge
  double lookahead_m = 0.6;            ///< pure-pursuit lookahead, metres
  double goal_tolerance_m = 0.12;      ///< metres
  double stop_distance_m = 0.25;       ///< free space kept in front of the robot, metres
  double side_margin_m = 0.08;         ///< corridor margin beside the footprint, metres
  double replan_period_s = 1.0;        ///< at most one replan per this, seconds
  double blocked_replan_s = 2.0;       ///< stopped this long by an obstacle: route around it
  double blocked_memory_s = 6.0;       ///< how long a blocker stays in the dynamic layer
  double recovery_after_s = 10.0;      ///< no progress for this long: back up and replan
  double deviation_m = 0.2;            ///< off the nominal path by more: avoiding
  double progress_period_s = 0.5;      ///< TaskProgress period, seconds
};

/// Everything a simulation run needs.
struct Scenario {
  std::string name;               ///< scenario name
  std::string source;             ///< file it was read from (or "<string>")
  std::string environment;        ///< environment id used in routes
  std::string time_zone = "UTC";  ///< IANA zone, passed on to the service
  double start_epoch_s = 1709539200.0;  ///< simulation clock at t = 0, Unix epoch seconds
  double utc_offset_s = 0.0;      ///< local time = UTC + offset (for time-of-day fields)
  double time_step_s = 0.05;      ///< fixed physics step, seconds; does not vary
  Vec2 bounds_min = Vec2::Zero(); ///< metres
  Vec2 bounds_max = Vec2(10, 10); ///< metres
  std::vector<KnownRect> walls;
  std::vector<KnownRect> shelves;
  std::vector<StationDef> stations;
  std::vector<RobotDef> robots;
  std::vector<FixedObstacleDef> fixed_obstacles;
  std::vector<MovingObstacleDef> moving_obstacles;
  std::vector<ActivityPeriod> activity;
  TaskGenDef tasks;
  PerceptionConfig perception;
  NavigationConfig navigation;

  /// The station called `name`; throws std::invalid_argument when there is none.
  const StationDef& station(const std::string& name) const;
  /// Activity factor at `time_of_day_s` (seconds after local midnight); 1 outside periods.
  double activity_factor(double time_of_day_s) const;
  /// Local time of day, seconds after midnight, of simulation time `t_s`.
  double time_of_day(double t_s) const;
  /// Known obstacles (shelf centres) as core points, metres.
  std::vector<Point> known_obstacle_points() const;
  /// The known-obstacle signature of this map (core obstacle_signature of the shelves).
  std::string obstacle_signature() const;
  /// A core route key for a route between two stations.
  RouteKey route_key(const std::string& home, const std::string& goal) const;
};

/// A route of a scenario that its robot can never drive.
struct RouteProblem {
  std::size_t route = 0;  ///< index in Scenario::tasks.routes
  std::string what;       ///< why, naming the stations and the robot
};

/// Routes whose goal cannot be reached from their home on the known map by the robot docked
/// at that home (the planner's inflated grid); parse_scenario() refuses them.
std::vector<RouteProblem> unreachable_routes(const Scenario& scenario);

/// Parses a scenario from YAML text. `source` names it in error messages.
/// Throws ScenarioError ("source:line:column: field: what") on any problem.
Scenario parse_scenario(const std::string& text, const std::string& source);

/// Loads a scenario file. `name_or_path` is a path, or the name of a shipped scenario
/// (e.g. "paper_c1", looked up in the shipped scenario folder). Throws ScenarioError.
Scenario load_scenario(const std::string& name_or_path);

/// Folder of the shipped scenarios.
std::string shipped_scenario_dir();

}  // namespace punctual::sim
