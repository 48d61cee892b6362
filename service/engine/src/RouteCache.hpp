#pragma once
// The engine's per-route cache: each route with a task in flight, its statistics and
// auxiliary corrections as the store has them now, so that the goal path needs no store
// call. Entries are shared by the tasks of a route (acquire/release) and refreshed when a
// booking changes the route's history or a command changes the environment's criterion.

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>

#include <punctual/core/Matching.hpp>
#include <punctual/core/Outcome.hpp>
#include <punctual/core/Predictors.hpp>
#include <punctual/core/Snapshot.hpp>
#include <punctual/engine/EngineConfig.hpp>
#include <punctual/store/HistoryStore.hpp>


namespace punctual::engine_detail {

class Log;

/// One cached route.
struct CacheEntry {
  RouteKey route;
  /// The route's statistics and auxiliary corrections as the store has them now
  /// (automatic mode: one correction per candidate, in option_corrections).
  HistorySnapshot current;
  AuxiliarySetting setting;  ///< what `current`'s corrections were selected with
  std::size_t users = 0;     ///< tasks in flight on this route
  bool loaded = false;       ///< false after a failed store read: read again at goal
};

/// The cache. Not thread-safe: the engine's mutex guards it.
class RouteCache {
 public:
  /// @param settings the environments' auxiliary settings (the engine's config); read on
  ///        each fill, must outlive the cache
  /// @param automatic the environments in automatic mode; must outlive the cache
  /// @param store_errors counter incremented on each failed store call
  RouteCache(HistoryStore& store, const MatchingRule& matching,
             const std::map<std::string, AuxiliarySetting>& settings,
             const std::map<std::string, AutoAuxiliary>& automatic,
             std::uint64_t& store_errors, Log& log);

  /// Takes a use of the route's entry, reading it from the store when new or not loaded
  /// (a failed read is logged and counted; the entry stays unloaded). Returns its key.
  std::string acquire(const RouteKey& route);
  /// Gives back a use taken by acquire(); the last one removes the entry.
  void release(const std::string& key);
  /// The environment's history for the route now (the criterion in force); nullopt when
  /// the entry is absent or not loaded.
  std::optional<HistorySnapshot> snapshot(const std::string& key) const;
  /// For a goal whose history is not loaded: reads the route again (acquiring it under
  /// `key` when it is not cached any more) and returns what the store holds now, or an
  /// empty history when it still cannot be read. `task_id` names the task in log lines.
  HistorySnapshot reload(std::string& key, const RouteKey& route, const std::string& task_id);
  /// After a booking in `environment`: reads again the statistics of the cached routes
  /// that match a route the store reports changed (every route of the environment when it
  /// cannot tell), and the auxiliary corrections the new record counts in.
  void refresh_after_booking(const std::string& environment, const Bookkeeping& booking,
                             const FinishReport& report);
  /// Reads again every route of `environment` (its criterion changed); returns how many
  /// were read.
  std::size_t refill(const std::string& environment);
  /// Reads again every cached route (the store removed records: a retention pass); returns
  /// how many were read.
  std::size_t refill_all();
  /// The auxiliary setting in force for an environment (the default: off).
  AuxiliarySetting setting(const std::string& environment) const;
  /// Routes in the cache.
  std::size_t size() const { return entries_.size(); }

 private:
  void fill(CacheEntry& entry);
  void load_auxiliary(CacheEntry& entry);
  HistorySnapshot snapshot_now(const CacheEntry& entry) const;

  HistoryStore& store_;
  const MatchingRule& matching_;
  const std::map<std::string, AuxiliarySetting>& settings_;
  const std::map<std::string, AutoAuxiliary>& automatic_;
  std::uint64_t& store_errors_;
  Log& log_;
  std::map<std::string, CacheEntry> entries_;
};

}  // namespace punctual::engine_detail
