#pragma once
/// The dashboard's core: the state of every environment, robot and task in flight as the
/// service's output and the agents' progress tell it, the JSON the page reads, and the event
/// stream to each browser (a sequence number per event, the latest event of each key kept
/// for clients that resume with Last-Event-ID, one bounded coalescing queue per client).
/// Pure: no DDS, no HTTP, no clock of its own (the clock is given); thread-safe.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <unordered_map>
#include <vector>

#include <punctual/core/Messages.hpp>
#include <punctual/dashboard/ClientQueue.hpp>
#include <punctual/dashboard/MapFile.hpp>

namespace punctual::dashboard {

/// Bounds of what the dashboard keeps, validated at start.
struct DashboardLimits {
  std::size_t max_robots = 5000;         ///< robots tracked; more are ignored (counted)
  std::size_t max_environments = 256;    ///< environments tracked; more are ignored (counted)
  std::size_t recent_outcomes = 100;     ///< outcomes listed, newest first
  std::size_t rate_points = 600;         ///< points of each correct-rate chart (thinned past it)
  std::size_t rate_window = 50;          ///< judged outcomes in the windowed correct rate
  std::size_t queue_capacity = 1024;     ///< events queued per client before a resync
  std::size_t max_clients = 32;          ///< event-stream clients at once
  double risk_probability = 0.5;         ///< P(miss) from which a task counts as at risk, (0, 1]
};

/// Throws std::invalid_argument naming the field when a limit is out of range.
void validate_limits(const DashboardLimits& limits);

/// Milliseconds since the Unix epoch; the dashboard's only notion of time.
using Clock = std::function<std::int64_t()>;

/// The dashboard's own figures (its /metrics).
struct DashboardStats {
  std::size_t clients = 0;            ///< event-stream clients connected
  std::uint64_t events = 0;           ///< events produced
  std::uint64_t dropped = 0;          ///< events dropped from clients' queues (coalesced or overflowed)
  std::size_t queued = 0;             ///< events queued over all clients now
  std::uint64_t resyncs = 0;          ///< snapshots sent instead of events a client fell behind on
  std::size_t robots = 0;             ///< robots tracked
  std::size_t environments = 0;       ///< environments tracked
  std::uint64_t messages = 0;         ///< DDS messages taken in
  std::uint64_t rejected_samples = 0; ///< DDS samples that could not be read
  std::uint64_t ignored = 0;          ///< messages past max_robots / max_environments
  std::uint64_t refused_clients = 0;  ///< event-stream clients refused (max_clients)
};

/// Prometheus text exposition (version 0.0.4) of `stats`.
std::string prometheus_text(const DashboardStats& stats);

/// How a robot is drawn: what its task's risk is.
enum class Risk : std::uint8_t { Idle, Learning, Ok, Warning, Miss };
/// "idle" / "learning" / "ok" / "warning" / "miss".
const char* to_string(Risk risk);

/// The state of everything the page shows; fed by the DDS edge, read by the HTTP edge.
class Dashboard {
 public:
  /// @param clock wall-clock milliseconds since the epoch (stamps received messages)
  Dashboard(DashboardLimits limits, Clock clock);
  ~Dashboard();
  Dashboard(const Dashboard&) = delete;
  Dashboard& operator=(const Dashboard&) = delete;

  /// Adds an environment's map (at start; an environment with a map is listed from the start).
  void add_map(MapInfo map);
  /// The map of `environment`, or nullptr.
  std::shared_ptr<const MapInfo> map(const std::string& environment) const;

  /// A robot's pose, leg and elapsed time (punctual_task_progress).
  void on_progress(const TaskProgress& m);
  /// The service took a task: its environment, deadline and expected total time.
  void on_task_accepted(const TaskAcceptedMessage& m);
  /// A running task's P(miss).
  void on_early_warning(const EarlyWarningMessage& m);
  /// The prediction at the goal, with every term of the formula.
  void on_prediction(const PredictionMessage& m);
  /// A task ended: it leaves the tasks in flight and joins the recent outcomes.
  void on_outcome(const OutcomeMessage& m);
  /// An environment's running figures (correct rate, rejected input).
  void on_summary(const EnvironmentSummary& s);
  /// A DDS sample that could not be read.
  void on_rejected(const std::string& reason);

  /// The whole state as JSON (what /api/v1/snapshot serves), with the sequence number of the
  /// last event it includes.
  std::string snapshot_json() const;
  /// The same as an event of type "snapshot" whose seq is that number.
  EventPtr snapshot_event() const;

  /// A new event-stream client. With `last_event_id` (a reconnecting browser), its queue
  /// holds the latest event of every key newer than that id; without one, or with one this
  /// dashboard never issued, it starts with a snapshot. nullptr when max_clients are
  /// connected.
  std::shared_ptr<ClientQueue> subscribe(std::optional<std::uint64_t> last_event_id);
  /// The client left (its queue is closed).
  void unsubscribe(const std::shared_ptr<ClientQueue>& queue);
  /// Counts a snapshot sent to a client that fell behind.
  void count_resync();

  /// The dashboard's own figures.
  DashboardStats stats() const;
  /// The latest sequence number issued (the first is the start time in ms x 1000, plus one).
  std::uint64_t seq() const;

 private:
  struct TaskView;
  struct RobotView;
  struct EnvironmentView;

  RobotView* robot(const std::string& id);
  EnvironmentView* environment(const std::string& id);
  TaskView* task_of(RobotView& r, const std::string& task_id, const std::string& environment);
  void emit(const std::string& type, const std::string& key, std::string data);
  void emit_robot(const RobotView& r);
  void emit_environment(const EnvironmentView& e, bool with_point);
  void emit_counters();
  std::string robot_json(const RobotView& r) const;
  std::string environment_json(const EnvironmentView& e, bool full, bool with_point) const;
  std::string snapshot_locked() const;

  DashboardLimits limits_;
  Clock clock_;
  mutable std::mutex mutex_;
  std::uint64_t seq_ = 0;
  std::uint64_t first_seq_ = 0;
  std::map<std::string, std::unique_ptr<RobotView>> robots_;
  std::map<std::string, std::unique_ptr<EnvironmentView>> environments_;
  std::deque<std::pair<std::string, std::string>> outcomes_;  // key, JSON; newest first
  std::unordered_map<std::string, EventPtr> latest_;           // per key
  std::set<std::shared_ptr<ClientQueue>> clients_;
  std::uint64_t dropped_ = 0;
  std::uint64_t resyncs_ = 0;
  std::uint64_t messages_ = 0;
  std::uint64_t rejected_ = 0;
  std::string last_rejected_;
  std::uint64_t ignored_ = 0;
  std::uint64_t refused_clients_ = 0;
};

}  // namespace punctual::dashboard
