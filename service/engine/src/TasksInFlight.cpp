#include "TasksInFlight.hpp"

#include <algorithm>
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
  auto it = tasks_.find(task_id);
  if (it != tasks_.end() && it->second.started.robot_id != task.started.robot_id) {
    unindex(it->second.started.robot_id, task_id);
  }
  const bool fresh = it == tasks_.end() || it->second.started.robot_id != task.started.robot_id;
  if (fresh) by_robot_[task.started.robot_id].push_back(task_id);
  return tasks_[task_id] = std::move(task);
}

void TasksInFlight::unindex(const std::string& robot_id, const std::string& task_id) {
  auto r = by_robot_.find(robot_id);
  if (r == by_robot_.end()) return;
  auto& ids = r->second;
  ids.erase(std::remove(ids.begin(), ids.end(), task_id), ids.end());
  if (ids.empty()) by_robot_.erase(r);
}

const std::vector<std::string>* TasksInFlight::robot_tasks(const std::string& robot_id) const {
  auto r = by_robot_.find(robot_id);
  return r == by_robot_.end() ? nullptr : &r->second;
}

void TasksInFlight::erase(const std::string& task_id) {
  auto it = tasks_.find(task_id);
  if (it == tasks_.end()) return;
  const std::string robot = it->second.started.robot_id;
  tasks_.erase(it);
  unindex(robot, task_id);
  if (robot_tasks(robot) == nullptr) robot_clock_.erase(robot);
}

void TasksInFlight::note_robot_time(const std::string& robot_id, double at_s) {
  auto [it, fresh] = robot_clock_.emplace(robot_id, at_s);
  if (!fresh && at_s > it->second) it->second = at_s;
}

std::optional<double> TasksInFlight::robot_time(const std::string& robot_id) const {
  auto it = robot_clock_.find(robot_id);
  if (it == robot_clock_.end()) return std::nullopt;
  return it->second;
}

std::vector<std::string> TasksInFlight::robots_with_replaced() const {
  std::vector<std::string> robots;
  for (const auto& [id, task] : tasks_) {
    if (task.replaced_at_s) robots.push_back(task.started.robot_id);
  }
  std::sort(robots.begin(), robots.end());
  robots.erase(std::unique(robots.begin(), robots.end()), robots.end());
  return robots;
}

std::vector<std::string> TasksInFlight::of_robot(const std::string& robot_id) const {
  const auto* ids = robot_tasks(robot_id);
  return ids ? *ids : std::vector<std::string>{};
}

void TasksInFlight::mark_replaced(const std::string& robot_id, double at_s,
                                  const std::string& current_id, double seen_s) {
  const auto* ids = robot_tasks(robot_id);
  if (ids == nullptr) return;
  for (const std::string& id : *ids) {
    if (id == current_id) continue;
    InFlight& task = tasks_.at(id);
    if (task.started.started_at_s > at_s) continue;
    if (!task.replaced_at_s || *task.replaced_at_s > at_s) task.replaced_at_s = at_s;
    if (!task.replaced_seen_s) task.replaced_seen_s = seen_s;
  }
}

std::optional<double> TasksInFlight::latest_start(const std::string& robot_id) const {
  std::optional<double> latest;
  const auto* ids = robot_tasks(robot_id);
  if (ids == nullptr) return latest;
  for (const std::string& id : *ids) {
    const InFlight& task = tasks_.at(id);
    if (!latest || task.started.started_at_s > *latest) latest = task.started.started_at_s;
  }
  return latest;
}

std::vector<std::string> TasksInFlight::replaced_due(const std::string& robot_id, double now_s,
                                                     double seen_now_s, double grace_s,
                                                     const std::string& except_id) const {
  std::vector<std::string> ids;
  const auto* mine = robot_tasks(robot_id);
  if (mine == nullptr) return ids;
  for (const std::string& id : *mine) {
    const InFlight& task = tasks_.at(id);
    if (id == except_id || !task.replaced_at_s) continue;
    const bool robot_due = now_s >= *task.replaced_at_s + grace_s;
    const bool service_due = !task.replaced_seen_s || seen_now_s >= *task.replaced_seen_s + grace_s;
    if (robot_due && service_due) ids.push_back(id);
  }
  return ids;
}

std::vector<std::string> TasksInFlight::replaced_before(const std::string& robot_id,
                                                        double started_at_s) const {
  std::vector<std::string> ids;
  const auto* mine = robot_tasks(robot_id);
  if (mine == nullptr) return ids;
  for (const std::string& id : *mine) {
    const InFlight& task = tasks_.at(id);
    if (!task.replaced_at_s) continue;
    if (task.started.started_at_s < started_at_s) ids.push_back(id);
  }
  return ids;
}

}  // namespace punctual::engine_detail
