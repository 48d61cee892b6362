#include <punctual/core/Predictors.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace punctual {

const char* to_string(PredictorKind kind) {
  switch (kind) {
    case PredictorKind::PaperFormula: return "paper";
    case PredictorKind::MissProbability: return "probability";
  }
  return "invalid";
}

PredictorKind parse_predictor_kind(const std::string& name) {
  for (PredictorKind k : {PredictorKind::PaperFormula, PredictorKind::MissProbability}) {
    if (name == to_string(k)) return k;
  }
  throw std::invalid_argument("unknown predictor '" + name + "' (expected paper or probability)");
}

void validate_probability_config(const ProbabilityConfig& c) {
  if (!(c.risk_threshold > 0.0 && c.risk_threshold < 1.0)) {
    throw std::invalid_argument("probability.risk_threshold must be in (0, 1)");
  }
  if (!std::isfinite(c.min_sigma_s) || !(c.min_sigma_s > 0.0)) {
    throw std::invalid_argument("probability.min_sigma_s must be finite and > 0");
  }
  if (!std::isfinite(c.obstacle_sigma_s) || c.obstacle_sigma_s < 0.0) {
    throw std::invalid_argument("probability.obstacle_sigma_s must be finite and >= 0");
  }
}

double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

namespace {

MissRisk risk(double deadline_s, double expected_total_s, double variance, double min_sigma) {
  MissRisk r;
  r.valid = true;
  r.expected_total_s = expected_total_s;
  r.sigma_s = std::max(min_sigma, std::sqrt(std::max(0.0, variance)));
  r.probability = 1.0 - normal_cdf((deadline_s - expected_total_s) / r.sigma_s);
  return r;
}

double predictive_inflation(std::size_t n) { return 1.0 + 1.0 / static_cast<double>(n); }

}  // namespace

MissRisk miss_probability_at_goal(const GoalState& state, const RouteStatistics* stats,
                                  const Prediction& paper, const ProbabilityConfig& config) {
  validate_goal_state(state);
  validate_probability_config(config);
  if (stats == nullptr || stats->count < 2) return MissRisk{};

  const int met = state.fixed_unknown_outbound + state.moving_unknown_outbound;
  double mean_return = paper.estimated_return_s;
  double var_return = stats->rt_stddev_s * stats->rt_stddev_s;
  const double pt_var = stats->pt_stddev_s * stats->pt_stddev_s;
  if (met == 0 && config.condition_on_outbound && pt_var > 0.0) {
    // Regression of the return leg on the outbound time: a run that was slow (wheel slip,
    // a slower robot) on the way out tends to be slow on the way back.
    const double beta = stats->pt_rt_covariance_s2 / pt_var;
    mean_return += beta * (state.current_execution_time_s - stats->pat_s);
    var_return -= stats->pt_rt_covariance_s2 * stats->pt_rt_covariance_s2 / pt_var;
  }
  if (met > 0 && config.condition_on_velocity && state.mean_velocity_outbound_mps > 0.0 &&
      stats->mean_velocity_mps > 0.0) {
    // A detour lengthens the way out's distance and time alike; its velocity is the pace.
    const double ratio =
        std::clamp(stats->mean_velocity_mps / state.mean_velocity_outbound_mps, 2.0 / 3.0, 1.5);
    mean_return += (ratio - 1.0) * (stats->tat_s - stats->pat_s);
  }
  var_return *= predictive_inflation(stats->count);
  var_return += met * config.obstacle_sigma_s * config.obstacle_sigma_s;
  return risk(state.deadline_s, state.current_execution_time_s + mean_return, var_return,
              config.min_sigma_s);
}

double straight_line_fraction(const Point& from, const Point& to, const Point& pose) {
  const double length = std::hypot(to.x_m - from.x_m, to.y_m - from.y_m);
  if (!(length > 1e-6)) return 0.0;
  const double left = std::hypot(to.x_m - pose.x_m, to.y_m - pose.y_m);
  return std::clamp(1.0 - left / length, 0.0, 1.0);
}

double leg_fraction_of(const TaskProgress& p, const RouteKey& route) {
  if (p.leg == Leg::AtGoal) return 0.0;
  if (std::isfinite(p.leg_progress) && p.leg_progress >= 0.0) return std::min(p.leg_progress, 1.0);
  return p.leg == Leg::Outbound
             ? straight_line_fraction(route.home.position, route.goal.position, p.pose)
             : straight_line_fraction(route.goal.position, route.home.position, p.pose);
}

