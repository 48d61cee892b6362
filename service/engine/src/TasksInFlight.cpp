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
  const bool moved = it != tasks_.end() && it->second.started.robot_id != task.started.robot_id;
  if (moved) unindex(it->second.started.robot_id, task_id, false);
  const bool fresh = it == tasks_.end() || moved;
  const std::string robot_id = task.started.robot_id;
  InFlight& stored = tasks_[task_id] = std::move(task);
  if (fresh) robots_[robot_id].tasks.emplace_back(task_id, &stored);
  return stored;
}

void TasksInFlight::unindex(const std::string& robot_id, const std::string& task_id,
                            bool forget_clock) {
  auto r = robots_.find(robot_id);
  if (r == robots_.end()) return;
  auto& ids = r->second.tasks;
  ids.erase(std::remove_if(ids.begin(), ids.end(),
                           [&task_id](const auto& entry) { return entry.first == task_id; }),
            ids.end());
  if (ids.empty() && (forget_clock || !r->second.clock)) robots_.erase(r);
}

const TasksInFlight::Robot* TasksInFlight::robot_with_tasks(const std::string& robot_id) const {
  auto r = robots_.find(robot_id);
  return r == robots_.end() || r->second.tasks.empty() ? nullptr : &r->second;
}

void TasksInFlight::erase(const std::string& task_id) {
  auto it = tasks_.find(task_id);
  if (it == tasks_.end()) return;
  const std::string robot = it->second.started.robot_id;
  tasks_.erase(it);
  unindex(robot, task_id, true);
}

void TasksInFlight::note_robot_time(const std::string& robot_id, double at_s) {
  advance_robot_time(robot_id, at_s);
}

double TasksInFlight::advance_robot_time(const std::string& robot_id, double at_s) {
  std::optional<double>& clock = robots_[robot_id].clock;
  if (!clock || at_s > *clock) clock = at_s;
  return *clock;
}

std::optional<double> TasksInFlight::robot_time(const std::string& robot_id) const {
  auto it = robots_.find(robot_id);
  if (it == robots_.end()) return std::nullopt;
  return it->second.clock;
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
  std::vector<std::string> ids;
  const Robot* robot = robot_with_tasks(robot_id);
  if (robot == nullptr) return ids;
  ids.reserve(robot->tasks.size());
  for (const auto& entry : robot->tasks) ids.push_back(entry.first);
  return ids;
}

void TasksInFlight::mark_replaced(const std::string& robot_id, double at_s,
                                  const std::string& current_id, double seen_s) {
  const Robot* robot = robot_with_tasks(robot_id);
  if (robot == nullptr) return;
  for (const auto& [id, task] : robot->tasks) {
    if (id == current_id) continue;
    if (task->started.started_at_s > at_s) continue;
    if (!task->replaced_at_s || *task->replaced_at_s > at_s) task->replaced_at_s = at_s;
    if (!task->replaced_seen_s) task->replaced_seen_s = seen_s;
  }
}

std::optional<double> TasksInFlight::latest_start(const std::string& robot_id) const {
  std::optional<double> latest;
  const Robot* robot = robot_with_tasks(robot_id);
  if (robot == nullptr) return latest;
  for (const auto& entry : robot->tasks) {
    const InFlight& task = *entry.second;
    if (!latest || task.started.started_at_s > *latest) latest = task.started.started_at_s;
  }
  return latest;
}

std::vector<std::string> TasksInFlight::replaced_due(const std::string& robot_id, double now_s,
                                                     double seen_now_s, double grace_s,
                                                     const std::string& except_id) const {
  std::vector<std::string> ids;
  const Robot* robot = robot_with_tasks(robot_id);
  if (robot == nullptr) return ids;
  for (const auto& [id, task] : robot->tasks) {
    if (!task->replaced_at_s || id == except_id) continue;
    const bool robot_due = now_s >= *task->replaced_at_s + grace_s;
    const bool service_due =
        !task->replaced_seen_s || seen_now_s >= *task->replaced_seen_s + grace_s;
    if (robot_due && service_due) ids.push_back(id);
  }
  return ids;
}

std::vector<std::string> TasksInFlight::replaced_before(const std::string& robot_id,
                                                        double started_at_s) const {
  std::vector<std::string> ids;
  const Robot* robot = robot_with_tasks(robot_id);
  if (robot == nullptr) return ids;
  for (const auto& [id, task] : robot->tasks) {
    if (!task->replaced_at_s) continue;
    if (task->started.started_at_s < started_at_s) ids.push_back(id);
  }
  return ids;
}

}  // namespace punctual::engine_detail
