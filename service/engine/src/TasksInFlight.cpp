#include "TasksInFlight.hpp"

#include <utility>

namespace punctual::engine_detail {

InFlight* TasksInFlight::find(const std::string& task_id) {
  auto it = tasks_.find(task_id);
  return it == tasks_.end() ? nullptr : &it->second;
}

const InFlight* TasksInFlight::find(const std::string& task_id) const {
  auto it = tasks_.find(task_id);
  return it == tasks_.end() ? nullptr : &it->second;
}

InFlight& TasksInFlight::put(const std::string& task_id, InFlight task) {
  return tasks_[task_id] = std::move(task);
}

void TasksInFlight::erase(const std::string& task_id) { tasks_.erase(task_id); }

std::vector<std::string> TasksInFlight::of_robot(const std::string& robot_id) const {
  std::vector<std::string> ids;
  for (const auto& [id, task] : tasks_) {
    if (task.started.robot_id == robot_id) ids.push_back(id);
  }
  return ids;
}

}  // namespace punctual::engine_detail
