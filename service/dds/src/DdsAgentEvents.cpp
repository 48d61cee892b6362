#include <punctual/dds/DdsAgentEvents.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <list>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <shared_mutex>
#include <type_traits>
#include <unordered_map>
#include <unordered_set>
#include <stdexcept>
#include <string>
#include <thread>
#include <type_traits>
#include <utility>
#include <vector>

#include <punctual/core/Printable.hpp>
#include <punctual/dds/Converters.hpp>
#include <punctual/dds/Names.hpp>
#include <punctual/idl/PunctualPubSubTypes.h>

#include "Endpoints.hpp"
#include "ReaderSupport.hpp"

namespace punctual {

using detail::TypedReader;
using detail::TypedWriter;
namespace fdds = eprosima::fastdds::dds;

// ---- writer ----------------------------------------------------------------------------

class DdsAgentEventWriter::Impl {
 public:
  Impl(DdsParticipant::Impl& p, AgentWriterOptions o)
      : options(std::move(o)),
        publisher(options.robot_id.empty() ? own_environment_publisher(p)
                                           : p.robot_publisher(options.robot_id)),
        started(p, dds::kTopicTaskStarted, dds::kProfileLifecycleWriter, publisher),
        progress(p, dds::kTopicTaskProgress, dds::kProfileProgressWriter, publisher),
        goal(p, dds::kTopicGoalReached, dds::kProfileLifecycleWriter, publisher),
        finished(p, dds::kTopicTaskFinished, dds::kProfileLifecycleWriter, publisher) {
    if (options.back_pressure_limit.count() <= 0) {
      throw std::invalid_argument("back_pressure_limit: must be > 0 ms");
    }
  }

  // A writer for any robot on a sharded participant writes in its one environment's
  // partition (the participant's publisher): several would send every event to each.
  static fdds::Publisher* own_environment_publisher(DdsParticipant::Impl& p) {
    (void)p.own_environment();  // throws unless unsharded or exactly one environment
    return nullptr;
  }

  void check_robot(const std::string& robot_id) const {
    if (!options.robot_id.empty() && robot_id != options.robot_id) {
      throw std::invalid_argument("robot_id: this writer publishes for robot '" +
                                  options.robot_id + "' only, got '" + robot_id + "'");
    }
  }

