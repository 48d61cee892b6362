#include <punctual/store/HistoryStore.hpp>

#include <stdexcept>
#include <string>

namespace punctual {

const char* to_string(TaskState state) {
  switch (state) {
    case TaskState::Started: return "started";
    case TaskState::AtGoal: return "at_goal";
    case TaskState::Finished: return "finished";
    case TaskState::Abandoned: return "abandoned";
  }
  return "invalid";
}

TaskState parse_task_state(const std::string& name) {
  for (TaskState s : {TaskState::Started, TaskState::AtGoal, TaskState::Finished,
                      TaskState::Abandoned}) {
    if (name == to_string(s)) return s;
  }
  throw std::invalid_argument("unknown task state '" + name +
                              "' (expected started, at_goal, finished or abandoned)");
}

FinishReport HistoryStore::finish_task_reporting(const TaskResult& result,
                                                const Bookkeeping& booking,
                                                const MatchingRule& rule) {
  FinishReport report;
  const std::string& environment = result.route.environment;
  const std::int64_t before = booking.main_record ? history_size(environment) : 0;
  report.written = finish_task(result, booking, rule);
  if (booking.main_record && report.written) {
    if (history_size(environment) == before + 1) {
      report.changed_routes.push_back(booking.main_record->route);
    } else {
      report.every_route = true;
    }
  }
  return report;
}

}  // namespace punctual
