#include <punctual/metrics/MetricsServer.hpp>

#include <arpa/inet.h>

#include <cctype>
#include <stdexcept>
#include <string>

namespace punctual {

ListenAddress parse_listen_address(const std::string& text) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == text.size()) {
    throw std::invalid_argument("must be HOST:PORT (e.g. 127.0.0.1:9464), got '" + text + "'");
  }
  const std::string host = text.substr(0, colon);
  const std::string port = text.substr(colon + 1);
  for (char c : port) {
    if (!std::isdigit(static_cast<unsigned char>(c))) {
      throw std::invalid_argument("port must be a number 0-65535, got '" + port + "'");
    }
  }
  ListenAddress a;
  a.port = port.size() > 5 ? 65536 : std::stoi(port);
  if (a.port > 65535) throw std::invalid_argument("port must be 0-65535, got '" + port + "'");
  unsigned char buffer[16];
  if (host == "localhost") {
    a.host = "127.0.0.1";
  } else if (host.front() == '[' && host.back() == ']' && host.size() > 2) {
    if (inet_pton(AF_INET6, host.substr(1, host.size() - 2).c_str(), buffer) != 1) {
      throw std::invalid_argument("'" + host + "' is not an IPv6 address");
    }
    a.host = host;
  } else if (inet_pton(AF_INET, host.c_str(), buffer) == 1) {
    a.host = host;
  } else {
    throw std::invalid_argument("host must be an IPv4 address, localhost or [IPv6], got '" +
                                host + "'");
  }
  return a;
}

}  // namespace punctual