  // A refused lifecycle write is back-pressure (KEEP_ALL history full of unacknowledged
  // samples; each attempt already blocked max_blocking_time): retry, never drop silently.
  template <typename Writer, typename Wire>
  void write_lifecycle(Writer& writer, Wire& wire, const char* topic, std::size_t& written) {
    const auto start = std::chrono::steady_clock::now();
    if (options.ordered) wait_for_other_topics(&written, start);
    for (;;) {
      if (writer.try_write(wire)) {
        std::lock_guard<std::mutex> lock(mutex);
        ++delivery.written;
        ++written;
        return;
      }
      const auto waited = std::chrono::duration_cast<std::chrono::milliseconds>(
          std::chrono::steady_clock::now() - start);
      if (waited >= options.back_pressure_limit) {
        {
          std::lock_guard<std::mutex> lock(mutex);
          ++delivery.undelivered;
        }
        throw std::runtime_error(std::string("dds: write on '") + topic + "' refused for " +
                                 std::to_string(waited.count()) +
                                 " ms (back-pressure: readers do not acknowledge); undelivered");
      }
      {
        std::lock_guard<std::mutex> lock(mutex);
        ++delivery.retries;
      }
      if (options.on_back_pressure) options.on_back_pressure(topic, waited);
      // Each attempt blocks max_blocking_time inside DDS; a refusal for another reason
      // (resource limits) returns at once, so do not spin.
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }

  // The three lifecycle topics are separate: a reader may take a later event of one before
  // an earlier event of another. Waiting until the samples already written on the other
  // topics are acknowledged (hence received) keeps a robot's events in the order written.
  // A wait past order_wait goes on with the write: late, never dropped.
  void wait_for_other_topics(const std::size_t* self, std::chrono::steady_clock::time_point start) {
    auto settle = [&](const auto& other, const std::size_t* count, bool* acked_once,
                      const char* other_topic) {
      if (count == self) return;
      bool first = false;
      {
        std::lock_guard<std::mutex> lock(mutex);
        if (*count == 0) return;
        first = !*acked_once;
      }
      const auto limit =
          std::min(first ? options.first_order_wait : options.order_wait,
                   options.back_pressure_limit);
      const auto left = std::max(std::chrono::milliseconds(0),
                                 std::chrono::duration_cast<std::chrono::milliseconds>(
                                     start + limit - std::chrono::steady_clock::now()));
      if (other.matched() > 0 && other.wait_acked(left)) {
        std::lock_guard<std::mutex> lock(mutex);
        *acked_once = true;
        return;
      }
      if (other.matched() == 0) return;  // nobody to wait for
      {
        std::lock_guard<std::mutex> lock(mutex);
        ++delivery.retries;
      }
      if (options.on_back_pressure) {
        options.on_back_pressure(other_topic, std::chrono::duration_cast<std::chrono::milliseconds>(
                                                  std::chrono::steady_clock::now() - start));
      }
    };
    settle(started, &started_written, &started_acked, dds::kTopicTaskStarted);
    settle(goal, &goal_written, &goal_acked, dds::kTopicGoalReached);
    settle(finished, &finished_written, &finished_acked, dds::kTopicTaskFinished);
  }

  // Fast DDS 2.9 gives a writer's instance back only once it is unregistered, and a
  // reader's only once it is not alive: a writer for many robots over time (a simulator,
  // a gateway) would end up refused for every new robot. Robots whose task has ended are
  // unregistered, least recently ended first, when the writer's budget is reached; the
  // others keep their latest events for a restarted service (TRANSIENT_LOCAL).
  void make_room(const std::string& robot, bool starting = false) {
    std::lock_guard<std::mutex> lock(instances_mutex);
    if (starting) {
      auto e = ended_at.find(robot);
      if (e != ended_at.end()) {
        ended_order.erase(e->second);
        ended_at.erase(e);
      }
    }
    if (registered.count(robot) != 0) return;
    const std::size_t budget = started.instance_budget();
    while (registered.size() >= budget && !ended_order.empty()) {
      const std::string oldest = ended_order.front();
      ended_order.pop_front();
      ended_at.erase(oldest);
      registered.erase(oldest);
      msg::TaskStarted s;
      s.robot_id(oldest);
      msg::TaskProgress p;
      p.robot_id(oldest);
      msg::GoalReached g;
      g.robot_id(oldest);
      msg::TaskFinished f;
      f.robot_id(oldest);
      started.unregister(s);
      progress.unregister(p);
      goal.unregister(g);
      finished.unregister(f);
    }
    registered.insert(robot);
  }

  void ended(const std::string& robot) {
    std::lock_guard<std::mutex> lock(instances_mutex);
    auto e = ended_at.find(robot);
    if (e != ended_at.end()) ended_order.erase(e->second);
    ended_order.push_back(robot);
    ended_at[robot] = std::prev(ended_order.end());
  }

  AgentWriterOptions options;
  std::mutex instances_mutex;
  std::set<std::string> registered;
  std::list<std::string> ended_order;  // least recently ended first
  std::map<std::string, std::list<std::string>::iterator> ended_at;
  mutable std::mutex mutex;
  AgentDelivery delivery;
  std::size_t started_written = 0;
  std::size_t goal_written = 0;
  std::size_t finished_written = 0;
  bool started_acked = false;  ///< a reader acknowledged this topic's events once
  bool goal_acked = false;
  bool finished_acked = false;
  fdds::Publisher* publisher;  ///< the robot's partition, or nullptr: the participant's
  TypedWriter<msg::TaskStarted, msg::TaskStartedPubSubType> started;
  TypedWriter<msg::TaskProgress, msg::TaskProgressPubSubType> progress;
  TypedWriter<msg::GoalReached, msg::GoalReachedPubSubType> goal;
  TypedWriter<msg::TaskFinished, msg::TaskFinishedPubSubType> finished;
};

DdsAgentEventWriter::DdsAgentEventWriter(DdsParticipant& participant, AgentWriterOptions options)
    : impl_(std::make_unique<Impl>(participant.impl(), std::move(options))) {}

DdsAgentEventWriter::~DdsAgentEventWriter() = default;

void DdsAgentEventWriter::on_task_started(const TaskStarted& event) {
  impl_->check_robot(event.robot_id);
  msg::TaskStarted wire = dds::to_idl(event);
  impl_->make_room(event.robot_id, true);
  impl_->write_lifecycle(impl_->started, wire, dds::kTopicTaskStarted, impl_->started_written);
}

void DdsAgentEventWriter::on_progress(const TaskProgress& event) {
  impl_->check_robot(event.robot_id);
  msg::TaskProgress wire = dds::to_idl(event);
  impl_->make_room(event.robot_id);
  impl_->progress.write(wire);
}

void DdsAgentEventWriter::on_goal_reached(const GoalReached& event) {
  impl_->check_robot(event.robot_id);
  msg::GoalReached wire = dds::to_idl(event);
  impl_->make_room(event.robot_id);
  impl_->write_lifecycle(impl_->goal, wire, dds::kTopicGoalReached, impl_->goal_written);
}

void DdsAgentEventWriter::on_task_finished(const TaskFinished& event) {
  impl_->check_robot(event.robot_id);
  msg::TaskFinished wire = dds::to_idl(event);
  impl_->make_room(event.robot_id);
  impl_->write_lifecycle(impl_->finished, wire, dds::kTopicTaskFinished, impl_->finished_written);
  impl_->ended(event.robot_id);
}

std::size_t DdsAgentEventWriter::matched_readers() const {
  return std::min({impl_->started.matched(), impl_->progress.matched(), impl_->goal.matched(),
                   impl_->finished.matched()});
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

std::vector<std::string> DdsAgentEventWriter::unacknowledged(
    std::chrono::milliseconds timeout) const {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  auto left = [&] {
    return std::max(std::chrono::milliseconds(0),
                    std::chrono::duration_cast<std::chrono::milliseconds>(
                        deadline - std::chrono::steady_clock::now()));
  };
  std::size_t written[3];
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    written[0] = impl_->started_written;
    written[1] = impl_->goal_written;
    written[2] = impl_->finished_written;
  }
  std::vector<std::string> out;
  auto check = [&](const auto& writer, std::size_t count, const char* topic) {
    if (count == 0) return;
    // No matched reader acknowledges trivially: nothing was delivered to anyone.
    if (writer.matched() == 0 || !writer.wait_acked(left())) out.emplace_back(topic);
  };
  check(impl_->started, written[0], dds::kTopicTaskStarted);
  check(impl_->goal, written[1], dds::kTopicGoalReached);
  check(impl_->finished, written[2], dds::kTopicTaskFinished);
  return out;
}

AgentDelivery DdsAgentEventWriter::delivery() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->delivery;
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
 private:
  // The robots one remote participant (an agent) has written for.
  struct Agent {
    std::mutex mutex;
    std::unordered_set<std::string> robots;
    std::atomic<bool> lost{false};
  };
  using WriterKey = detail::WriterDirectory::WriterKey;
  static constexpr std::size_t kMaxCachedWriters = 65536;  ///< 4 per agent
  struct WriterKeyHash {
    std::size_t operator()(const WriterKey& k) const noexcept {
      // GUIDs are random enough: the last 8 bytes of the prefix and the entity id.
      std::uint64_t a = 0;
      std::uint64_t b = 0;
      std::memcpy(&a, k.data() + 4, 8);
      std::memcpy(&b, k.data() + 8, 8);
      return static_cast<std::size_t>(a * 0x9E3779B97F4A7C15ULL ^ b);
    }
  };
  struct WriterEntry {
    std::optional<std::string> bound;  ///< the robot of the writer's partition, if any
    std::optional<std::string> environment;  ///< the environment of its partitions, if one
    std::shared_ptr<Agent> agent;      ///< its participant's
    std::atomic<bool> recorded{false};  ///< bound: its robot is in the agent's set
    std::atomic<std::uint64_t>* samples = nullptr;  ///< the counter of its environment
    bool foreign = false;  ///< its partitions' environment is not one this reader owns
  };

