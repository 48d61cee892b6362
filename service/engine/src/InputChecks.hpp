#pragma once
// Checks of incoming events, one per message type. Each returns the first problem found:
// the field (as named in Messages.hpp, dotted for nested fields) and why. Numbers must be
// plausible as well as finite (core Plausibility.hpp, engine.plausibility).

#include <cstddef>
#include <optional>
#include <string>

#include <punctual/core/Messages.hpp>
#include <punctual/core/Plausibility.hpp>

namespace punctual::engine_detail {

struct Problem {
  std::string field;
  std::string reason;
};

std::optional<Problem> check(const TaskStarted& event, std::size_t max_length,
                             const PlausibilityBounds& bounds);
std::optional<Problem> check(const TaskProgress& event, std::size_t max_length,
                             const PlausibilityBounds& bounds);
std::optional<Problem> check(const GoalReached& event, std::size_t max_length,
                             const PlausibilityBounds& bounds);
std::optional<Problem> check(const TaskFinished& event, std::size_t max_length,
                             const PlausibilityBounds& bounds);
std::optional<Problem> check(const AuxiliaryCommand& command, std::size_t max_length);
std::optional<Problem> check(const EstimateRequest& request, std::size_t max_length,
                             const PlausibilityBounds& bounds);

// True when `name` is usable as an id: non-empty and not longer than max_length.
bool usable_id(const std::string& name, std::size_t max_length);

// Text of a route for log lines and cache keys: exact, so two keys are equal only for
// the same route as given.
std::string route_key(const RouteKey& route);

}  // namespace punctual::engine_detail
