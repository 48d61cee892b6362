#pragma once
// DifObstacles of a finished task as the service books it, for assertions on what an
// agent's TaskFinished leads to.

#include <optional>

#include <punctual/core/Formula.hpp>
#include <punctual/core/Messages.hpp>
#include <punctual/core/Outcome.hpp>

namespace punctual::test {

/// DifObstacles (fixed unknown obstacles on the way back minus on the way out) of the
/// auxiliary record that core's book_outcome writes for this completed task, given a
/// prediction with history behind it; nullopt when it writes none (no obstacle met).
inline std::optional<int> dif_obstacles(const TaskFinished& finished) {
  TaskResult result;
  result.task_id = finished.task_id;
  result.route.environment = "any";
  result.deadline_s = finished.total_time_s + 1.0;
  result.partial_time_s = finished.partial_time_s;
  result.total_time_s = finished.total_time_s;
  result.fixed_unknown_outbound = finished.fixed_unknown_outbound;
  result.fixed_unknown_return = finished.fixed_unknown_return;
  result.moving_unknown_outbound = finished.moving_unknown_outbound;
  result.moving_unknown_return = finished.moving_unknown_return;
  result.mean_velocity_mps = finished.mean_velocity_mps;
  result.end = finished.end;
  Prediction prediction;
  prediction.history_count = 1;
  const Bookkeeping booked = book_outcome(result, prediction);
  if (!booked.auxiliary_record) return std::nullopt;
  return booked.auxiliary_record->dif_obstacles;
}

}  // namespace punctual::test
