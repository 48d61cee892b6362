#pragma once
/// A HistoryStore that answers from memory and writes behind, so that the service's event
/// path never waits for PostgreSQL and loses nothing while it is away:
///
/// - At construction the durable store's image() (histories, route capacities, open and
///   recent tasks, figures) is loaded into a MemoryHistoryStore; then the journal's entries
///   that the durable store had not confirmed are applied to that copy and queued again.
/// - Every write is applied to the copy at once, appended to the journal (one JSON line,
///   write(2) before the call returns: it survives a kill -9 of the service; fdatasync(2)
///   within `sync_interval`: it survives a crash of the machine), and queued.
/// - A writer thread hands the queue to the durable store in order, up to `batch_max`
///   entries at a time (HistoryStore::apply_batch), each an idempotent write (a replay is
///   harmless). While the durable store
///   fails (StoreError: PostgreSQL down, network gone), the entry is retried with backoff
///   from `retry_min` to `retry_max`; an entry the durable store refuses as malformed
///   (std::invalid_argument) is logged, counted as failed and written to `rejected.jsonl`
///   beside the journal, never silently dropped. Once everything is written, the mark of
///   what was written is saved (at most once a second, and when the store stops; a restart
///   replays only what follows it), and the journal is emptied when it holds
///   `compact_bytes`.
/// - The queue in memory holds at most `max_queued` entries; beyond that the journal on disk
///   is the queue (the writer reads it back once the memory queue is drained).
/// - Reads are answered by the copy; running figures (summary()) are the durable store's
///   at start plus what the copy has changed since.
///
/// One process per journal directory (an exclusive lock file); thread-safe.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include <punctual/store/HistoryStore.hpp>

namespace spdlog {
class logger;
}

namespace punctual {

/// Settings of WriteBehindStore.
struct WriteBehindConfig {
  std::string journal_dir;  ///< where journal.jsonl lives; created if missing; required
  /// Ended tasks kept in memory beside the open ones, so that replayed events of recently
  /// ended tasks are recognised without asking the durable store.
  std::size_t remembered_tasks = 20000;
  std::size_t max_queued = 200000;  ///< entries held in memory; beyond, the journal is the queue
  /// Most entries handed to the durable store at once (PgHistoryStore: one pipeline, one
  /// round trip, one transaction); 1 writes each entry on its own.
  std::size_t batch_max = 64;
  std::chrono::milliseconds sync_interval{10};  ///< most time between a write and its fdatasync
  std::chrono::milliseconds retry_min{100};     ///< first wait after a failed write
  std::chrono::milliseconds retry_max{2000};    ///< longest wait between attempts
  /// A journal larger than this while entries are still pending is rewritten with only
  /// those (so that a load that never lets the queue run dry keeps it bounded), bytes.
  std::uint64_t rewrite_bytes = 64ull << 20;
  /// Once every entry is written, the journal is emptied when it holds at least this many
  /// bytes (entries written already are skipped at a restart by the mark of what was
  /// written, so they may stay); 0 empties it at every drain. Emptying it waits for the
  /// file system with the engine's appends held, so it is done rarely, bytes.
  std::uint64_t compact_bytes = 1ull << 20;
  /// The copy in memory keeps at most this many auxiliary records per trip, dropping the
  /// oldest at each insert (MemoryHistoryStore::set_auxiliary_max_per_trip()); the durable
  /// store follows at each apply_auxiliary_retention(). nullopt: no cap; >= 1.
  std::optional<std::int64_t> auxiliary_max_per_trip;
};

/// Throws std::invalid_argument naming the field ("journal_dir", ...) when malformed.
void validate_config(const WriteBehindConfig& config);

/// Running figures of the write-behind path.
struct WriteBehindStats {
  std::uint64_t journaled = 0;   ///< entries appended to the journal since start
  std::uint64_t replayed = 0;    ///< entries of an earlier run taken from the journal at start
  std::uint64_t written = 0;     ///< entries the durable store has taken
  std::uint64_t retries = 0;     ///< failed attempts that will be retried
  std::uint64_t failed = 0;      ///< entries the durable store refused as malformed
  std::uint64_t pending = 0;     ///< entries not written yet
  std::uint64_t rewrites = 0;    ///< journal rewrites while entries were pending
  bool durable_up = true;        ///< the last attempt on the durable store succeeded
  std::uint64_t memory_tasks = 0;      ///< task rows in the copy (open + remembered ended)
  std::uint64_t memory_history = 0;    ///< main-history records in the copy
  std::uint64_t memory_auxiliary = 0;  ///< auxiliary records in the copy
};

/// See the file comment.
class WriteBehindStore final : public HistoryStore {
 public:
  /// Loads the durable store's image and the journal's unwritten tail, then starts the
  /// writer. Throws StoreError when the durable store cannot be read or the journal
  /// directory is unusable or locked by another process.
  /// @param durable written behind; used by the writer thread alone from then on; must
  ///        outlive this store
  /// @param rule the matching rule of the engine, for the copy in memory
  WriteBehindStore(HistoryStore& durable, const MatchingRule& rule, WriteBehindConfig config,
                   std::shared_ptr<spdlog::logger> logger = nullptr);
  /// The same, owning the durable store.
  WriteBehindStore(std::unique_ptr<HistoryStore> durable, const MatchingRule& rule,
                   WriteBehindConfig config, std::shared_ptr<spdlog::logger> logger = nullptr);
  /// Stops the writer (what is not written stays in the journal for the next start).
  ~WriteBehindStore() override;
  WriteBehindStore(const WriteBehindStore&) = delete;
  WriteBehindStore& operator=(const WriteBehindStore&) = delete;

  /// Waits until every queued entry is written or `timeout` passes; true when all are.
  bool flush(std::chrono::milliseconds timeout);
  /// Running figures.
  WriteBehindStats stats() const;
  /// Called on the writer thread with the time each entry the durable store took took
  /// (one successful attempt), e.g. for a latency histogram; must be quick. Empty: none.
  void set_write_observer(std::function<void(std::chrono::duration<double>)> observer);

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
  /// Applied to the copy at once (its answer, with what the copy's cap dropped since the
  /// last call), and journaled: the durable store applies the same bounds behind, in order
  /// with the writes before it.
  std::int64_t apply_auxiliary_retention(const AuxiliaryRetention& retention) override;
  using HistoryStore::start_task;
  bool start_task(const TaskStarted& started,
                  const std::optional<HistorySnapshot>& snapshot) override;
  bool record_goal(const GoalReached& goal, const Prediction& prediction) override;
  /// A goal is appended to the journal (a write(2), on disk when the process dies).
  bool records_goals_locally() const override { return true; }
  bool finish_task(const TaskResult& result, const Bookkeeping& booking,
                   const MatchingRule& rule) override;
  FinishReport finish_task_reporting(const TaskResult& result, const Bookkeeping& booking,
                                     const MatchingRule& rule) override;
  bool abandon_task(const std::string& task_id) override;
  std::optional<TaskRow> task(const std::string& task_id) override;
  std::vector<TaskRow> open_tasks() override;
  EnvironmentSummary summary(const std::string& environment) override;
  StoreImage image(std::size_t recent_ended) override;

 private:
  class Impl;
  std::unique_ptr<HistoryStore> owned_;  ///< the durable store when owned; outlives impl_
  std::unique_ptr<Impl> impl_;
};

}  // namespace punctual
