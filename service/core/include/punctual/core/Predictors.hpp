#pragma once
/// Predictors beside the paper's formula (which stays the default, exactly as published in
/// Formula.hpp). Each takes numbers and returns numbers.
///
/// - MissProbability: P(miss) at the goal from the history's spread. The return leg is
///   modelled as Normal with the paper's estimate as its mean (TAT - PAT + TAFO + TMO);
///   when no unknown obstacle was met on the way out, it is conditioned on the outbound
///   time actually observed (PT and the return leg are correlated in the history: a slow
///   robot is slow both ways). The spread is the predictive one, s * sqrt(1 + 1/n).
/// - EarlyWarning: P(miss) from the start onward, updated with progress along the way out.
/// - AutoAuxiliary: turns the auxiliary mechanism on when wrong predictions accumulate,
///   picks the criterion by replaying recent outcomes, and turns it off when it no longer
///   helps (the paper's future work, section VI).

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include <punctual/core/Auxiliary.hpp>
#include <punctual/core/Formula.hpp>
#include <punctual/core/Messages.hpp>
#include <punctual/core/Statistics.hpp>

namespace punctual {

/// Which predictor decides the verdict.
enum class PredictorKind : std::uint8_t {
  PaperFormula = 0,     ///< (1) as published
  MissProbability = 1,  ///< P(miss) >= risk threshold
};

/// "paper" / "probability".
const char* to_string(PredictorKind kind);
/// Parses a name produced by to_string(); throws std::invalid_argument otherwise.
PredictorKind parse_predictor_kind(const std::string& name);

/// Settings of the probabilistic predictor.
struct ProbabilityConfig {
  double risk_threshold = 0.5;    ///< verdict MISS when P(miss) >= this; in (0, 1)
  double min_sigma_s = 0.25;      ///< floor of the predictive spread, seconds; > 0
  double obstacle_sigma_s = 4.0;  ///< extra spread per unknown obstacle met, seconds; >= 0
  bool condition_on_outbound = true;  ///< use the PT / return-leg correlation
  /// When unknown obstacles were met on the way out (so its time says little of the robot's
  /// pace), scale the return leg by the history's mean velocity over the robot's outbound
  /// one (clamped to 2/3..3/2): a robot that drove slowly out drives slowly back.
  bool condition_on_velocity = false;
};

/// Throws std::invalid_argument naming the field when malformed.
void validate_probability_config(const ProbabilityConfig& config);

/// A probability of missing with the figures behind it.
struct MissRisk {
  double probability = 0.0;        ///< P(TT > DL), 0..1
  double expected_total_s = 0.0;   ///< expected TT, seconds from the start
  double sigma_s = 0.0;            ///< predictive standard deviation of TT, seconds
  bool valid = false;              ///< false when there is no history to judge from
};

/// Standard normal cumulative distribution function.
double normal_cdf(double z);

/// P(miss) at the goal. `paper` is the formula's prediction for the same inputs (its
/// estimate is the mean of the return leg). Invalid (probability 0) without history.
MissRisk miss_probability_at_goal(const GoalState& state, const RouteStatistics* stats,
                                  const Prediction& paper, const ProbabilityConfig& config);

/// Where a running task is, for the early warning.
struct ProgressState {
  double deadline_s = 0.0;        ///< DL, seconds from the start; > 0
  double elapsed_s = 0.0;         ///< seconds from the start; >= 0
  bool returning = false;         ///< false on the way out, true on the way back
  double leg_fraction = 0.0;      ///< share of the current leg's path done, 0..1
  double leg_elapsed_s = 0.0;     ///< seconds spent on the current leg so far; >= 0
  int unknown_obstacles = 0;      ///< unknown obstacles met so far; >= 0
  /// Where the robot's pace on this leg is measured from: the leg's share done at the
  /// reference report (see PaceReference), 0..leg_fraction; negative: no reference yet.
  double ref_fraction = -1.0;
  double ref_leg_elapsed_s = 0.0;  ///< seconds on this leg at the reference report
};

/// Share of a leg from which its pace is measured: what comes before it (turning on the
/// spot, accelerating) is part of every run and already in the history's mean, so it is not
/// taken for slowness.
inline constexpr double kPaceReferenceFraction = 0.1;

/// The caller's memory of one running task's pace reference (one per task).
struct PaceReference {
  bool returning = false;      ///< the leg it belongs to
  double fraction = -1.0;      ///< share of the leg at the reference; negative: none yet
  double leg_elapsed_s = 0.0;  ///< seconds on the leg at the reference
};

/// Takes this report as the leg's reference when it is the first at or beyond
/// kPaceReferenceFraction (a new leg starts a new reference), then copies the reference
/// into `state`.
void apply_pace_reference(ProgressState& state, PaceReference& reference);

/// Share of the leg from `from` to `to` done at `pose`, 0..1: how much nearer the target the
/// robot is than the leg's start, against the straight-line length (what a service that
/// knows the stations but not the robot's path can measure). 0 when the stations have no
/// distinct coordinates.
double straight_line_fraction(const Point& from, const Point& to, const Point& pose);

/// The share of the current leg done at a progress report, as the service takes it: 0 at
/// the goal; the robot's own `leg_progress` when it reports one (clamped to 0..1); else
/// straight_line_fraction between the leg's stations of `route`.
double leg_fraction_of(const TaskProgress& progress, const RouteKey& route);

/// The inputs of the formula and of P(miss) at the goal, from the agent's GoalReached.
GoalState goal_state_of(const GoalReached& goal, double deadline_s);

/// The early warning's inputs from a progress report of a task with deadline `deadline_s`
/// on `route`; `goal_cet_s` is the CET of its GoalReached, negative when that has not come.
/// nullopt for a report that cannot be judged: the task is done, or a return-leg report
/// overtook its GoalReached (the return leg's start is unknown). The pace reference is not
/// applied (apply_pace_reference).
std::optional<ProgressState> progress_state_of(const TaskProgress& progress, const RouteKey& route,
                                               double deadline_s, double goal_cet_s);

/// Throws std::invalid_argument naming the field when malformed.
void validate_progress(const ProgressState& state);

/// P(miss) while the task runs: the remaining part of the current leg is extrapolated
/// from the history's mean leg time, blended, as the leg progresses past its reference,
/// with the robot's own pace since the reference; plus the whole return leg when still on
/// the way out.
MissRisk early_miss_probability(const ProgressState& state, const RouteStatistics& stats,
                                const ProbabilityConfig& config);

/// Settings of the automatic auxiliary mechanism.
struct AutoAuxiliaryConfig {
  std::size_t window = 20;          ///< recent judged tasks replayed; >= 1
  std::size_t enable_after_wrong = 3;  ///< wrong predictions (mechanism off) in the window
                                       ///< that turn it on; >= 1
  std::vector<AuxiliaryCriterion> candidates;  ///< criteria it may pick; none = latest 5, all
};

/// Throws std::invalid_argument naming the field when malformed.
void validate_auto_config(const AutoAuxiliaryConfig& config);

/// What one candidate would have said for a judged task.
struct CandidateVerdict {
  AuxiliaryCriterion criterion;  ///< CriterionKind::None is "mechanism off"
  bool correct = false;          ///< its verdict agreed with what happened
};

/// The automatic auxiliary mechanism (one per environment). Feed it, for every judged
/// task, whether the formula without the mechanism and with each candidate criterion
/// would have been right; ask it which criterion to use next.
class AutoAuxiliary {
 public:
  /// Throws std::invalid_argument when the config is malformed.
  explicit AutoAuxiliary(AutoAuxiliaryConfig config);

  /// Records one judged task; `verdicts` holds "off" (kind None) and each candidate.
  void observe(const std::vector<CandidateVerdict>& verdicts);
  /// The criterion to use now (kind None when the mechanism is off).
  const AuxiliaryCriterion& current() const { return current_; }
  /// True while the mechanism is on.
  bool enabled() const { return current_.kind != CriterionKind::None; }
  /// The candidates including "off", in the order their scores are kept.
  const std::vector<AuxiliaryCriterion>& options() const { return options_; }
  /// Correct replays of each option in the current window (same order as options()).
  std::vector<std::size_t> scores() const;

 private:
  void decide();

  AutoAuxiliaryConfig config_;
  std::vector<AuxiliaryCriterion> options_;  // [0] is "off"
  std::deque<std::vector<bool>> window_;     // per task: correct per option
  AuxiliaryCriterion current_;
};

}  // namespace punctual
