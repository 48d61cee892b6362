#include <punctual/core/Formula.hpp>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace punctual {

namespace {

void require_non_negative(double v, const char* field) {
  if (!std::isfinite(v)) throw std::invalid_argument(std::string(field) + " is not finite");
  if (v < 0.0) throw std::invalid_argument(std::string(field) + " is negative");
}

void require_count(int v, const char* field) {
  if (v < 0) throw std::invalid_argument(std::string(field) + " is negative");
}

}  // namespace

void validate_config(const PredictionConfig& config) {
  if (config.min_history < 1) {
    throw std::invalid_argument("prediction.min_history must be >= 1");
  }
  if (config.tmo_policy != TmoPolicy::Fixed && config.tmo_policy != TmoPolicy::Observed) {
    throw std::invalid_argument("prediction.tmo_policy is not fixed or observed");
  }
  require_non_negative(config.tmo_per_moving_obstacle_s, "prediction.tmo_per_moving_obstacle_s");
}

void validate_goal_state(const GoalState& state) {
  if (!std::isfinite(state.deadline_s)) throw std::invalid_argument("deadline_s is not finite");
  if (!(state.deadline_s > 0.0)) throw std::invalid_argument("deadline_s must be > 0");
  require_non_negative(state.current_execution_time_s, "cet_s");
  require_count(state.fixed_unknown_outbound, "fixed_unknown_outbound");
  require_count(state.moving_unknown_outbound, "moving_unknown_outbound");
  require_non_negative(state.moving_avoidance_outbound_s, "moving_avoidance_outbound_s");
  require_non_negative(state.mean_velocity_outbound_mps, "mean_velocity_outbound_mps");
}

const char* to_string(Mode mode) {
  switch (mode) {
    case Mode::Learning: return "learning";
    case Mode::Prediction: return "prediction";
  }
  return "invalid";
}

const char* to_string(Verdict verdict) {
  switch (verdict) {
    case Verdict::Unknown: return "unknown";
    case Verdict::Meet: return "meet";
    case Verdict::Miss: return "miss";
  }
  return "invalid";
}

Prediction predict(const GoalState& state, const std::optional<RouteStatistics>& stats,
                   const PredictionConfig& config,
                   const std::optional<AuxiliaryCorrection>& correction,
                   CriterionKind criterion) {
  validate_goal_state(state);
  validate_config(config);

  Prediction p;
  p.deadline_s = state.deadline_s;
  p.cet_s = state.current_execution_time_s;
  p.remaining_s = p.deadline_s - p.cet_s;
  p.min_history = config.min_history;
  p.history_count = stats ? stats->count : 0;

  const bool fixed_met = state.fixed_unknown_outbound > 0;
  const bool moving_met = state.moving_unknown_outbound > 0;
  if (moving_met) {
    p.tmo_s = config.tmo_policy == TmoPolicy::Fixed
                  ? config.tmo_per_moving_obstacle_s * state.moving_unknown_outbound
                  : state.moving_avoidance_outbound_s;
  }
  if (correction && criterion != CriterionKind::None) {
    p.criterion = criterion;
    p.auxiliary_class = correction->winner;
    p.auxiliary_count = correction->records;
    p.auxiliary_correction_s = correction->correction_s;
  }
  // The majority rule adds its class's mean DifTime only when more or fewer won.
  const bool corrected = p.criterion != CriterionKind::None &&
                         (p.auxiliary_class == MajorityClass::More ||
                          p.auxiliary_class == MajorityClass::Fewer);

  if (p.history_count == 0) {
    // No history: PAT and TAT, and every term built on them, are not known. They are
    // published as NaN rather than as 0, which a reader would take for a measurement.
    const double unknown = std::numeric_limits<double>::quiet_NaN();
    p.pat_s = p.tat_s = unknown;
    p.tafo_formula_s = p.tafo_s = unknown;
    p.estimated_return_base_s = p.estimated_return_s = p.slack_s = unknown;
    p.reduced = false;
    p.mode = Mode::Learning;
    p.verdict = Verdict::Unknown;
    return p;
  }
  p.pat_s = stats->pat_s;
  p.tat_s = stats->tat_s;
  // (3) applies when nothing is added to TAT - PAT: no unknown obstacle and no correction.
  p.reduced = !fixed_met && !moving_met && !corrected;

  // (2): the time lost to fixed unknown obstacles on the way out is expected again on the
  // way back. Only fixed obstacles repeat; moving ones get the TMO reserve instead.
  p.tafo_formula_s = fixed_met ? p.cet_s - p.pat_s : 0.0;
  p.tafo_s = p.tafo_formula_s + p.auxiliary_correction_s;
  p.estimated_return_base_s = p.tat_s - p.pat_s + p.tafo_formula_s + p.tmo_s;
  p.estimated_return_s = p.tat_s - p.pat_s + p.tafo_s + p.tmo_s;
  p.slack_s = p.remaining_s - p.estimated_return_s;

  if (p.history_count < config.min_history) {
    p.mode = Mode::Learning;
    p.verdict = Verdict::Unknown;
    return p;
  }
  p.mode = Mode::Prediction;
  // (1), or (3) when TAFO = TMO = 0: DL - CET >= TAT - PAT + TAFO + TMO.
  p.verdict = p.remaining_s >= p.estimated_return_s ? Verdict::Meet : Verdict::Miss;
  p.formula_verdict = p.verdict;
  return p;
}

}  // namespace punctual
