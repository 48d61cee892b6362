#include <punctual/dds/DdsDispatcher.hpp>

#include <exception>
#include <stdexcept>
#include <utility>

namespace punctual {

DdsDispatcher::DdsDispatcher(DeliveryMode mode, ErrorHandler on_error, DispatcherLimits limits)
    : mode_(mode), on_error_(std::move(on_error)), limits_(limits) {
  if (limits_.max_ordered == 0) throw std::invalid_argument("DispatcherLimits::max_ordered: must be > 0");
  if (limits_.max_latest == 0) throw std::invalid_argument("DispatcherLimits::max_latest: must be > 0");
  if (limits_.progress_linger.count() < 0) {
    throw std::invalid_argument("DispatcherLimits::progress_linger: must be >= 0");
  }
  if (mode_ == DeliveryMode::DispatchThread) thread_ = std::thread([this] { run(); });
}

DdsDispatcher::~DdsDispatcher() { stop(); }

bool DdsDispatcher::run_inline(const std::function<void()>& job) {
  if (mode_ != DeliveryMode::Inline) return false;
  // Check stopping_ only once the run lock is held: stop() takes the run lock after
  // setting stopping_, so no job starts after stop() has returned.
  std::lock_guard<std::mutex> run_lock(run_mutex_);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_) return true;
  }
  execute(job);
  return true;
}

void DdsDispatcher::wait_for_room(std::unique_lock<std::mutex>& lock) {
  if (ordered_.size() < limits_.max_ordered) return;
  // A callback posting (or the dispatch thread itself) must not wait for itself.
  if (std::this_thread::get_id() == callback_thread_.load() ||
      std::this_thread::get_id() == thread_.get_id()) {
    return;
  }
  ++ordered_waits_;
  room_.wait(lock, [this] { return stopping_ || ordered_.size() < limits_.max_ordered; });
}

void DdsDispatcher::flush_latest(const std::string& key) {
  auto it = latest_.find(key);
  if (it == latest_.end()) return;
  // Its entry in latest_order_ stays behind, stale: run() skips it.
  ordered_.push_back(std::move(it->second.job));
  latest_.erase(it);
}

void DdsDispatcher::post(std::function<void()> job) {
  if (run_inline(job)) return;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    wait_for_room(lock);
    if (stopping_) return;
    ordered_.push_back(std::move(job));
  }
  wake_.notify_one();
}

void DdsDispatcher::post(const std::string& key, std::function<void()> job) {
  if (run_inline(job)) return;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    wait_for_room(lock);
    if (stopping_) return;
    flush_latest(key);
    ordered_.push_back(std::move(job));
  }
  wake_.notify_one();
}

void DdsDispatcher::post_latest(const std::string& key, std::function<void()> job) {
  if (run_inline(job)) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_) return;
    auto it = latest_.find(key);
    if (it != latest_.end()) {
      it->second.job = std::move(job);  // keeps its place in the lane
      ++coalesced_;
      return;
    }
    if (latest_.size() >= limits_.max_latest) {
      ++dropped_;
      return;
    }
    const std::uint64_t place = next_place_++;
    latest_.emplace(key, Latest{std::move(job), place});
    latest_order_.emplace_back(key, place);
    // Stale entries (keys moved to the ordered lane) stay bounded: drop them when they
    // outnumber the live ones.
    if (latest_order_.size() > 2 * latest_.size() + 1024) {
      std::deque<std::pair<std::string, std::uint64_t>> live;
      for (auto& entry : latest_order_) {
        auto found = latest_.find(entry.first);
        if (found != latest_.end() && found->second.place == entry.second) {
          live.push_back(std::move(entry));
        }
      }
      latest_order_ = std::move(live);
    }
    // Only a sleeping dispatch thread needs waking: one lingering or running finds this job
    // on its own, without a context switch per sample.
    if (!sleeping_) return;
    sleeping_ = false;
  }
  wake_.notify_one();
}

bool DdsDispatcher::wait_idle(std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  return idle_.wait_for(lock, timeout,
                        [this] { return ordered_.empty() && latest_.empty() && !running_job_; });
}

void DdsDispatcher::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
    ordered_.clear();
    latest_.clear();
    latest_order_.clear();
  }
  wake_.notify_all();
  room_.notify_all();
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

std::uint64_t DdsDispatcher::coalesced() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return coalesced_;
}

std::uint64_t DdsDispatcher::dropped() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return dropped_;
}

std::uint64_t DdsDispatcher::ordered_waits() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return ordered_waits_;
}

std::uint64_t DdsDispatcher::wakeups() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return wakeups_;
}

std::size_t DdsDispatcher::queued() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return ordered_.size() + latest_.size();
}

void DdsDispatcher::run() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    if (ordered_.empty() && latest_.empty() && !stopping_) {
      sleeping_ = true;
      wake_.wait(lock, [this] { return stopping_ || !ordered_.empty() || !latest_.empty(); });
      sleeping_ = false;
      if (stopping_) break;
      ++wakeups_;
      // Woken by progress alone: linger for more of it; an ordered job ends the wait at once.
      if (ordered_.empty() && limits_.progress_linger.count() > 0) {
        wake_.wait_for(lock, limits_.progress_linger,
                       [this] { return stopping_ || !ordered_.empty(); });
      }
    }
    if (stopping_) break;
    std::function<void()> job;
    if (!ordered_.empty()) {
      // The ordered lane first: goals and lifecycle events never wait behind progress.
      job = std::move(ordered_.front());
      ordered_.pop_front();
      room_.notify_all();
    } else {
      while (!latest_order_.empty()) {
        auto [key, place] = std::move(latest_order_.front());
        latest_order_.pop_front();
        auto it = latest_.find(key);
        if (it == latest_.end() || it->second.place != place) continue;  // stale
        job = std::move(it->second.job);
        latest_.erase(it);
        break;
      }
      if (!job) continue;
    }
    running_job_ = true;
    lock.unlock();
    {
      std::lock_guard<std::mutex> run_lock(run_mutex_);
      execute(job);
    }
    lock.lock();
    running_job_ = false;
    if (ordered_.empty() && latest_.empty()) idle_.notify_all();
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
