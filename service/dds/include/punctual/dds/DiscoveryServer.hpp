#pragma once
/// The locators of Fast DDS discovery servers as written in dds.discovery and --discovery:
/// `udp://10.0.0.5:11811` or `10.0.0.5:11811` (UDPv4), `udp://[2001:db8::1]:11811` or
/// `[::1]:11811` (UDPv6, the address in brackets as in URLs). Numeric addresses only (no
/// host names), a port always. No IPv6 zone ids (`[fe80::1%eth0]`) and so no link-local
/// addresses: Fast DDS 2.9 locators carry no zone, and a link-local address without one
/// cannot be reached. Pure: no DDS, no network.

#include <cstdint>
#include <optional>
#include <string>

namespace punctual {

/// One discovery server's UDP locator.
struct DiscoveryServerLocator {
  std::string address;     ///< numeric address in canonical form (inet_ntop), no brackets
  std::uint16_t port = 0;  ///< UDP port, 1..65535
  bool ipv6 = false;       ///< UDPv6 (written in brackets) rather than UDPv4
};

/// What parse_discovery_server() made of a text: the locator, or why there is none.
struct ParsedDiscoveryServer {
  std::optional<DiscoveryServerLocator> locator;  ///< set when the text is well-formed
  std::string error;  ///< when `locator` is empty: what is wrong, e.g. "port 0 is not 1..65535"
};

/// Reads one locator written `[udp://]IPv4:PORT` or `[udp://][IPv6]:PORT`.
ParsedDiscoveryServer parse_discovery_server(const std::string& text);

/// The locator as Fast DDS's server list (ROS_DISCOVERY_SERVER) writes it:
/// "10.0.0.5:11811" or "[2001:db8::1]:11811".
std::string fastdds_server_locator(const DiscoveryServerLocator& locator);

}  // namespace punctual
