#include <punctual/agent/StreamProtocol.hpp>

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <punctual/core/Matching.hpp>

#include "DifObstacles.hpp"
#include "RecordingAgentSink.hpp"

namespace punctual {
namespace {

using test::RecordingAgentSink;

const char* kTaskLine =
    R"({"type":"task","time":100.0,"task_id":"t-1","environment":"wh",)"
    R"("home":{"name":"dock-1","x":0,"y":0},"goal":{"x":30.5,"y":12},)"
    R"("deadline_s":95,"known_obstacles":[{"x":10,"y":4},{"x":1,"y":2}]})";

std::string error_of(const std::string& line) {
  try {
    parse_stream_line(line);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(StreamParse, TaskLine) {
  const auto l = parse_stream_line(kTaskLine);
  ASSERT_TRUE(l);
  EXPECT_DOUBLE_EQ(l->time_s, 100.0);
  const auto* t = std::get_if<StreamTask>(&l->command);
  ASSERT_NE(t, nullptr);
  EXPECT_EQ(t->assignment.task_id, "t-1");
  EXPECT_EQ(t->assignment.route.environment, "wh");
  EXPECT_EQ(t->assignment.route.home.name, "dock-1");
  EXPECT_TRUE(t->assignment.route.goal.name.empty());
  EXPECT_DOUBLE_EQ(t->assignment.route.goal.position.x_m, 30.5);
  EXPECT_DOUBLE_EQ(t->assignment.deadline_s, 95.0);
  ASSERT_EQ(t->assignment.known_obstacles.size(), 2u);
  EXPECT_DOUBLE_EQ(t->assignment.known_obstacles[1].y_m, 2.0);
}

TEST(StreamParse, StationByNameOnly) {
  const auto l = parse_stream_line(
      R"({"type":"task","time":1,"task_id":"t","environment":"wh","home":{"name":"a"},)"
      R"("goal":{"name":"b"},"deadline_s":5})");
  ASSERT_TRUE(l);
  const RouteKey& route = std::get<StreamTask>(l->command).assignment.route;
  EXPECT_EQ(route.goal.name, "b");
  // Name only: no coordinates, so it can never be taken for a station at (0, 0).
  EXPECT_FALSE(route.home.has_position);
  EXPECT_FALSE(route.goal.has_position);
  EXPECT_FALSE(station_matches(route.home, Station{"", Point{0.0, 0.0}}, MatchingRule{}));
  // A station with coordinates (and a name) has them.
  const auto both = parse_stream_line(
      R"({"type":"task","time":1,"task_id":"t","environment":"wh","home":{"name":"a","x":0,"y":0},)"
      R"("goal":{"x":1,"y":2},"deadline_s":5})");
  ASSERT_TRUE(both);
  EXPECT_TRUE(std::get<StreamTask>(both->command).assignment.route.home.has_position);
  EXPECT_TRUE(std::get<StreamTask>(both->command).assignment.route.goal.has_position);
}

TEST(StreamParse, PoseStatusObstacle) {
  auto p = parse_stream_line(R"({"type":"pose","time":5,"x":1.5,"y":-2,"heading":0.5,"velocity":0.7})");
  ASSERT_TRUE(p);
  const auto& pose = std::get<StreamPose>(p->command);
  EXPECT_DOUBLE_EQ(pose.pose.x_m, 1.5);
  EXPECT_DOUBLE_EQ(pose.pose.y_m, -2.0);
  EXPECT_DOUBLE_EQ(pose.heading_rad, 0.5);
  EXPECT_DOUBLE_EQ(pose.velocity_mps, 0.7);
  EXPECT_LT(pose.leg_progress, 0.0);  // not given
  auto q = parse_stream_line(R"({"type":"pose","time":6,"x":1,"y":2,"progress":0.25})");
  ASSERT_TRUE(q);
  EXPECT_DOUBLE_EQ(std::get<StreamPose>(q->command).leg_progress, 0.25);
  EXPECT_THROW(parse_stream_line(R"({"type":"pose","time":6,"x":1,"y":2,"progress":1.5})"),
               std::invalid_argument);

  const std::vector<std::pair<std::string, StreamStatus::Kind>> statuses = {
      {"goal_reached", StreamStatus::Kind::GoalReached},
      {"leaving_goal", StreamStatus::Kind::LeavingGoal},
      {"home_reached", StreamStatus::Kind::HomeReached},
      {"cancelled", StreamStatus::Kind::Cancelled},
      {"aborted", StreamStatus::Kind::Aborted}};
  for (const auto& [name, kind] : statuses) {
    auto s = parse_stream_line(R"({"type":"status","time":6,"status":")" + name + "\"}");
    ASSERT_TRUE(s) << name;
    EXPECT_EQ(std::get<StreamStatus>(s->command).kind, kind) << name;
  }

  auto o = parse_stream_line(
      R"({"type":"obstacle","time":7,"id":42,"moving":true,"x":3,"y":4,"avoidance_time_s":2.5})");
  ASSERT_TRUE(o);
  const auto& ob = std::get<StreamObstacle>(o->command).obstacle;
  EXPECT_EQ(ob.id, 42u);
  EXPECT_TRUE(ob.moving);
  EXPECT_DOUBLE_EQ(ob.avoidance_time_s, 2.5);
  EXPECT_DOUBLE_EQ(ob.position.y_m, 4.0);
}

TEST(StreamParse, BlankAndCommentLinesAreSkipped) {
  EXPECT_FALSE(parse_stream_line(""));
  EXPECT_FALSE(parse_stream_line("   \t"));
  EXPECT_FALSE(parse_stream_line("  # a comment"));
}

TEST(StreamParse, BadLinesNameTheField) {
  EXPECT_NE(error_of("{not json").find("not valid JSON"), std::string::npos);
  EXPECT_NE(error_of("[1,2]").find("not a JSON object"), std::string::npos);
  EXPECT_NE(error_of(R"({"type":"pose","x":1,"y":2})").find("'time'"), std::string::npos);
  EXPECT_NE(error_of(R"({"time":1,"x":1})").find("'type'"), std::string::npos);
  EXPECT_NE(error_of(R"({"type":"jump","time":1})").find("'type'"), std::string::npos);
  EXPECT_NE(error_of(R"({"type":"pose","time":"soon","x":1,"y":2})").find("'time'"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"type":"pose","time":-1,"x":1,"y":2})").find("'time'"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"type":"pose","time":1,"x":1})").find("'y'"), std::string::npos);
  // An out-of-range number fails in the JSON parser itself.
  EXPECT_NE(error_of(R"({"type":"pose","time":1,"x":1e999,"y":0})").find("not valid JSON"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"type":"pose","time":1,"x":1,"y":0,"velocity":-2})").find("'velocity'"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"type":"status","time":1,"status":"lost"})").find("'status'"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"type":"obstacle","time":1,"id":-3,"moving":false})").find("'id'"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"type":"obstacle","time":1,"id":3,"moving":"yes"})").find("'moving'"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"type":"obstacle","time":1,"id":3,"moving":false,"avoidance_time_s":-1})")
                .find("'avoidance_time_s'"),
            std::string::npos);
  std::string task = kTaskLine;
  EXPECT_NE(error_of(std::string(task).replace(task.find("95"), 2, "0")).find("'deadline_s'"),
            std::string::npos);
  EXPECT_NE(error_of(std::string(task).replace(task.find("\"t-1\""), 5, "\"\"")).find("'task_id'"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"type":"task","time":1,"task_id":"t","environment":"wh","home":{},)"
                     R"("goal":{"name":"b"},"deadline_s":5})")
                .find("'home'"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"type":"task","time":1,"task_id":"t","environment":"wh","home":{"x":1},)"
                     R"("goal":{"name":"b"},"deadline_s":5})")
                .find("'home'"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"type":"task","time":1,"task_id":"t","environment":"wh","home":{"name":"a"},)"
                     R"("goal":{"name":"b"},"deadline_s":5,"known_obstacles":[{"x":1}]})")
                .find("'known_obstacles[0].y'"),
            std::string::npos);
}

