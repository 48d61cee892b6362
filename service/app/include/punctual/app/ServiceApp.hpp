#pragma once
/// punctual-service assembled: PostgreSQL store, DDS participant, output writer, engine,
/// agent-event and command readers. Running from construction to destruction, so tests
/// can run the whole service in-process.

#include <chrono>
#include <cstddef>
#include <memory>
#include <string>

#include <punctual/app/ServiceConfig.hpp>

namespace spdlog {
class logger;
}

namespace punctual {

class PredictionEngine;

/// The running service. Construction connects, migrates, resumes tasks in flight and starts
/// listening; it throws (StoreError, std::runtime_error, std::invalid_argument) when any
/// part cannot start. Destruction stops delivery and deletes every DDS entity explicitly
/// before the participant.
class ServiceApp {
 public:
  /// @param config checked with check_startable() first (throws std::invalid_argument)
  /// @param logger nullptr: make_service_logger(config.log_level)
  explicit ServiceApp(const ServiceConfig& config, std::shared_ptr<spdlog::logger> logger = nullptr);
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

/// Runs the service until SIGINT or SIGTERM, then stops it cleanly. Returns the process
/// exit code (0 after a signal, 1 when it could not start), logging the reason.
int run_service(const ServiceConfig& config);

}  // namespace punctual
