#include "OutputThrottle.hpp"

#include <algorithm>
#include <chrono>
#include <optional>
#include <utility>

namespace punctual::engine_detail {

OutputThrottle::OutputThrottle(double summary_interval_s, std::size_t warnings_per_s, Flush flush)
    : flush_(std::move(flush)),
      summaries_(summary_interval_s),
      warnings_(warnings_per_s, 1.0),
      thread_([this] { run(); }) {}

OutputThrottle::~OutputThrottle() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

double OutputThrottle::now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

bool OutputThrottle::summary_now(const std::string& environment) {
  bool now = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    now = summaries_.request(environment, now_s());
  }
  if (!now) wake_.notify_all();
  return now;
}

RateLimiter::Admission OutputThrottle::admit_warning(const std::string& key) {
  RateLimiter::Admission a;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    a = warnings_.admit(key, now_s());
  }
  if (!a.pass) wake_.notify_all();
  return a;
}

void OutputThrottle::run() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stop_) {
    std::optional<double> next = summaries_.next_due();
    if (const std::optional<double> w = warnings_.next_expiry()) {
      next = next ? std::min(*next, *w) : *w;
    }
    if (!next) {
      wake_.wait(lock);
      continue;
    }
    const double wait_s = *next - now_s();
    if (wait_s > 0.0) {
      wake_.wait_for(lock, std::chrono::duration<double>(wait_s));
      continue;  // woken early (a new deadline, or stop) or on time: look again
    }
    const double now = now_s();
    std::vector<std::string> due = summaries_.due(now);
    std::vector<RateLimiter::Suppressed> suppressed = warnings_.expire(now);
    if (due.empty() && suppressed.empty()) continue;
    lock.unlock();
    flush_(due, suppressed);
    lock.lock();
  }
}

}  // namespace punctual::engine_detail
