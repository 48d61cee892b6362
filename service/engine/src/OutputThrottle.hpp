#pragma once
// Bounds what a flood of events costs: warning lines per kind of rejection and summaries
// per environment (core RateLimiter and Coalescer on the steady clock), with a thread that
// publishes the deferred summaries and reports the suppressed warnings once their time has
// come, so that the last summary after a burst and the count of what was not logged always
// go out even when no further event arrives.

#include <condition_variable>
#include <cstddef>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <punctual/core/RateLimit.hpp>

namespace punctual::engine_detail {

class OutputThrottle {
 public:
  /// Called on the throttle's thread with the environments whose deferred summary is due
  /// and the suppressed warnings to report (none of the throttle's locks held).
  using Flush = std::function<void(const std::vector<std::string>& summaries,
                                   const std::vector<RateLimiter::Suppressed>& suppressed)>;

  /// @param summary_interval_s at most one summary per environment per this many seconds
  /// @param warnings_per_s warning lines per key per second at the most
  OutputThrottle(double summary_interval_s, std::size_t warnings_per_s, Flush flush);
  /// Stops and joins the thread (call before what `flush` uses goes away).
  ~OutputThrottle();
  OutputThrottle(const OutputThrottle&) = delete;
  OutputThrottle& operator=(const OutputThrottle&) = delete;

  /// True when the environment's summary is to be published now; false when it is deferred
  /// (then `flush` is given it later).
  bool summary_now(const std::string& environment);
  /// Whether a warning of `key` is to be logged, and what was suppressed before it.
  RateLimiter::Admission admit_warning(const std::string& key);

 private:
  static double now_s();
  void run();

  Flush flush_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  Coalescer summaries_;
  RateLimiter warnings_;
  std::thread thread_;  // last: started once the members above exist
};

}  // namespace punctual::engine_detail
