#pragma once
/// The slow, per-robot and per-task parts of the drive noise (DriveNoise): everything that
/// makes up a leg's speed factor besides the per-leg draw (which DiffDrive keeps), and the
/// wait before moving off. Pure: no world, no clock; the robot tells it when a task starts
/// and when the return leg starts.

#include <cstdint>

#include <punctual/sim/Random.hpp>
#include <punctual/sim/Scenario.hpp>

namespace punctual::sim {

/// Persistent, per-task, drift and payload factors of one robot.
class NoiseModel {
 public:
  /// @param persistent_seed seeds the per-robot factor: fixed for the robot's life (a re-seed
  ///        does not change it)
  /// @param seed seeds the per-task draws (task factor, start delay, payload)
  NoiseModel(const DriveNoise& noise, std::uint64_t persistent_seed, std::uint64_t seed);

  /// Replaces the per-task stream; the current task's draws and the robot factor are kept.
  void reseed(std::uint64_t seed) { rng_ = Rng(seed); }
  /// Draws the task's shared factor and its start delay; call when a task starts.
  /// @param unit which robot of a fleet sharing this body runs the task (its own persistent
  ///        factor, drawn once from the persistent seed and `unit`); -1: the robot itself
  void begin_task(int unit = -1);
  /// Draws the return leg's payload slowdown; call when the robot leaves the goal.
  void begin_return();

  /// The persistent factor of the robot running the current task (1 when robot_speed_sd is 0).
  double robot_factor() const { return unit_ < 0 ? robot_factor_ : unit_factor(unit_); }
  /// The persistent factor of fleet unit `unit` (>= 0), fixed for the model's life.
  double unit_factor(int unit) const;
  /// The current task's factor, shared by both legs (1 when task_speed_sd is 0).
  double task_factor() const { return task_factor_; }
  /// The current return leg's payload factor, 1 − slowdown (1 when there is no payload noise).
  double payload_factor() const { return payload_factor_; }
  /// The current task's wait before moving off, seconds (>= 0).
  double start_delay_s() const { return start_delay_s_; }
  /// Battery drift at `t_s` seconds of simulated time: 1 − drift_per_h × hours into the
  /// current shift (shifts of shift_h hours from t = 0), at least 0.5.
  double drift_factor(double t_s) const;
  /// Factor on the wheels of an outbound leg starting at `t_s` (without the per-leg draw).
  double outbound_bias(double t_s) const { return robot_factor() * task_factor_ * drift_factor(t_s); }
  /// Factor on the wheels of a return leg starting at `t_s` (without the per-leg draw).
  double return_bias(double t_s) const { return outbound_bias(t_s) * payload_factor_; }

 private:
  DriveNoise noise_;
  Rng rng_;
  std::uint64_t persistent_seed_ = 0;
  int unit_ = -1;
  double robot_factor_ = 1.0;
  double task_factor_ = 1.0;
  double payload_factor_ = 1.0;
  double start_delay_s_ = 0.0;
};

}  // namespace punctual::sim