 public:
  Impl(DdsParticipant::Impl& p, AgentEventSink& sink, DdsDispatcher& dispatcher,
       AgentLostCallback on_lost, RejectedCallback on_rejected)
      : sink_(sink),
        dispatcher_(dispatcher),
        participant_(p),
        on_lost_(std::move(on_lost)),
        on_rejected_(std::move(on_rejected)),
        departures_(p.directory.watch_departures(
            [this](const ParticipantKey& key, bool dropped) { on_departure(key, dropped); })),
        started(p, dds::kTopicTaskStarted, dds::kProfileLifecycleReader,
                handler<msg::TaskStarted>(&AgentEventSink::on_task_started), liveliness(),
                refused(), p.robots_subscriber()),
        progress(p, dds::kTopicTaskProgress, dds::kProfileProgressReader,
                 handler<msg::TaskProgress>(&AgentEventSink::on_progress), liveliness(),
                 refused(), p.robots_subscriber()),
        goal(p, dds::kTopicGoalReached, dds::kProfileLifecycleReader,
             handler<msg::GoalReached>(&AgentEventSink::on_goal_reached), liveliness(),
             refused(), p.robots_subscriber()),
        finished(p, dds::kTopicTaskFinished, dds::kProfileLifecycleReader,
                 handler<msg::TaskFinished>(&AgentEventSink::on_task_finished), liveliness(),
                 refused(), p.robots_subscriber()) {}

