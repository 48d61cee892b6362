#pragma once
/// punctual-history inspect / export: what the store holds for an environment and its routes.

#include <cstddef>
#include <iosfwd>
#include <optional>
#include <string>

#include <punctual/core/Types.hpp>
#include <punctual/store/HistoryStore.hpp>

namespace punctual {

/// Which routes of an environment a command is about.
struct RouteQuery {
  std::string environment;          ///< environment id; must not be empty
  std::optional<Station> home;      ///< only routes from this home; nullopt: any
  std::optional<Station> goal;      ///< only routes to this goal; nullopt: any
  std::string obstacle_signature;   ///< only routes of this signature; empty: any
  double tolerance_m = 0.25;        ///< station matching by coordinates, metres; > 0
};

/// Parses a station as given on the command line: "NAME", "X,Y" (metres) or "NAME@X,Y".
/// Throws std::invalid_argument naming `field` for anything else.
Station parse_station_spec(const std::string& text, const char* field);

/// Prints the environment's settings, its task figures and its routes (each with its
/// statistics); with a home or a goal, also the latest `latest` records and auxiliary
/// records of each matching route. Throws std::invalid_argument when the environment is
/// not in the store.
void run_history_inspect(HistoryStore& store, const RouteQuery& query, std::size_t latest,
                         std::ostream& out);

/// What `punctual-history export` writes.
enum class ExportFormat { Csv, Jsonl };

/// Parses "csv" or "jsonl"; throws std::invalid_argument otherwise.
ExportFormat parse_export_format(const std::string& name);

/// Writes every main-history record (or, with `auxiliary`, every auxiliary record) of the
/// matching routes, oldest first, as CSV with a header or as JSON Lines. Returns the number
/// of records written. Throws std::invalid_argument when the environment is not in the store.
std::size_t run_history_export(HistoryStore& store, const RouteQuery& query, bool auxiliary,
                               ExportFormat format, std::ostream& out);

}  // namespace punctual