TEST(StreamAgentTest, BadLinesAreReportedWithTheirNumberAndTheAgentGoesOn) {
  RecordingAgentSink sink;
  TaskAgent agent("robot-1", sink);
  std::vector<std::string> errors;
  StreamAgent stream(agent, [&](const std::string& m) { errors.push_back(m); });

  std::stringstream in;
  in << kTaskLine << "\n"                                        // 1
     << R"({"type":"status","time":101,"status":"home_reached"})" << "\n"  // 2: wrong state
     << "garbage\n"                                              // 3: not JSON
     << "\n"                                                     // 4: blank
     << R"({"type":"pose","time":110,"x":5,"y":0})" << "\n"      // 5
     << R"({"type":"status","time":105,"status":"goal_reached"})" << "\n"  // 6: time backwards
     << R"({"type":"status","time":130,"status":"goal_reached"})" << "\n"  // 7
     << R"({"type":"status","time":160,"status":"home_reached"})" << "\n";  // 8
  const StreamStats s = stream.run(in);

  EXPECT_EQ(s.lines, 8u);
  EXPECT_EQ(s.applied, 4u);
  EXPECT_EQ(s.errors, 3u);
  ASSERT_EQ(errors.size(), 3u);
  EXPECT_EQ(errors[0].rfind("line 2: ", 0), 0u) << errors[0];
  EXPECT_NE(errors[0].find("home_reached"), std::string::npos);
  EXPECT_EQ(errors[1].rfind("line 3: ", 0), 0u) << errors[1];
  EXPECT_EQ(errors[2].rfind("line 6: ", 0), 0u) << errors[2];
  EXPECT_EQ(agent.state(), TaskAgent::State::Done);
  const auto f = sink.all<TaskFinished>();
  ASSERT_EQ(f.size(), 1u);
  EXPECT_DOUBLE_EQ(f[0].partial_time_s, 30.0);
  EXPECT_DOUBLE_EQ(f[0].total_time_s, 60.0);

  // Line numbers go on across runs.
  std::stringstream more("oops\n");
  stream.run(more);
  ASSERT_EQ(errors.size(), 4u);
  EXPECT_EQ(errors[3].rfind("line 9: ", 0), 0u) << errors[3];
}