  ~Impl() { participant_.directory.unwatch_departures(departures_); }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  // A sample refused by the reader's resource limits, or one that cannot be decoded, is
  // rejected like a malformed one: logged and counted (a refused one may be repaired later,
  // when there is room again).
  std::function<void(const std::string&)> refused() {
    return [this](const std::string& why) { reject(why); };
  }

  // Converts on the DDS thread (short), delivers through the dispatcher: progress on its
  // lane as the latest of its robot, the lifecycle events in order (DdsDispatcher.hpp).
  template <typename Wire, typename Plain>
  std::function<void(const Wire&, const fdds::SampleInfo&)> handler(
      void (AgentEventSink::*method)(const Plain&)) {
    return [this, method](const Wire& wire, const fdds::SampleInfo& info) {
      const std::shared_ptr<WriterEntry> writer = writer_entry(info.publication_handle);
      Plain event;
      try {
        event = dds::from_idl(wire);
      } catch (const std::exception& e) {
        count(*writer, "");
        reject(e.what());
        return;
      }
      if constexpr (std::is_same_v<Plain, TaskStarted>) {
        count(*writer, event.route.environment);
      } else {
        count(*writer, "");
      }
      if (auto problem = check_writer(*writer, event.robot_id)) {
        reject(*problem);
        return;
      }
      if constexpr (std::is_same_v<Plain, TaskStarted>) {
        if (auto problem = foreign_environment(info.publication_handle, event.route.environment)) {
          reject(*problem);
          return;
        }
      }
      // Queued jobs hold no pointer to this reader, only to the sink (which outlives it).
      std::string key = event.robot_id;
      auto job = [sink = &sink_, method, ev = std::move(event)] { (sink->*method)(ev); };
      if constexpr (std::is_same_v<Plain, TaskProgress>) {
        dispatcher_.post_latest(key, std::move(job));
      } else {
        dispatcher_.post(key, std::move(job));
      }
    };
  }

  std::function<void(const fdds::LivelinessChangedStatus&)> liveliness() {
    return [this](const fdds::LivelinessChangedStatus& status) { on_liveliness(status); };
  }

