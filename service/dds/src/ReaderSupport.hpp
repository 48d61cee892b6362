#pragma once
// Building blocks for readers that convert a wire sample and deliver it to a callback.

#include <exception>
#include <functional>
#include <memory>
#include <string>
#include <utility>

#include <punctual/dds/Converters.hpp>
#include <punctual/dds/DdsAgentEvents.hpp>
#include <punctual/dds/DdsDispatcher.hpp>

#include "Endpoints.hpp"

namespace punctual::detail {

/// A sample handler that converts on the DDS thread and queues `callback(plain)` on the
/// dispatcher; a conversion failure queues `on_rejected(reason)` instead. Queued jobs hold
/// copies of the callbacks, never a pointer to the reader. With `latest_of` set, the job
/// goes to the dispatcher's progress lane under the key `latest_of(plain)`: a newer sample
/// of that key replaces one still queued (DdsDispatcher::post_latest).
template <typename Wire, typename Plain>
std::function<void(const Wire&, const fdds::SampleInfo&)> deliver_to(
    DdsDispatcher& dispatcher, std::function<void(const Plain&)> callback,
    RejectedCallback on_rejected,
    std::function<const std::string&(const Plain&)> latest_of = {}) {
  return [&dispatcher, callback = std::move(callback), on_rejected = std::move(on_rejected),
          latest_of = std::move(latest_of)](const Wire& wire, const fdds::SampleInfo& /*info*/) {
    Plain plain;
    try {
      plain = dds::from_idl(wire);
    } catch (const std::exception& e) {
      if (on_rejected) dispatcher.post([on_rejected, reason = std::string(e.what())] {
        on_rejected(reason);
      });
      return;
    }
    if (latest_of) {
      const std::string key = latest_of(plain);
      dispatcher.post_latest(key, [callback, p = std::move(plain)] { callback(p); });
      return;
    }
    dispatcher.post([callback, p = std::move(plain)] { callback(p); });
  };
}

/// A reader created only when `callback` is set; in `subscriber` (nullptr: the
/// participant's).
template <typename Wire, typename Support, typename Plain>
std::unique_ptr<TypedReader<Wire, Support>> make_reader(
    DdsParticipant::Impl& participant, const char* topic, const char* profile,
    DdsDispatcher& dispatcher, const std::function<void(const Plain&)>& callback,
    const RejectedCallback& on_rejected, fdds::Subscriber* subscriber = nullptr,
    std::function<const std::string&(const Plain&)> latest_of = {}) {
  if (!callback) return nullptr;
  auto undecodable = [&dispatcher, on_rejected](const std::string& reason) {
    if (on_rejected) dispatcher.post([on_rejected, reason] { on_rejected(reason); });
  };
  return std::make_unique<TypedReader<Wire, Support>>(
      participant, topic, profile,
      deliver_to<Wire, Plain>(dispatcher, callback, on_rejected, std::move(latest_of)),
      typename TypedReader<Wire, Support>::LivelinessHandler{}, undecodable, subscriber);
}

/// True when `reader` is absent or has at least `writers` matched writers.
template <typename Reader>
bool has_writers(const std::unique_ptr<Reader>& reader, std::size_t writers) {
  return !reader || reader->matched() >= writers;
}

}  // namespace punctual::detail
