#pragma once
/// Which history records belong to a task's route.
///
/// Rule, symmetric in the two stations: when both have a name, they match when the names
/// are equal (coordinates are then not compared: a named station may be re-surveyed).
/// Otherwise (a name on one side at most) they match when both have coordinates and lie
/// within `tolerance_m` (Euclidean) of each other; a station given by name only
/// (Station::has_position false) therefore never matches by coordinates, so it matches
/// only a station of the same name. Environment and known-obstacle signature must be equal. The auxiliary history matches on
/// environment, home and goal only (paper IV), not on the signature.

#include <string>
#include <vector>

#include <punctual/core/Types.hpp>

namespace punctual {

/// How stations are compared.
struct MatchingRule {
  double tolerance_m = 0.25;  ///< metres; a real robot never stops on the same millimetre
};

/// True when `candidate` (from the history) is the station `query` (from a task) under `rule`.
bool station_matches(const Station& query, const Station& candidate, const MatchingRule& rule);

/// True when a history record's route is the task's route: environment, signature, home, goal.
bool route_matches(const RouteKey& query, const RouteKey& candidate, const MatchingRule& rule);

/// True when an auxiliary record belongs to the task's home and goal in the environment.
bool auxiliary_matches(const RouteKey& query, const AuxiliaryRecord& candidate,
                       const MatchingRule& rule);

/// Signature of an arrangement of known obstacles: positions rounded to `quantum_m`,
/// sorted, hashed (FNV-1a 64) and printed as 16 hex digits. Order-independent.
/// @param quantum_m rounding step in metres; must be > 0
std::string obstacle_signature(std::vector<Point> obstacles, double quantum_m = 0.05);

/// Throws std::invalid_argument naming `field` when a station with coordinates has one
/// that is not finite, or a station without coordinates has no name.
void validate_station(const Station& station, const char* field);

/// Throws std::invalid_argument when the rule's tolerance is not finite and > 0.
void validate_rule(const MatchingRule& rule);

}  // namespace punctual
