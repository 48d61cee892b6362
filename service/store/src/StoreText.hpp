#pragma once
/// Text forms the stores exchange with PostgreSQL: numbers (shortest exact round trip,
/// independent of the C locale), float8[] literals, microsecond times, the prediction as
/// JSON.

#include <cstdint>
#include <string>
#include <vector>

#include <punctual/core/Snapshot.hpp>
#include <punctual/core/Formula.hpp>
#include <punctual/core/Types.hpp>

namespace punctual::store_detail {

class JsonWriter;

/// Shortest text that reads back as the same double.
std::string format_double(double value);
/// Decimal text of an integer.
std::string format_int(std::int64_t value);
/// Parses a PostgreSQL float8 text; throws std::runtime_error on anything else.
double parse_double(const char* text);
/// Parses a PostgreSQL integer text; throws std::runtime_error on anything else.
std::int64_t parse_int(const char* text);

/// A float8[] literal of the positions: {x0,y0,x1,y1,...}.
std::string format_points(const std::vector<Point>& points);
/// Reads a literal written by format_points() (as PostgreSQL prints it back).
std::vector<Point> parse_points(const char* text);

/// Seconds since the epoch to whole microseconds (PostgreSQL's timestamptz resolution).
std::int64_t to_micros(double epoch_s);
/// Whole microseconds to seconds since the epoch.
double from_micros(std::int64_t micros);
/// The time as PostgreSQL keeps it: rounded to the microsecond.
double round_to_micros(double epoch_s);

/// The strings as a JSON array (["a","b"]).
std::string strings_to_json(const std::vector<std::string>& values);

/// Every term of the prediction as a JSON object.
std::string prediction_to_json(const Prediction& prediction);
/// prediction_to_json() written into `writer` as its next value.
void write_prediction(JsonWriter& writer, const Prediction& prediction);
/// Reads an object written by prediction_to_json(); throws std::runtime_error otherwise.
Prediction prediction_from_json(const std::string& json);
/// A task's history snapshot as a JSON object (the tasks.snapshot column).
std::string snapshot_to_json(const HistorySnapshot& snapshot);
/// snapshot_to_json() written into `writer` as its next value.
void write_snapshot(JsonWriter& writer, const HistorySnapshot& snapshot);
/// Reads an object written by snapshot_to_json(); throws std::runtime_error otherwise.
HistorySnapshot snapshot_from_json(const std::string& json);

}  // namespace punctual::store_detail
