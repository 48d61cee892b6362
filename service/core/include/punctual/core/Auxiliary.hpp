#pragma once
/// The auxiliary mechanism (paper IV): search criteria and the majority rule.
///
/// The store runs a criterion (latest N, all, time window) and returns the matching
/// auxiliary records; apply_majority_rule() turns them into a TAFO correction.
///
/// Majority rule, as decided here:
/// - Each record falls in one class by the sign of DifObstacles: MORE (> 0), SAME (= 0),
///   FEWER (< 0).
/// - The class with the most records wins. If SAME wins, the environment behaves as the
///   formula assumes and the correction is 0. If MORE or FEWER wins, the correction is the
///   mean DifTime of the records of that class (paper: 3 of the latest 4 found one more
///   obstacle, so TAFO += (7.2 + 8.6 + 8.4) / 3).
/// - Ties: when the largest count is shared by two or more classes the correction is 0
///   (no evidence that the environment changed in one direction); the result says TIE.
/// - Empty: no records, correction 0; the result says EMPTY.

#include <cstdint>
#include <string>
#include <vector>

#include <punctual/core/Types.hpp>

namespace punctual {

/// Which records of the auxiliary history are consulted.
enum class CriterionKind : std::uint8_t {
  None = 0,        ///< mechanism off
  LatestN = 1,     ///< the latest N executions of the route
  All = 2,         ///< every execution of the route
  TimeWindow = 3,  ///< executions started within a local time-of-day range (+ weekday/month)
};

/// A local time-of-day range, optionally restricted to weekdays and months.
/// start == end means the whole day. start > end wraps over midnight (e.g. 22:00-06:00).
struct TimeWindow {
  int start_minute = 0;          ///< minutes after local midnight, inclusive, 0..1439
  int end_minute = 0;            ///< minutes after local midnight, exclusive, 0..1439
  std::uint8_t weekday_mask = 0; ///< bit 0 = Monday ... bit 6 = Sunday; 0 = any weekday
  std::uint16_t month_mask = 0;  ///< bit 0 = January ... bit 11 = December; 0 = any month
};

/// A search criterion of the auxiliary mechanism.
struct AuxiliaryCriterion {
  CriterionKind kind = CriterionKind::None;
  int latest_n = 5;     ///< for LatestN; must be >= 1
  TimeWindow window;    ///< for TimeWindow
};

/// Local calendar fields of an instant in an environment's time zone.
struct LocalTime {
  int minute_of_day = 0;  ///< 0..1439
  int iso_weekday = 1;    ///< 1 = Monday ... 7 = Sunday
  int month = 1;          ///< 1..12
};

/// Local calendar fields of `epoch_s` in the IANA zone `time_zone` (system tz database).
/// Throws std::invalid_argument for an unknown zone.
LocalTime to_local_time(double epoch_s, const std::string& time_zone);

/// True when a record started at local time `t` is inside `window`.
bool in_window(const TimeWindow& window, const LocalTime& t);

/// Throws std::invalid_argument naming the field when the criterion is malformed.
void validate_criterion(const AuxiliaryCriterion& criterion);

/// Text name of a criterion kind: "none", "latest_n", "all", "time_window".
const char* to_string(CriterionKind kind);

/// Parses a name produced by to_string(); throws std::invalid_argument otherwise.
CriterionKind parse_criterion_kind(const std::string& name);

/// Which class won the majority rule.
enum class MajorityClass : std::uint8_t { Empty, Same, More, Fewer, Tie };

/// Text name of a majority class: "empty", "same", "more", "fewer", "tie".
const char* to_string(MajorityClass c);

/// What the auxiliary mechanism adds to TAFO.
struct AuxiliaryCorrection {
  double correction_s = 0.0;   ///< seconds added to TAFO
  MajorityClass winner = MajorityClass::Empty;
  std::size_t records = 0;     ///< records consulted
  std::size_t winning = 0;     ///< records in the winning class
};

/// The paper's majority rule over the records a criterion returned (see file comment).
AuxiliaryCorrection apply_majority_rule(const std::vector<AuxiliaryRecord>& records);

/// Applies a criterion to records in memory (the in-memory store and tests use this; the
/// PostgreSQL store does the same in SQL). `records` are the route's records; the result is
/// ordered newest first (ties by task id). Local time is computed in `time_zone`.
std::vector<AuxiliaryRecord> select_auxiliary(std::vector<AuxiliaryRecord> records,
                                              const AuxiliaryCriterion& criterion,
                                              const std::string& time_zone);

}  // namespace punctual
