#include <punctual/dds/DdsServiceOutput.hpp>

#include <punctual/dds/Converters.hpp>
#include <punctual/dds/Names.hpp>
#include <punctual/idl/PunctualPubSubTypes.h>

#include "Endpoints.hpp"
#include "ReaderSupport.hpp"

namespace punctual {

using detail::TypedReader;
using detail::TypedWriter;

class DdsServiceOutputWriter::Impl {
 public:
  Impl(DdsParticipant::Impl& p, const DdsServiceOutputOptions& options)
      : prediction(p, dds::kTopicPrediction, dds::kProfileOutputWriter),
        outcome(p, dds::kTopicOutcome, dds::kProfileOutcomeWriter),
        summary(p, dds::kTopicEnvironmentSummary, dds::kProfileOutputWriter),
        estimate(p, dds::kTopicEstimateReply, dds::kProfileRequestWriter),
        task_accepted(p, dds::kTopicTaskAccepted, dds::kProfileOutputWriter) {
    if (options.early_warning) {
      early_warning = std::make_unique<EarlyWarningWriter>(p, dds::kTopicEarlyWarning,
                                                           dds::kProfileOutputWriter);
    }
    set_strength(options.ownership_strength);
  }

  void set_strength(std::int32_t strength) {
    prediction.set_ownership_strength(strength);
    outcome.set_ownership_strength(strength);
    summary.set_ownership_strength(strength);
    task_accepted.set_ownership_strength(strength);
    if (early_warning) early_warning->set_ownership_strength(strength);
  }

  using EarlyWarningWriter = TypedWriter<msg::EarlyWarning, msg::EarlyWarningPubSubType>;
  TypedWriter<msg::Prediction, msg::PredictionPubSubType> prediction;
  TypedWriter<msg::Outcome, msg::OutcomePubSubType> outcome;
  TypedWriter<msg::EnvironmentSummary, msg::EnvironmentSummaryPubSubType> summary;
  TypedWriter<msg::EstimateReply, msg::EstimateReplyPubSubType> estimate;
  TypedWriter<msg::TaskAccepted, msg::TaskAcceptedPubSubType> task_accepted;
  std::unique_ptr<EarlyWarningWriter> early_warning;  // only when asked for
};

DdsServiceOutputWriter::DdsServiceOutputWriter(DdsParticipant& participant,
                                               DdsServiceOutputOptions options)
    : impl_(std::make_unique<Impl>(participant.impl(), options)) {}

DdsServiceOutputWriter::~DdsServiceOutputWriter() = default;

void DdsServiceOutputWriter::set_ownership_strength(std::int32_t strength) {
  impl_->set_strength(strength);
}

void DdsServiceOutputWriter::publish_prediction(const PredictionMessage& message) {
  msg::Prediction wire = dds::to_idl(message);
  impl_->prediction.write_keyed(wire, message.robot_id);
}

void DdsServiceOutputWriter::publish_outcome(const OutcomeMessage& message) {
  msg::Outcome wire = dds::to_idl(message);
  impl_->outcome.write_keyed(wire, message.robot_id);
}

void DdsServiceOutputWriter::publish_summary(const EnvironmentSummary& summary) {
  msg::EnvironmentSummary wire = dds::to_idl(summary);
  impl_->summary.write(wire);
}

void DdsServiceOutputWriter::publish_estimate(const EstimateReply& reply) {
  msg::EstimateReply wire = dds::to_idl(reply);
  impl_->estimate.write(wire);
}

void DdsServiceOutputWriter::publish_early_warning(const EarlyWarningMessage& message) {
  if (!impl_->early_warning) return;
  msg::EarlyWarning wire = dds::to_idl(message);
  impl_->early_warning->write_keyed(wire, message.robot_id);
}

void DdsServiceOutputWriter::publish_task_accepted(const TaskAcceptedMessage& message) {
  msg::TaskAccepted wire = dds::to_idl(message);
  impl_->task_accepted.write_keyed(wire, message.robot_id);
}

bool DdsServiceOutputWriter::wait_for_readers(std::size_t readers,
                                              std::chrono::milliseconds timeout) const {
  return detail::poll_until(
      [&] {
        return impl_->prediction.matched() >= readers && impl_->outcome.matched() >= readers &&
               impl_->summary.matched() >= readers && impl_->estimate.matched() >= readers;
      },
      timeout);
}

bool DdsServiceOutputWriter::wait_for_prediction_readers(std::size_t readers,
                                                         std::chrono::milliseconds timeout) const {
  return detail::poll_until([&] { return impl_->prediction.matched() >= readers; }, timeout);
}

bool DdsServiceOutputWriter::wait_for_early_warning_readers(
    std::size_t readers, std::chrono::milliseconds timeout) const {
  if (!impl_->early_warning) return false;
  return detail::poll_until([&] { return impl_->early_warning->matched() >= readers; },
                            timeout);
}

bool DdsServiceOutputWriter::wait_for_task_accepted_readers(
    std::size_t readers, std::chrono::milliseconds timeout) const {
  return detail::poll_until([&] { return impl_->task_accepted.matched() >= readers; }, timeout);
}

bool DdsServiceOutputWriter::wait_for_acknowledgments(std::chrono::milliseconds timeout) const {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  auto left = [&] {
    return std::max(std::chrono::milliseconds(0),
                    std::chrono::duration_cast<std::chrono::milliseconds>(
                        deadline - std::chrono::steady_clock::now()));
  };
  return impl_->prediction.wait_acked(left()) && impl_->outcome.wait_acked(left()) &&
         impl_->summary.wait_acked(left()) && impl_->estimate.wait_acked(left()) &&
         impl_->task_accepted.wait_acked(left()) &&
         (!impl_->early_warning || impl_->early_warning->wait_acked(left()));
}

class DdsServiceOutputReader::Impl {
 public:
  Impl(DdsParticipant::Impl& p, const ServiceOutputCallbacks& cb, DdsDispatcher& d,
       const RejectedCallback& rejected)
      : prediction(detail::make_reader<msg::Prediction, msg::PredictionPubSubType>(
            p, dds::kTopicPrediction, dds::kProfileOutputReader, d, cb.on_prediction, rejected)),
        outcome(detail::make_reader<msg::Outcome, msg::OutcomePubSubType>(
            p, dds::kTopicOutcome, dds::kProfileOutcomeReader, d, cb.on_outcome, rejected)),
        summary(detail::make_reader<msg::EnvironmentSummary, msg::EnvironmentSummaryPubSubType>(
            p, dds::kTopicEnvironmentSummary, dds::kProfileOutputReader, d, cb.on_summary,
            rejected)),
        estimate(detail::make_reader<msg::EstimateReply, msg::EstimateReplyPubSubType>(
            p, dds::kTopicEstimateReply, dds::kProfileRequestReader, d, cb.on_estimate,
            rejected)),
        early_warning(detail::make_reader<msg::EarlyWarning, msg::EarlyWarningPubSubType>(
            p, dds::kTopicEarlyWarning, dds::kProfileOutputReader, d, cb.on_early_warning,
            rejected)),
        task_accepted(detail::make_reader<msg::TaskAccepted, msg::TaskAcceptedPubSubType>(
            p, dds::kTopicTaskAccepted, dds::kProfileOutputReader, d, cb.on_task_accepted,
            rejected)) {}

