#pragma once
/// punctual-dashboard assembled: the maps loaded, the core, the HTTP server and the DDS
/// bridge, from a validated DashboardConfig.

#include <iosfwd>
#include <memory>
#include <string>

#include <punctual/dashboard/Dashboard.hpp>
#include <punctual/dashboard/DashboardBridge.hpp>
#include <punctual/dashboard/DashboardConfig.hpp>
#include <punctual/dashboard/DashboardServer.hpp>

namespace punctual::dashboard {

/// The running dashboard, from construction to destruction.
class DashboardApp {
 public:
  /// Validates `config` (std::invalid_argument naming the flag), loads the maps, starts the
  /// web server and the DDS readers, and says where it listens on `log`.
  DashboardApp(const DashboardConfig& config, std::ostream& log);
  /// Stops the web server, then DDS.
  ~DashboardApp();
  DashboardApp(const DashboardApp&) = delete;
  DashboardApp& operator=(const DashboardApp&) = delete;

  /// The page's address.
  std::string url() const { return server_->url(); }
  /// The core.
  Dashboard& dashboard() { return *dashboard_; }

 private:
  std::unique_ptr<Dashboard> dashboard_;
  std::unique_ptr<DashboardServer> server_;
  std::unique_ptr<DashboardBridge> bridge_;
};

}  // namespace punctual::dashboard
