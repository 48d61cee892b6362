#pragma once
/// The simulated fleet's connection to the prediction service, in one of two forms:
/// - in-process: a PredictionEngine over a MemoryHistoryStore, called directly from the
///   robots' agents (no DDS, no SQL);
/// - full stack: the agents publish over DDS (one DdsAgentEventWriter per robot on one
///   participant) to a separately running punctual-service (PostgreSQL behind it); the
///   predictions, outcomes and estimate replies come back through a DdsServiceOutputReader.
///
/// Both give the same predictions for the same seed: in full-stack mode each lifecycle call
/// waits, inside the call, for the service's answer to it (GoalReached: its prediction;
/// TaskFinished: its outcome; an estimate: its reply), so that the service has handled every
/// event before the simulation goes on, exactly as the in-process engine has. A wait that
/// runs out throws ServiceTimeout (from inside Simulation::step()), naming the task and what
/// did not come. TaskStarted and progress are not waited for (the engine holds a GoalReached
/// that overtakes its TaskStarted; progress only feeds early warnings, and is thinned to one
/// sample per robot per `progress_period` of wall time so that it never queues up ahead of
/// a lifecycle event).
///
/// The service's predictions and outcomes of this run's tasks are passed on to an observer
/// (the FleetManager); samples of other tasks (another run on the same partition, a
/// restarted service republishing) are ignored.

#include <chrono>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <punctual/core/Messages.hpp>
#include <punctual/dds/DdsParticipant.hpp>
#include <punctual/engine/EngineConfig.hpp>
#include <punctual/sim/FleetManager.hpp>

namespace punctual::sim {

/// The service did not answer within the configured time.
class ServiceTimeout : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The service as the simulation uses it.
class ServiceLink : public EstimateSource {
 public:
  ~ServiceLink() override = default;
  /// Where the robots' agents send their events (SimulationOptions::sink).
  virtual AgentEventSink& agent_sink() = 0;
  /// "in-process" or "full stack (DDS domain D, partition 'P')".
  virtual std::string describe() const = 0;
};

/// Settings of the in-process engine.
struct InProcessConfig {
  EngineConfig engine;                    ///< as punctual-service would run it
  std::vector<Environment> environments;  ///< put into the store first
};

/// An engine over a MemoryHistoryStore. `observer` gets every prediction and outcome (and
/// summary), synchronously, from inside the agent's call; it must outlive the link.
/// Throws std::invalid_argument naming the field for a bad engine config.
std::unique_ptr<ServiceLink> make_in_process_link(const InProcessConfig& config,
                                                  ServiceOutputSink& observer);

/// Settings of the full-stack link.
struct DdsLinkConfig {
  DdsConfig dds;  ///< domain, partition, profiles of the service to talk to
  /// Longest wait for the service's answer to one event or request.
  std::chrono::milliseconds reply_timeout{10000};
  /// Longest wait for the service to be discovered at start.
  std::chrono::milliseconds connect_timeout{30000};
  /// At most one progress sample per robot per this much wall time (0: every sample).
  std::chrono::milliseconds progress_period{100};
  /// An estimate request not answered within this much wall time is sent again, with the
  /// same request id (a reply can be lost, e.g. sent before the service matched our
  /// reader), until answered or reply_timeout; > 0.
  std::chrono::milliseconds request_retry{250};
};

/// Connects to a running punctual-service over DDS: creates the participant, one writer
/// set per robot of `robots`, the output reader and the command writer, then waits (at
/// most connect_timeout) until the service's readers and writers are matched and an
/// estimate request has been answered. Throws ServiceTimeout when the service is not found,
/// std::invalid_argument naming the field for a bad config. `observer` is called on the
/// link's dispatcher thread and must outlive the link.
std::unique_ptr<ServiceLink> make_dds_link(const DdsLinkConfig& config,
                                           const std::vector<std::string>& robots,
                                           const RouteKey& probe_route,
                                           ServiceOutputSink& observer);

}  // namespace punctual::sim