GoalState goal_state_of(const GoalReached& goal, double deadline_s) {
  GoalState s;
  s.deadline_s = deadline_s;
  s.current_execution_time_s = goal.cet_s;
  s.fixed_unknown_outbound = goal.fixed_unknown_outbound;
  s.moving_unknown_outbound = goal.moving_unknown_outbound;
  s.moving_avoidance_outbound_s = goal.moving_avoidance_outbound_s;
  s.mean_velocity_outbound_mps = goal.mean_velocity_outbound_mps;
  return s;
}

std::optional<ProgressState> progress_state_of(const TaskProgress& p, const RouteKey& route,
                                               double deadline_s, double goal_cet_s) {
  if (p.leg == Leg::Done) return std::nullopt;
  ProgressState s;
  s.deadline_s = deadline_s;
  s.elapsed_s = p.elapsed_s;
  s.unknown_obstacles = static_cast<int>(std::min<std::size_t>(p.obstacles.size(), 100000));
  s.returning = p.leg != Leg::Outbound;
  if (s.returning) {
    if (goal_cet_s < 0.0) return std::nullopt;
    s.leg_elapsed_s = std::clamp(p.elapsed_s - goal_cet_s, 0.0, p.elapsed_s);
  } else {
    s.leg_elapsed_s = p.elapsed_s;
  }
  s.leg_fraction = leg_fraction_of(p, route);
  return s;
}

void validate_progress(const ProgressState& s) {
  if (!std::isfinite(s.deadline_s) || !(s.deadline_s > 0.0)) {
    throw std::invalid_argument("deadline_s must be finite and > 0");
  }
  if (!std::isfinite(s.elapsed_s) || s.elapsed_s < 0.0) {
    throw std::invalid_argument("elapsed_s must be finite and >= 0");
  }
  if (!std::isfinite(s.leg_fraction) || s.leg_fraction < 0.0 || s.leg_fraction > 1.0) {
    throw std::invalid_argument("leg_fraction must be in 0..1");
  }
  if (!std::isfinite(s.leg_elapsed_s) || s.leg_elapsed_s < 0.0 || s.leg_elapsed_s > s.elapsed_s) {
    throw std::invalid_argument("leg_elapsed_s must be finite, >= 0 and <= elapsed_s");
  }
  if (s.unknown_obstacles < 0) throw std::invalid_argument("unknown_obstacles is negative");
  if (s.ref_fraction >= 0.0) {
    if (!std::isfinite(s.ref_fraction) || s.ref_fraction > s.leg_fraction) {
      throw std::invalid_argument("ref_fraction must be <= leg_fraction");
    }
    if (!std::isfinite(s.ref_leg_elapsed_s) || s.ref_leg_elapsed_s < 0.0 ||
        s.ref_leg_elapsed_s > s.leg_elapsed_s) {
      throw std::invalid_argument("ref_leg_elapsed_s must be finite, >= 0 and <= leg_elapsed_s");
    }
  } else if (std::isnan(s.ref_fraction)) {
    throw std::invalid_argument("ref_fraction must not be NaN");
  }
}

void apply_pace_reference(ProgressState& state, PaceReference& reference) {
  if (reference.returning != state.returning) reference = PaceReference{state.returning};
  if (reference.fraction < 0.0 && state.leg_fraction >= kPaceReferenceFraction) {
    reference.fraction = state.leg_fraction;
    reference.leg_elapsed_s = state.leg_elapsed_s;
  }
  // A late sample from before the reference keeps no pace of its own.
  if (reference.fraction >= 0.0 && reference.fraction <= state.leg_fraction &&
      reference.leg_elapsed_s <= state.leg_elapsed_s) {
    state.ref_fraction = reference.fraction;
    state.ref_leg_elapsed_s = reference.leg_elapsed_s;
  } else {
    state.ref_fraction = -1.0;
    state.ref_leg_elapsed_s = 0.0;
  }
}

MissRisk early_miss_probability(const ProgressState& state, const RouteStatistics& stats,
                                const ProbabilityConfig& config) {
  validate_progress(state);
  validate_probability_config(config);
  if (stats.count < 2) return MissRisk{};

  const double leg_mean = state.returning ? stats.tat_s - stats.pat_s : stats.pat_s;
  const double leg_sd = state.returning ? stats.rt_stddev_s : stats.pt_stddev_s;
  const double f = state.leg_fraction;
  // The history's leg time, trusted less as the robot's own pace on this leg, measured from
  // the reference (past the start-up), becomes known.
  double leg_total = leg_mean;
  const double ref = state.ref_fraction;
  if (ref >= 0.0 && ref < 1.0 && f - ref > 0.05) {
    const double seconds_per_share = (state.leg_elapsed_s - state.ref_leg_elapsed_s) / (f - ref);
    const double pace_total = state.leg_elapsed_s + (1.0 - f) * seconds_per_share;
    const double w = (f - ref) / (1.0 - ref);
    leg_total = (1.0 - w) * leg_mean + w * pace_total;
  }
  leg_total = std::max(leg_total, state.leg_elapsed_s);
  double remaining = leg_total - state.leg_elapsed_s;
  double variance = (1.0 - f) * leg_sd * leg_sd;
  if (!state.returning) {
    remaining += stats.tat_s - stats.pat_s;
    variance += stats.rt_stddev_s * stats.rt_stddev_s;
  }
  variance *= predictive_inflation(stats.count);
  variance += state.unknown_obstacles * config.obstacle_sigma_s * config.obstacle_sigma_s;
  return risk(state.deadline_s, state.elapsed_s + remaining, variance, config.min_sigma_s);
}

