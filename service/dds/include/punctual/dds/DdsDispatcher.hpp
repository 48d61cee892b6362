#pragma once
/// Serial delivery of received samples. DDS listeners run on Fast DDS threads (one per
/// reader and more); the service engine is not thread-safe. Every reader of this library
/// hands its callbacks to a DdsDispatcher, which runs them one at a time:
/// - DeliveryMode::DispatchThread (default): callbacks run in arrival order on the
///   dispatcher's own thread; the DDS thread only takes, converts and queues the sample.
/// - DeliveryMode::Inline: callbacks run on the DDS listener thread, under the
///   dispatcher's mutex (lowest latency; a slow callback then delays that reader).
/// Share one dispatcher between all readers that feed one non-thread-safe consumer.
/// An exception thrown by a callback is caught, counted and passed to the error handler.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

namespace punctual {

/// Where a DdsDispatcher runs its callbacks.
enum class DeliveryMode : std::uint8_t {
  DispatchThread = 0,  ///< on the dispatcher's own thread, in arrival order
  Inline = 1,          ///< on the DDS listener thread, under the dispatcher's mutex
};

/// Runs callbacks one at a time (see file comment).
class DdsDispatcher {
 public:
  /// Called with the message of an exception a callback threw (serialised like callbacks).
  using ErrorHandler = std::function<void(const std::string& what)>;

  /// Starts the dispatch thread in DeliveryMode::DispatchThread.
  explicit DdsDispatcher(DeliveryMode mode = DeliveryMode::DispatchThread,
                         ErrorHandler on_error = {});
  /// Stops; callbacks still queued are dropped.
  ~DdsDispatcher();
  DdsDispatcher(const DdsDispatcher&) = delete;
  DdsDispatcher& operator=(const DdsDispatcher&) = delete;

  /// Queues (or, Inline, runs) `job`. After stop(), jobs are dropped.
  void post(std::function<void()> job);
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

 private:
  void run();
  void execute(const std::function<void()>& job);

  DeliveryMode mode_;
  ErrorHandler on_error_;
  mutable std::mutex mutex_;      // queue and counters
  std::mutex run_mutex_;          // held while a callback runs
  std::condition_variable wake_;
  std::condition_variable idle_;
  std::deque<std::function<void()>> queue_;
  bool stopping_ = false;
  bool running_job_ = false;
  std::uint64_t failures_ = 0;
  std::uint64_t delivered_ = 0;
  std::atomic<std::thread::id> callback_thread_{};  // thread running a callback, if any
  std::thread thread_;
};

}  // namespace punctual
