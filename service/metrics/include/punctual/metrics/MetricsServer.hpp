#pragma once
/// The service's HTTP endpoints for operators (civetweb): GET /metrics (Prometheus text),
/// /livez (200 while the process serves requests) and /readyz (200 "ready", else 503 with
/// the reason on one line). Nothing else is served.

#include <functional>
#include <optional>
#include <string>

struct mg_context;

namespace punctual {

/// A listen address: an IPv4 literal, "localhost" (127.0.0.1) or a bracketed IPv6 literal,
/// a colon and a port 0-65535 (0: any free port).
struct ListenAddress {
  std::string host;  ///< as civetweb takes it: "127.0.0.1", "[::1]"
  int port = 0;
};

/// Parses "HOST:PORT"; throws std::invalid_argument saying what is wrong.
ListenAddress parse_listen_address(const std::string& text);

/// What the endpoints answer with; called on the server's threads.
struct MetricsEndpoints {
  std::function<std::string()> metrics;  ///< the exposition
  /// nullopt: ready; else why not (one line).
  std::function<std::optional<std::string>()> not_ready;
};

/// The running server; stops (waiting for requests being answered) on destruction.
class MetricsServer {
 public:
  /// Listens on `address` (parse_listen_address()); throws std::invalid_argument for a
  /// malformed one and std::runtime_error when it cannot listen (port taken).
  MetricsServer(const std::string& address, MetricsEndpoints endpoints);
  ~MetricsServer();
  MetricsServer(const MetricsServer&) = delete;
  MetricsServer& operator=(const MetricsServer&) = delete;

  /// The port listened on (the one chosen when 0 was asked for).
  int port() const { return port_; }

 private:
  MetricsEndpoints endpoints_;
  mg_context* context_ = nullptr;
  int port_ = 0;
};

}  // namespace punctual
