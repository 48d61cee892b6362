#include <punctual/sim/NoiseModel.hpp>

#include <algorithm>
#include <cmath>

namespace punctual::sim {
namespace {

double clamp(double v, double lo, double hi) { return std::min(hi, std::max(lo, v)); }

}  // namespace

NoiseModel::NoiseModel(const DriveNoise& noise, std::uint64_t persistent_seed, std::uint64_t seed)
    : noise_(noise), rng_(seed), persistent_seed_(persistent_seed) {
  robot_factor_ = clamp(noise_.robot_speed_mean, 0.5, 1.5);  // exactly 1 in the legacy preset
  if (noise_.robot_speed_sd > 0.0) {
    Rng persistent(persistent_seed);
    robot_factor_ = clamp(persistent.normal(noise_.robot_speed_mean, noise_.robot_speed_sd), 0.5, 1.5);
  }
}

double NoiseModel::unit_factor(int unit) const {
  if (noise_.robot_speed_sd <= 0.0) return clamp(noise_.robot_speed_mean, 0.5, 1.5);
  Rng persistent(mix_seed(persistent_seed_, 1000 + static_cast<std::uint64_t>(unit)));
  return clamp(persistent.normal(noise_.robot_speed_mean, noise_.robot_speed_sd), 0.5, 1.5);
}

void NoiseModel::begin_task(int unit) {
  unit_ = unit;
  // Nothing is drawn for a component that is off, so that the legacy preset keeps every
  // stream as it was (and this stream is a separate one anyway).
  task_factor_ = noise_.task_speed_sd > 0.0 ? clamp(rng_.normal(1.0, noise_.task_speed_sd), 0.5, 1.5) : 1.0;
  start_delay_s_ = noise_.start_delay_sd_s > 0.0
                       ? std::max(0.0, rng_.normal(noise_.start_delay_mean_s, noise_.start_delay_sd_s))
                       : noise_.start_delay_mean_s;
  payload_factor_ = 1.0;
}

void NoiseModel::begin_return() {
  const double slowdown = noise_.payload_sd > 0.0 ? rng_.normal(noise_.payload_mean, noise_.payload_sd)
                                                  : noise_.payload_mean;
  payload_factor_ = 1.0 - clamp(slowdown, 0.0, 0.5);
}

double NoiseModel::drift_factor(double t_s) const {
  if (noise_.drift_per_h <= 0.0) return 1.0;
  const double hours = std::fmod(std::max(0.0, t_s) / 3600.0, noise_.shift_h);
  return std::max(0.5, 1.0 - noise_.drift_per_h * hours);
}

}  // namespace punctual::sim
