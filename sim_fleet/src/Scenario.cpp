#include <punctual/sim/Scenario.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iomanip>
#include <limits>
#include <memory>
#include <set>
#include <sstream>
#include <tuple>

#include <yaml-cpp/yaml.h>

#include <punctual/app/YamlKeys.hpp>
#include <punctual/core/Auxiliary.hpp>
#include <punctual/core/Matching.hpp>
#include <punctual/sim/KnownMap.hpp>
#include <punctual/sim/Planner.hpp>

namespace punctual::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

/// Where we are in the file, for error messages.
struct Ctx {
  std::string source;
};

std::string where(const Ctx& ctx, const YAML::Mark& mark) {
  std::ostringstream out;
  out << ctx.source;
  if (!mark.is_null()) {
    out << ':' << (mark.line + 1) << ':' << (mark.column + 1);
  }
  return out.str();
}

[[noreturn]] void fail_at(const Ctx& ctx, const YAML::Mark& mark, const std::string& field,
                          const std::string& what) {
  throw ScenarioError(where(ctx, mark) + ": " + field + ": " + what);
}

[[noreturn]] void fail(const Ctx& ctx, const YAML::Node& node, const std::string& field,
                       const std::string& what) {
  fail_at(ctx, node.Mark(), field, what);
}

std::string join(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

std::string index_field(const std::string& parent, std::size_t i) {
  return parent + "[" + std::to_string(i) + "]";
}

void require_map(const Ctx& ctx, const YAML::Node& node, const std::string& field) {
  if (!node.IsMap()) {
    fail(ctx, node, field, "must be a mapping");
  }
}

void require_sequence(const Ctx& ctx, const YAML::Node& node, const std::string& field) {
  if (!node.IsSequence()) {
    fail(ctx, node, field, "must be a list");
  }
}

/// Rejects keys other than `allowed` (catches typos such as "probabilty").
void check_keys(const Ctx& ctx, const YAML::Node& map, const std::string& field,
                std::initializer_list<const char*> allowed) {
  require_map(ctx, map, field);
  for (const auto& kv : map) {
    const auto key = kv.first.as<std::string>();
    bool ok = false;
    for (const char* a : allowed) {
      ok = ok || key == a;
    }
    if (!ok) {
      fail(ctx, kv.first, join(field, key), "unknown field");
    }
  }
}

YAML::Node required(const Ctx& ctx, const YAML::Node& map, const std::string& field,
                    const char* key) {
  const YAML::Node child = map[key];
  if (!child) {
    fail(ctx, map, join(field, key), "missing");
  }
  return child;
}

double as_double(const Ctx& ctx, const YAML::Node& node, const std::string& field) {
  if (!node.IsScalar()) {
    fail(ctx, node, field, "must be a number");
  }
  double v = 0.0;
  try {
    v = node.as<double>();
  } catch (const YAML::Exception&) {
    fail(ctx, node, field, "must be a number, got '" + node.Scalar() + "'");
  }
  if (!std::isfinite(v)) {
    fail(ctx, node, field, "must be finite");
  }
  return v;
}

int as_int(const Ctx& ctx, const YAML::Node& node, const std::string& field) {
  if (!node.IsScalar()) {
    fail(ctx, node, field, "must be an integer");
  }
  try {
    return node.as<int>();
  } catch (const YAML::Exception&) {
    fail(ctx, node, field, "must be an integer, got '" + node.Scalar() + "'");
  }
}

bool as_bool(const Ctx& ctx, const YAML::Node& node, const std::string& field) {
  try {
    return node.as<bool>();
  } catch (const YAML::Exception&) {
    fail(ctx, node, field, "must be true or false");
  }
}

std::string as_string(const Ctx& ctx, const YAML::Node& node, const std::string& field) {
  if (!node.IsScalar()) {
    fail(ctx, node, field, "must be a string");
  }
  return node.Scalar();
}

/// Optional number with a check; keeps `value` when absent.
void opt_double(const Ctx& ctx, const YAML::Node& map, const std::string& parent,
                const char* key, double& value, double min, double max, bool min_open = false) {
  const YAML::Node n = map[key];
  if (!n) {
    return;
  }
  const std::string field = join(parent, key);
  const double v = as_double(ctx, n, field);
  if (v < min || (min_open && v <= min) || v > max) {
    std::ostringstream what;
    what << "must be " << (min_open ? "> " : ">= ") << min;
    if (max < 1e300) {
      what << " and <= " << max;
    }
    what << ", got " << v;
    fail(ctx, n, field, what.str());
  }
  value = v;
}

Vec2 as_vec2(const Ctx& ctx, const YAML::Node& node, const std::string& field) {
  if (!node.IsSequence() || node.size() != 2) {
    fail(ctx, node, field, "must be [x, y]");
  }
  return Vec2(as_double(ctx, node[0], field + "[0]"), as_double(ctx, node[1], field + "[1]"));
}

Vec2 as_size(const Ctx& ctx, const YAML::Node& node, const std::string& field) {
  const Vec2 s = as_vec2(ctx, node, field);
  if (!(s.x() > 0.0) || !(s.y() > 0.0)) {
    fail(ctx, node, field, "sizes must be > 0");
  }
  return s;
}

/// "HH:MM", "HH:MM:SS" or a number of seconds after midnight.
double as_time_of_day(const Ctx& ctx, const YAML::Node& node, const std::string& field) {
  if (!node.IsScalar()) {
    fail(ctx, node, field, "must be a time of day \"HH:MM\"");
  }
  const std::string s = node.Scalar();
  if (s.find(':') == std::string::npos) {
    const double v = as_double(ctx, node, field);
    if (v < 0.0 || v > 86400.0) {
      fail(ctx, node, field, "seconds after midnight must be in [0, 86400]");
    }
    return v;
  }
  int h = 0;
  int m = 0;
  int sec = 0;
  char extra = 0;
  const int n = std::sscanf(s.c_str(), "%d:%d:%d%c", &h, &m, &sec, &extra);
  if ((n != 2 && n != 3) || h < 0 || h > 24 || m < 0 || m > 59 || sec < 0 || sec > 59 ||
      (h == 24 && (m != 0 || sec != 0))) {
    fail(ctx, node, field, "must be a time of day \"HH:MM\" or \"HH:MM:SS\", got '" + s + "'");
  }
  return h * 3600.0 + m * 60.0 + sec;
}

/// Days from 1970-01-01 to a civil date (H. Hinnant's algorithm).
std::int64_t days_from_civil(std::int64_t y, unsigned m, unsigned d) {
  y -= m <= 2 ? 1 : 0;
  const std::int64_t era = (y >= 0 ? y : y - 399) / 400;
  const auto yoe = static_cast<unsigned>(y - era * 400);
  const unsigned doy = (153 * (m + (m > 2 ? static_cast<unsigned>(-3) : 9)) + 2) / 5 + d - 1;
  const unsigned doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + static_cast<std::int64_t>(doe) - 719468;
}

/// "YYYY-MM-DDTHH:MM:SSZ" (UTC) to epoch seconds.
double as_utc_instant(const Ctx& ctx, const YAML::Node& node, const std::string& field) {
  const std::string s = as_string(ctx, node, field);
  int y = 0;
  int mo = 0;
  int d = 0;
  int h = 0;
  int mi = 0;
  int se = 0;
  char z = 0;
  char extra = 0;
  if (std::sscanf(s.c_str(), "%d-%d-%dT%d:%d:%d%c%c", &y, &mo, &d, &h, &mi, &se, &z, &extra) !=
          7 ||
      z != 'Z' || mo < 1 || mo > 12 || d < 1 || d > 31 || h < 0 || h > 23 || mi < 0 ||
      mi > 59 || se < 0 || se > 59) {
    fail(ctx, node, field, "must be a UTC instant \"YYYY-MM-DDTHH:MM:SSZ\", got '" + s + "'");
  }
  const bool leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
  static constexpr int kDays[12] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  const int month_days = kDays[mo - 1] + (mo == 2 && leap ? 1 : 0);
  if (d > month_days) {
    fail(ctx, node, field,
         "no such date: " + std::to_string(y) + "-" + (mo < 10 ? "0" : "") + std::to_string(mo) +
             " has " + std::to_string(month_days) + " days, got '" + s + "'");
  }
  if (y < 1970 || y > 9999) {
    fail(ctx, node, field, "year must be in 1970..9999, got '" + s + "'");
  }
  const std::int64_t days =
      days_from_civil(y, static_cast<unsigned>(mo), static_cast<unsigned>(d));
  return static_cast<double>(days * 86400 + h * 3600 + mi * 60 + se);
}

/// "+HH:MM" / "-HH:MM" to seconds.
double as_utc_offset(const Ctx& ctx, const YAML::Node& node, const std::string& field) {
  const std::string s = as_string(ctx, node, field);
  int h = 0;
  int m = 0;
  char sign = 0;
  char extra = 0;
  if (std::sscanf(s.c_str(), "%c%d:%d%c", &sign, &h, &m, &extra) != 3 ||
      (sign != '+' && sign != '-') || h < 0 || h > 14 || m < 0 || m > 59) {
    fail(ctx, node, field, "must be \"+HH:MM\" or \"-HH:MM\", got '" + s + "'");
  }
  const double v = h * 3600.0 + m * 60.0;
  return sign == '-' ? -v : v;
}

/// [lo, hi] with lo <= hi; a single number means [v, v].
void opt_range(const Ctx& ctx, const YAML::Node& map, const std::string& parent, const char* key,
               double& lo, double& hi, double min) {
  const YAML::Node n = map[key];
  if (!n) {
    return;
  }
  const std::string field = join(parent, key);
  if (n.IsScalar()) {
    lo = hi = as_double(ctx, n, field);
  } else {
    const Vec2 v = as_vec2(ctx, n, field);
    lo = v.x();
    hi = v.y();
  }
  if (lo > hi) {
    fail(ctx, n, field, "range [min, max] must have min <= max");
  }
  if (lo < min) {
    std::ostringstream what;
    what << "values must be >= " << min;
    fail(ctx, n, field, what.str());
  }
}

KnownRect parse_rect(const Ctx& ctx, const YAML::Node& n, const std::string& field) {
  check_keys(ctx, n, field, {"name", "center", "size", "yaw_deg", "from", "to", "thickness"});
  KnownRect r;
  if (n["name"]) {
    r.name = as_string(ctx, n["name"], join(field, "name"));
  }
  if (n["from"] || n["to"]) {
    // A wall given by its two ends and a thickness.
    if (n["center"] || n["size"] || n["yaw_deg"]) {
      fail(ctx, n, field, "give either from/to/thickness or center/size/yaw_deg, not both");
    }
    const Vec2 a = as_vec2(ctx, required(ctx, n, field, "from"), join(field, "from"));
    const Vec2 b = as_vec2(ctx, required(ctx, n, field, "to"), join(field, "to"));
    double thickness = 0.1;
    opt_double(ctx, n, field, "thickness", thickness, 0.0, 1e9, true);
    const double len = (b - a).norm();
    if (!(len > 0.0)) {
      fail(ctx, n, field, "from and to must differ");
    }
    r.rect.center = 0.5 * (a + b);
    // Extend by half the thickness so that walls meeting at a corner close it.
    r.rect.size_m = Vec2(len + thickness, thickness);
    r.rect.yaw_rad = std::atan2(b.y() - a.y(), b.x() - a.x());
    return r;
  }
  r.rect.center = as_vec2(ctx, required(ctx, n, field, "center"), join(field, "center"));
  r.rect.size_m = as_size(ctx, required(ctx, n, field, "size"), join(field, "size"));
  double yaw_deg = 0.0;
  opt_double(ctx, n, field, "yaw_deg", yaw_deg, -360.0, 360.0);
  r.rect.yaw_rad = yaw_deg * kDeg;
  return r;
}

void parse_laser(const Ctx& ctx, const YAML::Node& n, const std::string& field, LaserConfig& l) {
  check_keys(ctx, n, field,
             {"fov_deg", "beams", "rate_hz", "range_m", "noise_sd_m", "world_raycast"});
  double fov_deg = l.fov_rad / kDeg;
  opt_double(ctx, n, field, "fov_deg", fov_deg, 0.0, 360.0, true);
  l.fov_rad = fov_deg * kDeg;
  if (n["beams"]) {
    l.beams = as_int(ctx, n["beams"], join(field, "beams"));
    if (l.beams < 2 || l.beams > 4096) {
      fail(ctx, n["beams"], join(field, "beams"), "must be in [2, 4096]");
    }
  }
  opt_double(ctx, n, field, "rate_hz", l.rate_hz, 0.0, 1000.0, true);
  opt_double(ctx, n, field, "range_m", l.range_m, 0.0, 100.0, true);
  opt_double(ctx, n, field, "noise_sd_m", l.noise_sd_m, 0.0, 1.0);
  if (n["world_raycast"]) {
    l.use_world_raycast = as_bool(ctx, n["world_raycast"], join(field, "world_raycast"));
  }
}

void parse_noise(const Ctx& ctx, const YAML::Node& n, const std::string& field, DriveNoise& d) {
  check_keys(ctx, n, field,
             {"preset", "slip_sd", "slip_tau_s", "jitter_sd", "leg_speed_sd", "robot_speed_mean", "robot_speed_sd",
              "task_speed_sd", "drift_per_h", "shift_h", "payload_mean", "payload_sd",
              "start_delay_mean_s", "start_delay_sd_s"});
  // The preset first: the other keys then change single components of it.
  if (n["preset"]) {
    const std::string name = as_string(ctx, n["preset"], join(field, "preset"));
    const std::optional<DriveNoise> preset = noise_preset(name);
    if (!preset) {
      std::string names;
      for (const std::string& p : noise_preset_names()) names += (names.empty() ? "" : ", ") + p;
      fail(ctx, n["preset"], join(field, "preset"), "unknown preset '" + name + "' (known: " + names + ")");
    }
    d = *preset;
  }
  opt_double(ctx, n, field, "slip_sd", d.slip_sd, 0.0, 0.5);
  opt_double(ctx, n, field, "slip_tau_s", d.slip_tau_s, 0.0, 1e6, true);
  opt_double(ctx, n, field, "jitter_sd", d.jitter_sd, 0.0, 0.5);
  opt_double(ctx, n, field, "leg_speed_sd", d.leg_speed_sd, 0.0, 0.5);
  opt_double(ctx, n, field, "robot_speed_mean", d.robot_speed_mean, 0.5, 1.5);
  opt_double(ctx, n, field, "robot_speed_sd", d.robot_speed_sd, 0.0, 0.5);
  opt_double(ctx, n, field, "task_speed_sd", d.task_speed_sd, 0.0, 0.5);
  opt_double(ctx, n, field, "drift_per_h", d.drift_per_h, 0.0, 0.1);
  opt_double(ctx, n, field, "shift_h", d.shift_h, 0.0, 1000.0, true);
  opt_double(ctx, n, field, "payload_mean", d.payload_mean, 0.0, 0.5);
  opt_double(ctx, n, field, "payload_sd", d.payload_sd, 0.0, 0.5);
  opt_double(ctx, n, field, "start_delay_mean_s", d.start_delay_mean_s, 0.0, 60.0);
  opt_double(ctx, n, field, "start_delay_sd_s", d.start_delay_sd_s, 0.0, 60.0);
}

/// Robot fields (used both for robot_defaults and each robot).
void parse_robot_fields(const Ctx& ctx, const YAML::Node& n, const std::string& field,
                        RobotDef& r, bool is_default) {
  if (is_default) {
    check_keys(ctx, n, field,
               {"footprint", "radius_m", "wheel_base_m", "max_wheel_speed_mps", "nav_speed_mps",
                "loaded_speed_mps", "max_accel_mps2", "max_decel_mps2", "max_turn_rate_dps",
                "max_turn_accel_dps2", "laser", "noise"});
  } else {
    check_keys(ctx, n, field,
               {"name", "home", "footprint", "radius_m", "wheel_base_m", "max_wheel_speed_mps",
                "nav_speed_mps", "loaded_speed_mps", "max_accel_mps2", "max_decel_mps2",
                "max_turn_rate_dps", "max_turn_accel_dps2", "laser", "noise"});
  }
  if (n["footprint"]) {
    r.footprint_m = as_size(ctx, n["footprint"], join(field, "footprint"));
  }
  opt_double(ctx, n, field, "radius_m", r.radius_m, 0.05, 5.0);
  opt_double(ctx, n, field, "wheel_base_m", r.wheel_base_m, 0.05, 5.0);
  opt_double(ctx, n, field, "max_wheel_speed_mps", r.max_wheel_speed_mps, 0.0, 10.0, true);
  opt_double(ctx, n, field, "nav_speed_mps", r.nav_speed_mps, 0.0, 10.0, true);
  opt_double(ctx, n, field, "loaded_speed_mps", r.loaded_speed_mps, 0.0, 10.0);
  opt_double(ctx, n, field, "max_accel_mps2", r.max_accel_mps2, 0.0, 20.0, true);
  opt_double(ctx, n, field, "max_decel_mps2", r.max_decel_mps2, 0.0, 20.0, true);
  double turn_dps = r.max_turn_rate_rps / kDeg;
  opt_double(ctx, n, field, "max_turn_rate_dps", turn_dps, 0.0, 1000.0, true);
  r.max_turn_rate_rps = turn_dps * kDeg;
  double turn_acc_dps2 = r.max_turn_accel_rps2 / kDeg;
  opt_double(ctx, n, field, "max_turn_accel_dps2", turn_acc_dps2, 0.0, 10000.0, true);
  r.max_turn_accel_rps2 = turn_acc_dps2 * kDeg;
  if (n["laser"]) {
    parse_laser(ctx, n["laser"], join(field, "laser"), r.laser);
  }
  if (n["noise"]) {
    parse_noise(ctx, n["noise"], join(field, "noise"), r.noise);
  }
  if (!is_default) {
    if (r.nav_speed_mps > r.max_wheel_speed_mps) {
      fail(ctx, n, join(field, "nav_speed_mps"), "must not exceed max_wheel_speed_mps");
    }
    if (r.loaded_speed_mps > r.max_wheel_speed_mps) {
      fail(ctx, n, join(field, "loaded_speed_mps"), "must not exceed max_wheel_speed_mps");
    }
    if (r.radius_m < 0.5 * r.footprint_m.y()) {
      fail(ctx, n, join(field, "radius_m"), "must be at least half the footprint width");
    }
  }
}

std::size_t opt_count(const Ctx& ctx, const YAML::Node& map, const std::string& parent,
                      const char* key) {
  const YAML::Node n = map[key];
  if (!n) {
    return 0;
  }
  const int v = as_int(ctx, n, join(parent, key));
  if (v < 0) {
    fail(ctx, n, join(parent, key), "must be >= 0");
  }
  return static_cast<std::size_t>(v);
}

Pose as_candidate(const Ctx& ctx, const YAML::Node& node, const std::string& field) {
  if (!node.IsSequence() || (node.size() != 2 && node.size() != 3)) {
    fail(ctx, node, field, "must be [x, y] or [x, y, yaw_deg]");
  }
  Pose p;
  p.position = Vec2(as_double(ctx, node[0], field + "[0]"), as_double(ctx, node[1], field + "[1]"));
  if (node.size() == 3) {
    p.heading_rad = as_double(ctx, node[2], field + "[2]") * kDeg;
  }
  return p;
}

double rect_distance(const OrientedRect& r, const Vec2& p) {
  if (r.contains(p)) {
    return 0.0;
  }
  const auto c = r.corners();
  double d = 1e300;
  for (std::size_t i = 0; i < 4; ++i) {
    d = std::min(d, point_segment_distance(p, c[i], c[(i + 1) % 4]));
  }
  return d;
}

/// True when two rectangles overlap (separating axis test).
bool rects_overlap(const OrientedRect& a, const OrientedRect& b) {
  if ((a.center - b.center).norm() > a.bounding_radius() + b.bounding_radius()) {
    return false;
  }
  const auto ca = a.corners();
  const auto cb = b.corners();
  for (const double yaw : {a.yaw_rad, a.yaw_rad + 0.5 * M_PI, b.yaw_rad, b.yaw_rad + 0.5 * M_PI}) {
    const Vec2 axis = unit(yaw);
    double amin = 1e300, amax = -1e300, bmin = 1e300, bmax = -1e300;
    for (std::size_t k = 0; k < 4; ++k) {
      amin = std::min(amin, ca[k].dot(axis));
      amax = std::max(amax, ca[k].dot(axis));
      bmin = std::min(bmin, cb[k].dot(axis));
      bmax = std::max(bmax, cb[k].dot(axis));
    }
    if (amax <= bmin || bmax <= amin) {
      return false;
    }
  }
  return true;
}

}  // namespace