  // A writer in a robot's own partition (robot_partition()) speaks for that robot only:
  // with DDS Security, only the identity granted that partition can publish there. Per
  // sample: one shared lock and one hash lookup of the writer (its partitions are parsed
  // once, at its first sample); a writer bound to a robot needs no more, a writer for many
  // robots (a gateway, a simulator) one lookup of the robot id in its agent's set.
  std::shared_ptr<WriterEntry> writer_entry(const fdds::InstanceHandle_t& writer) {
    WriterKey key{};
    std::memcpy(key.data(), writer.value, key.size());
    {
      std::shared_lock<std::shared_mutex> lock(writers_mutex_);
      auto it = writers_.find(key);
      if (it != writers_.end()) return it->second;
    }
    return add_writer(key);
  }

  std::optional<std::string> check_writer(WriterEntry& entry, const std::string& robot_id) {
    if (entry.bound && *entry.bound != robot_id) {
      return "robot_id: '" + printable(robot_id) + "' from the writer of robot '" +
             printable(*entry.bound) + "' (partition '" +
             printable(robot_partition(participant_.config.partition,
                                       entry.environment.value_or(""), *entry.bound)) +
             "'): a writer in a robot's partition speaks for that robot only";
    }
    Agent& agent = *entry.agent;
    if (!entry.bound || !entry.recorded.load(std::memory_order_acquire)) {
      std::lock_guard<std::mutex> lock(agent.mutex);
      if (agent.robots.find(robot_id) == agent.robots.end()) agent.robots.insert(robot_id);
      entry.recorded.store(true, std::memory_order_release);
    }
    agent.lost.store(false, std::memory_order_relaxed);  // a sample asserts liveliness
    return std::nullopt;
  }

  // The entry of a writer seen for the first time. Its partitions come from discovery
  // (which precedes its first sample); a writer not (yet) in the directory is not cached,
  // so that it is looked up again at its next sample, as before.
  std::shared_ptr<WriterEntry> add_writer(const WriterKey& key) {
    auto entry = std::make_shared<WriterEntry>();
    const auto partitions = participant_.directory.partitions_of(key);
    if (partitions) {
      entry->bound = robot_of_partitions(participant_.config.partition, *partitions);
      entry->environment = environment_of_partitions(participant_.config.partition, *partitions);
    }
    const SampleEnvironment where =
        sample_environment(participant_.config.environments, entry->environment, "");
    entry->samples = &samples_counter(where.environment);
    entry->foreign = where.foreign;
    ParticipantKey participant{};
    std::memcpy(participant.data(), key.data(), participant.size());
    {
      std::lock_guard<std::mutex> lock(agents_mutex_);
      auto& agent = agents_[participant];
      if (!agent) agent = std::make_shared<Agent>();
      entry->agent = agent;
    }
    if (partitions) {
      std::unique_lock<std::shared_mutex> lock(writers_mutex_);
      // A cache: writers that left (agents restarted) are never seen again; start over
      // rather than grow (the entries are made again at the next sample of each writer).
      if (writers_.size() >= kMaxCachedWriters) writers_.clear();
      writers_.emplace(key, entry);
    }
    return entry;
  }

  // On a sharded participant (DdsConfig::environments), a task's environment must be the
  // one of the partition its writer publishes in, or, for a writer whose partitions name
  // no single environment (a wildcard), one of those this participant owns.
  std::optional<std::string> foreign_environment(const fdds::InstanceHandle_t& writer,
                                                 const std::string& environment) const {
    const std::vector<std::string>& owned = participant_.config.environments;
    if (owned.empty() || (owned.size() == 1 && owned.front() == kAllEnvironments)) {
      return std::nullopt;
    }
    detail::WriterDirectory::WriterKey key{};
    std::memcpy(key.data(), writer.value, key.size());
    const auto partitions = participant_.directory.partitions_of(key);
    const auto bound = partitions ? environment_of_partitions(participant_.config.partition,
                                                              *partitions)
                                  : std::nullopt;
    if (bound) {
      if (*bound == environment) return std::nullopt;
      return "environment: '" + printable(environment) + "' from a writer in environment '" +
             printable(*bound) + "' (partition '" +
             printable(environment_partition(participant_.config.partition, *bound)) +
             "'): a writer in an environment's partition speaks for that environment only";
    }
    if (std::find(owned.begin(), owned.end(), environment) != owned.end()) return std::nullopt;
    return "environment: '" + printable(environment) +
           "' is not one of this service's environments (dds.environments)";
  }

