// Fuzz target: what a DDS reader of ours does with a received sample. The first byte picks
// one of the twelve wire types (idl/Punctual.idl); the rest is the serialized payload
// (encapsulation and CDR), deserialized by the type support our readers register (the
// generated one behind CheckedSupport, service/dds/src/Endpoints.hpp), then converted to
// the plain message (from_idl) and back (to_idl). A malformed sample must be refused (false, or std::invalid_argument from the
// converter), never crash or throw anything else into the middleware's thread.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include <fastdds/rtps/common/SerializedPayload.h>

#include <punctual/agent/TaskAcceptance.hpp>
#include <punctual/dds/Converters.hpp>
#include <punctual/idl/PunctualPubSubTypes.h>

#include "Endpoints.hpp"

namespace {

using namespace punctual;

template <typename Support, typename Wire>
void one(const std::uint8_t* data, std::size_t size) {
  detail::CheckedSupport<Support> support;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(size));
  if (size > 0) std::memcpy(payload.data, data, size);
  payload.length = static_cast<std::uint32_t>(size);
  Wire wire;
  if (!support.deserialize(&payload, &wire)) return;
  try {
    const auto plain = punctual::dds::from_idl(wire);
    const Wire again = punctual::dds::to_idl(plain);
    (void)again;
    if constexpr (std::is_same_v<Wire, msg::TaskAccepted>) {
      (void)describe_acceptance(plain);
    }
  } catch (const std::invalid_argument&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::uint8_t kind = data[0];
  ++data;
  --size;
  switch (kind % 12) {
    case 0: one<msg::TaskStartedPubSubType, msg::TaskStarted>(data, size); break;
    case 1: one<msg::TaskProgressPubSubType, msg::TaskProgress>(data, size); break;
    case 2: one<msg::GoalReachedPubSubType, msg::GoalReached>(data, size); break;
    case 3: one<msg::TaskFinishedPubSubType, msg::TaskFinished>(data, size); break;
    case 4: one<msg::PredictionPubSubType, msg::Prediction>(data, size); break;
    case 5: one<msg::EarlyWarningPubSubType, msg::EarlyWarning>(data, size); break;
    case 6: one<msg::TaskAcceptedPubSubType, msg::TaskAccepted>(data, size); break;
    case 7: one<msg::OutcomePubSubType, msg::Outcome>(data, size); break;
    case 8: one<msg::EnvironmentSummaryPubSubType, msg::EnvironmentSummary>(data, size); break;
    case 9: one<msg::AuxiliaryCommandPubSubType, msg::AuxiliaryCommand>(data, size); break;
    case 10: one<msg::EstimateRequestPubSubType, msg::EstimateRequest>(data, size); break;
    case 11: one<msg::EstimateReplyPubSubType, msg::EstimateReply>(data, size); break;
  }
  return 0;
}
