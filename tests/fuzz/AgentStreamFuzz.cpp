// Fuzz target: the agent's JSON Lines stream (robot_agent/README.md) as punctual-agent
// reads it: bytes split into lines by the LineSplitter, each line parsed and applied to a
// TaskAgent whose events go to an in-memory sink that checks them. A malformed line must
// be rejected with a message, never crash, hang or emit an event a service would misread.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <string>

#include <punctual/agent/StreamProtocol.hpp>
#include <punctual/agent/TaskAgent.hpp>

#include "app/AgentRunner.hpp"

namespace {

using namespace punctual;

[[noreturn]] void broken(const char* what) {
  std::fprintf(stderr, "invariant broken: %s\n", what);
  std::abort();
}

void check_time(double t, const char* what) {
  if (!std::isfinite(t) || t < 0.0) broken(what);
}

// Keeps no events, checks each: what the agent sends must be finite and in order.
class CheckingSink : public AgentEventSink {
 public:
  void on_task_started(const TaskStarted& e) override {
    if (e.task_id.empty() || e.route.environment.empty()) broken("TaskStarted with an empty id");
    check_time(e.started_at_s, "TaskStarted.started_at_s");
    if (!(e.deadline_s > 0.0) || !std::isfinite(e.deadline_s)) broken("TaskStarted.deadline_s");
    in_task_ = true;
  }
  void on_progress(const TaskProgress& e) override {
    if (!in_task_) broken("TaskProgress outside a task");
    check_time(e.elapsed_s, "TaskProgress.elapsed_s");
    if (!std::isfinite(e.pose.x_m) || !std::isfinite(e.pose.y_m)) broken("TaskProgress.pose");
    if (e.obstacles.size() > 2 * (obstacle_ids_limit_)) broken("TaskProgress.obstacles");
  }
  void on_goal_reached(const GoalReached& e) override {
    if (!in_task_) broken("GoalReached outside a task");
    check_time(e.cet_s, "GoalReached.cet_s");
    if (!std::isfinite(e.mean_velocity_outbound_mps)) broken("GoalReached.mean_velocity");
  }
  void on_task_finished(const TaskFinished& e) override {
    if (!in_task_) broken("TaskFinished outside a task");
    check_time(e.partial_time_s, "TaskFinished.partial_time_s");
    check_time(e.total_time_s, "TaskFinished.total_time_s");
    if (e.partial_time_s > e.total_time_s) broken("TaskFinished: PT > TT");
    if (!std::isfinite(e.mean_velocity_mps)) broken("TaskFinished.mean_velocity_mps");
    in_task_ = false;
  }
  std::size_t obstacle_ids_limit_ = 0;

 private:
  bool in_task_ = false;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  CheckingSink sink;
  TaskAgent agent("robot-1", sink);
  std::size_t rejected = 0;
  StreamAgent stream(agent, [&](const std::string& message) {
    if (message.empty()) broken("an empty rejection message");
    ++rejected;
  });
  // Every line could name a new obstacle: bounds the entries a task may hold.
  sink.obstacle_ids_limit_ = size;
  // A small line limit so that over-long lines are reached as well.
  LineSplitter splitter(4096);
  auto apply = [&](const std::string& line) { stream.apply_line(line, stream.stats().lines + 1); };
  auto overlong = [&](std::size_t bytes) {
    stream.reject_line(stream.stats().lines + 1, "longer than 4096 bytes (" +
                                                     std::to_string(bytes) + ")");
  };
  // Fed in two pieces, as reads from a socket arrive.
  const std::size_t half = size / 2;
  splitter.feed(reinterpret_cast<const char*>(data), half, apply, overlong);
  splitter.feed(reinterpret_cast<const char*>(data) + half, size - half, apply, overlong);
  splitter.finish(apply, overlong);
  if (agent.in_flight()) agent.abandon();
  const StreamStats& s = stream.stats();
  if (s.applied + s.errors > s.lines || s.errors != rejected) broken("stream counts");
  return 0;
}
