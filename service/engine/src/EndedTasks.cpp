#include "EndedTasks.hpp"

#include <utility>

namespace punctual::engine_detail {

std::optional<Ended> EndedTasks::find(const std::string& task_id) const {
  auto it = ended_.find(task_id);
  if (it == ended_.end()) return std::nullopt;
  return it->second;
}

void EndedTasks::remember(const std::string& task_id, Ended ended) {
  if (ended_.count(task_id) == 0) order_.push_back(task_id);
  ended_[task_id] = std::move(ended);
  while (order_.size() > capacity_) {
    ended_.erase(order_.front());
    order_.pop_front();
  }
}

void EndedTasks::mark_published(const std::string& task_id) {
  if (auto it = ended_.find(task_id); it != ended_.end()) it->second.outcome_published = true;
}

}  // namespace punctual::engine_detail
