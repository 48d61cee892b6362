// Writes the seed corpus of the converters fuzz target: one serialized sample of each wire
// type (the samples of the DDS tests), prefixed with the type's selector byte, into the
// folder given as the only argument.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include <fastdds/rtps/common/SerializedPayload.h>

#include <punctual/dds/Converters.hpp>
#include <punctual/idl/PunctualPubSubTypes.h>

#include "../dds/Samples.hpp"

namespace {

using namespace punctual;

template <typename Support, typename Plain>
void write(const std::string& dir, std::uint8_t kind, const char* name, const Plain& plain) {
  Support support;
  auto wire = dds::to_idl(plain);
  eprosima::fastrtps::rtps::SerializedPayload_t payload(support.m_typeSize);
  if (!support.serialize(&wire, &payload)) {
    std::fprintf(stderr, "cannot serialize %s\n", name);
    std::exit(1);
  }
  std::ofstream out(dir + "/" + name + ".cdr", std::ios::binary);
  out.put(static_cast<char>(kind));
  out.write(reinterpret_cast<const char*>(payload.data), payload.length);
  if (!out) {
    std::fprintf(stderr, "cannot write %s/%s.cdr\n", dir.c_str(), name);
    std::exit(1);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s DIR\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  using namespace punctual::test;
  write<msg::TaskStartedPubSubType>(dir, 0, "task_started", sample_task_started());
  write<msg::TaskProgressPubSubType>(dir, 1, "task_progress", sample_progress());
  write<msg::GoalReachedPubSubType>(dir, 2, "goal_reached", sample_goal());
  write<msg::TaskFinishedPubSubType>(dir, 3, "task_finished", sample_finished());
  write<msg::PredictionPubSubType>(dir, 4, "prediction", sample_prediction());
  EarlyWarningMessage warning;
  warning.task_id = "t-1";
  warning.robot_id = "robot-7";
  warning.environment = "warehouse-a";
  warning.leg = Leg::Return;
  warning.elapsed_s = 40.0;
  warning.deadline_s = 95.0;
  warning.miss_probability = 0.8;
  warning.expected_total_s = 101.0;
  warning.sigma_s = 4.0;
  warning.warning = true;
  warning.history_count = 12;
  write<msg::EarlyWarningPubSubType>(dir, 5, "early_warning", warning);
  write<msg::TaskAcceptedPubSubType>(dir, 6, "task_accepted", sample_task_accepted());
  write<msg::OutcomePubSubType>(dir, 7, "outcome", sample_outcome());
  write<msg::EnvironmentSummaryPubSubType>(dir, 8, "summary", sample_summary());
  write<msg::AuxiliaryCommandPubSubType>(dir, 9, "auxiliary_command", sample_auxiliary());
  write<msg::EstimateRequestPubSubType>(dir, 10, "estimate_request", sample_request());
  write<msg::EstimateReplyPubSubType>(dir, 11, "estimate_reply", sample_reply());
  return 0;
}
