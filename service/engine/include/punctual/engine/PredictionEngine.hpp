#pragma once
/// The prediction service's logic: agent events in, predictions, outcomes and summaries
/// out, the histories in a HistoryStore.
///
/// - TaskStarted: validated; the route's statistics and auxiliary records (for the
///   environment's current criterion) are loaded into a per-route cache, and the task keeps
///   a snapshot of them (HistorySnapshot), stored with the task's row; a TaskAccepted with
///   the snapshot's mode, record count, PAT, TAT and expected total is published. With
///   HistoryRead::TaskStart (the default, paper III-A) the task's prediction, its P(miss)
///   and its early warnings are computed from that snapshot, also after a restart; with
///   HistoryRead::Goal from the cache at the goal, which records of tasks finished in the
///   meantime have refreshed.
/// - GoalReached: the prediction is computed from the snapshot or the cache alone (core predict(),
///   apply_majority_rule() and miss_probability_at_goal(); no store call), published, then
///   stored with the goal. Every prediction carries the paper's terms and its verdict
///   (`formula_verdict`), and P(miss) when the route has at least 2 records; `verdict` is
///   the configured predictor's (EngineConfig::predictor) and `predictor` says which one
///   decided it (the formula in LEARNING mode, or when P(miss) could not be computed).
/// - TaskProgress: with early warnings on, the running task's P(miss) (core
///   early_miss_probability(), from the cached statistics) is published as an
///   EarlyWarningMessage, at most once per EarlyWarningConfig::min_interval_s of robot time
///   per task. The share of the current leg done is taken from the pose: how much nearer
///   the leg's target the robot is than the leg's start, against the straight-line length
///   between the two stations (0 when the stations have no distinct coordinates). The
///   return leg starts at the goal's CET; a return-leg sample that overtook its
///   GoalReached is skipped.
/// - Automatic auxiliary mechanism (AuxiliaryMode::Auto): the cache holds the auxiliary
///   records of every candidate criterion, so at the goal the engine also computes what
///   "off" and each candidate would have predicted (with the configured predictor) and
///   keeps that with the task; at the finish of a judged task it tells the environment's
///   AutoAuxiliary which of them were right, and the environment's criterion follows
///   AutoAuxiliary::current() from the next goal on (each switch logged as
///   event=auxiliary_switch). A fleet manager's command switches the environment to manual
///   mode. The mechanism's window lives in memory: a restarted engine starts it off again.
/// - TaskFinished: booked (core book_outcome()), stored in one transaction, the cache of
///   the routes whose history changed is refreshed, the outcome and the environment's
///   summary are published. A finish of a task the store has as finished whose outcome this
///   engine has not published (it was restarted between the commit and the publication,
///   and the agent's writer replays the event) publishes the stored outcome again.
/// - A robot runs one task at a time, but its next TaskStarted may overtake the previous
///   task's TaskFinished (another topic, still being repaired). The previous task is then
///   not abandoned at once: both are in flight, and the previous one is abandoned
///   ("replaced", outcome END_ABANDONED) only once EngineConfig::replaced_grace_s has
///   passed on the robot's clock (the times its events carry) since the new task's start
///   and on the service's clock since the engine saw it, or when a later task of the robot
///   finishes (one writer's finishes arrive in order). expire_replaced() checks the
///   service's clock for robots that send nothing more.
///
/// Replays are harmless: an event already applied (same task, same content) is ignored,
/// a task is stored once, and a task gets at most one prediction. A new engine over the
/// same store resumes the tasks in flight (HistoryStore::open_tasks()) and publishes
/// their predictions again, unchanged, for late-joining readers. A resumed task that had
/// not reached its goal gets its GoalReached again with the robot's latest events, but on
/// another topic than its TaskFinished, which may come first: that finish waits
/// EngineConfig::resumed_goal_grace_s for the goal (predicted, then the finish booked with
/// it). The goal may also have been reached while no engine was listening: a finish whose
/// wait ran out is then booked without a prediction rather than rejected, so that its
/// history record is not lost.
///
/// Bad input (empty or over-long ids, NaN, infinite or negative numbers, deadline <= 0,
/// an event for an unknown task, a completed task finishing before its goal, a second
/// goal with other values) is rejected: one warning naming the task and the field, one
/// more in the environment's rejected_messages (environment kUnattributed when the
/// message names none that is known, see add_environment()), and the engine goes on. An event rejected only
/// for its order (its task not started yet, or finished before its goal) is also held;
/// should the missing event arrive after all, the held one is applied then.
///
/// Thread-safe: every entry point takes one mutex, so events may come from several
/// middleware threads. Store failures (StoreError) are logged and counted; the engine
/// keeps running and a redelivered event is applied again.

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <punctual/core/Messages.hpp>
#include <punctual/core/Predictors.hpp>
#include <punctual/core/Snapshot.hpp>
#include <punctual/engine/EngineConfig.hpp>
#include <punctual/engine/EngineMetrics.hpp>
#include <punctual/store/HistoryStore.hpp>