// A sink that refuses what the wire refuses (as DdsAgentEventWriter does when a value does
// not fit, or when an event stays undelivered under back-pressure).
class RefusingSink : public RecordingAgentSink {
 public:
  void on_task_started(const TaskStarted& e) override {
    if (refuse_starts) throw std::runtime_error("dds: write refused; undelivered");
    RecordingAgentSink::on_task_started(e);
  }
  bool refuse_starts = false;
};

std::string task_line(const std::string& id, const std::string& extra = "") {
  return R"({"type":"task","time":100.0,"task_id":")" + id +
         R"(","environment":"wh","home":{"name":"dock-1","x":0,"y":0},)"
         R"("goal":{"x":30.5,"y":12},"deadline_s":95)" + extra + "}";
}

TEST(StreamAgentTest, ARejectedTaskLineLeavesTheAgentAsItWas) {
  RefusingSink sink;
  TaskAgent agent("robot-1", sink);
  std::vector<std::string> errors;
  StreamAgent stream(agent, [&](const std::string& m) { errors.push_back(m); });
  const std::string long_id(100, 'a');

  // Refused by the agent itself: a task id longer than the wire's 64 characters, a
  // deadline of 1e13 s, a start time in milliseconds, a station at 1e300 m, 300 known
  // obstacles (the wire carries 256), an over-long signature.
  std::string many;
  for (int i = 0; i < 300; ++i) many += std::string(i ? "," : "") + R"({"x":1,"y":2})";
  const std::vector<std::pair<std::string, std::string>> refused = {
      {task_line(long_id), "task_id: is 100 characters long, more than 64"},
      {R"({"type":"task","time":100.0,"task_id":"t","environment":"wh","home":{"x":0,"y":0},)"
       R"("goal":{"x":1,"y":1},"deadline_s":1e13})",
       "deadline_s: must be <= 1000000 s, got 1e+13"},
      {R"({"type":"task","time":1.7e12,"task_id":"t","environment":"wh","home":{"x":0,"y":0},)"
       R"("goal":{"x":1,"y":1},"deadline_s":10})",
       "started_at_s: must be <= 1e+11 s since the Unix epoch, got 1.7e+12"},
      {R"({"type":"task","time":100.0,"task_id":"t","environment":"wh","home":{"x":0,"y":0},)"
       R"("goal":{"x":1e300,"y":1},"deadline_s":10})",
       "route.goal: coordinates must be within +-100000 m, got (1e+300, 1)"},
      {task_line("t", R"(,"known_obstacles":[)" + many + "]"),
       "known_obstacles: must be <= 256, got 300"},
      {task_line("t", R"(,"obstacle_signature":")" + std::string(40, 's') + "\""),
       "route.obstacle_signature: is 40 characters long, more than 32"},
  };
  std::size_t n = 0;
  for (const auto& [line, reason] : refused) {
    SCOPED_TRACE(line.substr(0, 80));
    EXPECT_FALSE(stream.apply_line(line, ++n));
    ASSERT_EQ(errors.size(), n);
    EXPECT_NE(errors.back().find(reason), std::string::npos) << errors.back();
    EXPECT_EQ(agent.state(), TaskAgent::State::Idle);
    EXPECT_FALSE(agent.assignment().has_value());
  }
  // Refused by the sink (the wire): nothing changes either.
  sink.refuse_starts = true;
  EXPECT_FALSE(stream.apply_line(task_line("t-2"), ++n));
  EXPECT_EQ(agent.state(), TaskAgent::State::Idle);
  EXPECT_FALSE(agent.assignment().has_value());

  // A valid pose, goal and finish after the refused lines publish nothing for them.
  EXPECT_FALSE(stream.apply_line(R"({"type":"pose","time":110,"x":5,"y":0})", ++n));
  EXPECT_FALSE(stream.apply_line(R"({"type":"status","time":130,"status":"goal_reached"})", ++n));
  EXPECT_FALSE(stream.apply_line(R"({"type":"status","time":160,"status":"home_reached"})", ++n));
  EXPECT_TRUE(sink.events.empty());
  EXPECT_EQ(stream.stats().errors, n);

  // And the next good task runs.
  sink.refuse_starts = false;
  EXPECT_TRUE(stream.apply_line(task_line("t-3"), ++n));
  EXPECT_TRUE(stream.apply_line(R"({"type":"pose","time":110,"x":5,"y":0})", ++n));
  ASSERT_EQ(sink.all<TaskStarted>().size(), 1u);
  EXPECT_EQ(sink.all<TaskStarted>()[0].task_id, "t-3");
  ASSERT_EQ(sink.all<TaskProgress>().size(), 1u);
  EXPECT_EQ(sink.all<TaskProgress>()[0].task_id, "t-3");
}

