#pragma once
/// Settings of the prediction engine, validated once at start.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>

#include <punctual/core/Auxiliary.hpp>
#include <punctual/core/Formula.hpp>
#include <punctual/core/Matching.hpp>
#include <punctual/core/Messages.hpp>
#include <punctual/core/Plausibility.hpp>
#include <punctual/core/Predictors.hpp>

namespace punctual {

/// Who decides an environment's auxiliary criterion.
enum class AuxiliaryMode : std::uint8_t {
  Manual = 0,  ///< the configuration and the fleet manager's commands
  Auto = 1,    ///< the automatic mechanism (core AutoAuxiliary), from judged outcomes
};

/// "manual" / "auto".
const char* to_string(AuxiliaryMode mode);
/// Parses a name produced by to_string(); throws std::invalid_argument otherwise.
AuxiliaryMode parse_auxiliary_mode(const std::string& name);

/// When a task's history is read (paper III-A: "when the robot receives the indication of a
/// new task, before it starts moving").
enum class HistoryRead : std::uint8_t {
  TaskStart = 0,  ///< the paper's: each task keeps the snapshot it was started with
  Goal = 1,       ///< fresher: records of tasks that finished while it ran count too
};

/// "task_start" / "goal".
const char* to_string(HistoryRead read);
/// Parses a name produced by to_string(); throws std::invalid_argument otherwise.
HistoryRead parse_history_read(const std::string& name);

/// The auxiliary mechanism's setting for one environment.
struct AuxiliarySetting {
  bool enabled = false;          ///< off unless a config or a command turns it on
  AuxiliaryCriterion criterion;  ///< which auxiliary records are consulted when enabled
  /// Manual: `enabled` and `criterion` are as configured or commanded. Auto: they start off
  /// and follow AutoAuxiliary::current(); a command switches the environment to Manual.
  AuxiliaryMode mode = AuxiliaryMode::Manual;
  /// For AuxiliaryMode::Auto: window, wrong predictions that turn it on, candidates.
  AutoAuxiliaryConfig automatic;
};

/// The early warning on TaskProgress (core early_miss_probability()).
struct EarlyWarningConfig {
  bool enabled = false;          ///< publish EarlyWarningMessage while tasks run
  /// `warning` is true when P(miss) >= this; in (0, 1). Above the verdict's 0.5: a warning
  /// before the goal is acted on long before the deadline, so it asks for more confidence.
  double risk_threshold = 0.7;
  /// Least robot-clock time between two warnings of one task, seconds; >= 0.
  double min_interval_s = 1.0;
};

/// Longest id or name the wire accepts (checked by the DDS converters; idl/README.md,
/// "Wire limits"), characters.
inline constexpr std::size_t kWireStringBound = kWireMaxIdLength;

/// Everything the engine needs besides its store and its output.
struct EngineConfig {
  PredictionConfig prediction;   ///< min_history, TMO policy
  /// When the route statistics and auxiliary records of a task are read.
  HistoryRead history_read = HistoryRead::TaskStart;
  MatchingRule matching;         ///< station tolerance
  /// Which predictor decides a prediction's `verdict`. The paper's formula (the default)
  /// is computed and published in every case (`formula_verdict` and every term).
  PredictorKind predictor = PredictorKind::PaperFormula;
  /// Settings of P(miss), used by the probability predictor and the early warning; P(miss)
  /// is published with every prediction whose route has at least 2 records.
  ProbabilityConfig probability;
  /// Early warnings while tasks run.
  EarlyWarningConfig early_warning;
  /// Auxiliary setting per environment id; an environment not listed has the mechanism off.
  std::map<std::string, AuxiliarySetting> auxiliary;
  /// The store's cap on auxiliary records per trip (store.auxiliary_max_per_trip); a command
  /// asking for a latest N criterion with N above it is refused (it would see only the
  /// cap's records). nullopt: no cap.
  std::optional<std::int64_t> auxiliary_max_per_trip;
  /// Physical bounds of reported times (s), coordinates (m), speeds (m/s) and obstacle
  /// counts; a finite value beyond them is rejected at the wire like a NaN.
  PlausibilityBounds plausibility;
  /// Longest accepted id or name, characters; at most kWireStringBound.
  std::size_t max_string_length = 64;
  /// Ids of the configured environments. A TaskStarted or AuxiliaryCommand naming another
  /// is refused (logged, counted under kUnattributed), so that a typo never creates an
  /// environment, unless accept_unknown_environments.
  std::set<std::string> environments;
  /// YAML "engine.accept_unknown_environments": true accepts events of environments that
  /// are not configured (each is created on first use).
  bool accept_unknown_environments = false;
  /// The environments this engine's instance owns (dds.environments: a shard); empty: all.
  /// At start it resumes only their tasks in flight, so that instances sharing one store
  /// never take over each other's tasks.
  std::set<std::string> owned_environments;
  /// Ended task ids kept in memory to recognise replays without a store lookup.
  std::size_t remembered_tasks = 4096;
  /// Out-of-order events held in case their missing predecessor still arrives.
  std::size_t held_events = 256;
  /// Seconds a task still waits for its finish once a later TaskStarted of the same robot
  /// came (the finish may be repaired on its topic while the start overtook it); finite,
  /// >= 0; 0 abandons the earlier task at once. The wait is over when this much has passed
  /// on both clocks: the robot's (the times its events carry: starts, progress, goals,
  /// finishes) and the service's own (clock_s), since a robot's clock can run far ahead of
  /// the wire (events replayed from a file, a burst after a reconnect). The robot's later
  /// task finishing ends the wait too (one writer's samples arrive in order, so that finish
  /// is lost).
  double replaced_grace_s = 5.0;
  /// Seconds of the service's clock a completed TaskFinished of a resumed task that has no
  /// goal yet waits for that task's GoalReached: a restarted service receives each robot's
  /// latest events again, on separate topics, so the finish can come first. The goal
  /// arriving within the wait is predicted and the finish booked with that prediction; else
  /// the task is booked without one (its goal was reached while no service listened).
  /// Finite, >= 0; 0 books such a finish at once.
  double resumed_goal_grace_s = 5.0;
  /// The service's monotonic clock, seconds (steady_clock by default; tests set their own).
  std::function<double()> clock_s;
  /// A hot standby that took over: the prediction the previous leader published for a task,
  /// if it did (empty function: none). The fleet acted on that one, so the engine keeps it
  /// for the task rather than its own, which may rest on fewer records (the old leader's
  /// last writes may not have reached the store), and books a task whose goal it never
  /// received (acknowledged to the old leader) with it.
  std::function<std::optional<PredictionMessage>(const std::string& task_id)> leader_prediction;
  /// Seconds between two summaries of one environment at the most (a flood of events is
  /// summarised a few times a second, and once more when it ends, with exact counts);
  /// finite, >= 0; 0 publishes a summary after every event that changes one.
  double summary_min_interval_s = 0.25;
  /// Warning lines per second for rejections of one kind and field at the most; the others
  /// are counted and reported in one line per second ("event=rejected_suppressed"); >= 1.
  std::size_t rejection_log_per_s = 10;
};

/// Throws std::invalid_argument naming the field ("engine.prediction.min_history") when
/// the config is malformed.
void validate_config(const EngineConfig& config);

/// Throws std::invalid_argument naming the field when an enabled setting has no usable
/// criterion, or an automatic one a malformed config. `field` prefixes the message (e.g.
/// "auxiliary.warehouse-a").
void validate_setting(const AuxiliarySetting& setting, const std::string& field);

/// Throws std::invalid_argument naming the field ("early_warning.risk_threshold", after
/// `prefix`) when malformed.
void validate_early_warning(const EarlyWarningConfig& config, const std::string& prefix = "");

}  // namespace punctual
