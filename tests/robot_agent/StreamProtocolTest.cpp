#include <punctual/agent/StreamProtocol.hpp>

#include <fstream>
#include <sstream>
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
