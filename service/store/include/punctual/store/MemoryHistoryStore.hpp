#pragma once
/// The in-memory implementation of HistoryStore: the same contract as PgHistoryStore,
/// nothing persisted. For tests and fast experiments.

#include <cstdint>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include <punctual/store/HistoryStore.hpp>

namespace punctual {

/// HistoryStore in memory, built on the core's matching, statistics and auxiliary
/// selection. Thread-safe (one mutex). Times are kept to the microsecond, as in PostgreSQL.
class MemoryHistoryStore final : public HistoryStore {
 public:
  MemoryHistoryStore() = default;

  // HistoryStore, documented in HistoryStore.hpp.
  void put_environment(const Environment& environment) override;
  std::optional<Environment> environment(const std::string& id) override;
  void set_route_capacity(const RouteKey& route, const MatchingRule& rule,
                          std::optional<std::int64_t> capacity) override;
  std::optional<RouteStatistics> route_statistics(const RouteKey& route,
                                                  const MatchingRule& rule) override;
  std::vector<HistoryRecord> route_records(const RouteKey& route,
                                           const MatchingRule& rule) override;
  std::int64_t history_size(const std::string& environment) override;
  std::vector<RouteSummary> routes(const std::string& environment) override;
  std::vector<AuxiliaryRecord> auxiliary_records(const RouteKey& route, const MatchingRule& rule,
                                                 const AuxiliaryCriterion& criterion) override;
  bool add_history(const HistoryRecord& record, const MatchingRule& rule) override;
  bool add_auxiliary(const AuxiliaryRecord& record, const MatchingRule& rule) override;
  std::int64_t apply_auxiliary_retention(const AuxiliaryRetention& retention) override;
  using HistoryStore::start_task;
  bool start_task(const TaskStarted& started,
                  const std::optional<HistorySnapshot>& snapshot) override;
  bool record_goal(const GoalReached& goal, const Prediction& prediction) override;
  bool finish_task(const TaskResult& result, const Bookkeeping& booking,
                   const MatchingRule& rule) override;
  FinishReport finish_task_reporting(const TaskResult& result, const Bookkeeping& booking,
                                     const MatchingRule& rule) override;
  bool abandon_task(const std::string& task_id) override;
  /// Memory: a goal is recorded at once.
  bool records_goals_locally() const override { return true; }
  std::optional<TaskRow> task(const std::string& task_id) override;
  std::vector<TaskRow> open_tasks() override;
  EnvironmentSummary summary(const std::string& environment) override;
  StoreImage image(std::size_t recent_ended) override;

  /// Takes a task row as it is (e.g. from another store's image()); false when the task id
  /// is known already.
  bool import_task(const TaskRow& row);
  /// Forgets the oldest ended tasks beyond the latest `keep` (the histories stay).
  /// Returns how many were forgotten. Costs what it forgets, not what it keeps (the
  /// write-behind store calls it each time its queue runs dry).
  std::size_t forget_ended(std::size_t keep);

  /// Keeps at most `max_per_trip` auxiliary records of each trip from now on: each insert
  /// drops the trip's oldest beyond it (by started_at then task id), and the trips holding
  /// more lose theirs at once, so that memory stays bounded between retention passes.
  /// nullopt: no cap (the default). What it drops is counted in the next
  /// apply_auxiliary_retention()'s answer. Throws std::invalid_argument when < 1.
  void set_auxiliary_max_per_trip(std::optional<std::int64_t> max_per_trip);

  /// How much the store holds (what its memory grows with).
  struct Sizes {
    std::size_t tasks = 0;      ///< task rows, open and ended
    std::size_t history = 0;    ///< main-history records
    std::size_t auxiliary = 0;  ///< auxiliary records
  };
  /// Counts of what is held now.
  Sizes sizes() const;

 private:
  struct Route {
    RouteKey key;                         ///< stations of the route's first record
    std::optional<std::int64_t> capacity;
    std::set<std::int64_t> records;       ///< seq of its records
  };
  struct Trip {
    std::string environment;
    Station home;
    Station goal;
    std::vector<std::string> records;     ///< task ids of its auxiliary records
  };
  struct Stored {
    std::size_t route;                    ///< index into routes_
    HistoryRecord record;
  };
  struct EnvState {
    Environment settings;
    std::set<std::int64_t> records;       ///< seq of its main-history records
  };
  struct TaskEntry {
    std::int64_t seq = 0;
    TaskRow row;
  };

  EnvState& ensure_environment(const std::string& id);
  std::size_t find_or_add_route(const RouteKey& key, const MatchingRule& rule);
  std::vector<std::size_t> matching_routes(const RouteKey& key, const MatchingRule& rule) const;
  // `changed`, when given, collects the indices of the routes whose records changed.
  bool add_history_locked(const HistoryRecord& record, const MatchingRule& rule,
                          std::set<std::size_t>* changed = nullptr);
  bool add_auxiliary_locked(const AuxiliaryRecord& record, const MatchingRule& rule);
  // Removes the trip's records before `cutoff_s` and beyond the latest `keep`; how many.
  std::int64_t trim_trip(Trip& trip, std::optional<double> cutoff_s,
                         std::optional<std::int64_t> keep);
  void erase_record(std::int64_t seq, std::set<std::size_t>* changed = nullptr);
  void trim_route(std::size_t route, std::set<std::size_t>* changed = nullptr);
  void trim_environment(EnvState& env, std::set<std::size_t>* changed = nullptr);
  HistoryRecord as_stored(const Stored& stored) const;
  // Files a task that has just ended (or was imported ended) in ended_.
  void note_ended(std::map<std::string, TaskEntry>::iterator task);

  mutable std::mutex mutex_;
  std::map<std::string, EnvState> environments_;
  std::vector<Route> routes_;
  std::vector<Trip> trips_;
  std::map<std::int64_t, Stored> history_;        ///< by seq (insertion order)
  std::map<std::string, std::int64_t> history_ids_;  ///< task id -> seq
  std::map<std::string, std::pair<std::size_t, AuxiliaryRecord>> auxiliary_;  ///< by task id
  std::map<std::string, TaskEntry> tasks_;
  /// The ended tasks of tasks_ by seq, oldest first (what forget_ended() takes).
  std::map<std::int64_t, std::map<std::string, TaskEntry>::iterator> ended_;
  std::int64_t next_seq_ = 1;
  std::optional<std::int64_t> auxiliary_cap_;  ///< set_auxiliary_max_per_trip()
  std::int64_t auxiliary_capped_ = 0;  ///< records the cap dropped since the last retention
};

}  // namespace punctual
