#include <punctual/dashboard/DashboardServer.hpp>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>

#include <httplib.h>

#include <punctual/dashboard/Sse.hpp>
#include <punctual/dashboard/SseSession.hpp>

namespace punctual::dashboard {

class DashboardServer::Impl {
 public:
  Impl(Dashboard& dashboard, const DashboardConfig& config)
      : dashboard_(dashboard),
        host_(config.listen.host),
        batch_interval_(config.batch_interval_ms) {
    const std::string root = config.web_root.empty() ? default_web_root() : config.web_root;
    // One thread per stream client, and a few for the page, snapshots and metrics.
    const std::size_t threads = config.limits.max_clients + 8;
    server_.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
    server_.set_write_timeout(config.write_timeout_s, 0);
    server_.set_keep_alive_max_count(100);
    if (!server_.set_mount_point("/", root)) {
      throw std::runtime_error("--web-root: cannot serve '" + root + "'");
    }
    server_.set_file_request_handler([](const httplib::Request&, httplib::Response& res) {
      res.set_header("Cache-Control", "no-cache");
    });
    server_.Get("/api/v1/snapshot", [this](const httplib::Request&, httplib::Response& res) {
      res.set_header("Cache-Control", "no-store");
      res.set_content(dashboard_.snapshot_json(), "application/json");
    });
    server_.Get("/metrics", [this](const httplib::Request&, httplib::Response& res) {
      res.set_content(prometheus_text(dashboard_.stats()), "text/plain; version=0.0.4; charset=utf-8");
    });
    server_.Get(R"(/api/v1/maps/(.+)\.pgm)", [this](const httplib::Request& req, httplib::Response& res) {
      const auto map = dashboard_.map(req.matches[1]);
      if (!map) {
        res.status = 404;
        res.set_content("no map for this environment\n", "text/plain");
        return;
      }
      res.set_header("Cache-Control", "max-age=60");
      res.set_content(to_pgm(map->occupancy), "image/x-portable-graymap");
    });
    server_.Get("/api/v1/events", [this](const httplib::Request& req, httplib::Response& res) {
      std::optional<std::uint64_t> last;
      if (req.has_header("Last-Event-ID")) last = parse_last_event_id(req.get_header_value("Last-Event-ID"));
      auto stream = std::make_shared<Stream>(dashboard_, last);
      if (!stream->session.accepted()) {
        res.status = 503;
        res.set_header("Retry-After", "5");
        res.set_content("too many event-stream clients\n", "text/plain");
        return;
      }
      res.set_header("Cache-Control", "no-store");
      res.set_header("X-Accel-Buffering", "no");
      res.set_chunked_content_provider(
          "text/event-stream",
          [this, stream](std::size_t /*offset*/, httplib::DataSink& sink) {
            if (stopping_ || stream->session.closed()) return false;
            std::string bytes = stream->session.next(std::chrono::milliseconds(250));
            const auto now = std::chrono::steady_clock::now();
            if (bytes.empty()) {
              // Idle: a comment every second keeps proxies from timing out, and finds a
              // browser that left (the second write after it closed fails).
              if (now - stream->last_write < std::chrono::seconds(1)) return true;
              bytes = sse_comment("keep-alive");
            }
            if (!sink.write(bytes.data(), bytes.size())) return false;  // gone or too slow
            stream->last_write = now;
            // Let events gather (and coalesce per key) before the next write.
            if (batch_interval_.count() > 0) std::this_thread::sleep_for(batch_interval_);
            return !stopping_;
          },
          [stream](bool /*success*/) mutable { stream.reset(); });
    });
    if (config.listen.port == 0) {
      port_ = server_.bind_to_any_port(host_);
    } else {
      port_ = server_.bind_to_port(host_, config.listen.port) ? config.listen.port : -1;
    }
    if (port_ < 0) {
      throw std::runtime_error("--listen: cannot listen on " + host_ + ":" +
                               std::to_string(config.listen.port) +
                               " (address in use, not an address of this host, or a port below 1024 without privileges)");
    }
    thread_ = std::thread([this] { server_.listen_after_bind(); });
  }

  ~Impl() { stop(); }

  void stop() {
    if (stopped_.exchange(true)) return;
    stopping_ = true;
    server_.stop();
    if (thread_.joinable()) thread_.join();
  }

  int port() const { return port_; }
  const std::string& host() const { return host_; }

 private:
  // One client's stream, written by one server thread.
  struct Stream {
    Stream(Dashboard& d, std::optional<std::uint64_t> last) : session(d, last) {}
    SseSession session;
    std::chrono::steady_clock::time_point last_write = std::chrono::steady_clock::now();
  };

  Dashboard& dashboard_;
  std::string host_;
  std::chrono::milliseconds batch_interval_;
  httplib::Server server_;
  int port_ = -1;
  std::atomic<bool> stopping_{false};
  std::atomic<bool> stopped_{false};
  std::thread thread_;
};

DashboardServer::DashboardServer(Dashboard& dashboard, const DashboardConfig& config)
    : impl_(std::make_unique<Impl>(dashboard, config)) {}

DashboardServer::~DashboardServer() = default;

int DashboardServer::port() const { return impl_->port(); }

std::string DashboardServer::url() const {
  const std::string& h = impl_->host();
  const std::string shown = h.find(':') != std::string::npos ? "[" + h + "]" : h;
  return "http://" + shown + ":" + std::to_string(impl_->port()) + "/";
}

void DashboardServer::stop() { impl_->stop(); }

}  // namespace punctual::dashboard