namespace spdlog {
class logger;
}

namespace punctual {

namespace engine_detail {
struct Ended;
class EndedTasks;
class HeldEvents;
struct InFlight;
class Log;
class OutputThrottle;
class RouteCache;
class TasksInFlight;
}  // namespace engine_detail

// kUnattributed (EngineMetrics.hpp): the environment id under which rejections that name no
// known environment are counted.

/// Running counts of the engine, for tests and logs.
struct EngineStats {
  std::uint64_t events = 0;        ///< every event and command received
  std::uint64_t started = 0;       ///< tasks accepted as new
  std::uint64_t predictions = 0;   ///< predictions published (resumed ones excluded)
  std::uint64_t finished = 0;      ///< tasks booked as ended
  std::uint64_t abandoned = 0;     ///< tasks abandoned (agent lost or replaced)
  std::uint64_t duplicates = 0;    ///< replayed events ignored
  std::uint64_t rejected = 0;      ///< bad or out-of-order input, all environments
  std::uint64_t recovered = 0;     ///< held events applied after their predecessor came
  std::uint64_t store_errors = 0;  ///< store calls that failed
  std::uint64_t cache_misses = 0;  ///< goals whose route was not cached (store was read)
  std::uint64_t resumed = 0;       ///< tasks taken over from the store at construction
  std::uint64_t early_warnings = 0;      ///< early warnings published
  std::uint64_t auxiliary_switches = 0;  ///< criterion changes by the automatic mechanism
  std::uint64_t republished = 0;  ///< stored outcomes published again for a replayed finish
};

/// The engine. See the file comment.
class PredictionEngine : public AgentEventSink {
 public:
  /// Validates `config` (std::invalid_argument naming the field), then resumes the tasks
  /// in flight from `store` and republishes their predictions.
  /// @param store the histories and tasks; must outlive the engine
  /// @param output where predictions, outcomes, summaries and replies go; must outlive it
  /// @param logger where to log; nullptr: spdlog's default logger
  /// @param metrics told of events, rejections, predictions and outcomes (EngineMetrics.hpp);
  ///        nullptr: none; must outlive the engine
  PredictionEngine(HistoryStore& store, ServiceOutputSink& output, EngineConfig config,
                   std::shared_ptr<spdlog::logger> logger = nullptr,
                   EngineMetrics* metrics = nullptr);
  ~PredictionEngine() override;
  PredictionEngine(const PredictionEngine&) = delete;
  PredictionEngine& operator=(const PredictionEngine&) = delete;

