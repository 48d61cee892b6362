// Discovery-server locators (dds.discovery): IPv4 and bracketed IPv6, the errors for
// malformed ones, and the UDP transports a participant QoS gets for them. No network.
#include <gtest/gtest.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/UDPv6TransportDescriptor.h>

#include <punctual/dds/DdsParticipant.hpp>
#include <punctual/dds/DiscoveryServer.hpp>

namespace punctual {
namespace {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastdds::rtps::UDPv4TransportDescriptor;
using eprosima::fastdds::rtps::UDPv6TransportDescriptor;

DiscoveryServerLocator good(const std::string& text) {
  const ParsedDiscoveryServer p = parse_discovery_server(text);
  EXPECT_TRUE(p.locator.has_value()) << text << ": " << p.error;
  return p.locator.value_or(DiscoveryServerLocator{});
}

// The reason given for `text`, which must be refused.
std::string bad(const std::string& text) {
  const ParsedDiscoveryServer p = parse_discovery_server(text);
  EXPECT_FALSE(p.locator.has_value()) << text << " was accepted";
  EXPECT_FALSE(p.error.empty()) << text;
  return p.error;
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(DiscoveryServerLocator, Ipv4AsBefore) {
  for (const char* text : {"udp://10.0.0.5:11811", "10.0.0.5:11811"}) {
    const DiscoveryServerLocator l = good(text);
    EXPECT_EQ(l.address, "10.0.0.5");
    EXPECT_EQ(l.port, 11811);
    EXPECT_FALSE(l.ipv6);
    EXPECT_EQ(fastdds_server_locator(l), "10.0.0.5:11811");
  }
  EXPECT_EQ(good("127.0.0.1:1").port, 1);
  EXPECT_EQ(good("127.0.0.1:65535").port, 65535);
}

TEST(DiscoveryServerLocator, Ipv6InBrackets) {
  DiscoveryServerLocator l = good("[2001:db8::1]:11811");
  EXPECT_EQ(l.address, "2001:db8::1");
  EXPECT_EQ(l.port, 11811);
  EXPECT_TRUE(l.ipv6);
  EXPECT_EQ(fastdds_server_locator(l), "[2001:db8::1]:11811");
  l = good("udp://[::1]:11812");
  EXPECT_EQ(l.address, "::1");
  EXPECT_EQ(l.port, 11812);
  EXPECT_TRUE(l.ipv6);
  // Canonical form, as Fast DDS's server list reads it.
  EXPECT_EQ(good("[2001:DB8:0:0:0:0:0:A]:7400").address, "2001:db8::a");
  EXPECT_EQ(good("[fd00::2]:11811").address, "fd00::2");
}

TEST(DiscoveryServerLocator, MalformedOnesSayWhy) {
  EXPECT_TRUE(contains(bad("2001:db8::1:11811"), "in brackets")) << bad("2001:db8::1:11811");
  EXPECT_TRUE(contains(bad("::1"), "in brackets"));
  EXPECT_TRUE(contains(bad("[::1:11811"), "'[' without its ']'"));
  EXPECT_TRUE(contains(bad("::1]:11811"), "']' without its '['"));
  EXPECT_TRUE(contains(bad("[::1]"), "missing ':PORT' after ']'"));
  EXPECT_TRUE(contains(bad("[::1]11811"), "missing ':PORT' after ']'"));
  EXPECT_TRUE(contains(bad("[::1]:"), "missing port"));
  EXPECT_TRUE(contains(bad("[::1]:0"), "port '0' is not a number 1..65535"));
  EXPECT_TRUE(contains(bad("[::1]:65536"), "port '65536'"));
  EXPECT_TRUE(contains(bad("[::1]:118111"), "port '118111'"));
  EXPECT_TRUE(contains(bad("[::1]:x1"), "port 'x1'"));
  EXPECT_TRUE(contains(bad("10.0.0.5:0"), "port '0'"));
  EXPECT_TRUE(contains(bad("10.0.0.5:-1"), "port '-1'"));
  EXPECT_TRUE(contains(bad("10.0.0.5"), "missing ':PORT'"));
  EXPECT_TRUE(contains(bad("[fe80::1%eth0]:11811"), "zone ids ('%eth0') are not supported"));
  EXPECT_TRUE(contains(bad("[fe80::1]:11811"), "link-local"));
  EXPECT_TRUE(contains(bad("[::ffff:10.0.0.5]:11811"), "IPv4-mapped"));
  EXPECT_TRUE(contains(bad("[ff02::1]:11811"), "multicast"));
  EXPECT_TRUE(contains(bad("[10.0.0.5]:11811"), "brackets are for IPv6 addresses"));
  EXPECT_TRUE(contains(bad("[2001:db8::g]:11811"), "'2001:db8::g' is not an IPv6 address"));
  EXPECT_TRUE(contains(bad("[server.example]:11811"), "host names are not supported"));
  EXPECT_TRUE(contains(bad("nowhere:11811"), "'nowhere' is not an IPv4 address"));
  EXPECT_TRUE(contains(bad("udp://nowhere"), "missing ':PORT'"));
  EXPECT_TRUE(contains(bad("tcp://10.0.0.5:11811"), "only udp:// is supported"));
  EXPECT_TRUE(contains(bad("udp://"), "no address"));
  EXPECT_TRUE(contains(bad(""), "no address"));
}

TEST(DiscoveryServerLocator, TheConfigErrorNamesFieldLocatorAndReason) {
  DdsConfig config;
  config.discovery = {"[::1]:11811", "10.0.0.5:11811", "[2001:db8::1"};
  try {
    validate_config(config);
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_TRUE(contains(what, "dds.discovery: '[2001:db8::1': '[' without its ']'")) << what;
    EXPECT_TRUE(contains(what, "udp://[2001:db8::1]:11811")) << what;
  }
  config.discovery = {"[::1]:11811", "udp://10.0.0.5:11811"};
  EXPECT_NO_THROW(validate_config(config));
  const std::vector<DiscoveryServerLocator> servers = discovery_servers(config);
  ASSERT_EQ(servers.size(), 2u);
  EXPECT_TRUE(servers[0].ipv6);
  EXPECT_FALSE(servers[1].ipv6);
}

// What the shipped profiles declare, built by hand (the XML is checked by ProfilesTest).
std::shared_ptr<UDPv4TransportDescriptor> udp4(const std::vector<std::string>& interfaces) {
  auto t = std::make_shared<UDPv4TransportDescriptor>();
  t->sendBufferSize = 1048576;
  t->receiveBufferSize = 4194304;
  t->interfaceWhiteList = interfaces;
  return t;
}

fdds::DomainParticipantQos user_transports(
    std::shared_ptr<eprosima::fastdds::rtps::TransportDescriptorInterface> t) {
  fdds::DomainParticipantQos qos;
  qos.transport().use_builtin_transports = false;
  qos.transport().user_transports.push_back(std::move(t));
  return qos;
}

template <typename T>
const T* transport(const fdds::DomainParticipantQos& qos, std::size_t i) {
  if (i >= qos.transport().user_transports.size()) return nullptr;
  return dynamic_cast<const T*>(qos.transport().user_transports[i].get());
}

const std::vector<DiscoveryServerLocator> kIpv4 = {{"10.0.0.5", 11811, false}};
const std::vector<DiscoveryServerLocator> kIpv6 = {{"2001:db8::1", 11811, true}};
const std::vector<DiscoveryServerLocator> kBoth = {{"10.0.0.5", 11811, false},
                                                   {"2001:db8::1", 11811, true}};
const std::vector<DiscoveryServerLocator> kLoopbackBoth = {{"127.0.0.1", 11811, false},
                                                           {"::1", 11812, true}};

TEST(DiscoveryTransports, Ipv4ServersLeaveEveryProfileAsItWas) {
  fdds::DomainParticipantQos builtin;
  add_discovery_transports(builtin, kIpv4, "p");
  EXPECT_TRUE(builtin.transport().use_builtin_transports);
  EXPECT_TRUE(builtin.transport().user_transports.empty());
  fdds::DomainParticipantQos local = user_transports(udp4({"127.0.0.1"}));
  add_discovery_transports(local, kIpv4, "p");
  EXPECT_EQ(local.transport().user_transports.size(), 1u);
}

TEST(DiscoveryTransports, AnIpv6ServerAddsAUdpv6CopyOfTheUdpv4Transport) {
  fdds::DomainParticipantQos every = user_transports(udp4({}));
  add_discovery_transports(every, kIpv6, "p");
  ASSERT_EQ(every.transport().user_transports.size(), 2u);
  EXPECT_NE(transport<UDPv4TransportDescriptor>(every, 0), nullptr);
  const auto* six = transport<UDPv6TransportDescriptor>(every, 1);
  ASSERT_NE(six, nullptr);
  EXPECT_EQ(six->receiveBufferSize, 4194304u);
  EXPECT_EQ(six->sendBufferSize, 1048576u);
  EXPECT_TRUE(six->interfaceWhiteList.empty());
  EXPECT_FALSE(every.transport().use_builtin_transports);

  // Loopback only (punctual_participant_local): the UDPv6 one is on ::1 only.
  fdds::DomainParticipantQos local = user_transports(udp4({"127.0.0.1"}));
  add_discovery_transports(local, kLoopbackBoth, "p");
  ASSERT_EQ(local.transport().user_transports.size(), 2u);
  six = transport<UDPv6TransportDescriptor>(local, 1);
  ASSERT_NE(six, nullptr);
  EXPECT_EQ(six->interfaceWhiteList, std::vector<std::string>{"::1"});
}

TEST(DiscoveryTransports, TheBuiltinTransportsGetUdpv6WithTheParticipantsBuffers) {
  fdds::DomainParticipantQos qos;  // punctual_participant: UDPv4 and shared memory builtin
  qos.transport().send_socket_buffer_size = 1048576;
  qos.transport().listen_socket_buffer_size = 4194304;
  add_discovery_transports(qos, kIpv6, "p");
  EXPECT_TRUE(qos.transport().use_builtin_transports);
  ASSERT_EQ(qos.transport().user_transports.size(), 1u);
  const auto* six = transport<UDPv6TransportDescriptor>(qos, 0);
  ASSERT_NE(six, nullptr);
  EXPECT_EQ(six->receiveBufferSize, 4194304u);
  EXPECT_EQ(six->sendBufferSize, 1048576u);
}

TEST(DiscoveryTransports, AnIpv6OnlyProfileGetsUdpv4ForAnIpv4Server) {
  auto v6 = std::make_shared<UDPv6TransportDescriptor>();
  v6->receiveBufferSize = 4194304;
  v6->interfaceWhiteList = {"::1"};
  fdds::DomainParticipantQos qos = user_transports(v6);
  add_discovery_transports(qos, {kLoopbackBoth[1]}, "p");
  EXPECT_EQ(qos.transport().user_transports.size(), 1u);  // nothing missing
  add_discovery_transports(qos, kLoopbackBoth, "p");
  ASSERT_EQ(qos.transport().user_transports.size(), 2u);
  const auto* four = transport<UDPv4TransportDescriptor>(qos, 1);
  ASSERT_NE(four, nullptr);
  EXPECT_EQ(four->receiveBufferSize, 4194304u);
  EXPECT_EQ(four->interfaceWhiteList, std::vector<std::string>{"127.0.0.1"});
}

TEST(DiscoveryTransports, AnInterfaceWithNoCounterpartIsRefusedNamingTheProfile) {
  fdds::DomainParticipantQos qos = user_transports(udp4({"10.0.0.5"}));
  try {
    add_discovery_transports(qos, kIpv6, "site_profile");
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_TRUE(contains(what, "'site_profile' restricts its UDPv4 transport to interface "
                               "10.0.0.5")) << what;
    EXPECT_TRUE(contains(what, "declare a UDPv6 transport")) << what;
  }
  // A UDPv6 transport declared in the profile is used as it is, without an interface list.
  auto v6 = std::make_shared<UDPv6TransportDescriptor>();
  qos.transport().user_transports.push_back(v6);
  EXPECT_NO_THROW(add_discovery_transports(qos, kBoth, "site_profile"));
  EXPECT_EQ(qos.transport().user_transports.size(), 2u);
}

// Fast DDS 2.9.1 aborts (an assertion) when a UDPv6 transport restricted to interfaces is
// asked to reach a server off them, and does not match through one restricted to a global
// address: refused at start instead.
TEST(DiscoveryTransports, AUdpv6InterfaceListWorksOnlyAsLoopbackForServersOnThisHost) {
  fdds::DomainParticipantQos local = user_transports(udp4({"127.0.0.1"}));
  try {
    add_discovery_transports(local, kBoth, "punctual_participant_local");
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_TRUE(contains(what, "dds.discovery: '[2001:db8::1]:11811' is not on the loopback"))
        << what;
    EXPECT_TRUE(contains(what, "'punctual_participant_local' keeps UDPv6 to it (::1)")) << what;
  }
  auto v6 = std::make_shared<UDPv6TransportDescriptor>();
  v6->interfaceWhiteList = {"2001:db8::5"};
  fdds::DomainParticipantQos site = user_transports(v6);
  try {
    add_discovery_transports(site, kIpv6, "site_profile");
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_TRUE(contains(what, "'site_profile' restricts its UDPv6 transport to interface "
                               "2001:db8::5")) << what;
  }
  // IPv4 servers only: the UDPv6 transport is not used for discovery, nothing to refuse.
  site.transport().user_transports.push_back(udp4({}));
  EXPECT_NO_THROW(add_discovery_transports(site, kIpv4, "site_profile"));
}

}  // namespace
}  // namespace punctual
