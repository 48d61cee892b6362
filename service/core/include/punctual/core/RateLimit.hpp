#pragma once
/// Bounding what a flood of input costs the operator: log lines per kind and summaries per
/// environment. Pure: the caller passes the time (seconds of any monotonic clock).

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace punctual {

/// Lets at most `max_per_window` events of each key through per window of `window_s`
/// seconds and counts the others, so that one line can say how many were suppressed.
/// A key's window starts at its first event after the previous window ended.
class RateLimiter {
 public:
  /// What to do with one event.
  struct Admission {
    bool pass = false;            ///< let this event through (log it)
    std::uint64_t suppressed = 0; ///< events of the key suppressed in its window that just ended
    double window_s = 0.0;        ///< the window those were suppressed in, seconds
  };
  /// Suppressed events of a key whose window has ended.
  struct Suppressed {
    std::string key;
    std::uint64_t count = 0;  ///< events not let through
    double window_s = 0.0;    ///< over this many seconds
  };

  /// Throws std::invalid_argument naming the parameter when max_per_window is 0 or
  /// window_s is not finite and > 0.
  RateLimiter(std::size_t max_per_window, double window_s);

  /// One event of `key` at `now_s`. A count of events suppressed in the key's window that
  /// ended before `now_s` is reported here once (and not by expire()).
  Admission admit(const std::string& key, double now_s);
  /// The suppressed counts of windows that ended by `now_s`, each reported once; keys with
  /// nothing suppressed and an ended window are forgotten (memory stays bounded by the keys
  /// active in one window).
  std::vector<Suppressed> expire(double now_s);
  /// When the earliest window holding suppressed events ends; nullopt when none does.
  std::optional<double> next_expiry() const;

 private:
  struct Window {
    double start_s = 0.0;
    std::uint64_t passed = 0;
    std::uint64_t suppressed = 0;
  };
  std::size_t max_per_window_;
  double window_s_;
  std::map<std::string, Window> windows_;
};

/// Publishes an update of each key at most once per `min_interval_s`: one asked for sooner
/// is deferred to the end of the interval and then published once, however many were asked
/// for meanwhile. The caller publishes the state current at that time, so the last update
/// after a burst always goes out and its figures are exact. 0 publishes every update at once.
class Coalescer {
 public:
  /// Throws std::invalid_argument when min_interval_s is not finite and >= 0.
  explicit Coalescer(double min_interval_s);

  /// An update of `key` at `now_s`: true when it is to be published now (it is counted as
  /// published), false when it is deferred (due() will return the key).
  bool request(const std::string& key, double now_s);
  /// The deferred keys due at `now_s`, each counted as published at `now_s`.
  std::vector<std::string> due(double now_s);
  /// When the earliest deferred update is due; nullopt when none is deferred.
  std::optional<double> next_due() const;

 private:
  struct Key {
    double last_s = 0.0;
    bool pending = false;
  };
  double min_interval_s_;
  std::map<std::string, Key> keys_;
};

}  // namespace punctual
