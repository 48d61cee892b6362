#pragma once
/// The dashboard's HTTP edge (cpp-httplib): the page's files, /api/v1/snapshot,
/// /api/v1/events (Server-Sent Events), /api/v1/maps/<environment>.pgm and /metrics.

#include <memory>
#include <string>

#include <punctual/dashboard/Dashboard.hpp>
#include <punctual/dashboard/DashboardConfig.hpp>

namespace punctual::dashboard {

/// Serves `dashboard` over HTTP from construction to stop() or destruction.
class DashboardServer {
 public:
  /// Binds `config.listen` and starts serving on a thread of its own. Throws
  /// std::runtime_error naming the address when it cannot bind. `dashboard` must outlive this.
  DashboardServer(Dashboard& dashboard, const DashboardConfig& config);
  /// Stops.
  ~DashboardServer();
  DashboardServer(const DashboardServer&) = delete;
  DashboardServer& operator=(const DashboardServer&) = delete;

  /// The port it listens on (the one chosen when 0 was asked for).
  int port() const;
  /// "http://HOST:PORT/".
  std::string url() const;
  /// Stops accepting, ends every stream, joins the server thread (idempotent).
  void stop();

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace punctual::dashboard
