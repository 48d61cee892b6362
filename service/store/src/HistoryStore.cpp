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

}  // namespace punctual