  /// A task started.
  void on_task_started(const TaskStarted& event) override;
  /// Progress of a running task (validated; progress of an unknown task is dropped, as it
  /// is best effort and may overtake its TaskStarted). With early warnings on, publishes
  /// the task's P(miss) (rate-limited, no store call).
  void on_progress(const TaskProgress& event) override;
  /// The robot reached its goal: predicts and publishes, without a store call.
  void on_goal_reached(const GoalReached& event) override;
  /// The task ended: books, stores, publishes the outcome and the summary.
  void on_task_finished(const TaskFinished& event) override;
  /// The robot's agent is gone (liveliness lost): its tasks in flight are abandoned.
  void on_agent_lost(const std::string& robot_id);
  /// Abandons the replaced tasks whose grace has run out (EngineConfig::replaced_grace_s)
  /// of robots that sent nothing since, and books the finishes of resumed tasks whose wait
  /// for their goal ran out (EngineConfig::resumed_goal_grace_s); call it about once a
  /// second.
  void expire_replaced();
  /// Turns the auxiliary mechanism on or off for an environment (cache refreshed); an
  /// environment in automatic mode switches to manual mode.
  void on_auxiliary_command(const AuxiliaryCommand& command);
  /// The store removed auxiliary records (a retention pass, HistoryStore::
  /// apply_auxiliary_retention()): the cached routes are read again, so that tasks started
  /// from now on (and goals, with history_read: goal) see only the records kept. Returns
  /// how many routes were read.
  std::size_t on_auxiliary_history_trimmed();
  /// An AuxiliaryCommand refused before it reached on_auxiliary_command() (commands are off:
  /// `reason`), from `sender`: counted as rejected (under its environment when known, else
  /// kUnattributed); a warning when `log` (the caller rate-limits per sender), else debug.
  void on_refused_command(const AuxiliaryCommand& command, const std::string& sender,
                          const std::string& reason, bool log);
  /// Replies with the route's statistics (count 0 when the route has no history). An empty
  /// route.obstacle_signature means a route without known obstacles.
  void on_estimate_request(const EstimateRequest& request);
  /// A received sample that the middleware could not turn into a message (e.g. an unknown
  /// enumerator): rejected and counted under kUnattributed.
  void on_undecodable(const std::string& reason);

  /// Publishes the summary of every environment seen so far (e.g. at start, for
  /// late-joining dashboards).
  void publish_summaries();
  /// Makes an environment known (e.g. one configured but not used yet): its rejections
  /// are counted under its id and publish_summaries() includes it, and its events are
  /// accepted as those of a configured environment. Until then, rejections
  /// naming an environment that no accepted task or command has used count under
  /// kUnattributed, so that malformed input cannot create environments.
  void add_environment(const std::string& environment);

  /// Running counts.
  EngineStats stats() const;
  /// Rejections counted for an environment (kUnattributed included).
  std::uint64_t rejected(const std::string& environment) const;
  /// The auxiliary setting in force for an environment (in automatic mode: the criterion
  /// the mechanism chose, `enabled` false while it is off).
  AuxiliarySetting auxiliary_setting(const std::string& environment) const;
  /// Tasks in flight (started, not ended).
  std::size_t tasks_in_flight() const;
  /// Tasks in flight per environment (environments without any omitted).
  std::map<std::string, std::size_t> tasks_in_flight_by_environment() const;
  /// Routes in the cache.
  std::size_t cached_routes() const;

 private:
  void resume();
  void start_locked(const TaskStarted& event);
  void goal_locked(const GoalReached& event);
  // Stores the goal and its prediction; a refusal or a store error is logged and counted.
  void record_goal_locked(const GoalReached& event, const Prediction& prediction);
  void finish_locked(const TaskFinished& event);
  void abandon_locked(const std::string& task_id, const char* why);
  /// Publishes again the outcome of a task the store has as finished (the engine that
  /// booked it may have stopped before publishing it).
  void republish_outcome_locked(const std::string& task_id);
  /// Robot-clock epoch seconds of an event `offset_s` after its task's start; nullopt when
  /// the task is not in flight for that robot or the offset is not a time.
  std::optional<double> robot_time_locked(const std::string& task_id, const std::string& robot_id,
                                          double offset_s) const;
  /// Notes robot-clock `now_s` (epoch seconds) for the robot and abandons its replaced
  /// tasks whose grace has run out on both clocks, but `except_id` (whose event shows it
  /// is still alive).
  void expire_replaced_locked(const std::string& robot_id, double now_s,
                              const std::string& except_id);
  /// Service-clock seconds now.
  double clock_now_s() const;
  /// Books the finishes that waited for their goal past EngineConfig::resumed_goal_grace_s.
  void expire_goal_waits_locked();
  /// Books the finish a task was waiting with for its goal (the goal came, or the wait is
  /// over); false when it had none.
  bool book_waiting_finish_locked(const std::string& task_id);