  std::unique_ptr<TypedReader<msg::Prediction, msg::PredictionPubSubType>> prediction;
  std::unique_ptr<TypedReader<msg::Outcome, msg::OutcomePubSubType>> outcome;
  std::unique_ptr<TypedReader<msg::EnvironmentSummary, msg::EnvironmentSummaryPubSubType>>
      summary;
  std::unique_ptr<TypedReader<msg::EstimateReply, msg::EstimateReplyPubSubType>> estimate;
  std::unique_ptr<TypedReader<msg::EarlyWarning, msg::EarlyWarningPubSubType>> early_warning;
  std::unique_ptr<TypedReader<msg::TaskAccepted, msg::TaskAcceptedPubSubType>> task_accepted;
};

DdsServiceOutputReader::DdsServiceOutputReader(DdsParticipant& participant,
                                               ServiceOutputCallbacks callbacks,
                                               DdsDispatcher& dispatcher,
                                               RejectedCallback on_rejected)
    : impl_(std::make_unique<Impl>(participant.impl(), callbacks, dispatcher, on_rejected)) {}

DdsServiceOutputReader::~DdsServiceOutputReader() = default;

bool DdsServiceOutputReader::wait_for_writers(std::size_t writers,
                                              std::chrono::milliseconds timeout) const {
  return detail::poll_until(
      [&] {
        return detail::has_writers(impl_->prediction, writers) &&
               detail::has_writers(impl_->outcome, writers) &&
               detail::has_writers(impl_->summary, writers) &&
               detail::has_writers(impl_->estimate, writers) &&
               detail::has_writers(impl_->early_warning, writers) &&
               detail::has_writers(impl_->task_accepted, writers);
      },
      timeout);
}

}  // namespace punctual
