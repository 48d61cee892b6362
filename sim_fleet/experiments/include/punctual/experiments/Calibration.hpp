#pragma once
/// Calibration of the drive noise to the paper's Table III (the PT and TT minimum, mean and
/// maximum over 100 runs at history size 1000, per configuration). Pure: the base tasks come
/// from simulation runs (App: punctual-experiments --calibrate), the fit is arithmetic.
///
/// Procedure: one base run per configuration with the fitted components off (the rest of the
/// calibrated preset on); then, for each candidate size of the fitted components, every base
/// task is given fresh draws of them — a leg's driving time scales with 1 / its speed factor,
/// the start delay, N(mean, s.d.) cut at 0, adds to PT — and the expected minimum, mean and maximum over blocks of
/// 100 tasks (as in Table III) are compared with the paper's. The fit minimises the squared
/// differences of the spreads (mean − min and max − mean of PT and TT), then picks the
/// robot's persistent factor that brings the means closest (the start delay's mean adds to
/// them). The correct-prediction rates play no part.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace punctual::experiments {

/// Minimum, mean and maximum of a sample, seconds.
struct TimeRange {
  double min_s = 0.0;   ///< seconds
  double mean_s = 0.0;  ///< seconds
  double max_s = 0.0;   ///< seconds
};

/// One configuration of Table III: PT and TT.
struct TableThreeRow {
  std::string config;  ///< scenario name (paper_c1, ...)
  TimeRange pt;        ///< partial execution time, seconds
  TimeRange tt;        ///< total execution time, seconds
};

/// The paper's Table III (C1–C3, history size 1000).
const std::vector<TableThreeRow>& paper_table_three();

/// Sizes of the fitted drive-noise components (sim::DriveNoise fields of the same names).
struct NoiseSizes {
  double start_delay_sd_s = 0.0;    ///< s.d. of the wait before moving off, seconds
  double start_delay_mean_s = 0.0;  ///< its mean before the cut at 0, seconds
  double task_speed_sd = 0.0;     ///< per-task factor shared by both legs
  double leg_speed_sd = 0.0;      ///< per-leg factor
  double payload_sd = 0.0;        ///< return-leg payload slowdown
  /// The paper's robot's own persistent factor (robot_speed_mean): fitted to the means,
  /// after the spreads.
  double robot_speed_mean = 1.0;
};

/// One task of a base run (fitted components off).
struct BaseTask {
  double pt_s = 0.0;  ///< partial time, seconds
  double rt_s = 0.0;  ///< return leg TT − PT, seconds
};

/// PT and TT of a sample.
struct TimeStats {
  TimeRange pt;  ///< seconds
  TimeRange tt;  ///< seconds
};

/// Min / mean / max of `v` (zeros when empty).
TimeRange range_of(const std::vector<double>& v);

/// Expected PT and TT min / mean / max over `block` tasks: `blocks` blocks of the base tasks
/// (cycled) with fresh draws of the components at `sizes`; the min and max are averaged over
/// the blocks. The same `seed` gives the same draws for any sizes (common random numbers).
TimeStats surrogate_stats(const std::vector<BaseTask>& base, const NoiseSizes& sizes, std::uint64_t seed,
                          std::size_t blocks, std::size_t block);

/// Candidate values per component (each non-empty).
struct CalibrationGrid {
  std::vector<double> start_delay_sd_s;  ///< seconds
  /// The start delay's mean as a multiple of its s.d. (0: N(0, s.d.) cut at 0, half the
  /// tasks do not wait; 2: nearly every task waits, symmetrically around the mean).
  std::vector<double> start_delay_mean_ratio;
  std::vector<double> task_speed_sd;
  std::vector<double> leg_speed_sd;
  std::vector<double> payload_sd;
};

/// The best grid point and what it gives.
struct CalibrationFit {
  NoiseSizes sizes;
  double rms_s = 0.0;                 ///< RMS of the spread residuals, seconds
  double mean_rms_s = 0.0;            ///< RMS of the mean residuals (PT, TT), seconds
  std::vector<TimeStats> per_config;  ///< surrogate stats at `sizes`, in the targets' order
  std::size_t evaluated = 0;          ///< grid points tried
};

/// The RMS over configurations of the spread residuals (mean − min, max − mean of PT and TT)
/// of `stats` against `targets` (same order and length), seconds.
double spread_rms(const std::vector<TimeStats>& stats, const std::vector<TableThreeRow>& targets);

/// The RMS over configurations of the mean residuals of PT and TT, seconds.
double mean_rms(const std::vector<TimeStats>& stats, const std::vector<TableThreeRow>& targets);

/// Grid search (then a finer grid around the best point) of the sizes whose surrogate stats
/// fit the targets' spreads best; then the robot factor (0.90–1.10) that fits the means best. `bases[i]` is the base run of `targets[i]`. Throws
/// std::invalid_argument on mismatched lengths, an empty base or an empty grid axis.
CalibrationFit fit_noise(const std::vector<std::vector<BaseTask>>& bases, const std::vector<TableThreeRow>& targets,
                         const CalibrationGrid& grid, std::uint64_t seed, std::size_t blocks, std::size_t block);

}  // namespace punctual::experiments