  // One received sample of `writer`; `named`: the environment the sample names itself (a
  // TaskStarted's), which matters only when the writer's partitions name none. Per sample
  // one or two relaxed atomic additions.
  void count(const WriterEntry& writer, const std::string& named) {
    writer.samples->fetch_add(1, std::memory_order_relaxed);
    const bool foreign =
        writer.environment || named.empty()
            ? writer.foreign
            : sample_environment(participant_.config.environments, std::nullopt, named).foreign;
    if (foreign) foreign_.fetch_add(1, std::memory_order_relaxed);
  }

  // The counter of `environment`, made at its writer's first sample (map nodes do not
  // move); past kMaxCountedEnvironments (readers of every environment) the rest count as "".
  std::atomic<std::uint64_t>& samples_counter(const std::string& environment) {
    std::lock_guard<std::mutex> lock(samples_mutex_);
    auto it = samples_.find(environment);
    if (it != samples_.end()) return it->second;
    if (samples_.size() >= kMaxCountedEnvironments) {
      return samples_.try_emplace(std::string(), 0u).first->second;
    }
    return samples_.try_emplace(environment, 0u).first->second;
  }

  ReceivedSamples received() const {
    ReceivedSamples out;
    {
      std::lock_guard<std::mutex> lock(samples_mutex_);
      for (const auto& [environment, n] : samples_) {
        out.by_environment.emplace(environment, n.load(std::memory_order_relaxed));
      }
    }
    out.foreign = foreign_.load(std::memory_order_relaxed);
    return out;
  }

  void reject(const std::string& reason) {
    if (!on_rejected_) return;
    dispatcher_.post([cb = on_rejected_, reason] { cb(reason); });
  }

  void on_liveliness(const fdds::LivelinessChangedStatus& status) {
    std::shared_ptr<Agent> agent;
    {
      std::lock_guard<std::mutex> lock(agents_mutex_);
      auto it = agents_.find(participant_of(status.last_publication_handle));
      if (it == agents_.end()) return;  // never wrote a sample: no robot id to report
      agent = it->second;
    }
    if (status.not_alive_count_change > 0) {
      report_lost(*agent);
    } else if (status.alive_count_change > 0) {
      std::lock_guard<std::mutex> lock(agent->mutex);
      agent->lost.store(false);
    }
  }

  // A participant that left is forgotten (its GUID is never seen again). One dropped by
  // discovery (its lease ran out without a goodbye) is lost, if its writers' liveliness did
  // not tell first: the backstop for writers whose loss no lease of ours watches.
  void on_departure(const ParticipantKey& key, bool dropped) {
    std::shared_ptr<Agent> agent;
    {
      std::lock_guard<std::mutex> lock(agents_mutex_);
      auto it = agents_.find(key);
      if (it == agents_.end()) return;
      agent = std::move(it->second);
      agents_.erase(it);
    }
    {
      std::unique_lock<std::shared_mutex> lock(writers_mutex_);
      for (auto it = writers_.begin(); it != writers_.end();) {
        it = std::memcmp(it->first.data(), key.data(), key.size()) == 0 ? writers_.erase(it)
                                                                        : std::next(it);
      }
    }
    if (dropped) report_lost(*agent);
  }

