#pragma once
/// The agent stream: how any robot stack talks to punctual-agent. One JSON object per
/// line (JSON Lines); the format is documented in robot_agent/README.md. Blank lines and
/// lines whose first non-blank character is '#' are skipped.
///
/// Every line carries "type" and "time" (the robot's clock, seconds since the Unix epoch):
///   {"type":"task","time":T,"task_id":"t-1","environment":"warehouse-a",
///    "home":{"name":"dock-1","x":0,"y":0},"goal":{"x":30.5,"y":12},
///    "deadline_s":95,"known_obstacles":[{"x":10,"y":4}]}
///   {"type":"pose","time":T,"x":1.2,"y":0.4,"heading":0.1,"velocity":0.8}
///   {"type":"status","time":T,"status":"goal_reached"}   (or leaving_goal, home_reached,
///                                                         cancelled, aborted)
///   {"type":"obstacle","time":T,"id":7,"moving":false,"x":12,"y":4.5,"avoidance_time_s":3.1}

#include <cstddef>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <variant>

#include <punctual/agent/TaskAgent.hpp>

namespace punctual {

/// A task assignment line.
struct StreamTask {
  TaskAssignment assignment;
};

/// A pose line.
struct StreamPose {
  Point pose;                 ///< metres
  double heading_rad = 0.0;   ///< radians
  double velocity_mps = 0.0;  ///< m/s
  double leg_progress = -1.0; ///< share of the leg's planned path done, 0..1; -1: not given
};

/// A navigation status line.
struct StreamStatus {
  /// What navigation reports.
  enum class Kind : std::uint8_t { GoalReached, LeavingGoal, HomeReached, Cancelled, Aborted };
  Kind kind = Kind::GoalReached;
};

/// An obstacle line.
struct StreamObstacle {
  UnknownObstacle obstacle;  ///< leg is set by the agent, not by the stream
};

/// One parsed line of the stream.
struct StreamLine {
  double time_s = 0.0;  ///< robot clock, epoch seconds
  std::variant<StreamTask, StreamPose, StreamStatus, StreamObstacle> command;
};

/// Parses one line. nullopt for a blank or comment line. Throws std::invalid_argument
/// naming the field ("field 'deadline_s': must be > 0") for anything malformed.
std::optional<StreamLine> parse_stream_line(const std::string& line);

/// Counts of a stream run.
struct StreamStats {
  std::size_t lines = 0;    ///< lines read, blank and comment lines included
  std::size_t applied = 0;  ///< lines that changed the agent
  std::size_t errors = 0;   ///< lines rejected (parse error or invalid transition)
};

/// Feeds stream lines to a TaskAgent. A bad line (malformed, or not allowed in the
/// agent's state) is reported with its line number and skipped; the agent goes on.
class StreamAgent {
 public:
  /// Receives "line N: <reason>" for each rejected line.
  using ErrorHandler = std::function<void(const std::string& message)>;

  /// @param agent the state machine to drive; must outlive this object
  /// @param on_error called for each rejected line
  StreamAgent(TaskAgent& agent, ErrorHandler on_error);

  /// Applies one line; `line_number` counts from 1. Returns false when it was rejected.
  bool apply_line(const std::string& line, std::size_t line_number);

  /// Counts a line rejected before parsing (e.g. over-long) and reports `reason` for it.
  void reject_line(std::size_t line_number, const std::string& reason);

  /// Reads `in` to its end, line by line; line numbers continue across calls.
  StreamStats run(std::istream& in);

  /// Counts so far.
  const StreamStats& stats() const { return stats_; }

 private:
  TaskAgent& agent_;
  ErrorHandler on_error_;
  StreamStats stats_;
};

}  // namespace punctual
