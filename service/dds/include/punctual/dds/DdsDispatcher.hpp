#pragma once
/// Serial delivery of received samples. DDS listeners run on Fast DDS threads (one per
/// reader and more); the service engine is not thread-safe. Every reader of this library
/// hands its callbacks to a DdsDispatcher, which runs them one at a time:
/// - DeliveryMode::DispatchThread (default): callbacks run on the dispatcher's own thread;
///   the DDS thread only takes, converts and queues the sample.
/// - DeliveryMode::Inline: callbacks run on the DDS listener thread, under the
///   dispatcher's mutex (lowest latency; a slow callback then delays that reader).
/// Share one dispatcher between all readers that feed one non-thread-safe consumer.
/// An exception thrown by a callback is caught, counted and passed to the error handler.
///
/// Two lanes (DispatchThread):
/// - the ordered lane, post(): lifecycle events, goals, commands, losses, rejections, in
///   arrival order, never dropped. It runs before the progress lane whenever it holds a job.
///   Bounded by DispatcherLimits::max_ordered: a DDS thread posting into a full ordered lane
///   waits for room (the reliable KEEP_ALL readers then stop taking and the writers meet
///   back-pressure, AgentWriterOptions::back_pressure_limit); nothing is dropped silently.
///   A post from a callback itself never waits (it would wait for itself).
/// - the progress lane, post_latest(key): only the latest job of each key (a robot) is
///   kept; a newer one replaces a queued one in place (counted in coalesced()). At most
///   DispatcherLimits::max_latest keys wait; a job of one more key is dropped and counted in
///   dropped() (progress is best effort on the wire too, KEEP_LAST 1). post(key, job) first
///   moves a queued progress job of that key into the ordered lane, so that one robot's
///   events still run in the order received.
///
/// Wake-ups (DispatchThread): an ordered job wakes the dispatch thread at once. A progress
/// job posted while the thread sleeps idle wakes it too, but the thread then lingers up to
/// DispatcherLimits::progress_linger collecting more progress before it runs the lane (an
/// ordered job posted meanwhile ends the linger at once and runs first); progress posted
/// while the thread lingers or runs wakes nobody. At 30,000 samples/s that is about one
/// wake-up per linger instead of one per sample (counted in wakeups()).

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <utility>

namespace punctual {

/// Where a DdsDispatcher runs its callbacks.
enum class DeliveryMode : std::uint8_t {
  DispatchThread = 0,  ///< on the dispatcher's own thread, in arrival order
  Inline = 1,          ///< on the DDS listener thread, under the dispatcher's mutex
};

/// Bounds of a DdsDispatcher's two lanes (see file comment).
struct DispatcherLimits {
  /// Jobs the ordered lane holds before a poster waits for room; > 0.
  std::size_t max_ordered = 65536;
  /// Keys (robots) the progress lane holds; a job of one more key is dropped; > 0.
  std::size_t max_latest = 65536;
  /// How long the dispatch thread, woken by progress alone, waits for more progress before
  /// running it; 0 runs it at once (one wake-up per sample when samples come one by one).
  std::chrono::microseconds progress_linger{1000};
};

/// Runs callbacks one at a time (see file comment).
class DdsDispatcher {
 public:
  /// Called with the message of an exception a callback threw (serialised like callbacks).
  using ErrorHandler = std::function<void(const std::string& what)>;

  /// Starts the dispatch thread in DeliveryMode::DispatchThread. Throws
  /// std::invalid_argument when a limit is 0.
  explicit DdsDispatcher(DeliveryMode mode = DeliveryMode::DispatchThread,
                         ErrorHandler on_error = {}, DispatcherLimits limits = {});
  /// Stops; callbacks still queued are dropped.
  ~DdsDispatcher();
  DdsDispatcher(const DdsDispatcher&) = delete;
  DdsDispatcher& operator=(const DdsDispatcher&) = delete;

  /// Queues `job` on the ordered lane (or, Inline, runs it). After stop(), jobs are dropped.
  void post(std::function<void()> job);
  /// Like post(job), after moving a progress job of `key` still queued ahead of it.
  void post(const std::string& key, std::function<void()> job);
  /// Queues `job` on the progress lane as the latest of `key`, replacing a queued one (or,
  /// Inline, runs it).
  void post_latest(const std::string& key, std::function<void()> job);
  /// Blocks until nothing is queued or running, at most `timeout`; true when idle.
  bool wait_idle(std::chrono::milliseconds timeout);
  /// Stops accepting jobs, drops queued ones and waits for a running one (idempotent). No
  /// callback starts after it returns. Call before the consumer the callbacks refer to is
  /// destroyed. Callable from inside a callback (it then does not wait for that callback).
  void stop();
  /// The delivery mode.
  DeliveryMode mode() const { return mode_; }
  /// Callbacks that threw so far.
  std::uint64_t failures() const;
  /// Callbacks run so far.
  std::uint64_t delivered() const;
  /// Progress jobs replaced by a newer one of the same key before they ran.
  std::uint64_t coalesced() const;
  /// Progress jobs dropped because max_latest keys were already waiting.
  std::uint64_t dropped() const;
  /// Posts that waited for room in a full ordered lane.
  std::uint64_t ordered_waits() const;
  /// Times the dispatch thread, sleeping idle, was woken with a job to run.
  std::uint64_t wakeups() const;
  /// Jobs queued now, both lanes.
  std::size_t queued() const;

 private:
  void run();
  void execute(const std::function<void()>& job);
  bool run_inline(const std::function<void()>& job);
  // With mutex_ held: moves the queued progress job of `key`, if any, to the ordered lane.
  void flush_latest(const std::string& key);
  // With `lock` on mutex_ held: waits until the ordered lane has room (see file comment).
  void wait_for_room(std::unique_lock<std::mutex>& lock);

  DeliveryMode mode_;
  ErrorHandler on_error_;
  DispatcherLimits limits_;
  mutable std::mutex mutex_;      // lanes and counters
  std::mutex run_mutex_;          // held while a callback runs
  std::condition_variable wake_;
  std::condition_variable idle_;
  std::condition_variable room_;
  std::deque<std::function<void()>> ordered_;
  struct Latest {
    std::function<void()> job;
    std::uint64_t place = 0;  ///< its entry in latest_order_
  };
  std::unordered_map<std::string, Latest> latest_;  // key -> latest job
  // (key, place) in first-queued order; an entry whose place is not its key's is stale
  // (the key's job moved to the ordered lane) and skipped.
  std::deque<std::pair<std::string, std::uint64_t>> latest_order_;
  std::uint64_t next_place_ = 0;
  bool stopping_ = false;
  bool running_job_ = false;
  bool sleeping_ = false;  // the dispatch thread waits idle: progress must wake it
  std::uint64_t failures_ = 0;
  std::uint64_t delivered_ = 0;
  std::uint64_t coalesced_ = 0;
  std::uint64_t dropped_ = 0;
  std::uint64_t ordered_waits_ = 0;
  std::uint64_t wakeups_ = 0;
  std::atomic<std::thread::id> callback_thread_{};  // thread running a callback, if any
  std::thread thread_;
};

}  // namespace punctual
