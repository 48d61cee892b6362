#pragma once
/// Settings of the prediction engine, validated once at start.

#include <cstddef>
#include <map>
#include <string>

#include <punctual/core/Auxiliary.hpp>
#include <punctual/core/Formula.hpp>
#include <punctual/core/Matching.hpp>

namespace punctual {

/// The auxiliary mechanism's setting for one environment.
struct AuxiliarySetting {
  bool enabled = false;          ///< off unless a config or a command turns it on
  AuxiliaryCriterion criterion;  ///< which auxiliary records are consulted when enabled
};

/// Everything the engine needs besides its store and its output.
struct EngineConfig {
  PredictionConfig prediction;   ///< min_history, TMO policy
  MatchingRule matching;         ///< station tolerance
  /// Auxiliary setting per environment id; an environment not listed has the mechanism off.
  std::map<std::string, AuxiliarySetting> auxiliary;
  /// Longest accepted id or name, characters (mirrors the wire bound of the IDL).
  std::size_t max_string_length = 64;
  /// Ended task ids kept in memory to recognise replays without a store lookup.
  std::size_t remembered_tasks = 4096;
  /// Out-of-order events held in case their missing predecessor still arrives.
  std::size_t held_events = 256;
};

/// Throws std::invalid_argument naming the field ("engine.prediction.min_history") when
/// the config is malformed.
void validate_config(const EngineConfig& config);

/// Throws std::invalid_argument naming the field when an enabled setting has no usable
/// criterion. `field` prefixes the message (e.g. "auxiliary.warehouse-a").
void validate_setting(const AuxiliarySetting& setting, const std::string& field);

}  // namespace punctual
