#include <punctual/dds/DdsCommands.hpp>

#include <exception>
#include <sstream>
#include <string>
#include <utility>

#include <punctual/dds/Converters.hpp>
#include <punctual/dds/Names.hpp>
#include <punctual/idl/PunctualPubSubTypes.h>

#include "Endpoints.hpp"
#include "ReaderSupport.hpp"

namespace punctual {

using detail::TypedReader;
using detail::TypedWriter;

class DdsCommandWriter::Impl {
 public:
  explicit Impl(DdsParticipant::Impl& p)
      : auxiliary(p, dds::kTopicAuxiliaryCommand, dds::kProfileStateWriter),
        estimate(p, dds::kTopicEstimateRequest, dds::kProfileRequestWriter) {}

  TypedWriter<msg::AuxiliaryCommand, msg::AuxiliaryCommandPubSubType> auxiliary;
  TypedWriter<msg::EstimateRequest, msg::EstimateRequestPubSubType> estimate;
};

DdsCommandWriter::DdsCommandWriter(DdsParticipant& participant)
    : impl_(std::make_unique<Impl>(participant.impl())) {}

DdsCommandWriter::~DdsCommandWriter() = default;

void DdsCommandWriter::send_auxiliary(const AuxiliaryCommand& command) {
  msg::AuxiliaryCommand wire = dds::to_idl(command);
  impl_->auxiliary.write(wire);
}

void DdsCommandWriter::request_estimate(const EstimateRequest& request) {
  msg::EstimateRequest wire = dds::to_idl(request);
  impl_->estimate.write(wire);
}

bool DdsCommandWriter::wait_for_readers(std::size_t readers,
                                        std::chrono::milliseconds timeout) const {
  return detail::poll_until(
      [&] { return impl_->auxiliary.matched() >= readers && impl_->estimate.matched() >= readers; },
      timeout);
}

namespace {

// kTopicAuxiliaryCommand delivered with its sender: the participant part of the writer's GUID.
std::unique_ptr<TypedReader<msg::AuxiliaryCommand, msg::AuxiliaryCommandPubSubType>>
auxiliary_reader(DdsParticipant::Impl& p, const CommandCallbacks& cb, DdsDispatcher& d,
                 const RejectedCallback& rejected) {
  if (!cb.on_auxiliary_from) {
    return detail::make_reader<msg::AuxiliaryCommand, msg::AuxiliaryCommandPubSubType>(
        p, dds::kTopicAuxiliaryCommand, dds::kProfileStateReader, d, cb.on_auxiliary, rejected);
  }
  auto handler = [&d, callback = cb.on_auxiliary_from, rejected](
                     const msg::AuxiliaryCommand& wire, const eprosima::fastdds::dds::SampleInfo& info) {
    std::ostringstream sender;
    sender << info.sample_identity.writer_guid().guidPrefix;
    AuxiliaryCommand plain;
    try {
      plain = dds::from_idl(wire);
    } catch (const std::exception& e) {
      if (rejected) d.post([rejected, reason = std::string(e.what())] { rejected(reason); });
      return;
    }
    d.post([callback, p = std::move(plain), s = sender.str()] { callback(p, s); });
  };
  return std::make_unique<TypedReader<msg::AuxiliaryCommand, msg::AuxiliaryCommandPubSubType>>(
      p, dds::kTopicAuxiliaryCommand, dds::kProfileStateReader, std::move(handler));
}

}  // namespace

class DdsCommandReader::Impl {
 public:
  Impl(DdsParticipant::Impl& p, const CommandCallbacks& cb, DdsDispatcher& d,
       const RejectedCallback& rejected)
      : auxiliary(auxiliary_reader(p, cb, d, rejected)),
        estimate(detail::make_reader<msg::EstimateRequest, msg::EstimateRequestPubSubType>(
            p, dds::kTopicEstimateRequest, dds::kProfileRequestReader, d, cb.on_estimate_request,
            rejected)) {}

  std::unique_ptr<TypedReader<msg::AuxiliaryCommand, msg::AuxiliaryCommandPubSubType>> auxiliary;
  std::unique_ptr<TypedReader<msg::EstimateRequest, msg::EstimateRequestPubSubType>> estimate;
};

DdsCommandReader::DdsCommandReader(DdsParticipant& participant, CommandCallbacks callbacks,
                                   DdsDispatcher& dispatcher, RejectedCallback on_rejected)
    : impl_(std::make_unique<Impl>(participant.impl(), callbacks, dispatcher, on_rejected)) {}

DdsCommandReader::~DdsCommandReader() = default;

bool DdsCommandReader::wait_for_writers(std::size_t writers,
                                        std::chrono::milliseconds timeout) const {
  return detail::poll_until(
      [&] {
        return detail::has_writers(impl_->auxiliary, writers) &&
               detail::has_writers(impl_->estimate, writers);
      },
      timeout);
}

}  // namespace punctual
