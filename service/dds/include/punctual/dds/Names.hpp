#pragma once
/// Topic names, type names, QoS profile names and wire bounds of the Punctual DDS data
/// space, in one place. The IDL is idl/Punctual.idl; the profiles are
/// deploy/qos/punctual_profiles.xml. Changing a name here changes the wire contract.

#include <cstddef>

#include <punctual/core/Plausibility.hpp>

namespace punctual::dds {

// ---- topic names ----------------------------------------------------------------------
/// Robot agent -> service: a task started (keyed by robot id).
/// The DDS partition every piece uses unless configured otherwise: not the empty default
/// partition, so that Punctual's pieces never talk to other DDS applications by accident.
inline constexpr const char* kDefaultPartition = "punctual";
/// Infix of a robot's own partition: an agent publishes its robot's events in
/// `<partition>/robot/<robot id>` (robot_partition()), where DDS Security grants can bind a
/// robot id to one identity; the service reads `<partition>` and `<partition>/robot/*`.
inline constexpr const char* kRobotPartitionInfix = "robot/";
/// Infix of an environment's (shard's) partition: with DdsConfig::environments set, the
/// traffic of environment E is in `<partition>/env/E` (environment_partition()) and its
/// robots' events in `<partition>/env/E/robot/<robot id>`.
inline constexpr const char* kEnvironmentPartitionInfix = "env/";
inline constexpr const char* kTopicTaskStarted = "punctual_task_started";
/// Robot agent -> service: periodic progress (keyed by robot id, best effort).
inline constexpr const char* kTopicTaskProgress = "punctual_task_progress";
/// Robot agent -> service: the robot reached its goal (keyed by robot id).
inline constexpr const char* kTopicGoalReached = "punctual_goal_reached";
/// Robot agent -> service: the task ended (keyed by robot id).
inline constexpr const char* kTopicTaskFinished = "punctual_task_finished";
/// Service -> clients: the prediction at goal (keyed by robot id, transient local).
inline constexpr const char* kTopicPrediction = "punctual_prediction";
/// Service -> clients: the judged outcome of a task (keyed by robot id).
inline constexpr const char* kTopicOutcome = "punctual_outcome";
/// Service -> clients: running figures per environment (keyed by environment).
inline constexpr const char* kTopicEnvironmentSummary = "punctual_environment_summary";
/// Fleet manager -> service: auxiliary mechanism on/off (keyed by environment).
inline constexpr const char* kTopicAuxiliaryCommand = "punctual_auxiliary_command";
/// Client -> service: estimate request for a route (not keyed).
inline constexpr const char* kTopicEstimateRequest = "punctual_estimate_request";
/// Service -> client: estimate reply (not keyed; match on request id).
inline constexpr const char* kTopicEstimateReply = "punctual_estimate_reply";
/// Service -> clients: a running task's miss risk (keyed by robot id, transient local).
inline constexpr const char* kTopicEarlyWarning = "punctual_early_warning";
/// Service -> agents and clients: the service took a task, at its start (keyed by robot id,
/// transient local).
inline constexpr const char* kTopicTaskAccepted = "punctual_task_accepted";

// ---- type names (as registered by fastddsgen and Cyclone idlc) -------------------------
/// Type of kTopicTaskStarted.
inline constexpr const char* kTypeTaskStarted = "punctual::msg::TaskStarted";
/// Type of kTopicTaskProgress.
inline constexpr const char* kTypeTaskProgress = "punctual::msg::TaskProgress";
/// Type of kTopicGoalReached.
inline constexpr const char* kTypeGoalReached = "punctual::msg::GoalReached";
/// Type of kTopicTaskFinished.
inline constexpr const char* kTypeTaskFinished = "punctual::msg::TaskFinished";
/// Type of kTopicPrediction.
inline constexpr const char* kTypePrediction = "punctual::msg::Prediction";
/// Type of kTopicOutcome.
inline constexpr const char* kTypeOutcome = "punctual::msg::Outcome";
/// Type of kTopicEnvironmentSummary.
inline constexpr const char* kTypeEnvironmentSummary = "punctual::msg::EnvironmentSummary";
/// Type of kTopicAuxiliaryCommand.
inline constexpr const char* kTypeAuxiliaryCommand = "punctual::msg::AuxiliaryCommand";
/// Type of kTopicEstimateRequest.
inline constexpr const char* kTypeEstimateRequest = "punctual::msg::EstimateRequest";
/// Type of kTopicEstimateReply.
inline constexpr const char* kTypeEstimateReply = "punctual::msg::EstimateReply";
/// Type of kTopicEarlyWarning.
inline constexpr const char* kTypeEarlyWarning = "punctual::msg::EarlyWarning";
/// Type of kTopicTaskAccepted.
inline constexpr const char* kTypeTaskAccepted = "punctual::msg::TaskAccepted";

// ---- QoS profile names (deploy/qos/punctual_profiles.xml) ------------------------------
/// Participant for deployment: Fast DDS default transports (UDPv4 + shared memory).
inline constexpr const char* kProfileParticipant = "punctual_participant";
/// Participant for one host: UDPv4 on 127.0.0.1 only, no multicast interface (tests, demo).
inline constexpr const char* kProfileParticipantLocal = "punctual_participant_local";
/// Participant for containers and network namespaces: UDPv4 on every interface, no shared
/// memory.
inline constexpr const char* kProfileParticipantUdp = "punctual_participant_udp";
/// Participant for IPv6-only sites: UDPv6 on every interface, no UDPv4, no shared memory.
inline constexpr const char* kProfileParticipantUdp6 = "punctual_participant_udp6";
/// Participant for one host over IPv6 only: UDPv6 on ::1 only, no shared memory (tests).
inline constexpr const char* kProfileParticipantLocal6 = "punctual_participant_local6";
/// Lifecycle events and outcomes: RELIABLE, VOLATILE, KEEP_LAST per key, liveliness.
inline constexpr const char* kProfileLifecycleWriter = "punctual_lifecycle_writer";
/// Reader side of kProfileLifecycleWriter.
inline constexpr const char* kProfileLifecycleReader = "punctual_lifecycle_reader";
/// Progress: BEST_EFFORT, KEEP_LAST 1 per key, liveliness.
inline constexpr const char* kProfileProgressWriter = "punctual_progress_writer";
/// Reader side of kProfileProgressWriter.
inline constexpr const char* kProfileProgressReader = "punctual_progress_reader";
/// Current state (predictions, early warnings, task acceptances, summaries, auxiliary
/// commands): RELIABLE,
/// TRANSIENT_LOCAL, KEEP_LAST 1 per key, so a late joiner gets the latest value of every key.
inline constexpr const char* kProfileStateWriter = "punctual_state_writer";
/// Reader side of kProfileStateWriter (must also ask for TRANSIENT_LOCAL).
inline constexpr const char* kProfileStateReader = "punctual_state_reader";
/// The service's keyed outputs but outcomes (predictions, early warnings, task acceptances,
/// summaries): kProfileStateWriter with OWNERSHIP EXCLUSIVE, so that a reader takes each
/// key's samples from the strongest live service (the leader) only.
inline constexpr const char* kProfileOutputWriter = "punctual_output_writer";
/// Reader side of kProfileOutputWriter (must also ask for EXCLUSIVE ownership).
inline constexpr const char* kProfileOutputReader = "punctual_output_reader";
/// Outcomes: kProfileLifecycleWriter with OWNERSHIP EXCLUSIVE.
inline constexpr const char* kProfileOutcomeWriter = "punctual_outcome_writer";
/// Reader side of kProfileOutcomeWriter (must also ask for EXCLUSIVE ownership).
inline constexpr const char* kProfileOutcomeReader = "punctual_outcome_reader";
/// Requests and replies: RELIABLE, VOLATILE, KEEP_LAST 64, not keyed.
inline constexpr const char* kProfileRequestWriter = "punctual_request_writer";
/// Reader side of kProfileRequestWriter.
inline constexpr const char* kProfileRequestReader = "punctual_request_reader";

/// Every writer and reader profile name, checked at participant creation.
inline constexpr const char* kEndpointProfiles[] = {
    kProfileLifecycleWriter, kProfileLifecycleReader, kProfileProgressWriter,
    kProfileProgressReader,  kProfileStateWriter,     kProfileStateReader,
    kProfileRequestWriter,   kProfileRequestReader,   kProfileOutputWriter,
    kProfileOutputReader,    kProfileOutcomeWriter,   kProfileOutcomeReader,
};

// ---- wire limits (idl/README.md) -------------------------------------------------------
// The IDL's strings and sequences are unbounded so that a reader sees the real length of
// what arrives; these limits are checked by the converters on both sides (a longer value is
// refused when written, and rejected with its field when read). They are the core's
// (Plausibility.hpp), which the robot agent checks before publishing.
/// Longest task, robot or request id, characters.
inline constexpr std::size_t kMaxIdLength = kWireMaxIdLength;
/// Longest environment id or station name, characters.
inline constexpr std::size_t kMaxNameLength = kWireMaxIdLength;
/// Longest known-obstacle signature, characters.
inline constexpr std::size_t kMaxSignatureLength = kWireMaxSignatureLength;
/// Most known obstacles in a TaskStarted.
inline constexpr std::size_t kMaxKnownObstacles = kWireMaxKnownObstacles;
/// Most unknown-obstacle entries (one per obstacle and leg) in a TaskProgress.
inline constexpr std::size_t kMaxUnknownObstacles = kWireMaxUnknownObstacles;

}  // namespace punctual::dds
