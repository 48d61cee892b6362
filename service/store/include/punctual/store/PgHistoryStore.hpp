#pragma once
/// The PostgreSQL implementation of HistoryStore (libpq, one connection).

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include <punctual/store/HistoryStore.hpp>

namespace punctual {

/// How PgHistoryStore reaches its database.
struct PgStoreConfig {
  /// libpq connection string ("host=... dbname=..." or a postgresql:// URI); empty means
  /// libpq's defaults and PG* environment variables (PGHOST, PGPORT, PGDATABASE, ...).
  std::string conninfo;
  int connect_timeout_s = 5;                ///< seconds to wait for the server; >= 1
  std::string application_name = "punctual";  ///< shown in pg_stat_activity
};

/// Throws std::invalid_argument naming the field when the config is malformed.
void validate_config(const PgStoreConfig& config);

/// What PgHistoryStore::apply_task_retention() did.
struct TaskRetention {
  int partitions_made = 0;          ///< daily partitions made (today's and those ahead)
  int partitions_removed = 0;       ///< daily partitions dropped (or detached)
  std::int64_t tasks_removed = 0;   ///< task rows removed, in all
  std::int64_t open_removed = 0;    ///< of those, tasks still open (never ended)
};

/// HistoryStore on PostgreSQL. Connects and applies the embedded migrations (schema/) in
/// the constructor; every statement is prepared once per connection and takes its values
/// as parameters. Thread-safe: calls are serialised on the one connection. When the
/// connection breaks, a call resets it, prepares its statements again and retries once.
/// Times are kept to the microsecond.
class PgHistoryStore final : public HistoryStore {
 public:
  /// Connects and migrates; throws StoreError when the server is unreachable, a migration
  /// fails, or the database's schema is newer than this binary's.
  explicit PgHistoryStore(const PgStoreConfig& config);
  ~PgHistoryStore() override;
  PgHistoryStore(const PgHistoryStore&) = delete;
  PgHistoryStore& operator=(const PgHistoryStore&) = delete;

  /// The highest schema version this binary knows (its last embedded migration).
  static int known_schema_version();
  /// Times the connection was found broken and re-established since construction.
  std::uint64_t reconnect_count() const;
  /// Keeps the tasks table to its last `retention_days` days (schema/README.md,
  /// "Retention"): makes the daily partitions (UTC) of today and the `ahead_days` days
  /// after, drops each partition recorded wholly before now - retention_days (with
  /// `detach`, detaches it instead and leaves it as a table of its own, to archive) and
  /// deletes the older rows of the default partition, in one transaction. The main and
  /// auxiliary histories are not touched. Throws std::invalid_argument when retention_days
  /// < 1 or ahead_days < 0, StoreError on failure.
  TaskRetention apply_task_retention(int retention_days, bool detach = false,
                                     int ahead_days = 2);
  /// Statements sent to the server since construction (each one round trip; BEGIN and
  /// COMMIT count), for benchmarks.
  std::uint64_t statement_count() const;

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
  /// One call of punctual_auxiliary_retention() (schema/005_auxiliary_retention.sql).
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
  std::optional<TaskRow> task(const std::string& task_id) override;
  std::vector<TaskRow> open_tasks() override;
  EnvironmentSummary summary(const std::string& environment) override;
  StoreImage image(std::size_t recent_ended) override;
  /// The task writes and records of a run of entries go in one pipeline (libpq pipeline
  /// mode: one round trip, one transaction, all or nothing); environment and route
  /// settings one call each. When a pipeline fails, its entries are tried one by one, so
  /// that the outcome tells which entry the database did not take.
  std::vector<store_detail::BatchOutcome> apply_batch(
      const std::vector<store_detail::JournalEntry>& entries) override;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

/// Whether the PostgreSQL server answers, for a health check: one connection of its own
/// (opened on the first check), a `SELECT 1` per check, a new connection after a failure.
/// Thread-safe (checks are serialised).
class PgProbe {
 public:
  /// Does not connect yet. @param config as for PgHistoryStore (validated by the caller)
  explicit PgProbe(PgStoreConfig config);
  ~PgProbe();
  PgProbe(const PgProbe&) = delete;
  PgProbe& operator=(const PgProbe&) = delete;

  /// nullopt when the server answered; else libpq's reason on one line. Blocks at most
  /// about config.connect_timeout_s when the server does not answer at all.
  std::optional<std::string> check();

 private:
  struct Connection;
  PgStoreConfig config_;
  std::mutex mutex_;
  std::unique_ptr<Connection> connection_;
};

}  // namespace punctual
