#include <punctual/dds/DiscoveryServer.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>

namespace punctual {

namespace {

ParsedDiscoveryServer failure(std::string why) { return {std::nullopt, std::move(why)}; }

// "11811" as a port; nullopt unless 1..65535 in decimal digits.
std::optional<std::uint16_t> port_of(const std::string& text) {
  if (text.empty() || text.size() > 5) return std::nullopt;
  if (text.find_first_not_of("0123456789") != std::string::npos) return std::nullopt;
  const long p = std::stol(text);
  if (p < 1 || p > 65535) return std::nullopt;
  return static_cast<std::uint16_t>(p);
}

std::string port_error(const std::string& port) {
  if (port.empty()) return "missing port after ':'";
  return "port '" + port + "' is not a number 1..65535";
}

ParsedDiscoveryServer parse_ipv6(const std::string& s) {
  const auto close = s.find(']');
  if (close == std::string::npos) return failure("'[' without its ']'");
  const std::string inside = s.substr(1, close - 1);
  if (inside.find('%') != std::string::npos) {
    return failure("IPv6 zone ids ('%" + inside.substr(inside.find('%') + 1) +
                   "') are not supported: Fast DDS 2.9 locators carry none; use a global or "
                   "unique-local address");
  }
  in6_addr a6{};
  if (::inet_pton(AF_INET6, inside.c_str(), &a6) != 1) {
    in_addr a4{};
    if (::inet_pton(AF_INET, inside.c_str(), &a4) == 1) {
      return failure("brackets are for IPv6 addresses: write " + inside + ":PORT");
    }
    return failure("'" + inside + "' is not an IPv6 address (host names are not supported)");
  }
  if (IN6_IS_ADDR_LINKLOCAL(&a6)) {
    return failure("'" + inside + "' is link-local: it needs a zone id, which Fast DDS 2.9 "
                   "locators cannot carry; use a global or unique-local address");
  }
  if (IN6_IS_ADDR_V4MAPPED(&a6)) {
    return failure("'" + inside + "' is an IPv4-mapped address: write the IPv4 address "
                   "without brackets");
  }
  if (IN6_IS_ADDR_MULTICAST(&a6)) {
    return failure("'" + inside + "' is a multicast address: a server's is unicast");
  }
  const std::string rest = s.substr(close + 1);
  if (rest.empty() || rest[0] != ':') return failure("missing ':PORT' after ']'");
  const std::string port = rest.substr(1);
  const auto p = port_of(port);
  if (!p) return failure(port_error(port));
  char canonical[INET6_ADDRSTRLEN] = {0};
  ::inet_ntop(AF_INET6, &a6, canonical, sizeof canonical);
  return {DiscoveryServerLocator{canonical, *p, true}, ""};
}

ParsedDiscoveryServer parse_ipv4(const std::string& s) {
  const auto colon = s.rfind(':');
  if (colon == std::string::npos) return failure("missing ':PORT'");
  const std::string ip = s.substr(0, colon);
  const std::string port = s.substr(colon + 1);
  in_addr a4{};
  if (::inet_pton(AF_INET, ip.c_str(), &a4) != 1) {
    return failure("'" + ip + "' is not an IPv4 address (host names are not supported)");
  }
  const auto p = port_of(port);
  if (!p) return failure(port_error(port));
  return {DiscoveryServerLocator{ip, *p, false}, ""};
}

}  // namespace

ParsedDiscoveryServer parse_discovery_server(const std::string& text) {
  std::string s = text;
  const std::string scheme = "udp://";
  if (s.compare(0, scheme.size(), scheme) == 0) {
    s = s.substr(scheme.size());
  } else if (const auto sep = s.find("://"); sep != std::string::npos) {
    return failure("scheme '" + s.substr(0, sep) + "://': only udp:// is supported");
  }
  if (s.empty()) return failure("no address");
  if (s[0] == '[') return parse_ipv6(s);
  if (s.find(']') != std::string::npos) return failure("']' without its '['");
  if (s.find(':') != s.rfind(':')) {
    return failure("an IPv6 address goes in brackets, e.g. [2001:db8::1]:11811");
  }
  return parse_ipv4(s);
}

std::string fastdds_server_locator(const DiscoveryServerLocator& locator) {
  const std::string port = std::to_string(locator.port);
  return locator.ipv6 ? "[" + locator.address + "]:" + port : locator.address + ":" + port;
}

}  // namespace punctual
