#pragma once
/// The write-behind journal: one line of JSON per store write, appended before the write
/// is handed to the durable store, so that what the service applied survives a kill -9 of
/// the service and an outage of PostgreSQL. Every write it carries is idempotent in both
/// stores, so replaying an entry that already reached the durable store is harmless.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <punctual/store/HistoryStore.hpp>

namespace punctual::store_detail {

/// Which HistoryStore write an entry is.
enum class JournalOp : std::uint8_t {
  PutEnvironment = 0,
  SetRouteCapacity = 1,
  AddHistory = 2,
  AddAuxiliary = 3,
  StartTask = 4,
  RecordGoal = 5,
  FinishTask = 6,
  AbandonTask = 7,
  AuxiliaryRetention = 8,
};

/// One store write with its arguments (only those of `op` are meaningful).
struct JournalEntry {
  std::uint64_t seq = 0;  ///< position in the journal, from 1, never reused
  JournalOp op = JournalOp::PutEnvironment;
  Environment environment;               ///< PutEnvironment
  RouteKey route;                        ///< SetRouteCapacity
  std::optional<std::int64_t> capacity;  ///< SetRouteCapacity
  MatchingRule rule;                     ///< SetRouteCapacity, AddHistory, AddAuxiliary, FinishTask
  HistoryRecord history;                 ///< AddHistory
  AuxiliaryRecord auxiliary;             ///< AddAuxiliary
  TaskStarted started;                   ///< StartTask
  std::optional<HistorySnapshot> snapshot;  ///< StartTask
  GoalReached goal;                      ///< RecordGoal
  Prediction prediction;                 ///< RecordGoal
  TaskResult result;                     ///< FinishTask
  Bookkeeping booking;                   ///< FinishTask
  std::string task_id;                   ///< AbandonTask
  AuxiliaryRetention retention;          ///< AuxiliaryRetention
};

/// "start_task", "finish_task", ... for log lines.
const char* to_string(JournalOp op);

/// The entry as one line of JSON (no newline). NaN doubles are written as null.
std::string encode(const JournalEntry& entry);
/// Reads a line written by encode(); throws std::runtime_error when it is not one.
JournalEntry decode(const std::string& line);

/// The task an entry belongs to; empty for environment and route settings.
std::string task_of(const JournalEntry& entry);

/// Applies the entry to `store`; returns what the store's call returned (true for the
/// calls that return nothing). Throws what the store throws.
/// `report`, when given, receives what a FinishTask entry changed in the main history.
bool apply(HistoryStore& store, const JournalEntry& entry, FinishReport* report = nullptr);

/// What became of one entry handed to HistoryStore::apply_batch().
struct BatchOutcome {
  enum class Kind {
    Written,      ///< the store has it (or had it: a replay)
    Refused,      ///< malformed (std::invalid_argument); will never be taken
    Unavailable,  ///< not taken for now (StoreError); neither it nor the rest were
  };
  Kind kind = Kind::Written;
  std::string error;  ///< why, for Refused and Unavailable
};

/// The outcome of one call of apply(): Written, or what the exception says.
BatchOutcome apply_one(HistoryStore& store, const JournalEntry& entry);

}  // namespace punctual::store_detail
