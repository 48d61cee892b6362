#include "HeldEvents.hpp"

#include <algorithm>
#include <utility>

namespace punctual::engine_detail {

namespace {

bool is_goal(const Held& h) { return std::holds_alternative<GoalReached>(h.event); }

}  // namespace

void HeldEvents::hold(const std::string& task_id, HeldEvent event,
                      const std::string& counted_in) {
  if (capacity_ == 0) return;
  held_.push_back(Held{task_id, std::move(event), counted_in});
  while (held_.size() > capacity_) held_.pop_front();
}

std::vector<Held> HeldEvents::take(const std::string& task_id) {
  std::vector<Held> mine;
  for (auto it = held_.begin(); it != held_.end();) {
    if (it->task_id == task_id) {
      mine.push_back(std::move(*it));
      it = held_.erase(it);
    } else {
      ++it;
    }
  }
  std::stable_sort(mine.begin(), mine.end(),
                   [](const Held& a, const Held& b) { return is_goal(a) && !is_goal(b); });
  return mine;
}

bool HeldEvents::holds_finish(const std::string& task_id) const {
  return std::any_of(held_.begin(), held_.end(), [&](const Held& h) {
    return h.task_id == task_id && std::holds_alternative<TaskFinished>(h.event);
  });
}

}  // namespace punctual::engine_detail
