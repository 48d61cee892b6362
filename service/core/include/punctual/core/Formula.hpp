#pragma once
/// The deadline-missing prediction (paper III-B):
///   DL - CET >= TAT - PAT + TAFO + TMO          (1)
///   TAFO = CET - PAT                            (2)  when fixed unknown obstacles were met
///   DL - CET >= TAT - PAT                       (3)  when no unknown obstacle was met
/// TAFO is taken exactly as (2), so it may be negative when the robot was faster than PAT.
/// The auxiliary correction (paper IV) is added to TAFO.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include <punctual/core/Auxiliary.hpp>
#include <punctual/core/Statistics.hpp>

namespace punctual {

/// How TMO, the reserve for moving obstacles met on the way out, is computed.
enum class TmoPolicy : std::uint8_t {
  Fixed = 0,     ///< moving obstacles met x a fixed reserve per obstacle
  Observed = 1,  ///< the avoidance time observed per moving obstacle on the way out, summed
};

/// Settings of the predictor, validated once at start.
struct PredictionConfig {
  std::size_t min_history = 10;           ///< fewer matching records: LEARNING mode
  TmoPolicy tmo_policy = TmoPolicy::Fixed;
  double tmo_per_moving_obstacle_s = 2.0; ///< seconds, for TmoPolicy::Fixed; >= 0
};

/// Throws std::invalid_argument naming the field when the config is malformed.
void validate_config(const PredictionConfig& config);

/// What is known when the robot reaches its goal.
struct GoalState {
  double deadline_s = 0.0;                 ///< DL: seconds from the task start; > 0
  double current_execution_time_s = 0.0;   ///< CET: seconds from the task start; >= 0
  int fixed_unknown_outbound = 0;          ///< fixed unknown obstacles met on the way out
  int moving_unknown_outbound = 0;         ///< moving unknown obstacles met on the way out
  double moving_avoidance_outbound_s = 0.0;///< total time spent avoiding moving ones, s
  /// Mean velocity on the way out (distance over CET), m/s; 0: unknown. Not a term of the
  /// formula; P(miss) may use it (ProbabilityConfig::condition_on_velocity).
  double mean_velocity_outbound_mps = 0.0;
};

/// Throws std::invalid_argument naming the field for NaN, infinite or negative inputs.
/// A deadline already passed (CET > DL) is valid input: the verdict is then MISS.
void validate_goal_state(const GoalState& state);

/// LEARNING when the history is too short to predict; PREDICTION otherwise.
enum class Mode : std::uint8_t { Learning = 0, Prediction = 1 };

/// The formula's answer; Unknown only in LEARNING mode.
enum class Verdict : std::uint8_t { Unknown = 0, Meet = 1, Miss = 2 };

/// "learning" / "prediction".
const char* to_string(Mode mode);
/// "unknown" / "meet" / "miss".
const char* to_string(Verdict verdict);

/// A prediction with every term of the formula, so that a reader can check it.
/// A term that cannot be known is NaN: with no matching history (LEARNING, history_count
/// 0) PAT, TAT, both TAFOs, both estimated returns and the slack; DL, CET, DL - CET, TMO
/// and the auxiliary terms are always numbers. With 1 .. min_history - 1 records every
/// term is computed from them as in PREDICTION mode, and the verdict stays Unknown.
struct Prediction {
  Mode mode = Mode::Learning;
  Verdict verdict = Verdict::Unknown;
  std::size_t history_count = 0;     ///< matching main-history records used
  std::size_t min_history = 0;       ///< records needed for PREDICTION mode
  double deadline_s = 0.0;           ///< DL, s
  double cet_s = 0.0;                ///< CET, s
  double pat_s = 0.0;                ///< PAT, s (NaN with no history)
  double tat_s = 0.0;                ///< TAT, s (NaN with no history)
  double tafo_s = 0.0;               ///< TAFO including the auxiliary correction, s (NaN: no history)
  double tafo_formula_s = 0.0;       ///< TAFO from (2) alone, before the correction, s (NaN: no history)
  double tmo_s = 0.0;                ///< TMO, s
  double auxiliary_correction_s = 0.0;  ///< added to TAFO by the auxiliary mechanism, s
  CriterionKind criterion = CriterionKind::None;  ///< auxiliary criterion used
  MajorityClass auxiliary_class = MajorityClass::Empty;  ///< what the majority rule found
  std::size_t auxiliary_count = 0;   ///< auxiliary records consulted
  /// True exactly when (3) applied: history known, no unknown obstacle (fixed or moving)
  /// met on the way out and no auxiliary correction added (class neither More nor Fewer).
  bool reduced = false;
  double remaining_s = 0.0;          ///< DL - CET, s
  double estimated_return_s = 0.0;   ///< TAT - PAT + TAFO + TMO, s (NaN: no history)
  double estimated_return_base_s = 0.0;  ///< the same without the auxiliary correction, s (NaN: no history)
  double slack_s = 0.0;              ///< remaining - estimated return; < 0 means MISS, s (NaN: no history)
  /// The verdict of (1) itself; equal to `verdict` unless another predictor decided it.
  Verdict formula_verdict = Verdict::Unknown;
  /// Which predictor decided `verdict` (PredictorKind in Predictors.hpp; 0 = the formula).
  std::uint8_t predictor = 0;
  double miss_probability = -1.0;    ///< P(miss) when a probabilistic predictor ran, else -1
};

/// Computes the prediction at goal. `stats` is nullopt when the route has no history.
/// `correction` is what the auxiliary mechanism found (nullopt when it is off).
/// Throws std::invalid_argument on malformed input (see validate_goal_state).
Prediction predict(const GoalState& state, const std::optional<RouteStatistics>& stats,
                   const PredictionConfig& config,
                   const std::optional<AuxiliaryCorrection>& correction = std::nullopt,
                   CriterionKind criterion = CriterionKind::None);

}  // namespace punctual
