#include <punctual/dds/DdsDispatcher.hpp>

#include <exception>
#include <utility>

namespace punctual {

DdsDispatcher::DdsDispatcher(DeliveryMode mode, ErrorHandler on_error)
    : mode_(mode), on_error_(std::move(on_error)) {
  if (mode_ == DeliveryMode::DispatchThread) thread_ = std::thread([this] { run(); });
}

DdsDispatcher::~DdsDispatcher() { stop(); }

void DdsDispatcher::post(std::function<void()> job) {
  if (mode_ == DeliveryMode::Inline) {
    // Check stopping_ only once the run lock is held: stop() takes the run lock after
    // setting stopping_, so no job starts after stop() has returned.
    std::lock_guard<std::mutex> run_lock(run_mutex_);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (stopping_) return;
    }
    execute(job);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_) return;
    queue_.push_back(std::move(job));
  }
  wake_.notify_one();
}

bool DdsDispatcher::wait_idle(std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  return idle_.wait_for(lock, timeout, [this] { return queue_.empty() && !running_job_; });
}

void DdsDispatcher::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
    queue_.clear();
  }
  wake_.notify_all();
  // Called from inside a callback: the job running is the caller itself; do not wait on it.
  if (std::this_thread::get_id() == callback_thread_.load()) return;
  if (thread_.joinable()) thread_.join();
  // Inline: wait for a callback running on a DDS thread to finish.
  std::lock_guard<std::mutex> run_lock(run_mutex_);
  idle_.notify_all();
}

std::uint64_t DdsDispatcher::failures() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return failures_;
}

std::uint64_t DdsDispatcher::delivered() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return delivered_;
}

void DdsDispatcher::run() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    wake_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
    if (stopping_) break;
    std::function<void()> job = std::move(queue_.front());
    queue_.pop_front();
    running_job_ = true;
    lock.unlock();
    {
      std::lock_guard<std::mutex> run_lock(run_mutex_);
      execute(job);
    }
    lock.lock();
    running_job_ = false;
    if (queue_.empty()) idle_.notify_all();
  }
  running_job_ = false;
  idle_.notify_all();
}

// Runs one job with run_mutex_ held by the caller.
void DdsDispatcher::execute(const std::function<void()>& job) {
  std::string error;
  bool failed = false;
  callback_thread_.store(std::this_thread::get_id());
  try {
    job();
  } catch (const std::exception& e) {
    failed = true;
    error = e.what();
  } catch (...) {
    failed = true;
    error = "unknown exception";
  }
  callback_thread_.store(std::thread::id());
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++delivered_;
    if (failed) ++failures_;
  }
  if (failed && on_error_) {
    try {
      on_error_(error);
    } catch (...) {
      // An error handler that throws must not take the dispatch thread down.
    }
  }
}

}  // namespace punctual
