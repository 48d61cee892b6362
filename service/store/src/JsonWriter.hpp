#pragma once
// A JSON text written in one pass into one string: what the journal and the store's JSON
// columns are written with. A tree of nlohmann::json objects took 50-100 us an entry on the
// goal path (its maps, and a prediction parsed back in to be embedded); this writes the
// same values (read back with nlohmann::json) in a few microseconds. Non-finite numbers are
// written as null, as nlohmann::json writes them; a string that is not UTF-8 is refused, as
// nlohmann::json refuses it.

#include <charconv>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace punctual::store_detail {

/// Writes one JSON value (objects and arrays nested); keys in the order given.
class JsonWriter {
 public:
  /// Starts an object (as a value: after key(), in an array, or at the top).
  JsonWriter& begin_object();
  /// Ends the innermost object.
  JsonWriter& end_object();
  /// Starts an array.
  JsonWriter& begin_array();
  /// Ends the innermost array.
  JsonWriter& end_array();
  /// The key of the next value in the innermost object (written as given: a plain name).
  JsonWriter& key(std::string_view name);

  /// A string value; throws std::invalid_argument when it is not UTF-8.
  JsonWriter& value(std::string_view text);
  /// A string value.
  JsonWriter& value(const char* text) { return value(std::string_view(text)); }
  /// A string value.
  JsonWriter& value(const std::string& text) { return value(std::string_view(text)); }
  /// A number: the shortest text that reads back as the same double (a whole one with
  /// ".0"); null when not finite.
  JsonWriter& value(double number);
  /// true or false.
  JsonWriter& value(bool flag);
  /// An integer.
  template <typename Int, std::enable_if_t<std::is_integral_v<Int> && !std::is_same_v<Int, bool>,
                                           int> = 0>
  JsonWriter& value(Int number) {
    before_value();
    char buffer[24];  // every 64-bit integer fits
    out_.append(buffer, std::to_chars(buffer, buffer + sizeof buffer, number).ptr);
    return *this;
  }
  /// The value, or null when there is none.
  template <typename T>
  JsonWriter& value(const std::optional<T>& maybe) {
    return maybe ? value(*maybe) : null();
  }
  /// null.
  JsonWriter& null();
  /// An array of strings.
  JsonWriter& value(const std::vector<std::string>& texts);

  /// key(name) then value(v).
  template <typename T>
  JsonWriter& field(std::string_view name, const T& v) {
    key(name);
    return value(v);
  }
  /// key(name) then null().
  JsonWriter& null_field(std::string_view name) {
    key(name);
    return null();
  }

  /// The text written so far (one complete value once every object and array is ended).
  const std::string& text() const { return out_; }
  /// Moves the text out.
  std::string take() { return std::move(out_); }

 private:
  void before_value();

  std::string out_;
  std::vector<bool> first_;  // per open object or array: no member written yet
  bool after_key_ = false;
};

}  // namespace punctual::store_detail
