// Cyclone DDS interop: predictions and task acceptances published by DdsServiceOutputWriter
// (Fast DDS) are received by a C reader built with Cyclone DDS from the same IDL, with every
// field intact. The reader runs with the configuration we ship to integrators,
// deploy/interop/cyclonedds.xml, loaded as a file; a missing or broken file fails the tests.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <punctual/dds/DdsServiceOutput.hpp>
#include <punctual/dds/Names.hpp>

#include "Samples.hpp"
#include "TestSupport.hpp"

namespace punctual {
namespace {

using namespace punctual::test;
using std::chrono::milliseconds;
using std::chrono::seconds;

using Fields = std::map<std::string, std::string>;

std::string cyclone_uri(const std::string& path) { return "CYCLONEDDS_URI=file://" + path; }

// The reader with the shipped configuration (or `config`), on our test domain.
std::unique_ptr<ChildProcess> start_cyclone(const std::string& partition, std::size_t count,
                                            const char* topic,
                                            const std::string& config = PUNCTUAL_CYCLONE_CONFIG) {
  return std::make_unique<ChildProcess>(
      std::vector<std::string>{PUNCTUAL_CYCLONE_READER, std::to_string(test_domain()), partition,
                               std::to_string(count), "30", topic},
      std::vector<std::string>{cyclone_uri(config)});
}

Fields parse_fields(const std::string& line) {
  Fields fields;
  std::istringstream in(line);
  std::string word;
  in >> word;  // "prediction", "task_accepted"
  while (in >> word) {
    const auto eq = word.find('=');
    if (eq != std::string::npos) fields[word.substr(0, eq)] = word.substr(eq + 1);
  }
  return fields;
}

double num(const Fields& f, const std::string& key) {
  auto it = f.find(key);
  EXPECT_NE(it, f.end()) << "missing field " << key;
  return it == f.end() ? -1e300 : std::strtod(it->second.c_str(), nullptr);
}

// Equal, or NaN on both sides (the reader prints NaN as "nan").
void expect_same(const Fields& f, const std::string& key, double expected) {
  const double got = num(f, key);
  EXPECT_TRUE((std::isnan(expected) && std::isnan(got)) || got == expected)
      << key << ": " << got << " vs " << expected;
}

// Reads sample lines until `count` distinct robots arrived (at most 15 s per line).
std::map<std::string, Fields> read_by_robot(ChildProcess& cyclone, std::size_t count) {
  std::map<std::string, Fields> received;
  std::string line;
  while (received.size() < count && cyclone.read_line(line, seconds(15))) {
    if (line == "matched") continue;
    const Fields fields = parse_fields(line);
    EXPECT_EQ(fields.count("robot_id"), 1u) << line;
    if (fields.count("robot_id") == 1) received[fields.at("robot_id")] = fields;
  }
  return received;
}

void expect_matches(const PredictionMessage& m, const Fields& f) {
  const Prediction& p = m.prediction;
  EXPECT_EQ(f.at("robot_id"), m.robot_id);
  EXPECT_EQ(f.at("task_id"), m.task_id);
  EXPECT_EQ(f.at("environment"), m.environment);
  EXPECT_EQ(num(f, "mode"), static_cast<double>(p.mode));
  EXPECT_EQ(num(f, "verdict"), static_cast<double>(p.verdict));
  EXPECT_EQ(num(f, "history_count"), static_cast<double>(p.history_count));
  EXPECT_EQ(num(f, "min_history"), static_cast<double>(p.min_history));
  EXPECT_EQ(num(f, "deadline_s"), p.deadline_s);
  EXPECT_EQ(num(f, "cet_s"), p.cet_s);
  EXPECT_EQ(num(f, "pat_s"), p.pat_s);
  EXPECT_EQ(num(f, "tat_s"), p.tat_s);
  EXPECT_EQ(num(f, "tafo_s"), p.tafo_s);
  EXPECT_EQ(num(f, "tafo_formula_s"), p.tafo_formula_s);
  EXPECT_EQ(num(f, "tmo_s"), p.tmo_s);
  EXPECT_EQ(num(f, "auxiliary_correction_s"), p.auxiliary_correction_s);
  EXPECT_EQ(num(f, "criterion"), static_cast<double>(p.criterion));
  EXPECT_EQ(num(f, "auxiliary_class"), static_cast<double>(p.auxiliary_class));
  EXPECT_EQ(num(f, "auxiliary_count"), static_cast<double>(p.auxiliary_count));
  EXPECT_EQ(num(f, "reduced"), p.reduced ? 1.0 : 0.0);
  EXPECT_EQ(num(f, "remaining_s"), p.remaining_s);
  EXPECT_EQ(num(f, "estimated_return_s"), p.estimated_return_s);
  EXPECT_EQ(num(f, "estimated_return_base_s"), p.estimated_return_base_s);
  EXPECT_EQ(num(f, "slack_s"), p.slack_s);
  EXPECT_EQ(num(f, "made_at_s"), m.made_at_s);
}

void expect_matches(const TaskAcceptedMessage& m, const Fields& f) {
  EXPECT_EQ(f.at("robot_id"), m.robot_id);
  EXPECT_EQ(f.at("task_id"), m.task_id);
  EXPECT_EQ(f.at("environment"), m.environment);
  EXPECT_EQ(num(f, "mode"), static_cast<double>(m.mode));
  EXPECT_EQ(num(f, "history_count"), static_cast<double>(m.history_count));
  EXPECT_EQ(num(f, "min_history"), static_cast<double>(m.min_history));
  expect_same(f, "pat_s", m.pat_s);
  expect_same(f, "tat_s", m.tat_s);
  EXPECT_EQ(num(f, "deadline_s"), m.deadline_s);
  expect_same(f, "expected_total_s", m.expected_total_s);
  EXPECT_EQ(num(f, "auxiliary_count"), static_cast<double>(m.auxiliary_count));
  EXPECT_EQ(num(f, "criterion"), static_cast<double>(m.criterion));
  EXPECT_EQ(num(f, "accepted_at_s"), m.accepted_at_s);
}

TEST(CycloneInterop, TheShippedConfigurationIsAFileThatExists) {
  std::ifstream in(PUNCTUAL_CYCLONE_CONFIG);
  ASSERT_TRUE(in.good()) << PUNCTUAL_CYCLONE_CONFIG;
  const std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // What the integrator's section in idl/README.md says it holds.
  EXPECT_NE(xml.find("<Peers>"), std::string::npos);
  EXPECT_NE(xml.find("<SPDPInterval>"), std::string::npos);
}

// Cyclone does not fall back to defaults on a bad file: the tests below, which run the
// reader with the shipped file, would fail if it were missing or broken.
TEST(CycloneInterop, CycloneRefusesAMissingOrBrokenConfiguration) {
  const std::string partition = unique_partition();
  {
    auto cyclone = start_cyclone(partition, 1, dds::kTopicPrediction,
                                 "/nonexistent/punctual/cyclonedds.xml");
    std::string line;
    EXPECT_FALSE(cyclone->read_line(line, seconds(15)) && line == "ready") << line;
    EXPECT_EQ(cyclone->wait_exit(seconds(15)), 1);
  }
  {
    std::ifstream in(PUNCTUAL_CYCLONE_CONFIG);
    std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    xml.resize(xml.size() / 2);  // cut in the middle: not well-formed
    const std::string broken = "/tmp/punctual_cyclone_broken_" + std::to_string(::getpid()) + ".xml";
    std::ofstream(broken) << xml;
    auto cyclone = start_cyclone(partition, 1, dds::kTopicPrediction, broken);
    std::string line;
    EXPECT_FALSE(cyclone->read_line(line, seconds(15)) && line == "ready") << line;
    EXPECT_EQ(cyclone->wait_exit(seconds(15)), 1);
    std::remove(broken.c_str());
  }
}

TEST(CycloneInterop, CycloneReaderReceivesOurPredictions) {
  const std::string partition = unique_partition();
  DdsParticipant participant(local_config(partition, "punctual_test_interop"));
  DdsServiceOutputWriter writer(participant);

  std::vector<PredictionMessage> sent;
  sent.push_back(sample_prediction("robot-c0", -4.75));
  PredictionMessage meet = sample_prediction("robot-c1", 12.5);
  meet.prediction.verdict = Verdict::Meet;
  meet.prediction.reduced = false;
  meet.prediction.criterion = CriterionKind::LatestN;
  meet.prediction.auxiliary_class = MajorityClass::Tie;
  sent.push_back(meet);
  PredictionMessage learning = sample_prediction("robot-c2", 0.0);
  learning.prediction.mode = Mode::Learning;
  learning.prediction.verdict = Verdict::Unknown;
  learning.prediction.history_count = 3;
  learning.task_id = "task-learning-0001";
  sent.push_back(learning);

  auto cyclone = start_cyclone(partition, sent.size(), dds::kTopicPrediction);
  std::string line;
  ASSERT_TRUE(cyclone->read_line(line, seconds(15))) << "Cyclone reader did not start";
  ASSERT_EQ(line, "ready");
  ASSERT_TRUE(writer.wait_for_prediction_readers(1, seconds(20)))
      << "the Cyclone reader was not discovered";

  for (const PredictionMessage& m : sent) writer.publish_prediction(m);

  const auto received = read_by_robot(*cyclone, sent.size());
  ASSERT_EQ(received.size(), sent.size()) << "Cyclone received " << received.size();
  for (const PredictionMessage& m : sent) {
    SCOPED_TRACE(m.robot_id);
    ASSERT_EQ(received.count(m.robot_id), 1u);
    expect_matches(m, received.at(m.robot_id));
  }
  EXPECT_EQ(cyclone->wait_exit(seconds(10)), 0);
}

TEST(CycloneInterop, ACycloneReaderOfOneEnvironmentReceivesThatShardsPredictionsOnly) {
  // Sharded instances publish in <partition>/env/<id> (idl/README.md): a Cyclone reader
  // subscribed to wh-a's partition gets wh-a's instance's predictions, not wh-b's.
  const std::string partition = unique_partition();
  DdsConfig a = local_config(partition, "punctual_test_interop_a");
  a.environments = {"wh-a"};
  DdsConfig b = local_config(partition, "punctual_test_interop_b");
  b.environments = {"wh-b"};
  DdsParticipant service_a(a);
  DdsParticipant service_b(b);
  DdsServiceOutputWriter writer_a(service_a);
  DdsServiceOutputWriter writer_b(service_b);
  auto cyclone = start_cyclone(environment_partition(partition, "wh-a"), 1,
                               dds::kTopicPrediction);
  std::string line;
  ASSERT_TRUE(cyclone->read_line(line, seconds(15))) << "Cyclone reader did not start";
  ASSERT_EQ(line, "ready");
  ASSERT_TRUE(writer_a.wait_for_prediction_readers(1, seconds(20)))
      << "the Cyclone reader was not discovered";
  PredictionMessage other = sample_prediction("robot-cb", 1.0);
  other.environment = "wh-b";
  writer_b.publish_prediction(other);  // first: it would be the one read if it came through
  PredictionMessage own = sample_prediction("robot-ca", 2.0);
  own.environment = "wh-a";
  writer_a.publish_prediction(own);
  const auto received = read_by_robot(*cyclone, 1);
  ASSERT_EQ(received.size(), 1u);
  ASSERT_EQ(received.count("robot-ca"), 1u);
  expect_matches(own, received.at("robot-ca"));
  EXPECT_EQ(cyclone->wait_exit(seconds(10)), 0);
}

TEST(CycloneInterop, CycloneReaderReceivesOurTaskAcceptances) {
  const std::string partition = unique_partition();
  DdsParticipant participant(local_config(partition, "punctual_test_interop"));
  DdsServiceOutputWriter writer(participant);
  const std::vector<TaskAcceptedMessage> sent = {
      sample_task_accepted("robot-c0"), sample_task_accepted_unknown_route("robot-c1")};

  auto cyclone = start_cyclone(partition, sent.size(), dds::kTopicTaskAccepted);
  std::string line;
  ASSERT_TRUE(cyclone->read_line(line, seconds(15))) << "Cyclone reader did not start";
  ASSERT_EQ(line, "ready");
  ASSERT_TRUE(writer.wait_for_task_accepted_readers(1, seconds(20)))
      << "the Cyclone reader was not discovered";
  for (const TaskAcceptedMessage& m : sent) writer.publish_task_accepted(m);

  const auto received = read_by_robot(*cyclone, sent.size());
  ASSERT_EQ(received.size(), sent.size()) << "Cyclone received " << received.size();
  for (const TaskAcceptedMessage& m : sent) {
    SCOPED_TRACE(m.robot_id);
    ASSERT_EQ(received.count(m.robot_id), 1u);
    expect_matches(m, received.at(m.robot_id));
  }
  EXPECT_EQ(cyclone->wait_exit(seconds(10)), 0);
}

// A Fast DDS participant that appears after the Cyclone reader is running (an agent, a
// restarted service) is found within seconds. On one host Fast DDS's multicast
// announcements reach the reader (about 0.1 s here); across hosts the shipped file's peers
// and 1 s announcement period are what bound the delay (see the file's comments).
TEST(CycloneInterop, CycloneReaderFindsAParticipantThatStartsAfterIt) {
  const std::string partition = unique_partition();
  auto cyclone = start_cyclone(partition, 1, dds::kTopicTaskAccepted);
  std::string line;
  ASSERT_TRUE(cyclone->read_line(line, seconds(15))) << "Cyclone reader did not start";
  ASSERT_EQ(line, "ready");

  const auto started = std::chrono::steady_clock::now();
  DdsParticipant participant(local_config(partition, "punctual_test_interop_late"));
  DdsServiceOutputWriter writer(participant);
  ASSERT_TRUE(writer.wait_for_task_accepted_readers(1, seconds(5)))
      << "the late participant was not found by the Cyclone reader within 5 s";
  const double found_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  std::printf("late participant matched by Cyclone after %.2f s\n", found_s);
  writer.publish_task_accepted(sample_task_accepted("robot-late"));
  const auto received = read_by_robot(*cyclone, 1);
  ASSERT_EQ(received.count("robot-late"), 1u);
  expect_matches(sample_task_accepted("robot-late"), received.at("robot-late"));
  EXPECT_EQ(cyclone->wait_exit(seconds(10)), 0);
}

}  // namespace
}  // namespace punctual
