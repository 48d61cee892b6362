#pragma once
/// The per-client queue of the dashboard's event stream: bounded, and coalesced to the
/// latest event of each key, so that a browser that reads slowly (or not at all) never
/// stalls the DDS side and never makes the dashboard's memory grow.

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

namespace punctual::dashboard {

/// One event of the stream. Its `data` carries the whole current state of `key` (a robot's
/// row, an environment's summary, an outcome), so a later event of the same key supersedes
/// an earlier one and only the latest needs to reach a client.
struct Event {
  std::uint64_t seq = 0;  ///< sequence number, the SSE `id:`; increases by one per event
  std::string type;       ///< SSE `event:` name ("robot", "environment", "outcome", "snapshot")
  std::string key;        ///< what the event is the state of, e.g. "robot/robot-1"
  std::string data;       ///< JSON, one line
};

/// Events are shared, never copied, between the clients' queues.
using EventPtr = std::shared_ptr<const Event>;

/// What a client's writer takes from its queue in one go.
struct Batch {
  /// The queue overflowed (or the client needs the whole state first): send a snapshot, then
  /// the events of `events` newer than the snapshot.
  bool resync = false;
  std::vector<EventPtr> events;  ///< in sequence order
  bool closed = false;           ///< the queue was closed: end the stream
};

/// A bounded queue of events ordered by sequence number, holding at most one per key.
/// Thread-safe: the DDS side pushes, the client's HTTP writer takes.
class ClientQueue {
 public:
  /// @param capacity most events held (distinct keys); > 0. Past it the queue is emptied and
  ///                 the client resynchronised with a snapshot.
  explicit ClientQueue(std::size_t capacity);

  /// Adds `event`; a queued event of the same key is removed (it is superseded). Returns the
  /// number of events this dropped: 1 for a superseded one, the whole queue on an overflow.
  std::size_t push(EventPtr event);
  /// Asks for a snapshot before the next events (a new client, an unknown Last-Event-ID).
  void request_resync();
  /// Takes everything queued, waiting at most `wait` while there is nothing.
  Batch take(std::chrono::milliseconds wait);
  /// Ends the stream: take() returns at once with `closed`.
  void close();

  /// Events queued now.
  std::size_t size() const;
  /// Events this queue dropped so far (superseded or cleared on overflow).
  std::uint64_t dropped() const;
  /// The bound given at construction.
  std::size_t capacity() const { return capacity_; }

 private:
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::size_t capacity_;
  std::map<std::uint64_t, EventPtr> by_seq_;
  std::unordered_map<std::string, std::uint64_t> seq_of_key_;
  bool resync_ = false;
  bool closed_ = false;
  std::uint64_t dropped_ = 0;
};

}  // namespace punctual::dashboard
