#include <punctual/experiments/Calibration.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <punctual/sim/Random.hpp>

namespace punctual::experiments {
namespace {

/// Standard normal draws of one synthesised task: task, outbound leg, return leg, payload,
/// start delay.
using Draws = std::array<double, 5>;

std::vector<Draws> draws_for(std::uint64_t seed, std::size_t n) {
  sim::Rng rng(seed);
  std::vector<Draws> z(n);
  for (Draws& d : z) {
    for (double& x : d) x = rng.normal(0.0, 1.0);
  }
  return z;
}

double clamp(double v, double lo, double hi) { return std::min(hi, std::max(lo, v)); }

/// As NoiseModel / DiffDrive draw them.
TimeStats stats_from(const std::vector<BaseTask>& base, const NoiseSizes& s, const std::vector<Draws>& z,
                     std::size_t blocks, std::size_t block) {
  TimeStats out;
  double pt_sum = 0.0, tt_sum = 0.0;
  double pt_min = 0.0, pt_max = 0.0, tt_min = 0.0, tt_max = 0.0;
  for (std::size_t b = 0; b < blocks; ++b) {
    double bmin_pt = std::numeric_limits<double>::infinity(), bmax_pt = -bmin_pt;
    double bmin_tt = bmin_pt, bmax_tt = -bmin_pt;
    for (std::size_t k = 0; k < block; ++k) {
      const std::size_t i = b * block + k;
      const BaseTask& t = base[i % base.size()];
      const Draws& d = z[i];
      const double task = clamp(1.0 + s.task_speed_sd * d[0], 0.5, 1.5);
      const double out_leg = clamp(1.0 + s.leg_speed_sd * d[1], 0.5, 1.5);
      const double ret_leg = clamp(1.0 + s.leg_speed_sd * d[2], 0.5, 1.5);
      const double payload = 1.0 - clamp(s.payload_sd * d[3], 0.0, 0.5);
      const double delay = std::max(0.0, s.start_delay_mean_s + s.start_delay_sd_s * d[4]);
      const double robot = s.robot_speed_mean;
      const double pt = t.pt_s / (robot * task * out_leg) + delay;
      const double tt = pt + t.rt_s / (robot * task * ret_leg * payload);
      pt_sum += pt;
      tt_sum += tt;
      bmin_pt = std::min(bmin_pt, pt);
      bmax_pt = std::max(bmax_pt, pt);
      bmin_tt = std::min(bmin_tt, tt);
      bmax_tt = std::max(bmax_tt, tt);
    }
    pt_min += bmin_pt;
    pt_max += bmax_pt;
    tt_min += bmin_tt;
    tt_max += bmax_tt;
  }
  const double nb = static_cast<double>(blocks);
  const double n = nb * static_cast<double>(block);
  out.pt = {pt_min / nb, pt_sum / n, pt_max / nb};
  out.tt = {tt_min / nb, tt_sum / n, tt_max / nb};
  return out;
}

void check_axis(const std::vector<double>& axis, const char* name) {
  if (axis.empty()) throw std::invalid_argument(std::string("calibration grid: ") + name + ": empty");
  for (double v : axis) {
    if (!(v >= 0.0) || !std::isfinite(v)) throw std::invalid_argument(std::string("calibration grid: ") + name + ": values must be >= 0");
  }
}

/// Five points from v − step to v + step (cut at 0), for the finer pass.
std::vector<double> around(double v, const std::vector<double>& axis) {
  double step = 0.0;
  for (std::size_t i = 1; i < axis.size(); ++i) step = std::max(step, axis[i] - axis[i - 1]);
  if (step <= 0.0) return {v};
  std::vector<double> out;
  for (int k = -2; k <= 2; ++k) {
    const double x = v + 0.5 * step * k;
    if (x >= 0.0) out.push_back(x);
  }
  return out;
}

}  // namespace

const std::vector<TableThreeRow>& paper_table_three() {
  static const std::vector<TableThreeRow> rows = {
      {"paper_c1", {40.97, 42.56, 45.12}, {99.95, 102.24, 104.73}},
      {"paper_c2", {41.22, 44.23, 45.78}, {102.23, 104.32, 106.23}},
      {"paper_c3", {43.83, 46.33, 48.56}, {105.34, 108.77, 110.97}},
  };
  return rows;
}

TimeRange range_of(const std::vector<double>& v) {
  TimeRange r;
  if (v.empty()) return r;
  r.min_s = *std::min_element(v.begin(), v.end());
  r.max_s = *std::max_element(v.begin(), v.end());
  double sum = 0.0;
  for (double x : v) sum += x;
  r.mean_s = sum / static_cast<double>(v.size());
  return r;
}

TimeStats surrogate_stats(const std::vector<BaseTask>& base, const NoiseSizes& sizes, std::uint64_t seed,
                          std::size_t blocks, std::size_t block) {
  if (base.empty() || blocks == 0 || block == 0) throw std::invalid_argument("surrogate_stats: empty base or blocks");
  return stats_from(base, sizes, draws_for(seed, blocks * block), blocks, block);
}

double spread_rms(const std::vector<TimeStats>& stats, const std::vector<TableThreeRow>& targets) {
  if (stats.size() != targets.size() || stats.empty()) throw std::invalid_argument("spread_rms: lengths differ");
  double sum = 0.0;
  for (std::size_t i = 0; i < stats.size(); ++i) {
    auto add = [&sum](const TimeRange& ours, const TimeRange& paper) {
      const double lo = (ours.mean_s - ours.min_s) - (paper.mean_s - paper.min_s);
      const double hi = (ours.max_s - ours.mean_s) - (paper.max_s - paper.mean_s);
      sum += lo * lo + hi * hi;
    };
    add(stats[i].pt, targets[i].pt);
    add(stats[i].tt, targets[i].tt);
  }
  return std::sqrt(sum / static_cast<double>(4 * stats.size()));
}

double mean_rms(const std::vector<TimeStats>& stats, const std::vector<TableThreeRow>& targets) {
  if (stats.size() != targets.size() || stats.empty()) throw std::invalid_argument("mean_rms: lengths differ");
  double sum = 0.0;
  for (std::size_t i = 0; i < stats.size(); ++i) {
    sum += std::pow(stats[i].pt.mean_s - targets[i].pt.mean_s, 2) + std::pow(stats[i].tt.mean_s - targets[i].tt.mean_s, 2);
  }
  return std::sqrt(sum / static_cast<double>(2 * stats.size()));
}

CalibrationFit fit_noise(const std::vector<std::vector<BaseTask>>& bases, const std::vector<TableThreeRow>& targets,
                         const CalibrationGrid& grid, std::uint64_t seed, std::size_t blocks, std::size_t block) {
  if (bases.size() != targets.size() || bases.empty()) throw std::invalid_argument("fit_noise: one base run per target");
  for (const auto& b : bases) {
    if (b.empty()) throw std::invalid_argument("fit_noise: empty base run");
  }
  if (blocks == 0 || block == 0) throw std::invalid_argument("fit_noise: blocks and block must be > 0");
  check_axis(grid.start_delay_sd_s, "start_delay_sd_s");
  check_axis(grid.start_delay_mean_ratio, "start_delay_mean_ratio");
  check_axis(grid.task_speed_sd, "task_speed_sd");
  check_axis(grid.leg_speed_sd, "leg_speed_sd");
  check_axis(grid.payload_sd, "payload_sd");
  std::vector<std::vector<Draws>> z;
  for (std::size_t i = 0; i < bases.size(); ++i) z.push_back(draws_for(sim::mix_seed(seed, i), blocks * block));

  CalibrationFit best;
  double best_ratio = 0.0;
  best.rms_s = std::numeric_limits<double>::infinity();
  auto search = [&](const CalibrationGrid& g) {
    for (double d : g.start_delay_sd_s) {
     for (double ratio : g.start_delay_mean_ratio) {
      for (double t : g.task_speed_sd) {
        for (double l : g.leg_speed_sd) {
          for (double p : g.payload_sd) {
            const NoiseSizes s{d, ratio * d, t, l, p};
            std::vector<TimeStats> stats;
            for (std::size_t i = 0; i < bases.size(); ++i) stats.push_back(stats_from(bases[i], s, z[i], blocks, block));
            const double rms = spread_rms(stats, targets);
            ++best.evaluated;
            if (rms < best.rms_s) {
              best.rms_s = rms;
              best.sizes = s;
              best.per_config = stats;
              best.mean_rms_s = mean_rms(stats, targets);
              best_ratio = ratio;
            }
          }
        }
      }
     }
    }
  };
  search(grid);
  const NoiseSizes coarse = best.sizes;
  search({around(coarse.start_delay_sd_s, grid.start_delay_sd_s), {best_ratio},
          around(coarse.task_speed_sd, grid.task_speed_sd),
          around(coarse.leg_speed_sd, grid.leg_speed_sd), around(coarse.payload_sd, grid.payload_sd)});
  // The robot's own factor: the means, the spreads kept (they scale with it only slightly).
  double best_mean = best.mean_rms_s;
  const NoiseSizes spread_fit = best.sizes;
  for (int k = -50; k <= 50; ++k) {
    NoiseSizes s = spread_fit;
    s.robot_speed_mean = 1.0 + 0.002 * k;
    std::vector<TimeStats> stats;
    for (std::size_t i = 0; i < bases.size(); ++i) stats.push_back(stats_from(bases[i], s, z[i], blocks, block));
    const double m = mean_rms(stats, targets);
    ++best.evaluated;
    if (m < best_mean) {
      best_mean = m;
      best.sizes = s;
      best.per_config = stats;
      best.rms_s = spread_rms(stats, targets);
      best.mean_rms_s = m;
    }
  }
  return best;
}

}  // namespace punctual::experiments
