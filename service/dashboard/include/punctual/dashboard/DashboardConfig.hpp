#pragma once
/// punctual-dashboard's settings, filled from the command line and validated once at start.

#include <string>

#include <punctual/dashboard/Dashboard.hpp>
#include <punctual/dds/DdsParticipant.hpp>

namespace punctual::dashboard {

/// Where the HTTP server listens.
struct ListenAddress {
  std::string host = "127.0.0.1";  ///< name or address; "0.0.0.0" for every interface
  int port = 8090;                 ///< TCP port, 0..65535 (0: any free port, printed at start)
};

/// "HOST:PORT" (or "[V6ADDRESS]:PORT"). Throws std::invalid_argument ("--listen: ...").
ListenAddress parse_listen(const std::string& text);

/// Everything punctual-dashboard needs.
struct DashboardConfig {
  ListenAddress listen;
  std::string web_root;  ///< folder holding index.html; empty: default_web_root()
  std::string maps;      ///< folder of <environment>.yaml maps; empty: none
  DdsConfig dds;         ///< where the service is
  DashboardLimits limits;
  int batch_interval_ms = 100;   ///< a client's events go out at most this often, ms (coalesced in between)
  int write_timeout_s = 10;      ///< a client that takes nothing for this long is dropped, s
};

/// The page's folder: <prefix>/share/punctual/dashboard beside the running executable when
/// it exists, else the configured install folder when it exists, else the source tree's
/// service/dashboard/web.
std::string default_web_root();

/// Throws std::invalid_argument naming the flag when a setting is malformed: the listen
/// address, a web root without index.html, a maps folder that is missing or holds a
/// malformed map, the limits, the DDS settings.
void validate_config(const DashboardConfig& config);

}  // namespace punctual::dashboard
