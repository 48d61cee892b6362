#include <punctual/dds/DdsAgentEvents.hpp>

#include <array>
#include <cstring>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <punctual/dds/Converters.hpp>
#include <punctual/dds/Names.hpp>
#include <punctual/idl/PunctualPubSubTypes.h>

#include "Endpoints.hpp"

namespace punctual {

using detail::TypedReader;
using detail::TypedWriter;
namespace fdds = eprosima::fastdds::dds;

// ---- writer ----------------------------------------------------------------------------

class DdsAgentEventWriter::Impl {
 public:
  explicit Impl(DdsParticipant::Impl& p)
      : started(p, dds::kTopicTaskStarted, dds::kProfileLifecycleWriter),
        progress(p, dds::kTopicTaskProgress, dds::kProfileProgressWriter),
        goal(p, dds::kTopicGoalReached, dds::kProfileLifecycleWriter),
        finished(p, dds::kTopicTaskFinished, dds::kProfileLifecycleWriter) {}

  TypedWriter<msg::TaskStarted, msg::TaskStartedPubSubType> started;
  TypedWriter<msg::TaskProgress, msg::TaskProgressPubSubType> progress;
  TypedWriter<msg::GoalReached, msg::GoalReachedPubSubType> goal;
  TypedWriter<msg::TaskFinished, msg::TaskFinishedPubSubType> finished;
};

DdsAgentEventWriter::DdsAgentEventWriter(DdsParticipant& participant)
    : impl_(std::make_unique<Impl>(participant.impl())) {}

DdsAgentEventWriter::~DdsAgentEventWriter() = default;

void DdsAgentEventWriter::on_task_started(const TaskStarted& event) {
  msg::TaskStarted wire = dds::to_idl(event);
  impl_->started.write(wire);
}

void DdsAgentEventWriter::on_progress(const TaskProgress& event) {
  msg::TaskProgress wire = dds::to_idl(event);
  impl_->progress.write(wire);
}

void DdsAgentEventWriter::on_goal_reached(const GoalReached& event) {
  msg::GoalReached wire = dds::to_idl(event);
  impl_->goal.write(wire);
}

void DdsAgentEventWriter::on_task_finished(const TaskFinished& event) {
  msg::TaskFinished wire = dds::to_idl(event);
  impl_->finished.write(wire);
}

bool DdsAgentEventWriter::wait_for_readers(std::size_t readers,
                                           std::chrono::milliseconds timeout) const {
  return detail::poll_until(
      [&] {
        return impl_->started.matched() >= readers && impl_->progress.matched() >= readers &&
               impl_->goal.matched() >= readers && impl_->finished.matched() >= readers;
      },
      timeout);
}

// ---- reader ----------------------------------------------------------------------------

namespace {

// Writers of one remote participant share its 12-byte GUID prefix; the instance handle of
// a writer is its GUID, prefix first.
using ParticipantKey = std::array<unsigned char, 12>;

ParticipantKey participant_of(const fdds::InstanceHandle_t& writer) {
  ParticipantKey key{};
  std::memcpy(key.data(), writer.value, key.size());
  return key;
}

}  // namespace

class DdsAgentEventReader::Impl {
 public:
  Impl(DdsParticipant::Impl& p, AgentEventSink& sink, DdsDispatcher& dispatcher,
       AgentLostCallback on_lost, RejectedCallback on_rejected)
      : sink_(sink),
        dispatcher_(dispatcher),
        on_lost_(std::move(on_lost)),
        on_rejected_(std::move(on_rejected)),
        started(p, dds::kTopicTaskStarted, dds::kProfileLifecycleReader,
                handler<msg::TaskStarted>(&AgentEventSink::on_task_started), liveliness()),
        progress(p, dds::kTopicTaskProgress, dds::kProfileProgressReader,
                 handler<msg::TaskProgress>(&AgentEventSink::on_progress), liveliness()),
        goal(p, dds::kTopicGoalReached, dds::kProfileLifecycleReader,
             handler<msg::GoalReached>(&AgentEventSink::on_goal_reached), liveliness()),
        finished(p, dds::kTopicTaskFinished, dds::kProfileLifecycleReader,
                 handler<msg::TaskFinished>(&AgentEventSink::on_task_finished), liveliness()) {}

