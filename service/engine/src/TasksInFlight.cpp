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

void TasksInFlight::mark_replaced(const std::string& robot_id, double at_s,
                                  const std::string& current_id) {
  for (auto& [id, task] : tasks_) {
    if (id == current_id || task.started.robot_id != robot_id) continue;
    if (task.started.started_at_s > at_s) continue;
    if (!task.replaced_at_s || *task.replaced_at_s > at_s) task.replaced_at_s = at_s;
  }
}

std::optional<double> TasksInFlight::latest_start(const std::string& robot_id) const {
  std::optional<double> latest;
  for (const auto& [id, task] : tasks_) {
    if (task.started.robot_id != robot_id) continue;
    if (!latest || task.started.started_at_s > *latest) latest = task.started.started_at_s;
  }
  return latest;
}

std::vector<std::string> TasksInFlight::replaced_due(const std::string& robot_id, double now_s,
                                                     double grace_s,
                                                     const std::string& except_id) const {
  std::vector<std::string> ids;
  for (const auto& [id, task] : tasks_) {
    if (id == except_id || task.started.robot_id != robot_id || !task.replaced_at_s) continue;
    if (now_s >= *task.replaced_at_s + grace_s) ids.push_back(id);
  }
  return ids;
}

std::vector<std::string> TasksInFlight::replaced_before(const std::string& robot_id,
                                                        double started_at_s) const {
  std::vector<std::string> ids;
  for (const auto& [id, task] : tasks_) {
    if (task.started.robot_id != robot_id || !task.replaced_at_s) continue;
    if (task.started.started_at_s < started_at_s) ids.push_back(id);
  }
  return ids;
}

}  // namespace punctual::engine_detail
