#pragma once
/// The boundary between the service and its persistent state: the fleet's main and
/// auxiliary histories and the tasks table. Two implementations honour one contract
/// (tests/store/StoreContractTest.cpp): PgHistoryStore (PostgreSQL, libpq) and
/// MemoryHistoryStore (in memory, for fast experiments and tests).

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <punctual/core/Auxiliary.hpp>
#include <punctual/core/Matching.hpp>
#include <punctual/core/Messages.hpp>
#include <punctual/core/Outcome.hpp>
#include <punctual/core/Snapshot.hpp>
#include <punctual/core/Statistics.hpp>
#include <punctual/core/Types.hpp>

namespace punctual {

namespace store_detail {
struct JournalEntry;
struct BatchOutcome;
}  // namespace store_detail

/// A store failure: server unreachable, statement failed, schema newer than this binary.
class StoreError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Where a task is in its life, as the tasks table keeps it.
enum class TaskState : std::uint8_t { Started = 0, AtGoal = 1, Finished = 2, Abandoned = 3 };

/// "started" / "at_goal" / "finished" / "abandoned".
const char* to_string(TaskState state);
/// Parses a name produced by to_string(); throws std::invalid_argument otherwise.
TaskState parse_task_state(const std::string& name);

/// A task from start to outcome.
struct TaskRow {
  TaskStarted started;                     ///< as the agent announced it
  TaskState state = TaskState::Started;
  std::optional<GoalReached> goal;         ///< once at goal
  std::optional<Prediction> prediction;    ///< the prediction made at goal
  std::optional<TaskResult> result;        ///< once finished
  std::optional<bool> prediction_correct;  ///< once finished and judged
  /// The history the task is predicted from, as read at its start; nullopt when none was
  /// kept (the route could not be read then, or the row predates snapshots).
  std::optional<HistorySnapshot> snapshot;
};

/// A route of the main history and how many records it holds now.
struct RouteSummary {
  RouteKey route;            ///< stations of the route's first record, and its signature
  std::int64_t records = 0;  ///< main-history records kept for it
};

/// What finish_task_reporting() changed in the main history, so that a cache of route
/// statistics reads again only the routes whose records changed.
struct FinishReport {
  bool written = false;  ///< finish_task()'s answer: false when the task was finished already
  /// The stored routes whose main-history records changed, by the keys the store keeps for
  /// them (stations of their first record): the route the booked record joined and every
  /// route a capacity limit took a record from. Empty when the main history did not change.
  std::vector<RouteKey> changed_routes;
  /// True when the store cannot tell which routes changed: any route of the environment
  /// may have (changed_routes is then incomplete).
  bool every_route = false;
};

/// Everything a copy in memory needs to answer as the store does (WriteBehindStore).
struct StoreImage {
  std::vector<Environment> environments;  ///< every environment's settings
  /// Routes given a capacity of their own (set_route_capacity()), with it.
  std::vector<std::pair<RouteKey, std::int64_t>> route_capacities;
  std::vector<HistoryRecord> history;      ///< every main-history record, oldest first
  std::vector<AuxiliaryRecord> auxiliary;  ///< every auxiliary record, oldest first
  /// Every open task and the latest ended ones (as many as asked for), oldest first.
  std::vector<TaskRow> tasks;
  std::vector<EnvironmentSummary> summaries;  ///< one per environment
};

/// Bounds on the auxiliary history (schema/README.md, "Retention of the auxiliary
/// history"): what apply_auxiliary_retention() removes. Each bound is off when unset.
struct AuxiliaryRetention {
  /// Records whose started_at is before this are removed; seconds since the Unix epoch
  /// (UTC, the records' own clock); nullopt: no age bound.
  std::optional<double> cutoff_s;
  /// Of each trip (environment, home, goal) only the latest this many records are kept,
  /// by started_at then task id (the order of the index auxiliary_trip); 1..2^31-1; nullopt: no
  /// bound.
  std::optional<std::int64_t> max_per_trip;
  /// The environments whose records it applies to (a shard's own); empty: every one.
  std::vector<std::string> environments;
};

/// Throws std::invalid_argument naming the field ("max_per_trip", "cutoff_s",
/// "environments") when malformed.
void validate_auxiliary_retention(const AuxiliaryRetention& retention);

/// Persistent histories and tasks. Unknown environments are created on first use with
/// default settings (UTC, capacity 1000). Every write that belongs together is atomic.
/// Methods throw StoreError on failure and std::invalid_argument on malformed input.
class HistoryStore {
 public:
  virtual ~HistoryStore() = default;

  /// Creates or updates an environment (time zone, main-history capacity).
  virtual void put_environment(const Environment& environment) = 0;
  /// The environment's settings; nullopt when unknown.
  virtual std::optional<Environment> environment(const std::string& id) = 0;
  /// Sets the capacity of one route (records kept for it), or removes it with nullopt.
  virtual void set_route_capacity(const RouteKey& route, const MatchingRule& rule,
                                  std::optional<std::int64_t> capacity) = 0;