TEST(StreamAgentTest, ImplausibleLinesInATaskAreRefusedAndTheTaskGoesOn) {
  RecordingAgentSink sink;
  TaskAgent agent("robot-1", sink);
  std::vector<std::string> errors;
  StreamAgent stream(agent, [&](const std::string& m) { errors.push_back(m); });
  std::size_t n = 0;
  ASSERT_TRUE(stream.apply_line(task_line("t-1"), ++n));
  const std::vector<std::pair<std::string, std::string>> refused = {
      {R"({"type":"pose","time":110,"x":1e300,"y":0})", "pose: coordinates must be within"},
      {R"({"type":"pose","time":110,"x":1,"y":0,"velocity":300})",
       "velocity_mps: must be <= 20 m/s, got 300"},
      {R"({"type":"obstacle","time":110,"id":1,"moving":false,"x":0,"y":-1e200})",
       "position: coordinates must be within"},
      {R"({"type":"obstacle","time":110,"id":1,"moving":false,"avoidance_time_s":1e13})",
       "avoidance_time_s: must be <= 1000000 s, got 1e+13"},
      {R"({"type":"status","time":1e13,"status":"goal_reached"})",
       "now_s: the task would have run 9999999999900 s, more than 1000000 s"},
  };
  for (const auto& [line, reason] : refused) {
    SCOPED_TRACE(line);
    EXPECT_FALSE(stream.apply_line(line, ++n));
    EXPECT_NE(errors.back().find(reason), std::string::npos) << errors.back();
    EXPECT_EQ(agent.state(), TaskAgent::State::Outbound);
  }
  EXPECT_EQ(sink.events.size(), 1u);  // the start only
  EXPECT_TRUE(agent.account().obstacles.empty());
  EXPECT_TRUE(stream.apply_line(R"({"type":"pose","time":110,"x":5,"y":0})", ++n));
  EXPECT_TRUE(stream.apply_line(R"({"type":"status","time":130,"status":"goal_reached"})", ++n));
  EXPECT_TRUE(stream.apply_line(R"({"type":"status","time":160,"status":"home_reached"})", ++n));
  const auto f = sink.all<TaskFinished>();
  ASSERT_EQ(f.size(), 1u);
  EXPECT_DOUBLE_EQ(f[0].total_time_s, 60.0);
}

