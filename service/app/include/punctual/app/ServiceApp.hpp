#pragma once
/// punctual-service assembled: PostgreSQL store, DDS participant, output writer, engine,
/// agent-event and command readers. Running from construction to destruction, so tests
/// can run the whole service in-process.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include <punctual/app/ServiceConfig.hpp>
#include <punctual/app/Takeover.hpp>
#include <punctual/dds/DdsParticipant.hpp>
#include <punctual/dds/DdsServiceOutput.hpp>
#include <punctual/store/LeaderLock.hpp>

namespace spdlog {
class logger;
}

namespace punctual {

class PredictionEngine;

/// How a ServiceApp leads (all optional: an in-process service of a test leads alone).
struct ServiceRole {
  /// The leadership; when set and not held yet, the start takes it after connecting to
  /// PostgreSQL (retrying for database.start_wait_s, at least 5 s), and fails when another
  /// instance holds it. Must outlive the app.
  LeaderLock* lock = nullptr;
  /// A participant made before (a standby's, already discovered); nullptr: made at start.
  std::unique_ptr<DdsParticipant> participant;
  /// Output writers made before on `participant` (a standby's, already matched by the
  /// clients, so that none misses the first outputs after a takeover); nullptr: made at start.
  std::unique_ptr<DdsServiceOutputWriter> output;
  /// What the leader this instance takes over from was seen publishing (not published
  /// again); nullptr: nothing to take over.
  std::shared_ptr<const PublishedByLeader> published;
};

/// The running service. Construction connects, migrates, resumes tasks in flight and starts
/// listening; it throws (StoreError, std::runtime_error, std::invalid_argument) when any
/// part cannot start. Destruction stops delivery and deletes every DDS entity explicitly
/// before the participant.
class ServiceApp {
 public:
  /// @param config checked with check_startable() first (throws std::invalid_argument)
  /// @param logger nullptr: make_service_logger(config.log_level)
  /// @param role leadership, a participant made before, what an old leader published
  explicit ServiceApp(const ServiceConfig& config, std::shared_ptr<spdlog::logger> logger = nullptr,
                      ServiceRole role = {});
  ~ServiceApp();
  ServiceApp(const ServiceApp&) = delete;
  ServiceApp& operator=(const ServiceApp&) = delete;

  /// The engine, for tests and status queries.
  PredictionEngine& engine();

  /// Blocks until every output topic has at least `readers` matched readers as the
  /// service's writers see them, at most `timeout`; true when reached. Outcomes are not
  /// kept for readers that match later, so a client that must see them waits for this.
  bool wait_for_output_readers(std::size_t readers, std::chrono::milliseconds timeout) const;
  /// The same for the early-warning topic (false at once when early warnings are off).
  bool wait_for_early_warning_readers(std::size_t readers,
                                      std::chrono::milliseconds timeout) const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

/// A logger writing logfmt lines ("ts=... level=... logger=punctual event=... task=...")
/// to stderr at `level` (trace, debug, info, warn, error; invalid_argument otherwise).
std::shared_ptr<spdlog::logger> make_service_logger(const std::string& level);

/// Runs the service until SIGINT or SIGTERM, then stops it cleanly. With config.standby it
/// first stands by (a participant reading the leader's outputs, the leadership tried every
/// 0.5 s) and starts when it takes over. While leading, the leadership is checked every
/// 0.5 s; found lost (another instance took over while this one could not reach
/// PostgreSQL), the service stops. Returns the process exit code (0 after a signal, 1 when
/// it could not start, 3 when it lost its leadership), logging the reason.
int run_service(const ServiceConfig& config);

}  // namespace punctual