  /// What a task is predicted from at its goal (or judged from by the early warning): its
  /// start snapshot with HistoryRead::TaskStart, else the cache; nullptr when neither is
  /// loaded. `scratch` holds a snapshot made from the cache.
  const HistorySnapshot* history_for(const engine_detail::InFlight& task,
                                     HistorySnapshot& scratch) const;
  void publish_accepted_locked(const std::string& task_id, const engine_detail::InFlight& task);
  Prediction decide(const GoalState& state, const std::optional<RouteStatistics>& stats,
                    const std::optional<AuxiliaryCorrection>& correction,
                    CriterionKind criterion) const;
  void early_warning_locked(engine_detail::InFlight& task, const TaskProgress& event);
  void learn_auxiliary(const std::string& environment, const std::string& task_id,
                       const std::vector<std::pair<AuxiliaryCriterion, Verdict>>& replay,
                       bool deadline_met);

  /// The ended task as remembered, else as the store has it; nullopt when not ended.
  std::optional<engine_detail::Ended> ended_task(const std::string& task_id);
  /// Applies the events held for a task whose predecessor has now come.
  void replay_held(const std::string& task_id);

  /// True when events may name `environment` (configured, or unknown ones accepted).
  bool environment_allowed(const std::string& environment) const;
  /// Rejects `event` (once per reusing start) when it is not a replay of `earlier`, the
  /// task that has its id ("in flight" or "ended": `state`); false when it is a replay.
  bool reject_reused_locked(const TaskStarted& event, const TaskStarted& earlier,
                            const char* state);
  /// Logs and counts a rejected event; returns the summary it is counted in.
  std::string reject(const std::string& environment, RejectReason why, const char* kind,
                     const std::string& task_id, const std::string& field,
                     const std::string& reason);
  /// The environment as a metric label: itself when known, else kUnattributed.
  std::string label_locked(const std::string& environment) const;
  /// The environment of a task in flight or remembered as ended; empty when unknown.
  std::string environment_of_locked(const std::string& task_id) const;
  /// Logs one line for `count` rejections of a kind and field that were not logged.
  void log_suppressed(const std::string& key, std::uint64_t count, double window_s);
  /// Publishes the environment's summary, or (with `coalesce`, and one published less than
  /// EngineConfig::summary_min_interval_s ago) leaves it to the throttle's thread.
  void publish_summary_locked(const std::string& environment, bool coalesce = true);
  AuxiliarySetting setting_locked(const std::string& environment) const;

  HistoryStore& store_;
  ServiceOutputSink& output_;
  EngineConfig config_;
  std::unique_ptr<engine_detail::Log> log_;  ///< escapes every string it is given
  NoEngineMetrics no_metrics_;
  EngineMetrics* metrics_;  ///< the caller's, or no_metrics_

  mutable std::mutex mutex_;
  std::map<std::string, AutoAuxiliary> automatic_;  ///< environments in automatic mode
  EngineStats stats_;
  std::unique_ptr<engine_detail::RouteCache> cache_;
  std::unique_ptr<engine_detail::TasksInFlight> tasks_;
  std::unique_ptr<engine_detail::EndedTasks> ended_;
  std::unique_ptr<engine_detail::HeldEvents> held_;
  std::set<std::string> finishes_waiting_goal_;  ///< resumed tasks whose finish came first
  std::unique_ptr<engine_detail::EndedTasks> reused_;  ///< reusing starts already rejected
  std::map<std::string, std::uint64_t> rejected_;
  std::set<std::string> environments_;
  /// Last: destroyed (its thread joined) before what its thread uses.
  std::unique_ptr<engine_detail::OutputThrottle> throttle_;
};

}  // namespace punctual
