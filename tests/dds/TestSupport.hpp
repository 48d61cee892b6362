#pragma once
// Shared pieces of the DDS integration tests: the test domain, an isolating partition per
// test, bounded waits, and child processes.

#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include <sys/types.h>

#include <punctual/dds/DdsParticipant.hpp>

namespace punctual::test {

/// PUNCTUAL_TEST_DOMAIN, default 142.
int test_domain();

/// A partition unique to this process and call, so that tests running in parallel on the
/// same domain never see each other's samples.
std::string unique_partition();

/// A loopback-only participant config on the test domain in `partition`, with the
/// source tree's profiles file (or PUNCTUAL_TEST_QOS_FILE when set).
DdsConfig local_config(const std::string& partition, const std::string& name = "punctual_test");

/// Values delivered by a callback, with a bounded wait on a condition over them.
template <typename T>
class Collector {
 public:
  /// Callback that appends a copy.
  std::function<void(const T&)> sink() {
    return [this](const T& value) { add(value); };
  }
  void add(const T& value) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      values_.push_back(value);
    }
    changed_.notify_all();
  }
  /// Waits until `done(values)` holds, at most `timeout`; true when it held.
  bool wait(const std::function<bool(const std::vector<T>&)>& done,
            std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    return changed_.wait_for(lock, timeout, [&] { return done(values_); });
  }
  /// Waits for at least `n` values.
  bool wait_count(std::size_t n, std::chrono::milliseconds timeout) {
    return wait([n](const std::vector<T>& v) { return v.size() >= n; }, timeout);
  }
  std::vector<T> values() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return values_;
  }

 private:
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<T> values_;
};

/// How a child process ended.
struct ExitStatus {
  bool timed_out = false;  ///< still running when the wait ended
  bool exited = false;     ///< ended by exit() or returning from main (`code` is valid)
  int code = -1;           ///< exit code when `exited`
  int signal = 0;          ///< the signal that killed it, 0 when none
};

/// A child process with its stdout on a pipe; killed (SIGKILL) and reaped on destruction.
class ChildProcess {
 public:
  /// Starts `argv[0]` with `argv` and the extra environment entries "NAME=value".
  ChildProcess(const std::vector<std::string>& argv, const std::vector<std::string>& env = {});
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  /// Reads one line of the child's stdout, waiting at most `timeout`; false on timeout or
  /// end of stream.
  bool read_line(std::string& line, std::chrono::milliseconds timeout);
  /// Sends `signal` to the child.
  void signal(int signal);
  /// Sends SIGKILL and reaps the child.
  void kill_now();
  /// Waits for the child to exit, at most `timeout`; its exit code, or -1 on timeout/signal.
  int wait_exit(std::chrono::milliseconds timeout);
  /// Waits for the child to end, at most `timeout`, and tells how it ended.
  ExitStatus wait_status(std::chrono::milliseconds timeout);

 private:
  pid_t pid_ = -1;
  int out_fd_ = -1;
  std::string buffer_;
};

}  // namespace punctual::test
