#pragma once
/// Checks of YAML documents shared by the service configuration and the simulator's
/// scenarios.

#include <optional>
#include <string>

#include <yaml-cpp/yaml.h>

namespace punctual {

/// A key given twice in one mapping. yaml-cpp keeps both pairs and node[key] returns the
/// first, so an appended override would be silently ignored.
struct DuplicateKey {
  std::string path;      ///< "engine.held_events", "environments[1].auxiliary.latest_n"
  int first_line = 0;    ///< 1-based line of the first occurrence
  int second_line = 0;   ///< 1-based line of the repeated one
  /// "engine.held_events: duplicate key at lines 12 and 40 (the first would win)".
  std::string message() const;
};

/// The first key repeated in a mapping anywhere in `root` (depth first), nullopt when none.
std::optional<DuplicateKey> find_duplicate_key(const YAML::Node& root);

}  // namespace punctual
