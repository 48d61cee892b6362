#pragma once
/// What a task is predicted from: the history as it was when the task started (paper III-A:
/// "the history is consulted when the robot receives the indication of a new task, before it
/// starts moving"). Kept with the task, in memory and in the tasks table, so that records of
/// tasks that finish while it runs, and a restart of the service, change nothing.

#include <optional>
#include <vector>

#include <punctual/core/Auxiliary.hpp>
#include <punctual/core/Statistics.hpp>

namespace punctual {

/// The route statistics and the auxiliary corrections of one task, read at its start.
struct HistorySnapshot {
  /// The route's main-history statistics (PAT, TAT, spreads); nullopt: no record.
  std::optional<RouteStatistics> statistics;
  /// The environment's auxiliary mechanism was on.
  bool auxiliary_enabled = false;
  /// The criterion in force (automatic mode: the one the mechanism had chosen).
  AuxiliaryCriterion criterion;
  /// The majority rule over that criterion's records (records 0 when off).
  AuxiliaryCorrection correction;
  /// Automatic mode: the majority rule for each candidate, in AutoAuxiliary::options()
  /// order ([0] is "off" and adds nothing); empty in manual mode.
  std::vector<AuxiliaryCorrection> option_corrections;
};

}  // namespace punctual
