#pragma once
/// Physical plausibility bounds of the values robots report: one place, used by the
/// service's input checks at the wire, by the agent before it publishes, and (through the
/// ceilings) by the store. A value outside them is a unit mistake or a corrupted sample,
/// never a measurement: it is refused with the field and what was wrong.

#include <cstddef>
#include <optional>
#include <string>

#include <punctual/core/Messages.hpp>
#include <punctual/core/Types.hpp>

namespace punctual {

/// The largest value a configuration may give each bound. The store refuses anything
/// beyond them, and its queries are written so that no value within them can overflow.
inline constexpr double kCeilingTimeS = 1e9;          ///< seconds (about 31 years)
inline constexpr double kCeilingCoordinateM = 1e8;    ///< metres (beyond the Earth's size)
inline constexpr double kCeilingSpeedMps = 1e4;       ///< m/s (beyond any vehicle)
inline constexpr int kCeilingCount = 1000000;         ///< obstacles
/// Latest accepted epoch second (about the year 5138): later is surely milliseconds given
/// as seconds, and cannot be kept to the microsecond comfortably.
inline constexpr double kMaxEpochS = 1e11;

/// Wire limits (idl/Punctual.idl, idl/README.md): the longest id or name, characters.
inline constexpr std::size_t kWireMaxIdLength = 64;
/// Longest known-obstacle signature on the wire, characters.
inline constexpr std::size_t kWireMaxSignatureLength = 32;
/// Most known obstacles of one task on the wire.
inline constexpr std::size_t kWireMaxKnownObstacles = 256;
/// Most unknown-obstacle entries (one per obstacle and leg) of one task on the wire.
inline constexpr std::size_t kWireMaxUnknownObstacles = 128;

/// Bounds of reported values; the defaults are the service's (deploy/service.yaml).
struct PlausibilityBounds {
  /// Longest duration (deadline, CET, PT, TT, elapsed and avoidance times), seconds. A task
  /// of 11.6 days is no task; a robot clock in milliseconds gives 1000 times too much.
  double max_time_s = 1e6;
  /// Largest |x| and |y| of a position in an environment's map frame, metres: 100 km
  /// covers any site; a position in millimetres or a garbage float does not fit.
  double max_abs_coordinate_m = 1e5;
  /// Highest speed, m/s: 20 m/s (72 km/h) is beyond any mobile robot in a building or a
  /// yard (warehouse robots and forklifts move at 1 to 5 m/s).
  double max_speed_mps = 20.0;
  /// Most obstacles in one count or list (unknown obstacles met on a leg, known obstacles
  /// of a task); the wire carries at most 128 unknown-obstacle entries per task and 256
  /// known obstacles, so a larger count cannot come from a complete report.
  int max_obstacle_count = 256;
};

/// Throws std::invalid_argument naming the field (after `prefix`, e.g.
/// "engine.plausibility.max_time_s") when a bound is not finite, not > 0, or above its ceiling.
void validate_bounds(const PlausibilityBounds& bounds, const std::string& prefix = "");

/// Why a duration is not plausible ("must be <= 1000000 s, got 1e+13"); nullopt when it is
/// finite and in [0, max_time_s].
std::optional<std::string> check_duration(double seconds, const PlausibilityBounds& bounds);

/// Why a coordinate pair is not plausible; nullopt when both are finite and within
/// max_abs_coordinate_m.
std::optional<std::string> check_position(const Point& p, const PlausibilityBounds& bounds);

/// Why a speed is not plausible; nullopt when finite and in [0, max_speed_mps].
std::optional<std::string> check_speed(double mps, const PlausibilityBounds& bounds);

/// Why a count is not plausible; nullopt when in [0, max_obstacle_count].
std::optional<std::string> check_count(long long count, const PlausibilityBounds& bounds);

/// Why an epoch time is not plausible; nullopt when finite and in [0, kMaxEpochS].
std::optional<std::string> check_epoch(double seconds);

/// A value that is not plausible: its field (as named in Messages.hpp, dotted for nested
/// fields) and what was wrong.
struct Implausible {
  std::string field;   ///< e.g. "total_time_s", "route.goal"
  std::string reason;  ///< e.g. "must be <= 1000000 s, got 1e+13"
};

/// The first implausible value of an event; nullopt when every number is plausible.
/// Non-numeric checks (ids, order, states) are the receiver's.
std::optional<Implausible> check_plausible(const TaskStarted& event, const PlausibilityBounds& bounds);
/// See check_plausible(const TaskStarted&, ...).
std::optional<Implausible> check_plausible(const TaskProgress& event, const PlausibilityBounds& bounds);
/// See check_plausible(const TaskStarted&, ...).
std::optional<Implausible> check_plausible(const GoalReached& event, const PlausibilityBounds& bounds);
/// See check_plausible(const TaskStarted&, ...).
std::optional<Implausible> check_plausible(const TaskFinished& event, const PlausibilityBounds& bounds);
/// The route's station coordinates (a station given by name only has none).
std::optional<Implausible> check_plausible(const RouteKey& route, const PlausibilityBounds& bounds);

/// The bounds at their ceilings: what the store accepts.
PlausibilityBounds ceiling_bounds();

/// A number for a message: exact when short, else 6 significant digits ("1e+13").
std::string format_number(double value);

}  // namespace punctual