std::vector<RouteProblem> unreachable_routes(const Scenario& sc) {
  std::vector<RouteProblem> out;
  std::vector<KnownShape> shapes;
  for (const auto* rects : {&sc.walls, &sc.shelves}) {
    for (const KnownRect& r : *rects) {
      shapes.push_back(KnownShape{r.rect, 0});
    }
  }
  const KnownMap map(std::move(shapes), sc.bounds_min, sc.bounds_max, sc.navigation.map_resolution_m);
  // One planner grid per robot radius, as the simulation builds them.
  std::vector<std::pair<double, std::unique_ptr<GridPlanner>>> planners;
  std::vector<std::vector<int>> regions;
  for (std::size_t i = 0; i < sc.tasks.routes.size(); ++i) {
    const RouteDef& route = sc.tasks.routes[i];
    const RobotDef* robot = nullptr;
    for (const RobotDef& r : sc.robots) {
      robot = r.home == route.home ? &r : robot;
    }
    if (robot == nullptr) {
      continue;  // no robot lives there: the route is never run
    }
    std::size_t k = 0;
    while (k < planners.size() && planners[k].first != robot->radius_m) {
      ++k;
    }
    if (k == planners.size()) {
      PlannerConfig pc;
      pc.resolution_m = sc.navigation.planner_resolution_m;
      pc.radius_m = robot->radius_m + sc.navigation.inflation_margin_m;
      planners.emplace_back(robot->radius_m,
                            std::make_unique<GridPlanner>(map, sc.bounds_min, sc.bounds_max, pc));
      regions.push_back(planners.back().second->static_regions());
    }
    const GridPlanner& planner = *planners[k].second;
    const int home = planner.region_of(regions[k], sc.station(route.home).position);
    const int goal = planner.region_of(regions[k], sc.station(route.goal).position);
    if (home < 0 || goal < 0 || home != goal) {
      std::ostringstream what;
      what << "station '" << route.goal << "' cannot be reached from home '" << route.home
           << "' by robot '" << robot->name << "' (radius " << robot->radius_m << " m + "
           << sc.navigation.inflation_margin_m << " m margin): walls or shelves close every way "
              "between them";
      out.push_back(RouteProblem{i, what.str()});
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------------

std::size_t grid_cells(const Vec2& bounds_min, const Vec2& bounds_max, double resolution_m) {
  const double w = std::ceil((bounds_max.x() - bounds_min.x()) / resolution_m);
  const double h = std::ceil((bounds_max.y() - bounds_min.y()) / resolution_m);
  const double cells = w * h;
  if (!(cells >= 0.0)) {
    return 0;
  }
  if (cells >= 1.8e19) {
    return std::numeric_limits<std::size_t>::max();
  }
  return static_cast<std::size_t>(cells);
}

const StationDef& Scenario::station(const std::string& station_name) const {
  for (const auto& s : stations) {
    if (s.name == station_name) {
      return s;
    }
  }
  throw std::invalid_argument("unknown station '" + station_name + "'");
}

double Scenario::activity_factor(double time_of_day_s) const {
  double factor = 1.0;
  for (const auto& p : activity) {
    const bool inside = p.from_s <= p.to_s ? (time_of_day_s >= p.from_s && time_of_day_s < p.to_s)
                                           : (time_of_day_s >= p.from_s || time_of_day_s < p.to_s);
    if (inside) {
      factor = p.factor;
    }
  }
  return factor;
}

double Scenario::time_of_day(double t_s) const {
  const double local = start_epoch_s + utc_offset_s + t_s;
  double tod = std::fmod(local, 86400.0);
  if (tod < 0.0) {
    tod += 86400.0;
  }
  return tod;
}

std::vector<Point> Scenario::known_obstacle_points() const {
  std::vector<Point> out;
  out.reserve(shelves.size());
  for (const auto& s : shelves) {
    out.push_back(Point{s.rect.center.x(), s.rect.center.y()});
  }
  return out;
}

std::string Scenario::obstacle_signature() const {
  return punctual::obstacle_signature(known_obstacle_points());
}

RouteKey Scenario::route_key(const std::string& home, const std::string& goal) const {
  const StationDef& h = station(home);
  const StationDef& g = station(goal);
  RouteKey key;
  key.environment = environment;
  key.home = Station{h.name, Point{h.position.x(), h.position.y()}};
  key.goal = Station{g.name, Point{g.position.x(), g.position.y()}};
  key.obstacle_signature = obstacle_signature();
  return key;
}

Scenario parse_scenario(const std::string& text, const std::string& source) {
  const Ctx ctx{source};
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    fail_at(ctx, e.mark, "(syntax)", e.msg);
  }
  if (!root || root.IsNull()) {
    throw ScenarioError(source + ": (file): empty scenario");
  }
  if (auto d = find_duplicate_key(root)) throw ScenarioError(source + ":" + std::to_string(d->second_line) + ": " + d->message());
  try {
    check_keys(ctx, root, "",
               {"name", "environment", "time_zone", "start", "utc_offset", "time_step_s",
                "bounds", "walls", "shelves", "stations", "robot_defaults", "robots",
                "fixed_obstacles", "moving_obstacles", "activity", "tasks", "perception",
                "navigation"});
    Scenario sc;
    sc.source = source;
    sc.name = as_string(ctx, required(ctx, root, "", "name"), "name");
    sc.environment = as_string(ctx, required(ctx, root, "", "environment"), "environment");
    if (sc.environment.empty()) {
      fail(ctx, root["environment"], "environment", "must not be empty");
    }
    if (root["time_zone"]) {
      sc.time_zone = as_string(ctx, root["time_zone"], "time_zone");
      try {
        (void)to_local_time(0.0, sc.time_zone);
      } catch (const std::invalid_argument&) {
        fail(ctx, root["time_zone"], "time_zone",
             "unknown time zone '" + sc.time_zone + "' (an IANA name such as Europe/Lisbon or UTC)");
      }
    }
    if (root["start"]) {
      sc.start_epoch_s = as_utc_instant(ctx, root["start"], "start");
    }
    if (root["utc_offset"]) {
      sc.utc_offset_s = as_utc_offset(ctx, root["utc_offset"], "utc_offset");
    }
    opt_double(ctx, root, "", "time_step_s", sc.time_step_s, 0.001, 0.2);

    const YAML::Node bounds = required(ctx, root, "", "bounds");
    check_keys(ctx, bounds, "bounds", {"min", "max"});
    sc.bounds_min = as_vec2(ctx, required(ctx, bounds, "bounds", "min"), "bounds.min");
    sc.bounds_max = as_vec2(ctx, required(ctx, bounds, "bounds", "max"), "bounds.max");
    if (!(sc.bounds_max.x() > sc.bounds_min.x()) || !(sc.bounds_max.y() > sc.bounds_min.y())) {
      fail(ctx, bounds, "bounds", "max must be greater than min in x and y");
    }
    const double area = (sc.bounds_max - sc.bounds_min).prod();
    if (area > 250000.0) {
      fail(ctx, bounds, "bounds", "area above 250000 m^2 is not supported");
    }
    {
      const double far = std::max({std::abs(sc.bounds_min.x()), std::abs(sc.bounds_min.y()),
                                   std::abs(sc.bounds_max.x()), std::abs(sc.bounds_max.y())});
      if (far > kMaxCoordinateM) {
        std::ostringstream what;
        what << "the map reaches " << far << " m from the origin; at most " << kMaxCoordinateM
             << " m is supported (Box2D computes in float32 and loses a robot's motion far from "
                "the origin): give coordinates relative to a local origin, e.g. subtract ("
             << sc.bounds_min.x() << ", " << sc.bounds_min.y() << ") from every position";
        fail(ctx, bounds, "bounds", what.str());
      }
    }

    auto parse_rects = [&](const char* key, std::vector<KnownRect>& out) {
      const YAML::Node list = root[key];
      if (!list) {
        return;
      }
      require_sequence(ctx, list, key);
      for (std::size_t i = 0; i < list.size(); ++i) {
        out.push_back(parse_rect(ctx, list[i], index_field(key, i)));
      }
    };
    parse_rects("walls", sc.walls);
    parse_rects("shelves", sc.shelves);

    // Navigation first: the station checks below need the inflation margin.
    if (root["navigation"]) {
      const YAML::Node n = root["navigation"];
      const std::string f = "navigation";
      check_keys(ctx, n, f,
                 {"map_resolution_m", "planner_resolution_m", "inflation_margin_m",
                  "cost_distance_m", "cost_weight", "lookahead_m", "goal_tolerance_m",
                  "stop_distance_m", "side_margin_m", "replan_period_s", "blocked_replan_s",
                  "blocked_memory_s", "recovery_after_s", "deviation_m", "progress_period_s"});
      NavigationConfig& c = sc.navigation;
      opt_double(ctx, n, f, "map_resolution_m", c.map_resolution_m, 0.01, 0.5);
      opt_double(ctx, n, f, "planner_resolution_m", c.planner_resolution_m, 0.02, 1.0);
      opt_double(ctx, n, f, "inflation_margin_m", c.inflation_margin_m, 0.0, 2.0);
      opt_double(ctx, n, f, "cost_distance_m", c.cost_distance_m, 0.0, 10.0);
      opt_double(ctx, n, f, "cost_weight", c.cost_weight, 0.0, 1000.0);
      opt_double(ctx, n, f, "lookahead_m", c.lookahead_m, 0.1, 5.0);
      opt_double(ctx, n, f, "goal_tolerance_m", c.goal_tolerance_m, 0.01, 2.0);
      opt_double(ctx, n, f, "stop_distance_m", c.stop_distance_m, 0.0, 5.0);
      opt_double(ctx, n, f, "side_margin_m", c.side_margin_m, 0.0, 2.0);
      opt_double(ctx, n, f, "replan_period_s", c.replan_period_s, 0.0, 60.0);
      opt_double(ctx, n, f, "blocked_replan_s", c.blocked_replan_s, 0.0, 600.0);
      opt_double(ctx, n, f, "blocked_memory_s", c.blocked_memory_s, 0.0, 600.0);
      opt_double(ctx, n, f, "recovery_after_s", c.recovery_after_s, 1.0, 3600.0);
      opt_double(ctx, n, f, "deviation_m", c.deviation_m, 0.01, 5.0);
      opt_double(ctx, n, f, "progress_period_s", c.progress_period_s, 0.01, 60.0);
    }
    // The grids are allocated when the world is built: refuse what would not fit first.
    for (const auto& [key, resolution, bytes] :
         {std::tuple<const char*, double, double>{"map_resolution_m", sc.navigation.map_resolution_m, 13.0},
          std::tuple<const char*, double, double>{"planner_resolution_m",
                                                  sc.navigation.planner_resolution_m, 18.0}}) {
      // The known map's distance field has a margin of 1 m around the bounds.
      const Vec2 margin = std::string(key) == "map_resolution_m" ? Vec2(1.0, 1.0) : Vec2(0.0, 0.0);
      const std::size_t cells = grid_cells(sc.bounds_min - margin, sc.bounds_max + margin, resolution);
      if (cells > kMaxGridCells) {
        const double side = std::sqrt(area / static_cast<double>(kMaxGridCells));
        std::ostringstream what;
        what << resolution << " m cells over the " << (sc.bounds_max - sc.bounds_min).x() << " x "
             << (sc.bounds_max - sc.bounds_min).y() << " m bounds make " << static_cast<double>(cells)
             << " cells (about " << std::setprecision(3)
             << static_cast<double>(cells) * bytes / 1e9 << " GB); at most " << kMaxGridCells
             << " are supported: use cells of at least " << std::ceil(side * 1000.0) / 1000.0 << " m";
        const YAML::Node nav = root["navigation"];
        fail(ctx, nav && nav[key] ? nav[key] : bounds, join("navigation", key), what.str());
      }
    }
    if (root["perception"]) {
      const YAML::Node n = root["perception"];
      const std::string f = "perception";
      check_keys(ctx, n, f,
                 {"known_threshold_m", "cluster_gap_m", "min_cluster_points", "gate_m",
                  "track_timeout_s", "window_s", "classify_after_s", "moving_speed_mps", "moving_displacement_m",
                  "met_distance_m", "path_corridor_m", "path_lookahead_m", "merge_distance_m",
                  "memory_s", "fleet_known", "fleet_margin_m", "same_obstacle_m"});
      PerceptionConfig& c = sc.perception;
      opt_double(ctx, n, f, "known_threshold_m", c.known_threshold_m, 0.01, 2.0);
      opt_double(ctx, n, f, "cluster_gap_m", c.cluster_gap_m, 0.01, 5.0);
      if (n["min_cluster_points"]) {
        c.min_cluster_points = as_int(ctx, n["min_cluster_points"], f + ".min_cluster_points");
        if (c.min_cluster_points < 1) {
          fail(ctx, n["min_cluster_points"], f + ".min_cluster_points", "must be >= 1");
        }
      }
      opt_double(ctx, n, f, "gate_m", c.gate_m, 0.01, 10.0);
      opt_double(ctx, n, f, "track_timeout_s", c.track_timeout_s, 0.01, 60.0);
      opt_double(ctx, n, f, "window_s", c.window_s, 0.05, 60.0);
      opt_double(ctx, n, f, "classify_after_s", c.classify_after_s, 0.0, 60.0);
      opt_double(ctx, n, f, "moving_speed_mps", c.moving_speed_mps, 0.0, 10.0, true);
      opt_double(ctx, n, f, "moving_displacement_m", c.moving_displacement_m, 0.0, 20.0);
      opt_double(ctx, n, f, "met_distance_m", c.met_distance_m, 0.0, 20.0);
      opt_double(ctx, n, f, "path_corridor_m", c.path_corridor_m, 0.0, 10.0);
      opt_double(ctx, n, f, "path_lookahead_m", c.path_lookahead_m, 0.0, 50.0);
      opt_double(ctx, n, f, "merge_distance_m", c.merge_distance_m, 0.0, 10.0);
      opt_double(ctx, n, f, "memory_s", c.memory_s, 0.0, 86400.0);
      opt_double(ctx, n, f, "same_obstacle_m", c.same_obstacle_m, 0.0, 5.0);
      if (n["fleet_known"]) {
        c.fleet_known = as_bool(ctx, n["fleet_known"], join(f, "fleet_known"));
      }
      opt_double(ctx, n, f, "fleet_margin_m", c.fleet_margin_m, 0.0, 5.0);
    }

    // Robot defaults, then robots.
    RobotDef defaults;
    if (root["robot_defaults"]) {
      parse_robot_fields(ctx, root["robot_defaults"], "robot_defaults", defaults, true);
    }

    const YAML::Node stations = required(ctx, root, "", "stations");
    require_sequence(ctx, stations, "stations");
    std::set<std::string> station_names;
    for (std::size_t i = 0; i < stations.size(); ++i) {
      const std::string f = index_field("stations", i);
      const YAML::Node n = stations[i];
      check_keys(ctx, n, f, {"name", "position", "heading_deg"});
      StationDef s;
      s.name = as_string(ctx, required(ctx, n, f, "name"), join(f, "name"));
      if (s.name.empty()) {
        fail(ctx, n["name"], join(f, "name"), "must not be empty");
      }
      if (!station_names.insert(s.name).second) {
        fail(ctx, n["name"], join(f, "name"), "duplicate station '" + s.name + "'");
      }
      s.position = as_vec2(ctx, required(ctx, n, f, "position"), join(f, "position"));
      double heading_deg = 0.0;
      opt_double(ctx, n, f, "heading_deg", heading_deg, -360.0, 360.0);
      s.heading_rad = heading_deg * kDeg;
      sc.stations.push_back(s);
    }

    const YAML::Node robots = required(ctx, root, "", "robots");
    require_sequence(ctx, robots, "robots");
    if (robots.size() == 0) {
      fail(ctx, robots, "robots", "at least one robot is needed");
    }
    if (robots.size() > kMaxRobots) {
      fail(ctx, robots, "robots",
           std::to_string(robots.size()) + " robots; at most " + std::to_string(kMaxRobots) +
               " are supported (the cost grows with the square of the fleet: 100 robots ran at "
               "about 1.5x real time, 300 at 0.3x; see sim_fleet/README.md, Limits)");
    }
    std::set<std::string> robot_names;
    double max_radius = 0.0;
    for (std::size_t i = 0; i < robots.size(); ++i) {
      const std::string f = index_field("robots", i);
      RobotDef r = defaults;
      parse_robot_fields(ctx, robots[i], f, r, false);
      r.name = as_string(ctx, required(ctx, robots[i], f, "name"), join(f, "name"));
      if (r.name.empty() || !robot_names.insert(r.name).second) {
        fail(ctx, robots[i]["name"], join(f, "name"), "must be non-empty and unique");
      }
      r.home = as_string(ctx, required(ctx, robots[i], f, "home"), join(f, "home"));
      if (station_names.count(r.home) == 0) {
        fail(ctx, robots[i]["home"], join(f, "home"), "unknown station '" + r.home + "'");
      }
      for (const RobotDef& other : sc.robots) {
        if (other.home == r.home) {
          fail(ctx, robots[i]["home"], join(f, "home"),
               "station '" + r.home + "' is already the home of robot '" + other.name + "'");
        }
      }
      max_radius = std::max(max_radius, r.radius_m);
      sc.robots.push_back(r);
    }

    // Stations must be reachable: inside the bounds and clear of the known map.
    for (std::size_t i = 0; i < sc.stations.size(); ++i) {
      const StationDef& s = sc.stations[i];
      const std::string f = index_field("stations", i) + ".position";
      const YAML::Node pos = stations[i]["position"];
      if (s.position.x() < sc.bounds_min.x() || s.position.y() < sc.bounds_min.y() ||
          s.position.x() > sc.bounds_max.x() || s.position.y() > sc.bounds_max.y()) {
        fail(ctx, pos, f, "station '" + s.name + "' lies outside the bounds");
      }
      const double clearance = max_radius + sc.navigation.inflation_margin_m;
      for (const auto* list : {&sc.walls, &sc.shelves}) {
        for (const auto& k : *list) {
          if (rect_distance(k.rect, s.position) < clearance) {
            std::ostringstream what;
            what << "station '" << s.name << "' is closer than " << clearance
                 << " m to a wall or shelf" << (k.name.empty() ? "" : " ('" + k.name + "')");
            fail(ctx, pos, f, what.str());
          }
        }
      }
    }

    // Two robots docked on top of one another would push each other off their homes.
    for (std::size_t i = 0; i < sc.robots.size(); ++i) {
      const StationDef& hi = sc.station(sc.robots[i].home);
      const OrientedRect ri{hi.position, sc.robots[i].footprint_m, hi.heading_rad};
      for (std::size_t j = 0; j < i; ++j) {
        const StationDef& hj = sc.station(sc.robots[j].home);
        const OrientedRect rj{hj.position, sc.robots[j].footprint_m, hj.heading_rad};
        if (rects_overlap(ri, rj)) {
          std::ostringstream what;
          what << "robot '" << sc.robots[i].name << "' docked at '" << hi.name
               << "' overlaps robot '" << sc.robots[j].name << "' docked at '" << hj.name << "' ("
               << (hi.position - hj.position).norm() << " m apart): their homes must be further apart";
          fail(ctx, robots[i]["home"], index_field("robots", i) + ".home", what.str());
        }
      }
    }

    auto inside_bounds = [&](const Vec2& p) {
      return p.x() >= sc.bounds_min.x() && p.y() >= sc.bounds_min.y() && p.x() <= sc.bounds_max.x() &&
             p.y() <= sc.bounds_max.y();
    };
    auto outside_text = [&](const Vec2& p) {
      std::ostringstream what;
      what << "(" << p.x() << ", " << p.y() << ") lies outside the bounds [" << sc.bounds_min.x() << ", "
           << sc.bounds_max.x() << "] x [" << sc.bounds_min.y() << ", " << sc.bounds_max.y() << "]";
      return what.str();
    };

    if (root["fixed_obstacles"]) {
      const YAML::Node list = root["fixed_obstacles"];
      require_sequence(ctx, list, "fixed_obstacles");
      for (std::size_t i = 0; i < list.size(); ++i) {
        const std::string f = index_field("fixed_obstacles", i);
        const YAML::Node n = list[i];
        check_keys(ctx, n, f,
                   {"name", "size", "candidates", "probability", "appear_at", "disappear_at",
                    "redraw", "redraw_every_s", "after_tasks"});
        FixedObstacleDef o;
        o.name = n["name"] ? as_string(ctx, n["name"], join(f, "name")) : f;
        if (n["size"]) {
          o.size_m = as_size(ctx, n["size"], join(f, "size"));
        }
        const YAML::Node cands = required(ctx, n, f, "candidates");
        require_sequence(ctx, cands, join(f, "candidates"));
        if (cands.size() == 0) {
          fail(ctx, cands, join(f, "candidates"), "at least one candidate place is needed");
        }
        for (std::size_t k = 0; k < cands.size(); ++k) {
          o.candidates.push_back(as_candidate(ctx, cands[k], index_field(join(f, "candidates"), k)));
          if (!inside_bounds(o.candidates.back().position)) {
            fail(ctx, cands[k], index_field(join(f, "candidates"), k),
                 outside_text(o.candidates.back().position));
          }
        }
        opt_double(ctx, n, f, "probability", o.probability, 0.0, 1.0);
        if (n["appear_at"]) {
          o.appear_at_s = as_time_of_day(ctx, n["appear_at"], join(f, "appear_at"));
        }
        if (n["disappear_at"]) {
          o.disappear_at_s = as_time_of_day(ctx, n["disappear_at"], join(f, "disappear_at"));
        }
        if (n["redraw"]) {
          const std::string r = as_string(ctx, n["redraw"], join(f, "redraw"));
          if (r == "interval") {
            o.redraw = Redraw::Interval;
          } else if (r == "task_start") {
            o.redraw = Redraw::TaskStart;
          } else if (r == "goal_reached") {
            o.redraw = Redraw::GoalReached;
          } else {
            fail(ctx, n["redraw"], join(f, "redraw"),
                 "must be interval, task_start or goal_reached, got '" + r + "'");
          }
        }
        opt_double(ctx, n, f, "redraw_every_s", o.redraw_every_s, 1.0, 86400.0);
        o.after_tasks = opt_count(ctx, n, f, "after_tasks");
        sc.fixed_obstacles.push_back(o);
      }
    }

    if (root["moving_obstacles"]) {
      const YAML::Node list = root["moving_obstacles"];
      require_sequence(ctx, list, "moving_obstacles");
      for (std::size_t i = 0; i < list.size(); ++i) {
        const std::string f = index_field("moving_obstacles", i);
        const YAML::Node n = list[i];
        check_keys(ctx, n, f,
                   {"name", "kind", "count", "points", "loop", "speed_mps", "pause_s",
                    "radius_m", "size", "active_from", "active_to", "after_tasks"});
        MovingObstacleDef o;
        o.name = n["name"] ? as_string(ctx, n["name"], join(f, "name")) : f;
        const std::string kind = as_string(ctx, required(ctx, n, f, "kind"), join(f, "kind"));
        if (kind == "person") {
          o.kind = MovingKind::Person;
        } else if (kind == "forklift") {
          o.kind = MovingKind::Forklift;
          o.loop = true;
          o.speed_min_mps = 1.2;
          o.speed_max_mps = 1.8;
        } else {
          fail(ctx, n["kind"], join(f, "kind"), "must be person or forklift, got '" + kind + "'");
        }
        if (n["count"]) {
          o.count = as_int(ctx, n["count"], join(f, "count"));
          if (o.count < 0 || o.count > 1000) {
            fail(ctx, n["count"], join(f, "count"), "must be in [0, 1000]");
          }
        }
        const YAML::Node pts = required(ctx, n, f, "points");
        require_sequence(ctx, pts, join(f, "points"));
        if (pts.size() < 2) {
          fail(ctx, pts, join(f, "points"), "at least two points are needed");
        }
        for (std::size_t k = 0; k < pts.size(); ++k) {
          o.points.push_back(as_vec2(ctx, pts[k], index_field(join(f, "points"), k)));
          const Vec2& p = o.points.back();
          if (!inside_bounds(p)) {
            fail(ctx, pts[k], index_field(join(f, "points"), k), outside_text(p));
          }
          for (const auto* rects : {&sc.walls, &sc.shelves}) {
            for (const KnownRect& r : *rects) {
              if (r.rect.contains(p)) {
                std::ostringstream what;
                what << "(" << p.x() << ", " << p.y() << ") lies inside a wall or shelf"
                     << (r.name.empty() ? "" : " ('" + r.name + "')") << ": nobody can walk there";
                fail(ctx, pts[k], index_field(join(f, "points"), k), what.str());
              }
            }
          }
        }
        if (n["loop"]) {
          o.loop = as_bool(ctx, n["loop"], join(f, "loop"));
        }
        opt_range(ctx, n, f, "speed_mps", o.speed_min_mps, o.speed_max_mps, 0.0);
        if (!(o.speed_min_mps > 0.0)) {
          fail(ctx, n["speed_mps"], join(f, "speed_mps"), "must be > 0");
        }
        opt_range(ctx, n, f, "pause_s", o.pause_min_s, o.pause_max_s, 0.0);
        opt_double(ctx, n, f, "radius_m", o.radius_m, 0.05, 2.0);
        if (n["size"]) {
          o.size_m = as_size(ctx, n["size"], join(f, "size"));
        }
        if (n["active_from"]) {
          o.active_from_s = as_time_of_day(ctx, n["active_from"], join(f, "active_from"));
        }
        if (n["active_to"]) {
          o.active_to_s = as_time_of_day(ctx, n["active_to"], join(f, "active_to"));
        }
        o.after_tasks = opt_count(ctx, n, f, "after_tasks");
        sc.moving_obstacles.push_back(o);
      }
    }

    if (root["activity"]) {
      const YAML::Node list = root["activity"];
      require_sequence(ctx, list, "activity");
      for (std::size_t i = 0; i < list.size(); ++i) {
        const std::string f = index_field("activity", i);
        const YAML::Node n = list[i];
        check_keys(ctx, n, f, {"from", "to", "factor"});
        ActivityPeriod p;
        p.from_s = as_time_of_day(ctx, required(ctx, n, f, "from"), join(f, "from"));
        p.to_s = as_time_of_day(ctx, required(ctx, n, f, "to"), join(f, "to"));
        p.factor = as_double(ctx, required(ctx, n, f, "factor"), join(f, "factor"));
        if (p.factor < 0.0 || p.factor > 100.0) {
          fail(ctx, n["factor"], join(f, "factor"), "must be in [0, 100]");
        }
        sc.activity.push_back(p);
      }
    }

    const YAML::Node tasks = required(ctx, root, "", "tasks");
    check_keys(ctx, tasks, "tasks",
               {"routes", "idle_s", "goal_dwell_s", "deadline", "abort_after_s", "stuck_after_s"});
    const YAML::Node routes = required(ctx, tasks, "tasks", "routes");
    require_sequence(ctx, routes, "tasks.routes");
    if (routes.size() == 0) {
      fail(ctx, routes, "tasks.routes", "at least one route is needed");
    }
    std::vector<std::string> route_fields;  // parallel to sc.tasks.routes, for messages
    std::vector<YAML::Node> route_nodes;
    for (std::size_t i = 0; i < routes.size(); ++i) {
      const std::string f = index_field("tasks.routes", i);
      const YAML::Node n = routes[i];
      check_keys(ctx, n, f, {"home", "goal", "weight"});
      // home and goal: a station name, or a list of them (every pair becomes a route).
      auto names = [&](const char* key) {
        const YAML::Node v = required(ctx, n, f, key);
        std::vector<std::pair<std::string, YAML::Node>> out;
        if (v.IsSequence()) {
          if (v.size() == 0) {
            fail(ctx, v, join(f, key), "must not be an empty list");
          }
          for (std::size_t k = 0; k < v.size(); ++k) {
            out.emplace_back(as_string(ctx, v[k], index_field(join(f, key), k)), v[k]);
          }
        } else {
          out.emplace_back(as_string(ctx, v, join(f, key)), v);
        }
        for (const auto& [name, node] : out) {
          if (station_names.count(name) == 0) {
            fail(ctx, node, join(f, key), "unknown station '" + name + "'");
          }
        }
        return out;
      };
      const auto homes = names("home");
      const auto goals = names("goal");
      double weight = 1.0;
      opt_double(ctx, n, f, "weight", weight, 0.0, 1e9, true);
      for (const auto& h : homes) {
        for (const auto& g : goals) {
          if (h.first == g.first) {
            fail(ctx, g.second, join(f, "goal"), "must differ from home ('" + h.first + "')");
          }
          sc.tasks.routes.push_back(RouteDef{h.first, g.first, weight});
          route_fields.push_back(join(f, "goal"));
          route_nodes.push_back(g.second);
        }
      }
    }
    for (std::size_t i = 0; i < sc.robots.size(); ++i) {
      const bool has_route =
          std::any_of(sc.tasks.routes.begin(), sc.tasks.routes.end(),
                      [&](const RouteDef& r) { return r.home == sc.robots[i].home; });
      if (!has_route) {
        fail(ctx, robots[i]["home"], index_field("robots", i) + ".home",
             "no route in tasks.routes starts at '" + sc.robots[i].home + "'");
      }
    }
    opt_range(ctx, tasks, "tasks", "idle_s", sc.tasks.idle_min_s, sc.tasks.idle_max_s, 0.0);
    opt_range(ctx, tasks, "tasks", "goal_dwell_s", sc.tasks.dwell_min_s, sc.tasks.dwell_max_s, 0.0);
    opt_double(ctx, tasks, "tasks", "abort_after_s", sc.tasks.abort_after_s, 1.0, 86400.0);
    // By default twice the abort time: a task's own drives end at abort_after_s, so what this
    // catches is a robot that cannot get home even after its task was aborted.
    sc.tasks.stuck_after_s = 2.0 * sc.tasks.abort_after_s;
    opt_double(ctx, tasks, "tasks", "stuck_after_s", sc.tasks.stuck_after_s, 1.0, 864000.0);
    const YAML::Node dl = required(ctx, tasks, "tasks", "deadline");
    {
      const std::string f = "tasks.deadline";
      check_keys(ctx, dl, f,
                 {"policy", "value_s", "offset_s", "min_history", "fallback_s", "range_s"});
      DeadlinePolicy& p = sc.tasks.deadline;
      const std::string policy = as_string(ctx, required(ctx, dl, f, "policy"), f + ".policy");
      if (policy == "fixed") {
        p.kind = DeadlinePolicy::Kind::Fixed;
        p.value_s = as_double(ctx, required(ctx, dl, f, "value_s"), f + ".value_s");
        if (!(p.value_s > 0.0)) {
          fail(ctx, dl["value_s"], f + ".value_s", "must be > 0");
        }
      } else if (policy == "relative_to_tat") {
        p.kind = DeadlinePolicy::Kind::RelativeToTat;
        opt_range(ctx, dl, f, "offset_s", p.offset_min_s, p.offset_max_s, -1e9);
        if (dl["min_history"]) {
          const int m = as_int(ctx, dl["min_history"], f + ".min_history");
          if (m < 1) {
            fail(ctx, dl["min_history"], f + ".min_history", "must be >= 1");
          }
          p.min_history = static_cast<std::size_t>(m);
        }
        opt_double(ctx, dl, f, "fallback_s", p.fallback_s, 0.0, 1e9, true);
      } else if (policy == "uniform") {
        p.kind = DeadlinePolicy::Kind::Uniform;
        if (!dl["range_s"]) {
          fail(ctx, dl, f + ".range_s", "missing");
        }
        opt_range(ctx, dl, f, "range_s", p.min_s, p.max_s, 0.0);
        if (!(p.min_s > 0.0)) {
          fail(ctx, dl["range_s"], f + ".range_s", "must be > 0");
        }
      } else {
        fail(ctx, dl["policy"], f + ".policy",
             "must be fixed, relative_to_tat or uniform, got '" + policy + "'");
      }
    }
    for (const RouteProblem& p : unreachable_routes(sc)) {
      fail(ctx, route_nodes[p.route], route_fields[p.route], p.what);
    }
    return sc;
  } catch (const ScenarioError&) {
    throw;
  } catch (const YAML::Exception& e) {
    fail_at(ctx, e.mark, "(structure)", e.msg);
  }
}

std::string shipped_scenario_dir() {
  // Installed: <prefix>/bin/punctual-sim beside <prefix>/share/punctual/scenarios.
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const std::filesystem::path installed =
        exe.parent_path().parent_path() / "share" / "punctual" / "scenarios";
    if (std::filesystem::is_directory(installed, ec)) return installed.string();
  }
#ifdef PUNCTUAL_SIM_SCENARIO_DIR
  return PUNCTUAL_SIM_SCENARIO_DIR;
#else
  return "sim_fleet/scenarios";
#endif
}

Scenario load_scenario(const std::string& name_or_path) {
  std::string path = name_or_path;
  std::ifstream in(path);
  if (!in && name_or_path.find('/') == std::string::npos) {
    path = shipped_scenario_dir() + "/" + name_or_path +
           (name_or_path.size() > 5 && name_or_path.substr(name_or_path.size() - 5) == ".yaml"
                ? ""
                : ".yaml");
    in.open(path);
  }
  if (!in) {
    throw ScenarioError(name_or_path + ": (file): cannot be opened");
  }
  std::ostringstream text;
  text << in.rdbuf();
  return parse_scenario(text.str(), path);
}

const std::vector<std::string>& noise_preset_names() {
  static const std::vector<std::string> names{"legacy", "calibrated", "calibrated-fleet"};
  return names;
}

std::optional<DriveNoise> noise_preset(const std::string& name) {
  if (name == "legacy") return DriveNoise{};  // slip, jitter and a per-leg factor
  if (name == "calibrated-fleet") {
    // The calibrated robot as one of a fleet: robots differ by a persistent factor (wheel
    // radius, motor) of 2 % s.d. Set, not fitted: Table III has one robot, whose factor is
    // the rooms' nominal speed by construction.
    DriveNoise d = *noise_preset("calibrated");
    d.robot_speed_sd = 0.02;
    return d;
  }
  if (name == "calibrated") {
    // Fitted to the paper's Table III by `punctual-experiments --calibrate` (the fit and its
    // residuals: sim_fleet/experiments/report/calibration.md). The battery drift is set, not
    // fitted (one room's times cannot tell it from the per-task factor); the per-robot factor
    // is that of the paper's one robot, fitted to the means; no spread between robots (see
    // "calibrated-fleet").
    DriveNoise d;
    d.slip_sd = 0.02;
    d.slip_tau_s = 2.0;
    d.jitter_sd = 0.01;
    d.leg_speed_sd = 0.0045;
    d.robot_speed_mean = 1.04;  // the paper's robot's own factor, fitted to the means
    d.robot_speed_sd = 0.0;
    d.task_speed_sd = 0.0;
    d.drift_per_h = 0.002;
    d.shift_h = 8.0;
    d.payload_mean = 0.0;
    d.payload_sd = 0.0;
    d.start_delay_mean_s = 2.4;
    d.start_delay_sd_s = 0.8;
    return d;
  }
  return std::nullopt;
}

}  // namespace punctual::sim
