#pragma once
/// Statistics of a route's main-history records (paper III-B: PAT and TAT).

#include <cstddef>
#include <optional>
#include <vector>

#include <punctual/core/Types.hpp>

namespace punctual {

/// Summary of the matching main-history records.
struct RouteStatistics {
  std::size_t count = 0;          ///< matching records
  double pat_s = 0.0;             ///< PAT: mean partial time, seconds
  double tat_s = 0.0;             ///< TAT: mean total time, seconds
  double pt_stddev_s = 0.0;       ///< sample standard deviation of PT (0 for one record), s
  double tt_stddev_s = 0.0;       ///< sample standard deviation of TT (0 for one record), s
  double rt_stddev_s = 0.0;       ///< sample standard deviation of the return leg TT - PT, s
  double pt_rt_covariance_s2 = 0.0;  ///< sample covariance of PT and TT - PT (0 for one), s^2
  double pt_min_s = 0.0;          ///< s
  double pt_max_s = 0.0;          ///< s
  double tt_min_s = 0.0;          ///< s
  double tt_max_s = 0.0;          ///< s
  double mean_velocity_mps = 0.0; ///< mean of the records' mean velocities, m/s
};

/// Statistics over `partial_s` and `total_s` (same length); nullopt when empty.
/// Throws std::invalid_argument when the lengths differ or a value is not finite.
std::optional<RouteStatistics> compute_statistics(const std::vector<double>& partial_s,
                                                  const std::vector<double>& total_s,
                                                  const std::vector<double>& velocity_mps);

/// Statistics over whole records (all assumed to be of one route); nullopt when empty.
std::optional<RouteStatistics> compute_statistics(const std::vector<HistoryRecord>& records);

}  // namespace punctual
