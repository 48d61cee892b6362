#pragma once
/// Bookkeeping for a finished task (paper III-A and IV): what enters which history, and
/// whether the prediction was right.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <punctual/core/Formula.hpp>
#include <punctual/core/Types.hpp>

namespace punctual {

/// How a task ended.
enum class EndReason : std::uint8_t { Completed = 0, Cancelled = 1, Aborted = 2, Abandoned = 3 };

/// "completed" / "cancelled" / "aborted" / "abandoned".
const char* to_string(EndReason reason);
/// Parses a name produced by to_string(); throws std::invalid_argument otherwise.
EndReason parse_end_reason(const std::string& name);

/// Everything known about a task when it ends.
struct TaskResult {
  std::string task_id;
  RouteKey route;
  double started_at_s = 0.0;       ///< task start, seconds since the Unix epoch (UTC)
  double deadline_s = 0.0;         ///< DL, seconds from the start
  double partial_time_s = 0.0;     ///< PT, seconds from the start to the goal
  double total_time_s = 0.0;       ///< TT, seconds from the start to home again
  int fixed_unknown_outbound = 0;
  int fixed_unknown_return = 0;
  int moving_unknown_outbound = 0;
  int moving_unknown_return = 0;
  double mean_velocity_mps = 0.0;  ///< m/s
  std::vector<Point> known_obstacles;  ///< metres
  EndReason end = EndReason::Completed;
};

/// Throws std::invalid_argument naming the field for NaN, infinite or negative values,
/// PT > TT, an empty task id or environment.
void validate_result(const TaskResult& result);

/// What a finished task leaves behind.
struct Bookkeeping {
  bool deadline_met = false;                   ///< TT <= DL (completed tasks only)
  std::optional<HistoryRecord> main_record;    ///< completed and no unknown obstacle met
  std::optional<AuxiliaryRecord> auxiliary_record;  ///< completed, unknown obstacles met,
                                                    ///< and an estimate existed
  std::optional<bool> prediction_correct;      ///< only for a completed task predicted in
                                               ///< PREDICTION mode
};

/// Books a finished task. `prediction` is the one made at goal (nullopt if none was made).
/// DifObstacles = fixed unknown obstacles on the way back minus on the way out.
/// DifTime = actual return time (TT - PT) minus the estimated return time without the
/// auxiliary correction (TAT - PAT + TAFO + TMO), so the auxiliary history measures the
/// formula itself and does not chase its own corrections. An auxiliary record needs an
/// estimate, i.e. a prediction with at least one history record behind it.
Bookkeeping book_outcome(const TaskResult& result, const std::optional<Prediction>& prediction);

}  // namespace punctual