namespace {

bool same_criterion(const AuxiliaryCriterion& a, const AuxiliaryCriterion& b) {
  if (a.kind != b.kind) return false;
  switch (a.kind) {
    case CriterionKind::LatestN: return a.latest_n == b.latest_n;
    case CriterionKind::TimeWindow:
      return a.window.start_minute == b.window.start_minute &&
             a.window.end_minute == b.window.end_minute &&
             a.window.weekday_mask == b.window.weekday_mask &&
             a.window.month_mask == b.window.month_mask;
    default: return true;
  }
}

}  // namespace

void validate_auto_config(const AutoAuxiliaryConfig& c) {
  if (c.window < 1) throw std::invalid_argument("auto_auxiliary.window must be >= 1");
  if (c.enable_after_wrong < 1) {
    throw std::invalid_argument("auto_auxiliary.enable_after_wrong must be >= 1");
  }
  for (const AuxiliaryCriterion& k : c.candidates) {
    if (k.kind == CriterionKind::None) {
      throw std::invalid_argument("auto_auxiliary.candidates must not contain 'none'");
    }
    validate_criterion(k);
  }
}

AutoAuxiliary::AutoAuxiliary(AutoAuxiliaryConfig config) : config_(std::move(config)) {
  validate_auto_config(config_);
  options_.push_back(AuxiliaryCriterion{});
  if (config_.candidates.empty()) {
    AuxiliaryCriterion latest;
    latest.kind = CriterionKind::LatestN;
    latest.latest_n = 5;
    AuxiliaryCriterion all;
    all.kind = CriterionKind::All;
    config_.candidates = {latest, all};
  }
  for (const AuxiliaryCriterion& k : config_.candidates) options_.push_back(k);
}

void AutoAuxiliary::observe(const std::vector<CandidateVerdict>& verdicts) {
  std::vector<bool> row(options_.size(), false);
  std::vector<bool> seen(options_.size(), false);
  for (const CandidateVerdict& v : verdicts) {
    for (std::size_t i = 0; i < options_.size(); ++i) {
      if (same_criterion(options_[i], v.criterion)) {
        row[i] = v.correct;
        seen[i] = true;
      }
    }
  }
  for (std::size_t i = 0; i < options_.size(); ++i) {
    if (!seen[i]) {
      throw std::invalid_argument(std::string("auto auxiliary: no verdict for option '") +
                                  to_string(options_[i].kind) + "'");
    }
  }
  window_.push_back(std::move(row));
  while (window_.size() > config_.window) window_.pop_front();
  decide();
}

std::vector<std::size_t> AutoAuxiliary::scores() const {
  std::vector<std::size_t> s(options_.size(), 0);
  for (const auto& row : window_) {
    for (std::size_t i = 0; i < row.size(); ++i) s[i] += row[i] ? 1 : 0;
  }
  return s;
}

void AutoAuxiliary::decide() {
  const std::vector<std::size_t> s = scores();
  const std::size_t wrong_off = window_.size() - s[0];
  std::size_t best = 1;
  for (std::size_t i = 2; i < options_.size(); ++i) {
    if (s[i] > s[best]) best = i;
  }
  std::size_t now = 0;
  for (std::size_t i = 1; i < options_.size(); ++i) {
    if (same_criterion(options_[i], current_) && enabled()) now = i;
  }
  if (now == 0) {
    // Off: turn on only once the formula alone has been wrong often enough and a criterion
    // would have done strictly better on the same tasks.
    if (wrong_off >= config_.enable_after_wrong && s[best] > s[0]) current_ = options_[best];
    return;
  }
  if (s[now] <= s[0] && s[best] <= s[0]) {
    current_ = AuxiliaryCriterion{};  // no longer helps
    return;
  }
  if (s[best] > s[now]) current_ = options_[best];  // strictly better: switch
}

}  // namespace punctual
