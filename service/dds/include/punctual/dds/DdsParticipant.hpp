#pragma once
/// One DDS domain participant with the Punctual QoS profiles loaded, plus the publisher,
/// subscriber and topics the adapters share, optionally with DDS Security. RAII: the
/// destructor deletes every contained entity and then the participant explicitly (with DDS
/// Security on, Fast DDS 2.9 crashes at exit otherwise). A secure participant still alive
/// when the process exits (std::exit, a participant that was leaked) is deleted the same
/// way by an exit handler, before OpenSSL cleans up.
///
/// Destroy every writer and reader built on a participant before the participant.
///
/// Profiles: Fast DDS keeps parsed profiles process-wide and the first definition of a name
/// wins, so a process uses one profiles file (several participants may share it). Loading
/// a second file that redefines a profile name throws instead of being ignored silently.

#include <chrono>
#include <functional>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <punctual/dds/DiscoveryServer.hpp>
#include <punctual/dds/Names.hpp>

namespace eprosima::fastdds::dds {
class DomainParticipant;
class DomainParticipantQos;
}

namespace punctual {

/// DDS Security credentials of one participant (deploy/security/README.md): PEM
/// certificates and key, and the governance and permissions documents signed (S/MIME) by
/// the permissions CA. Either every path, or `directory` + `identity` for a PKI laid out by
/// deploy/security/make-pki.sh; a path given explicitly wins over the one from `directory`.
struct DdsSecurityConfig {
  std::string directory;             ///< a make-pki.sh output directory; empty: paths only
  std::string identity;              ///< participant name in `directory` (e.g. "service")
  std::string identity_ca;           ///< identity CA certificate; <directory>/identity_ca.pem
  std::string identity_certificate;  ///< own certificate; <directory>/<identity>/cert.pem
  std::string private_key;           ///< own private key; <directory>/<identity>/key.pem
  std::string permissions_ca;        ///< permissions CA certificate; <directory>/permissions_ca.pem
  std::string governance;            ///< signed governance; <directory>/governance.p7s
  std::string permissions;           ///< signed permissions; <directory>/permissions.p7s
};

/// The credentials of `identity` in a make-pki.sh output `directory` (not yet checked).
DdsSecurityConfig security_from_directory(const std::string& directory,
                                          const std::string& identity);

/// `security` with every path filled in from `directory` + `identity` and made absolute.
/// Throws std::invalid_argument naming the field and the file ("dds.security.private_key:
/// cannot read file '/pki/service/key.pem'") when a path is missing or unreadable.
DdsSecurityConfig resolve_security(const DdsSecurityConfig& security);

/// Settings of a participant, validated by the constructor.
struct DdsConfig {
  int domain_id = 0;             ///< DDS domain id, 0..232
  std::string profiles_file;     ///< XML QoS profiles; empty: default_profiles_file()
  std::string participant_profile = dds::kProfileParticipant;  ///< profile in that file
  std::string partition = dds::kDefaultPartition;  ///< DDS partition of all endpoints; "": DDS's default partition
  std::string name = "punctual"; ///< participant name seen in discovery tools
  /// The environments (shards) whose traffic this participant takes part in, each in its
  /// own partition `<partition>/env/<id>` (environment_partition()); empty: the unsharded
  /// partition `<partition>` as before. A service or an agent names its own; "*" alone
  /// stands for every environment and the unsharded traffic (dashboards, monitors, fleet
  /// managers).
  std::vector<std::string> environments;
  /// Fast DDS discovery servers, "udp://IPv4:PORT" or "udp://[IPv6]:PORT" (udp:// may be
  /// left out; DiscoveryServer.hpp): the participant is a discovery-server CLIENT of each
  /// (server i is the one started with `-i i`, as in ROS_DISCOVERY_SERVER), with a UDPv6
  /// transport added for IPv6 servers (add_discovery_transports()); empty: multicast
  /// discovery (SIMPLE).
  std::vector<std::string> discovery;
  /// DDS Security (authentication, access control, encryption); nullopt: security off.
  std::optional<DdsSecurityConfig> security;
  /// Called with the participant QoS read from `participant_profile`, before the
  /// participant is created; empty: the profile as it is. A seam for tests and tools that
  /// need what XML cannot say (e.g. Fast DDS's lossy test transport).
  std::function<void(eprosima::fastdds::dds::DomainParticipantQos&)> adjust_participant_qos;
};

/// The profiles file used when DdsConfig::profiles_file is empty: the environment variable
/// FASTRTPS_DEFAULT_PROFILES_FILE if set, else the installed
/// share/punctual/qos/punctual_profiles.xml if it exists, else the source tree's
/// deploy/qos/punctual_profiles.xml.
std::string default_profiles_file();

/// The partition in which an agent publishes the events of `robot_id`:
/// `<partition>/robot/<robot_id>` ("robot/<robot_id>" under the default partition ""). A
/// DDS Security grant for that partition binds the robot id to one identity.
std::string robot_partition(const std::string& partition, const std::string& robot_id);
/// The robot id of a writer's partitions: the one `<partition>/robot/<id>` or
/// `<partition>/env/<environment>/robot/<id>` among them
/// (`id` without fnmatch wildcards); nullopt when there is none, or more than one.
std::optional<std::string> robot_of_partitions(const std::string& partition,
                                               const std::vector<std::string>& partitions);

/// The environment id that stands for every environment in DdsConfig::environments.
inline constexpr const char* kAllEnvironments = "*";

/// The partition of environment `environment`'s traffic: `<partition>/env/<environment>`
/// ("env/<environment>" under the default partition ""). Throws std::invalid_argument when
/// `environment` is empty or holds '/' or one of the fnmatch wildcards * ? [ ] \.
std::string environment_partition(const std::string& partition, const std::string& environment);
/// The partition in which an agent of environment `environment` publishes the events of
/// `robot_id`: `<environment_partition()>/robot/<robot_id>`; robot_partition() when
/// `environment` is empty.
std::string robot_partition(const std::string& partition, const std::string& environment,
                            const std::string& robot_id);
/// The environment of a writer's partitions: the one `<partition>/env/<id>` or
/// `<partition>/env/<id>/robot/<robot>` among them; nullopt when there is none, a wildcard,
/// or more than one.
std::optional<std::string> environment_of_partitions(const std::string& partition,
                                                     const std::vector<std::string>& partitions);
/// The partitions of a participant's own publisher and subscriber for `config`:
/// `<partition>` when unsharded; one environment_partition() per environment; for "*",
/// `<partition>` and `<partition>/env/*`.
std::vector<std::string> participant_partitions(const DdsConfig& config);
/// The partitions in which a participant reads the agents' events: participant_partitions()
/// and the robots' partitions under each.
std::vector<std::string> robots_partitions(const DdsConfig& config);
/// "a,b , c" as {"a", "b", "c"} (for --environments and --discovery); "" as {}.
std::vector<std::string> split_list(const std::string& comma_separated);

/// Throws std::invalid_argument naming the field ("dds.domain_id") when malformed, or
/// naming the field and the file when a security file is missing (see resolve_security).
void validate_config(const DdsConfig& config);

/// What creating a participant checks before it touches the network: validate_config(), the
/// security files, and that the profiles file loads and defines the participant profile and
/// every endpoint profile. Throws std::invalid_argument or std::runtime_error naming the field.
void check_profiles(const DdsConfig& config);

/// The parsed dds.discovery of `config`, in its order. Throws std::invalid_argument naming
/// the field, the locator and what is wrong with it ("dds.discovery: '[::1]': missing
/// ':PORT' after ']'; ...").
std::vector<DiscoveryServerLocator> discovery_servers(const DdsConfig& config);

/// Gives `qos` a UDP transport of each IP family among `servers` that it has none of:
/// UDPv6 for an IPv6 server, UDPv4 for an IPv4 one (the builtin transports count as UDPv4).
/// The added transport copies the profile's transport of the other family (buffer sizes,
/// TTL, message size; builtin transports: the participant's socket buffer sizes), and a
/// loopback-only interface list becomes the other family's loopback (127.0.0.1 <-> ::1).
/// Leaves `qos` as it was when it has every family needed. Throws std::invalid_argument
/// naming `profile` when the transport to copy is restricted to other interfaces (their
/// addresses have no counterpart in the other family: declare that transport in the profile).
void add_discovery_transports(eprosima::fastdds::dds::DomainParticipantQos& qos,
                              const std::vector<DiscoveryServerLocator>& servers,
                              const std::string& profile);

/// A DDS domain participant for the Punctual data space.
/// Socket buffer sizes, bytes (0: the system default).
struct SocketBufferSizes {
  std::uint32_t receive = 0;  ///< SO_RCVBUF, bytes
  std::uint32_t send = 0;     ///< SO_SNDBUF, bytes
};

/// The kernel's caps on what a socket may ask (net.core.rmem_max, net.core.wmem_max),
/// bytes; nullopt when /proc/sys/net/core cannot be read.
std::optional<SocketBufferSizes> kernel_socket_buffer_caps();

/// A warning naming the sysctl settings to raise when a cap in `caps` is below what
/// `asked` asks (Linux then gives the cap, silently); nullopt when everything fits.
std::optional<std::string> socket_buffer_warning(const SocketBufferSizes& asked,
                                                 const SocketBufferSizes& caps);

class DdsParticipant {
 public:
  /// Loads the profiles file (throws std::runtime_error naming the file when it is missing,
  /// malformed, redefines a profile another file already defined in this process, or lacks
  /// `participant_profile` or a profile of Names.hpp) and creates the participant.
  /// Throws std::invalid_argument naming the field when `config` is malformed.
  explicit DdsParticipant(const DdsConfig& config);
  /// Deletes contained entities, then the participant.
  ~DdsParticipant();
  DdsParticipant(const DdsParticipant&) = delete;
  DdsParticipant& operator=(const DdsParticipant&) = delete;

  /// The settings it was built with (profiles_file resolved).
  const DdsConfig& config() const;
  /// The largest socket buffers its profile asks for (builtin transports and the UDP
  /// transports it declares), bytes.
  SocketBufferSizes socket_buffers() const;
  /// The Fast DDS participant, for tools and tests.
  eprosima::fastdds::dds::DomainParticipant& native();

  /// Internals shared with the writers and readers of this library.
  class Impl;
  /// Access for the writers and readers of this library.
  Impl& impl();

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace punctual
