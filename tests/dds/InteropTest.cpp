// Cyclone DDS interop: predictions published by DdsServiceOutputWriter (Fast DDS) are
// received by a C reader built with Cyclone DDS from the same IDL, with every field intact.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <punctual/dds/DdsServiceOutput.hpp>

#include "Samples.hpp"
#include "TestSupport.hpp"

namespace punctual {
namespace {

using namespace punctual::test;
using std::chrono::seconds;

// Cyclone on the loopback interface only, unicast discovery towards 127.0.0.1 (the
// loopback interface does not carry multicast for Cyclone).
const char* kCycloneConfig =
    "CYCLONEDDS_URI=<CycloneDDS><Domain id=\"any\"><General><Interfaces>"
    "<NetworkInterface address=\"127.0.0.1\"/></Interfaces><AllowMulticast>false</AllowMulticast>"
    "</General><Discovery><ParticipantIndex>auto</ParticipantIndex>"
    "<MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>"
    "<Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery></Domain></CycloneDDS>";

std::map<std::string, std::string> parse_fields(const std::string& line) {
  std::map<std::string, std::string> fields;
  std::istringstream in(line);
  std::string word;
  in >> word;  // "prediction"
  while (in >> word) {
    const auto eq = word.find('=');
    if (eq != std::string::npos) fields[word.substr(0, eq)] = word.substr(eq + 1);
  }
  return fields;
}

double num(const std::map<std::string, std::string>& f, const std::string& key) {
  auto it = f.find(key);
  EXPECT_NE(it, f.end()) << "missing field " << key;
  return it == f.end() ? -1e300 : std::strtod(it->second.c_str(), nullptr);
}

void expect_matches(const PredictionMessage& m, const std::map<std::string, std::string>& f) {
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

  ChildProcess cyclone({PUNCTUAL_CYCLONE_READER, std::to_string(test_domain()), partition,
                        std::to_string(sent.size()), "30"},
                       {kCycloneConfig});
  std::string line;
  ASSERT_TRUE(cyclone.read_line(line, seconds(15))) << "Cyclone reader did not start";
  ASSERT_EQ(line, "ready");
  ASSERT_TRUE(writer.wait_for_prediction_readers(1, seconds(20)))
      << "the Cyclone reader was not discovered";

  for (const PredictionMessage& m : sent) writer.publish_prediction(m);

  std::map<std::string, std::map<std::string, std::string>> received;
  while (received.size() < sent.size() && cyclone.read_line(line, seconds(15))) {
    const auto fields = parse_fields(line);
    ASSERT_EQ(fields.count("robot_id"), 1u) << line;
    received[fields.at("robot_id")] = fields;
  }
  ASSERT_EQ(received.size(), sent.size()) << "Cyclone received " << received.size();
  for (const PredictionMessage& m : sent) {
    SCOPED_TRACE(m.robot_id);
    ASSERT_EQ(received.count(m.robot_id), 1u);
    expect_matches(m, received.at(m.robot_id));
  }
  EXPECT_EQ(cyclone.wait_exit(seconds(10)), 0);
}

}  // namespace
}  // namespace punctual
