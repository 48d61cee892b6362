#pragma once
/// Input checks shared by both HistoryStore implementations, so that they reject the same
/// input with the same std::invalid_argument message.

#include <cstdint>
#include <optional>
#include <string>

#include <punctual/store/HistoryStore.hpp>

namespace punctual::store_detail {

/// Throws when `id` is empty, naming `field`.
void require_id(const std::string& id, const char* field);
/// Environment id, IANA time zone (system tz database), capacity >= 1.
void validate_environment(const Environment& environment);
/// Environment id and both stations of a route query.
void validate_route_key(const RouteKey& route);
/// A route capacity, when given, is >= 1.
void validate_capacity(const std::optional<std::int64_t>& capacity);
/// Ids, route, finite non-negative times (PT <= TT), counts, obstacles, start time.
void validate_history_record(const HistoryRecord& record);
/// Ids, stations, finite start time and DifTime.
void validate_auxiliary_record(const AuxiliaryRecord& record);
/// Ids, route, obstacles, deadline > 0, start time.
void validate_started(const TaskStarted& started);
/// Id, finite non-negative CET, counts, avoidance times and velocity.
void validate_goal(const GoalReached& goal);
/// Every term finite.
void validate_prediction(const Prediction& prediction);
/// Finite statistics and corrections, a valid criterion when enabled.
void validate_snapshot(const HistorySnapshot& snapshot);
/// The result (core validate_result) and the records it books, which must carry its id.
void validate_booking(const TaskResult& result, const Bookkeeping& booking);
/// A cutoff within the epoch range, max_per_trip >= 1, non-empty environment ids.
void check_auxiliary_retention(const AuxiliaryRetention& retention);

}  // namespace punctual::store_detail