  // Reports each robot of `agent` lost once, until the agent is alive again.
  void report_lost(Agent& agent) {
    std::vector<std::string> lost_robots;
    {
      std::lock_guard<std::mutex> lock(agent.mutex);
      if (agent.lost.load()) return;
      agent.lost.store(true);
      lost_robots.assign(agent.robots.begin(), agent.robots.end());
      std::sort(lost_robots.begin(), lost_robots.end());
    }
    if (!on_lost_) return;
    for (std::string& robot : lost_robots) {
      dispatcher_.post(robot, [cb = on_lost_, robot] { cb(robot); });
    }
  }

 private:
  AgentEventSink& sink_;
  DdsDispatcher& dispatcher_;
  DdsParticipant::Impl& participant_;
  AgentLostCallback on_lost_;
  RejectedCallback on_rejected_;
  std::mutex agents_mutex_;
  std::map<ParticipantKey, std::shared_ptr<Agent>> agents_;
  std::shared_mutex writers_mutex_;
  std::unordered_map<WriterKey, std::shared_ptr<WriterEntry>, WriterKeyHash> writers_;
  static constexpr std::size_t kMaxCountedEnvironments = 1024;
  mutable std::mutex samples_mutex_;  ///< insertions into samples_
  std::map<std::string, std::atomic<std::uint64_t>> samples_;  ///< by environment
  std::atomic<std::uint64_t> foreign_{0};
  std::uint64_t departures_ = 0;  ///< the directory's token for on_departure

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

ReceivedSamples DdsAgentEventReader::received() const { return impl_->received(); }

SampleEnvironment sample_environment(const std::vector<std::string>& owned,
                                     const std::optional<std::string>& writer,
                                     const std::string& named) {
  SampleEnvironment out;
  out.environment = writer.value_or("");
  const std::string& decides = writer ? *writer : named;
  const bool sharded = !owned.empty() && !(owned.size() == 1 && owned.front() == kAllEnvironments);
  out.foreign = sharded && !decides.empty() &&
                std::find(owned.begin(), owned.end(), decides) == owned.end();
  return out;
}

bool DdsAgentEventReader::wait_for_writers(std::size_t writers,
                                           std::chrono::milliseconds timeout) const {
  return detail::poll_until(
      [&] {
        return impl_->started.matched() >= writers && impl_->progress.matched() >= writers &&
               impl_->goal.matched() >= writers && impl_->finished.matched() >= writers;
      },
      timeout);
}

// ---- progress only ---------------------------------------------------------------------

class DdsProgressReader::Impl {
 public:
  Impl(DdsParticipant::Impl& p, const std::function<void(const TaskProgress&)>& on_progress,
       DdsDispatcher& d, const RejectedCallback& rejected)
      : progress(detail::make_reader<msg::TaskProgress, msg::TaskProgressPubSubType>(
            p, dds::kTopicTaskProgress, dds::kProfileProgressReader, d, on_progress, rejected,
            p.robots_subscriber(),  // agents publish in their robots' partitions
            // Only a robot's latest progress matters to a view of the fleet: a dispatcher
            // that falls behind runs each robot's newest sample once, never a backlog.
            std::function<const std::string&(const TaskProgress&)>(
                [](const TaskProgress& t) -> const std::string& { return t.robot_id; }))) {
    if (!progress) throw std::invalid_argument("DdsProgressReader: on_progress must be set");
  }
  std::unique_ptr<TypedReader<msg::TaskProgress, msg::TaskProgressPubSubType>> progress;
};

DdsProgressReader::DdsProgressReader(DdsParticipant& participant,
                                     std::function<void(const TaskProgress&)> on_progress,
                                     DdsDispatcher& dispatcher, RejectedCallback on_rejected)
    : impl_(std::make_unique<Impl>(participant.impl(), on_progress, dispatcher, on_rejected)) {}

DdsProgressReader::~DdsProgressReader() = default;

bool DdsProgressReader::wait_for_writers(std::size_t writers,
                                         std::chrono::milliseconds timeout) const {
  return detail::poll_until([&] { return impl_->progress->matched() >= writers; }, timeout);
}

}  // namespace punctual