  /// Statistics over the route's main-history records; nullopt when there are none.
  virtual std::optional<RouteStatistics> route_statistics(const RouteKey& route,
                                                          const MatchingRule& rule) = 0;
  /// The route's main-history records, oldest first.
  virtual std::vector<HistoryRecord> route_records(const RouteKey& route,
                                                   const MatchingRule& rule) = 0;
  /// Main-history records of an environment, all routes.
  virtual std::int64_t history_size(const std::string& environment) = 0;
  /// The environment's routes (those that hold records now), in the order they were made.
  virtual std::vector<RouteSummary> routes(const std::string& environment) = 0;
  /// Auxiliary records of the route's home and goal (signature ignored) selected by
  /// `criterion`, newest first; the time window is evaluated in the environment's zone.
  /// CriterionKind::None returns nothing.
  virtual std::vector<AuxiliaryRecord> auxiliary_records(const RouteKey& route,
                                                         const MatchingRule& rule,
                                                         const AuxiliaryCriterion& criterion) = 0;

  /// Adds a main-history record; when the route's or the environment's capacity is
  /// reached the oldest record (route's, then environment's) is replaced.
  /// Returns false (and changes nothing) when the task id is already recorded.
  virtual bool add_history(const HistoryRecord& record, const MatchingRule& rule) = 0;
  /// Adds an auxiliary record; false when the task id is already recorded.
  virtual bool add_auxiliary(const AuxiliaryRecord& record, const MatchingRule& rule) = 0;
  /// Removes the auxiliary records beyond `retention`'s bounds, in one transaction; the
  /// main history and the tasks are not touched. Returns how many records it removed (a
  /// store that also caps each trip at insert adds those it dropped since its last call).
  /// Throws std::invalid_argument when `retention` is malformed.
  virtual std::int64_t apply_auxiliary_retention(const AuxiliaryRetention& retention) = 0;

  /// Records a started task with the history snapshot it will be predicted from; false
  /// (nothing written) when the task id is known already.
  virtual bool start_task(const TaskStarted& started,
                          const std::optional<HistorySnapshot>& snapshot) = 0;
  /// Records a started task without a snapshot.
  bool start_task(const TaskStarted& started) { return start_task(started, std::nullopt); }
  /// Records the goal and the prediction made there; false when the task is unknown or
  /// already past the goal.
  virtual bool record_goal(const GoalReached& goal, const Prediction& prediction) = 0;
  /// True when record_goal() is a local append that takes microseconds and survives the
  /// process (a journal, memory): the engine then stores a prediction before publishing it.
  /// False (a round trip to a database, seconds in an outage): it publishes first.
  virtual bool records_goals_locally() const { return false; }
  /// Ends a task in one transaction: its result and state, the main or auxiliary record
  /// that `booking` carries, and the prediction's correctness. False (nothing written)
  /// when the task is already finished; an unknown task is recorded as it ends.
  virtual bool finish_task(const TaskResult& result, const Bookkeeping& booking,
                           const MatchingRule& rule) = 0;
  /// finish_task(), also saying which routes' main history it changed. The default (for a
  /// store that cannot tell) calls history_size() before and after finish_task(): when the
  /// history grew by the booked record only that record's route changed, otherwise a
  /// capacity limit replaced a record of any route (every_route).
  virtual FinishReport finish_task_reporting(const TaskResult& result, const Bookkeeping& booking,
                                             const MatchingRule& rule);
  /// Marks a task whose agent died as abandoned; false when unknown or already ended.
  virtual bool abandon_task(const std::string& task_id) = 0;
  /// One task; nullopt when unknown.
  virtual std::optional<TaskRow> task(const std::string& task_id) = 0;
  /// Tasks started but not ended (for a restarted service), oldest first.
  virtual std::vector<TaskRow> open_tasks() = 0;
  /// Running figures of an environment from the tasks table (rejected_messages is 0: the
  /// service counts those).
  virtual EnvironmentSummary summary(const std::string& environment) = 0;
  /// Everything at once, for a copy in memory; `recent_ended`: how many of the latest ended
  /// tasks to include besides the open ones.
  virtual StoreImage image(std::size_t recent_ended) = 0;

  /// Applies write-behind journal entries (the store library's record of one write call
  /// each, see WriteBehindStore) in order, stopping after the first that the store cannot
  /// take for now (StoreError). A store may take several in one go (PgHistoryStore: one
  /// round trip, one transaction). Default: one call each.
  virtual std::vector<store_detail::BatchOutcome> apply_batch(
      const std::vector<store_detail::JournalEntry>& entries);
};

}  // namespace punctual