  // Converts on the DDS thread (short), delivers through the dispatcher.
  template <typename Wire, typename Plain>
  std::function<void(const Wire&, const fdds::SampleInfo&)> handler(
      void (AgentEventSink::*method)(const Plain&)) {
    return [this, method](const Wire& wire, const fdds::SampleInfo& info) {
      Plain event;
      try {
        event = dds::from_idl(wire);
      } catch (const std::exception& e) {
        reject(e.what());
        return;
      }
      seen(info.publication_handle, event.robot_id);
      // Queued jobs hold no pointer to this reader, only to the sink (which outlives it).
      dispatcher_.post([sink = &sink_, method, ev = std::move(event)] { (sink->*method)(ev); });
    };
  }

  std::function<void(const fdds::LivelinessChangedStatus&)> liveliness() {
    return [this](const fdds::LivelinessChangedStatus& status) { on_liveliness(status); };
  }

  void reject(const std::string& reason) {
    if (!on_rejected_) return;
    dispatcher_.post([cb = on_rejected_, reason] { cb(reason); });
  }

  void seen(const fdds::InstanceHandle_t& writer, const std::string& robot_id) {
    std::lock_guard<std::mutex> lock(mutex_);
    Agent& agent = agents_[participant_of(writer)];
    agent.robots.insert(robot_id);
    agent.lost = false;  // a sample is an assertion of liveliness
  }

  void on_liveliness(const fdds::LivelinessChangedStatus& status) {
    std::vector<std::string> lost_robots;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      auto it = agents_.find(participant_of(status.last_publication_handle));
      if (it == agents_.end()) return;  // never wrote a sample: no robot id to report
      if (status.not_alive_count_change > 0 && !it->second.lost) {
        it->second.lost = true;
        lost_robots.assign(it->second.robots.begin(), it->second.robots.end());
      } else if (status.alive_count_change > 0) {
        it->second.lost = false;
      }
    }
    if (!on_lost_) return;
    for (std::string& robot : lost_robots) {
      dispatcher_.post([cb = on_lost_, robot = std::move(robot)] { cb(robot); });
    }
  }

 private:
  struct Agent {
    std::set<std::string> robots;
    bool lost = false;
  };

  AgentEventSink& sink_;
  DdsDispatcher& dispatcher_;
  AgentLostCallback on_lost_;
  RejectedCallback on_rejected_;
  std::mutex mutex_;
  std::map<ParticipantKey, Agent> agents_;

 public:
  // Declared last: their listeners use the members above.
  TypedReader<msg::TaskStarted, msg::TaskStartedPubSubType> started;
  TypedReader<msg::TaskProgress, msg::TaskProgressPubSubType> progress;
  TypedReader<msg::GoalReached, msg::GoalReachedPubSubType> goal;
  TypedReader<msg::TaskFinished, msg::TaskFinishedPubSubType> finished;
};

DdsAgentEventReader::DdsAgentEventReader(DdsParticipant& participant, AgentEventSink& sink,
                                         DdsDispatcher& dispatcher,
                                         AgentLostCallback on_agent_lost,
                                         RejectedCallback on_rejected)
    : impl_(std::make_unique<Impl>(participant.impl(), sink, dispatcher, std::move(on_agent_lost),
                                   std::move(on_rejected))) {}

DdsAgentEventReader::~DdsAgentEventReader() = default;

bool DdsAgentEventReader::wait_for_writers(std::size_t writers,
                                           std::chrono::milliseconds timeout) const {
  return detail::poll_until(
      [&] {
        return impl_->started.matched() >= writers && impl_->progress.matched() >= writers &&
               impl_->goal.matched() >= writers && impl_->finished.matched() >= writers;
      },
      timeout);
}

}  // namespace punctual
