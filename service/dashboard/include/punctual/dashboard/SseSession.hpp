#pragma once
/// One browser's event stream, independent of the HTTP library: what to write next, from
/// the client's queue (a snapshot first when it is new, resumes from an unknown id or fell
/// behind; then its events in order, each at most once).

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include <punctual/dashboard/Dashboard.hpp>

namespace punctual::dashboard {

/// The bytes of one client's stream. Not thread-safe: one writer per session.
class SseSession {
 public:
  /// Subscribes to `dashboard` (which must outlive this); `accepted()` is false when the
  /// dashboard has max_clients already.
  SseSession(Dashboard& dashboard, std::optional<std::uint64_t> last_event_id);
  /// Unsubscribes.
  ~SseSession();
  SseSession(const SseSession&) = delete;
  SseSession& operator=(const SseSession&) = delete;

  /// False when the dashboard refused the client (too many).
  bool accepted() const { return queue_ != nullptr; }
  /// The next bytes to write: the retry hint first, then a snapshot and/or events; empty
  /// when nothing came within `wait`.
  std::string next(std::chrono::milliseconds wait);
  /// The queue was closed (the dashboard is going away).
  bool closed() const { return closed_; }
  /// The id of the last event written (0: none).
  std::uint64_t last_sent() const { return last_sent_; }

 private:
  Dashboard& dashboard_;
  std::shared_ptr<ClientQueue> queue_;
  std::uint64_t last_sent_ = 0;
  bool started_ = false;
  bool first_snapshot_ = true;  // a new client's first snapshot is not a resync
  bool closed_ = false;
};

}  // namespace punctual::dashboard
