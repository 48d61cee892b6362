#include <punctual/dashboard/ClientQueue.hpp>

#include <stdexcept>
#include <utility>

namespace punctual::dashboard {

ClientQueue::ClientQueue(std::size_t capacity) : capacity_(capacity) {
  if (capacity == 0) throw std::invalid_argument("queue capacity: must be > 0");
}

std::size_t ClientQueue::push(EventPtr event) {
  std::size_t dropped = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return 0;
    auto it = seq_of_key_.find(event->key);
    if (it != seq_of_key_.end()) {
      by_seq_.erase(it->second);
      seq_of_key_.erase(it);
      dropped = 1;
    } else if (by_seq_.size() >= capacity_) {
      // Too far behind to catch up event by event: start again from a snapshot, which
      // holds every key's latest state.
      dropped = by_seq_.size() + 1;
      by_seq_.clear();
      seq_of_key_.clear();
      resync_ = true;
      dropped_ += dropped;
      wake_.notify_one();
      return dropped;
    }
    seq_of_key_.emplace(event->key, event->seq);
    by_seq_.emplace(event->seq, std::move(event));
    dropped_ += dropped;
  }
  wake_.notify_one();
  return dropped;
}

void ClientQueue::request_resync() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    resync_ = true;
  }
  wake_.notify_one();
}

Batch ClientQueue::take(std::chrono::milliseconds wait) {
  std::unique_lock<std::mutex> lock(mutex_);
  wake_.wait_for(lock, wait, [&] { return closed_ || resync_ || !by_seq_.empty(); });
  Batch batch;
  batch.closed = closed_;
  batch.resync = resync_;
  resync_ = false;
  batch.events.reserve(by_seq_.size());
  for (auto& [seq, event] : by_seq_) batch.events.push_back(std::move(event));
  by_seq_.clear();
  seq_of_key_.clear();
  return batch;
}

void ClientQueue::close() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    closed_ = true;
  }
  wake_.notify_all();
}

std::size_t ClientQueue::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return by_seq_.size();
}

std::uint64_t ClientQueue::dropped() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return dropped_;
}

}  // namespace punctual::dashboard
