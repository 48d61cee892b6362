#pragma once
/// punctual-history: seeds a demonstration history and prints predictions with every term.

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include <punctual/store/HistoryStore.hpp>

namespace punctual {

/// Options of `punctual-history demo`.
struct HistoryDemoOptions {
  std::string environment = "demo-lab";  ///< environment id to fill
  std::string time_zone = "Europe/Lisbon";  ///< the environment's zone
  int records_per_route = 200;           ///< main-history records generated per route; >= 1
  int min_history = 50;                  ///< records needed for PREDICTION mode; >= 1
  std::uint64_t seed = 1;                ///< random seed of the generated history
};

/// Fills `store` with a generated history of three routes (the paper's three static
/// configurations, Table III figures) plus auxiliary records, then prints predictions for
/// a set of situations at goal with every formula term to `out`.
/// Throws std::invalid_argument for bad options and StoreError for store failures.
void run_history_demo(HistoryStore& store, const HistoryDemoOptions& options, std::ostream& out);

/// Options of `punctual-history retention` for the auxiliary history.
struct AuxiliaryRetentionOptions {
  std::optional<int> days;                 ///< --auxiliary-days: records older are removed; >= 1
  std::optional<std::int64_t> max_per_trip;  ///< --auxiliary-max-per-trip: kept per trip; >= 1
  std::vector<std::string> environments;   ///< --auxiliary-environment: only these; empty: all
};

/// Applies the auxiliary history's retention once (HistoryStore::apply_auxiliary_retention)
/// with the cutoff `days` before `now_s` (seconds since the Unix epoch), and prints what it
/// removed to `out`; returns that count. Throws std::invalid_argument for bad options.
std::int64_t run_auxiliary_retention(HistoryStore& store, const AuxiliaryRetentionOptions& options,
                                     double now_s, std::ostream& out);

/// Prints the statistics of a route (by station names) to `out`; false when unknown.
bool print_route_statistics(HistoryStore& store, const RouteKey& route, std::ostream& out);

}  // namespace punctual