TEST(StreamAgentTest, TheObstacleOverTheWireLimitIsRefusedAndTheTaskStaysUsable) {
  RecordingAgentSink sink;
  TaskAgent agent("robot-1", sink);
  std::vector<std::string> errors;
  StreamAgent stream(agent, [&](const std::string& m) { errors.push_back(m); });
  std::size_t n = 0;
  ASSERT_TRUE(stream.apply_line(task_line("t-1"), ++n));
  auto obstacle = [](int id, double avoidance_s) {
    return R"({"type":"obstacle","time":110,"id":)" + std::to_string(id) +
           R"(,"moving":false,"x":1,"y":1,"avoidance_time_s":)" + std::to_string(avoidance_s) +
           "}";
  };
  for (int id = 0; id < 128; ++id) ASSERT_TRUE(stream.apply_line(obstacle(id, 1.0), ++n));
  EXPECT_FALSE(stream.apply_line(obstacle(500, 1.0), ++n));
  EXPECT_NE(errors.back().find("obstacle id 500: the task already has 128 unknown-obstacle "
                               "entries, the wire limit"),
            std::string::npos)
      << errors.back();
  EXPECT_EQ(agent.account().obstacles.size(), 128u);
  // An obstacle already counted is still updated, and poses still go out.
  EXPECT_TRUE(stream.apply_line(obstacle(5, 3.0), ++n));
  EXPECT_TRUE(stream.apply_line(R"({"type":"pose","time":111,"x":5,"y":0})", ++n));
  ASSERT_EQ(sink.all<TaskProgress>().size(), 1u);
  EXPECT_EQ(sink.all<TaskProgress>()[0].obstacles.size(), 128u);
  EXPECT_TRUE(stream.apply_line(R"({"type":"status","time":130,"status":"goal_reached"})", ++n));
  // At the goal the way back has its own entries, within the same limit per task.
  EXPECT_FALSE(stream.apply_line(obstacle(1, 1.0), ++n));
  EXPECT_TRUE(stream.apply_line(R"({"type":"status","time":160,"status":"home_reached"})", ++n));
  const auto f = sink.all<TaskFinished>();
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].fixed_unknown_outbound, 128);
  EXPECT_EQ(f[0].fixed_unknown_return, 0);
  EXPECT_EQ(errors.size(), 2u);
}

TEST(StreamAgentTest, ExampleFileRunsCleanly) {
  std::ifstream in(PUNCTUAL_AGENT_EXAMPLE);
  ASSERT_TRUE(in) << PUNCTUAL_AGENT_EXAMPLE;
  RecordingAgentSink sink;
  TaskAgent agent("robot-1", sink);
  std::vector<std::string> errors;
  StreamAgent stream(agent, [&](const std::string& m) { errors.push_back(m); });
  stream.run(in);
  EXPECT_TRUE(errors.empty()) << errors.front();
  EXPECT_EQ(agent.state(), TaskAgent::State::Done);
  const auto g = sink.all<GoalReached>();
  ASSERT_EQ(g.size(), 1u);
  EXPECT_DOUBLE_EQ(g[0].cet_s, 46.0);
  EXPECT_EQ(g[0].fixed_unknown_outbound, 1);
  EXPECT_EQ(g[0].moving_unknown_outbound, 1);
  EXPECT_DOUBLE_EQ(g[0].fixed_avoidance_outbound_s, 4.5);
  const auto f = sink.all<TaskFinished>();
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].fixed_unknown_return, 1);
  EXPECT_DOUBLE_EQ(f[0].total_time_s, 93.0);
}

TEST(StreamAgentTest, ExampleStreamMeetsTheSameFixedObstacleOnBothLegs) {
  // The shipped example meets the fixed box of the way out again on the way back, under
  // the same tracker id: the paper's central assumption, so DifObstacles must be 0.
  std::ifstream in(PUNCTUAL_AGENT_EXAMPLE);
  ASSERT_TRUE(in) << PUNCTUAL_AGENT_EXAMPLE;
  RecordingAgentSink sink;
  TaskAgent agent("robot-1", sink);
  std::vector<std::string> errors;
  StreamAgent stream(agent, [&](const std::string& m) { errors.push_back(m); });
  stream.run(in);
  ASSERT_TRUE(errors.empty()) << errors.front();

  const TaskAccount& acc = agent.account();
  std::vector<std::uint32_t> fixed_out;
  std::vector<std::uint32_t> fixed_back;
  for (const UnknownObstacle& o : acc.obstacles) {
    if (!o.moving) (o.leg == Leg::Outbound ? fixed_out : fixed_back).push_back(o.id);
  }
  ASSERT_EQ(fixed_back.size(), 1u);
  EXPECT_EQ(fixed_out, fixed_back);  // the same tracker id on both legs

  const auto f = sink.all<TaskFinished>();
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].fixed_unknown_outbound, 1);
  EXPECT_EQ(f[0].fixed_unknown_return, f[0].fixed_unknown_outbound);
  EXPECT_EQ(test::dif_obstacles(f[0]), 0);
  // Each leg its own avoidance time: 4.5 s on the way out, 4.0 s on the way back.
  EXPECT_DOUBLE_EQ(acc.fixed_avoidance_outbound_s, 4.5);
  EXPECT_DOUBLE_EQ(acc.fixed_avoidance_return_s, 4.0);
}

}  // namespace
}  // namespace punctual
