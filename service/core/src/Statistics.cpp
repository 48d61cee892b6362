#include <punctual/core/Statistics.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace punctual {

namespace {

struct Moments {
  double mean = 0.0;
  double stddev = 0.0;
  double min = 0.0;
  double max = 0.0;
};

// Two-pass mean and sample standard deviation: exact enough to agree with SQL's
// avg/stddev_samp to 1e-9 on histories of a few thousand records.
Moments moments(const std::vector<double>& v) {
  Moments m;
  double sum = 0.0;
  m.min = v.front();
  m.max = v.front();
  for (double x : v) {
    sum += x;
    m.min = std::min(m.min, x);
    m.max = std::max(m.max, x);
  }
  const auto n = static_cast<double>(v.size());
  m.mean = sum / n;
  if (v.size() > 1) {
    double ss = 0.0;
    for (double x : v) ss += (x - m.mean) * (x - m.mean);
    m.stddev = std::sqrt(ss / (n - 1.0));
  }
  return m;
}

}  // namespace

std::optional<RouteStatistics> compute_statistics(const std::vector<double>& partial_s,
                                                  const std::vector<double>& total_s,
                                                  const std::vector<double>& velocity_mps) {
  if (partial_s.size() != total_s.size() || partial_s.size() != velocity_mps.size()) {
    throw std::invalid_argument("compute_statistics: partial, total and velocity differ in length");
  }
  if (partial_s.empty()) return std::nullopt;
  for (std::size_t i = 0; i < partial_s.size(); ++i) {
    if (!std::isfinite(partial_s[i]) || !std::isfinite(total_s[i]) ||
        !std::isfinite(velocity_mps[i])) {
      throw std::invalid_argument("compute_statistics: a time or velocity is not finite");
    }
  }
  const Moments pt = moments(partial_s);
  const Moments tt = moments(total_s);
  const Moments vel = moments(velocity_mps);
  std::vector<double> return_s(partial_s.size());
  for (std::size_t i = 0; i < partial_s.size(); ++i) return_s[i] = total_s[i] - partial_s[i];
  const Moments rt = moments(return_s);
  double cov = 0.0;
  if (partial_s.size() > 1) {
    for (std::size_t i = 0; i < partial_s.size(); ++i) {
      cov += (partial_s[i] - pt.mean) * (return_s[i] - rt.mean);
    }
    cov /= static_cast<double>(partial_s.size() - 1);
  }
  RouteStatistics s;
  s.count = partial_s.size();
  s.pat_s = pt.mean;
  s.tat_s = tt.mean;
  s.pt_stddev_s = pt.stddev;
  s.tt_stddev_s = tt.stddev;
  s.rt_stddev_s = rt.stddev;
  s.pt_rt_covariance_s2 = cov;
  s.pt_min_s = pt.min;
  s.pt_max_s = pt.max;
  s.tt_min_s = tt.min;
  s.tt_max_s = tt.max;
  s.mean_velocity_mps = vel.mean;
  return s;
}

std::optional<RouteStatistics> compute_statistics(const std::vector<HistoryRecord>& records) {
  std::vector<double> pt, tt, vel;
  pt.reserve(records.size());
  tt.reserve(records.size());
  vel.reserve(records.size());
  for (const HistoryRecord& r : records) {
    pt.push_back(r.partial_time_s);
    tt.push_back(r.total_time_s);
    vel.push_back(r.mean_velocity_mps);
  }
  return compute_statistics(pt, tt, vel);
}

}  // namespace punctual
