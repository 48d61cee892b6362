#include <punctual/metrics/MetricsServer.hpp>

#include <civetweb.h>

#include <cstring>
#include <exception>
#include <stdexcept>
#include <string>
#include <utility>

namespace punctual {

namespace {

void reply(mg_connection* conn, int status, const char* reason, const char* type,
           const std::string& body) {
  mg_printf(conn,
            "HTTP/1.1 %d %s\r\nContent-Type: %s\r\nContent-Length: %zu\r\n"
            "Cache-Control: no-store\r\nConnection: close\r\n\r\n",
            status, reason, type, body.size());
  mg_write(conn, body.data(), body.size());
}

bool is_get(mg_connection* conn) {
  const mg_request_info* info = mg_get_request_info(conn);
  return info != nullptr && info->request_method != nullptr &&
         (std::strcmp(info->request_method, "GET") == 0 ||
          std::strcmp(info->request_method, "HEAD") == 0);
}

constexpr const char* kText = "text/plain; charset=utf-8";

int on_metrics(mg_connection* conn, void* data) {
  const auto* e = static_cast<const MetricsEndpoints*>(data);
  if (!is_get(conn)) {
    reply(conn, 405, "Method Not Allowed", kText, "GET only\n");
    return 405;
  }
  try {
    reply(conn, 200, "OK", "text/plain; version=0.0.4; charset=utf-8", e->metrics());
    return 200;
  } catch (const std::exception& ex) {
    reply(conn, 500, "Internal Server Error", kText, std::string(ex.what()) + "\n");
    return 500;
  }
}

int on_livez(mg_connection* conn, void*) {
  reply(conn, 200, "OK", kText, "alive\n");
  return 200;
}

int on_readyz(mg_connection* conn, void* data) {
  const auto* e = static_cast<const MetricsEndpoints*>(data);
  std::optional<std::string> why;
  try {
    why = e->not_ready();
  } catch (const std::exception& ex) {
    why = std::string("readiness check failed: ") + ex.what();
  }
  if (why) {
    reply(conn, 503, "Service Unavailable", kText, "not ready: " + *why + "\n");
    return 503;
  }
  reply(conn, 200, "OK", kText, "ready\n");
  return 200;
}

int on_other(mg_connection* conn, void*) {
  reply(conn, 404, "Not Found", kText, "not found (/metrics, /livez, /readyz)\n");
  return 404;
}

// civetweb would print to stderr; the service logs its own start failure.
int quiet(const mg_connection*, const char*) { return 1; }

}  // namespace

MetricsServer::MetricsServer(const std::string& address, MetricsEndpoints endpoints)
    : endpoints_(std::move(endpoints)) {
  const ListenAddress a = parse_listen_address(address);
  const std::string ports = a.host + ":" + std::to_string(a.port);
  const char* options[] = {"listening_ports", ports.c_str(), "num_threads", "2",
                           "request_timeout_ms", "10000", nullptr};
  mg_callbacks callbacks;
  std::memset(&callbacks, 0, sizeof callbacks);
  callbacks.log_message = quiet;
  context_ = mg_start(&callbacks, nullptr, options);
  if (context_ == nullptr) {
    throw std::runtime_error("metrics: cannot listen on " + address +
                             " (address in use or not on this machine)");
  }
  mg_set_request_handler(context_, "/metrics$", on_metrics, &endpoints_);
  mg_set_request_handler(context_, "/livez$", on_livez, &endpoints_);
  mg_set_request_handler(context_, "/readyz$", on_readyz, &endpoints_);
  mg_set_request_handler(context_, "/", on_other, &endpoints_);
  mg_server_port bound[4];
  const int n = mg_get_server_ports(context_, 4, bound);
  port_ = n > 0 ? bound[0].port : a.port;
}

MetricsServer::~MetricsServer() {
  if (context_ != nullptr) mg_stop(context_);
}

}  // namespace punctual
