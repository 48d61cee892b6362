#include <punctual/dashboard/DashboardApp.hpp>

#include <chrono>
#include <ostream>

namespace punctual::dashboard {

namespace {
std::int64_t wall_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}
}  // namespace

DashboardApp::DashboardApp(const DashboardConfig& config, std::ostream& log) {
  validate_config(config);
  dashboard_ = std::make_unique<Dashboard>(config.limits, wall_ms);
  if (!config.maps.empty()) {
    for (MapInfo& m : load_maps(config.maps)) {
      log << "punctual-dashboard: map of " << m.environment << ": " << m.source << " ("
          << m.occupancy.width << " x " << m.occupancy.height << " at " << m.resolution_m
          << " m, " << m.stations.size() << " stations)\n";
      dashboard_->add_map(std::move(m));
    }
  }
  server_ = std::make_unique<DashboardServer>(*dashboard_, config);
  bridge_ = std::make_unique<DashboardBridge>(*dashboard_, config.dds);
  std::string environments;
  for (const std::string& e : config.dds.environments) {
    environments += (environments.empty() ? "" : ",") + e;
  }
  log << "punctual-dashboard: listening on DDS domain " << config.dds.domain_id << ", partition '"
      << config.dds.partition << "'"
      << (environments.empty() ? std::string() : ", environments '" + environments + "'")
      << (config.dds.discovery.empty() ? "" : ", through discovery servers") << "\n";
  log << "punctual-dashboard: serving " << server_->url() << std::endl;
}

DashboardApp::~DashboardApp() {
  if (server_) server_->stop();
  bridge_.reset();
  server_.reset();
}

}  // namespace punctual::dashboard
