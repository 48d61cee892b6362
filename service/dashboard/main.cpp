// punctual-dashboard: the live web dashboard of the fleet, a DDS client of punctual-service.
#include <atomic>
#include <chrono>
#include <csignal>
#include <iostream>
#include <thread>

#include <CLI/CLI.hpp>

#include <punctual/dashboard/DashboardApp.hpp>

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int /*sig*/) { g_stop = true; }
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"punctual-dashboard: the fleet's robots, tasks in flight, predictions and outcomes in a web page"};
  punctual::dashboard::DashboardConfig config;
  config.dds.name = "punctual-dashboard";
  std::string listen = "127.0.0.1:8090";
  app.add_option("--listen", listen, "HOST:PORT of the web server (port 0: any free port)")->capture_default_str();
  app.add_option("--web-root", config.web_root,
                 "folder of the page (default: the installed share/punctual/dashboard, else the source tree's)");
  app.add_option("--maps", config.maps,
                 "folder of map_server maps, DIR/<environment>.yaml + its PGM (punctual-sim --export-map writes them)");
  app.add_option("--domain", config.dds.domain_id, "DDS domain id")->capture_default_str();
  app.add_option("--partition", config.dds.partition, "DDS partition")->capture_default_str();
  std::string environments, discovery;
  app.add_option("--environments", environments,
                 "environments to show, comma-separated, each in <partition>/env/<id>; '*': every "
                 "environment and the unsharded traffic; default: the unsharded traffic only");
  app.add_option("--discovery", discovery,
                 "Fast DDS discovery servers, comma-separated udp://IPv4:PORT or "
                 "udp://[IPv6]:PORT; default: "
                 "multicast discovery");
  app.add_option("--qos-profiles", config.dds.profiles_file,
                 "Fast DDS QoS profiles XML file (default: the installed punctual_profiles.xml)");
  app.add_option("--participant-profile", config.dds.participant_profile, "participant profile")->capture_default_str();
  std::string security_dir;
  std::string security_identity = "dashboard";
  app.add_option("--security-dir", security_dir, "DDS Security: a deploy/security/make-pki.sh directory");
  app.add_option("--security-identity", security_identity, "DDS Security: this participant's name in it")
      ->capture_default_str();
  app.add_option("--max-clients", config.limits.max_clients, "event-stream clients at once")->capture_default_str();
  app.add_option("--queue-capacity", config.limits.queue_capacity,
                 "events queued per client (one per robot, environment or outcome) before it gets a snapshot instead")
      ->capture_default_str();
  app.add_option("--max-robots", config.limits.max_robots, "robots tracked")->capture_default_str();
  app.add_option("--recent-outcomes", config.limits.recent_outcomes, "outcomes listed")->capture_default_str();
  app.add_option("--risk-probability", config.limits.risk_probability,
                 "P(miss) from which a running task is drawn at risk")->capture_default_str();
  app.add_option("--batch-interval", config.batch_interval_ms,
                 "a browser's events are sent at most this often, ms (coalesced per robot in between)")
      ->capture_default_str();
  app.add_option("--write-timeout", config.write_timeout_s,
                 "a browser that takes no data for this long is disconnected, s")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  config.dds.environments = punctual::split_list(environments);
  config.dds.discovery = punctual::split_list(discovery);

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    config.listen = punctual::dashboard::parse_listen(listen);
    if (!security_dir.empty()) {
      config.dds.security = punctual::security_from_directory(security_dir, security_identity);
    }
    punctual::dashboard::DashboardApp dashboard(config, std::cerr);
    while (!g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    std::cerr << "punctual-dashboard: stopping\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "punctual-dashboard: " << e.what() << '\n';
    return 1;
  }
}
