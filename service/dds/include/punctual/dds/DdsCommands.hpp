#pragma once
/// Commands to the service over DDS: kTopicAuxiliaryCommand (keyed by environment,
/// TRANSIENT_LOCAL: a restarted service gets the current setting of every environment) and
/// kTopicEstimateRequest (not keyed). A fleet manager or a test writes them; the service
/// reads them. The replies come back on DdsServiceOutputReader::on_estimate.

#include <chrono>
#include <cstddef>
#include <functional>
#include <string>
#include <memory>

#include <punctual/core/Messages.hpp>
#include <punctual/dds/DdsAgentEvents.hpp>
#include <punctual/dds/DdsDispatcher.hpp>
#include <punctual/dds/DdsParticipant.hpp>

namespace punctual {

/// Publishes commands. Each call throws std::invalid_argument when a field exceeds its IDL
/// bound and std::runtime_error when DDS refuses the sample. Thread-safe.
class DdsCommandWriter {
 public:
  /// Creates the two writers on `participant` (which must outlive this object).
  explicit DdsCommandWriter(DdsParticipant& participant);
  ~DdsCommandWriter();
  DdsCommandWriter(const DdsCommandWriter&) = delete;
  DdsCommandWriter& operator=(const DdsCommandWriter&) = delete;

  /// Publishes on kTopicAuxiliaryCommand.
  void send_auxiliary(const AuxiliaryCommand& command);
  /// Publishes on kTopicEstimateRequest.
  void request_estimate(const EstimateRequest& request);

  /// Blocks until both topics have at least `readers` matched readers, at most `timeout`;
  /// true when reached.
  bool wait_for_readers(std::size_t readers, std::chrono::milliseconds timeout) const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

/// What a DdsCommandReader delivers. A reader is created only for the callbacks set.
struct CommandCallbacks {
  std::function<void(const AuxiliaryCommand&)> on_auxiliary;       ///< kTopicAuxiliaryCommand
  /// kTopicAuxiliaryCommand with its sender (the GUID prefix of the writer's participant,
  /// "01.0f.a2..."); used instead of on_auxiliary when set.
  std::function<void(const AuxiliaryCommand&, const std::string& sender)> on_auxiliary_from;
  std::function<void(const EstimateRequest&)> on_estimate_request;  ///< kTopicEstimateRequest
};

/// Receives commands and delivers them through a DdsDispatcher (serialised; share the
/// dispatcher of the DdsAgentEventReader to serialise with the agents' events).
class DdsCommandReader {
 public:
  /// Creates one reader per callback set. `participant` and `dispatcher` must outlive this.
  DdsCommandReader(DdsParticipant& participant, CommandCallbacks callbacks,
                   DdsDispatcher& dispatcher, RejectedCallback on_rejected = {});
  /// Detaches the listeners and deletes the readers.
  ~DdsCommandReader();
  DdsCommandReader(const DdsCommandReader&) = delete;
  DdsCommandReader& operator=(const DdsCommandReader&) = delete;

  /// Blocks until each created reader has at least `writers` matched writers, at most
  /// `timeout`; true when reached.
  bool wait_for_writers(std::size_t writers, std::chrono::milliseconds timeout) const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace punctual
