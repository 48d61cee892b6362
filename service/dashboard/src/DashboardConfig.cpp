#include <punctual/dashboard/DashboardConfig.hpp>

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <stdexcept>

namespace punctual::dashboard {

ListenAddress parse_listen(const std::string& text) {
  const auto bad = [&](const std::string& why) {
    return std::invalid_argument("--listen: " + why + ", got '" + text + "' (expected HOST:PORT, e.g. 127.0.0.1:8090)");
  };
  const std::size_t colon = text.rfind(':');
  if (colon == std::string::npos) throw bad("no port");
  std::string host = text.substr(0, colon);
  const std::string port = text.substr(colon + 1);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  } else if (host.find(':') != std::string::npos) {
    throw bad("an IPv6 address must be in brackets");
  }
  if (host.empty()) throw bad("no host");
  if (!std::all_of(host.begin(), host.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '.' || c == '-' || c == ':' || c == '_';
      })) {
    throw bad("the host has characters a host name cannot have");
  }
  if (port.empty() || port.size() > 5 ||
      !std::all_of(port.begin(), port.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)) != 0; })) {
    throw bad("the port must be a number 0..65535");
  }
  const int p = std::stoi(port);
  if (p > 65535) throw bad("the port must be a number 0..65535");
  return ListenAddress{host, p};
}

std::string default_web_root() {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path beside = exe.parent_path().parent_path() / "share" / "punctual" / "dashboard";
    if (fs::exists(beside / "index.html", ec)) return beside.string();
  }
  if (fs::exists(fs::path(PUNCTUAL_DASHBOARD_INSTALL_DIR) / "index.html", ec)) return PUNCTUAL_DASHBOARD_INSTALL_DIR;
  return PUNCTUAL_DASHBOARD_SOURCE_DIR;
}

void validate_config(const DashboardConfig& c) {
  namespace fs = std::filesystem;
  if (c.listen.host.empty()) throw std::invalid_argument("--listen: no host");
  if (c.listen.port < 0 || c.listen.port > 65535) throw std::invalid_argument("--listen: the port must be 0..65535");
  const std::string root = c.web_root.empty() ? default_web_root() : c.web_root;
  std::error_code ec;
  if (!fs::is_directory(root, ec)) throw std::invalid_argument("--web-root: '" + root + "' is not a folder");
  const fs::path index = fs::path(root) / "index.html";
  if (::access(index.c_str(), R_OK) != 0) {
    throw std::invalid_argument("--web-root: '" + root + "' has no readable index.html");
  }
  if (!c.maps.empty()) {
    try {
      (void)load_maps(c.maps);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("--") + e.what());  // "maps: ..."
    }
  }
  if (c.batch_interval_ms < 0 || c.batch_interval_ms > 10000) {
    throw std::invalid_argument("--batch-interval: must be 0..10000 ms");
  }
  if (c.write_timeout_s < 1 || c.write_timeout_s > 3600) {
    throw std::invalid_argument("--write-timeout: must be 1..3600 s");
  }
  try {
    validate_limits(c.limits);
  } catch (const std::invalid_argument& e) {
    std::string what = e.what();
    std::replace(what.begin(), what.begin() + static_cast<long>(std::min(what.find(':'), what.size())), '_', '-');
    throw std::invalid_argument("--" + what);
  }
  punctual::validate_config(c.dds);
}

}  // namespace punctual::dashboard
