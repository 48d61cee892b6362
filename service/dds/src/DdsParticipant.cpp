#include <punctual/dds/DdsParticipant.hpp>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <arpa/inet.h>
#include <netinet/in.h>

#include <tinyxml2.h>

#include <fastdds/rtps/attributes/ServerAttributes.h>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/qos/PublisherQos.hpp>
#include <fastdds/dds/subscriber/qos/SubscriberQos.hpp>
#include <fastdds/rtps/transport/SocketTransportDescriptor.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/UDPv6TransportDescriptor.h>

#include "ParticipantImpl.hpp"

namespace punctual {

namespace fdds = eprosima::fastdds::dds;

namespace {

bool readable(const std::string& path) {
  std::ifstream in(path);
  return in.good();
}

// The profile names a Fast DDS XML file defines, read without registering anything.
// Throws std::runtime_error naming the file when it cannot be read or parsed.
std::set<std::string> profile_names(const std::string& path, const char* field) {
  if (!readable(path)) {
    throw std::runtime_error(std::string(field) + ": cannot read QoS profiles file '" + path + "'");
  }
  tinyxml2::XMLDocument doc;
  if (doc.LoadFile(path.c_str()) != tinyxml2::XML_SUCCESS) {
    throw std::runtime_error(std::string(field) + ": QoS profiles file '" + path +
                             "' is not well-formed XML: " + doc.ErrorStr());
  }
  std::set<std::string> names;
  const tinyxml2::XMLElement* root = doc.RootElement();
  const tinyxml2::XMLElement* profiles = root == nullptr ? nullptr
                                         : std::string(root->Name()) == "profiles"
                                             ? root
                                             : root->FirstChildElement("profiles");
  for (const tinyxml2::XMLElement* e = profiles == nullptr ? nullptr : profiles->FirstChildElement();
       e != nullptr; e = e->NextSiblingElement()) {
    if (const char* name = e->Attribute("profile_name")) names.insert(name);
  }
  return names;
}

// Fast DDS keeps every profile it has parsed in one process-wide manager, and the first
// definition of a name wins: a second file redefining a name would be ignored silently.
// This registry loads each file once and refuses such a redefinition loudly.
class ProfileRegistry {
 public:
  static ProfileRegistry& instance() {
    static ProfileRegistry registry;
    return registry;
  }

  // Loads `path` (once) and returns the profile names it defines.
  std::set<std::string> load(const std::string& path) {
    std::lock_guard<std::mutex> lock(mutex_);
    absorb_fastdds_defaults();
    auto it = files_.find(path);
    if (it != files_.end()) return it->second;
    std::set<std::string> names = profile_names(path, "dds.profiles_file");
    for (const std::string& name : names) {
      auto owner = owner_.find(name);
      if (owner != owner_.end()) {
        throw std::runtime_error("dds.profiles_file: profile '" + name + "' in '" + path +
                                 "' is already defined by '" + owner->second +
                                 "' in this process (Fast DDS would keep the first definition)");
      }
    }
    if (fdds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(path) !=
        ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("dds.profiles_file: Fast DDS could not load the QoS profiles in '" +
                               path + "'");
    }
    add(path, names);
    return names;
  }

 private:
  // Fast DDS loads FASTRTPS_DEFAULT_PROFILES_FILE and ./DEFAULT_FASTRTPS_PROFILES.xml on its
  // own when the first participant is created; do it now and record what they define.
  void absorb_fastdds_defaults() {
    if (defaults_absorbed_) return;
    defaults_absorbed_ = true;
    const char* env = std::getenv("FASTRTPS_DEFAULT_PROFILES_FILE");
    std::vector<std::pair<std::string, const char*>> defaults;
    if (env != nullptr && *env != '\0') {
      defaults.emplace_back(env, "FASTRTPS_DEFAULT_PROFILES_FILE");
    }
    if (readable("DEFAULT_FASTRTPS_PROFILES.xml")) {
      defaults.emplace_back("DEFAULT_FASTRTPS_PROFILES.xml", "DEFAULT_FASTRTPS_PROFILES.xml");
    }
    for (const auto& [file, field] : defaults) add(file, profile_names(file, field));
    if (fdds::DomainParticipantFactory::get_instance()->load_profiles() !=
        ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("dds: Fast DDS could not load its default profiles file (" +
                               std::string(env != nullptr ? env : "DEFAULT_FASTRTPS_PROFILES.xml") +
                               ")");
    }
  }

  void add(const std::string& file, const std::set<std::string>& names) {
    files_[file] = names;
    for (const std::string& name : names) owner_.emplace(name, file);
  }

  std::mutex mutex_;
  bool defaults_absorbed_ = false;
  std::map<std::string, std::set<std::string>> files_;  // file -> names it defines
  std::map<std::string, std::string> owner_;            // name -> first file defining it
};

// DDS Security plugin and property names (Fast DDS 2.9 builtin plugins).
constexpr const char* kAuthPrefix = "dds.sec.auth.builtin.PKI-DH.";
constexpr const char* kAccessPrefix = "dds.sec.access.builtin.Access-Permissions.";

std::string file_uri(const std::string& absolute_path) { return "file://" + absolute_path; }

// Fills `path` from the directory when empty, makes it absolute, and checks it is readable.
void resolve_file(std::string& path, const std::string& derived, const char* field) {
  const std::string full = std::string("dds.security.") + field;
  if (path.empty()) path = derived;
  if (path.empty()) {
    throw std::invalid_argument(full + ": no file given (set it, or dds.security.directory and "
                                       "dds.security.identity)");
  }
  std::error_code ec;
  const std::filesystem::path absolute = std::filesystem::absolute(path, ec);
  if (!ec) path = absolute.lexically_normal().string();
  if (std::filesystem::is_directory(path, ec) || !readable(path)) {
    throw std::invalid_argument(full + ": cannot read file '" + path + "'");
  }
}

// Secure participants still alive, deleted by an exit handler. Fast DDS 2.9 crashes in its
// own static clean-up when a secure participant outlives main(): OpenSSL's exit handler has
// already run by then. The handler is registered after the first secure participant exists,
// hence after OpenSSL registered its own, so it runs first (exit handlers run in reverse).
class SecureRegistry {
 public:
  static SecureRegistry& instance() {
    static SecureRegistry* registry = new SecureRegistry();  // never destroyed: used at exit
    return *registry;
  }
  void add(DdsParticipant::Impl* impl) {
    std::lock_guard<std::mutex> lock(mutex_);
    live_.insert(impl);
    if (!handler_registered_) {
      handler_registered_ = true;
      std::atexit([] { SecureRegistry::instance().destroy_all(); });
    }
  }
  void remove(DdsParticipant::Impl* impl) {
    std::lock_guard<std::mutex> lock(mutex_);
    live_.erase(impl);
  }

 private:
  void destroy_all() {
    std::lock_guard<std::mutex> lock(mutex_);
    for (DdsParticipant::Impl* impl : live_) impl->destroy();
    live_.clear();
  }

  std::mutex mutex_;
  std::set<DdsParticipant::Impl*> live_;
  bool handler_registered_ = false;
};

}  // namespace

DdsSecurityConfig security_from_directory(const std::string& directory,
                                          const std::string& identity) {
  DdsSecurityConfig security;
  security.directory = directory;
  security.identity = identity;
  return security;
}

DdsSecurityConfig resolve_security(const DdsSecurityConfig& security) {
  DdsSecurityConfig r = security;
  std::string dir;
  if (!r.directory.empty()) {
    std::error_code ec;
    if (!std::filesystem::is_directory(r.directory, ec)) {
      throw std::invalid_argument("dds.security.directory: not a directory '" + r.directory + "'");
    }
    if (r.identity.empty()) {
      throw std::invalid_argument(
          "dds.security.identity: must name the participant's credentials in '" + r.directory +
          "' (e.g. service, agent-1, dashboard, fleet-manager)");
    }
    if (r.identity.find('/') != std::string::npos || r.identity == "." || r.identity == "..") {
      throw std::invalid_argument("dds.security.identity: not a participant name '" +
                                  r.identity + "'");
    }
    dir = r.directory + "/";
  }
  const std::string own = dir.empty() ? std::string() : dir + r.identity + "/";
  resolve_file(r.identity_ca, dir.empty() ? "" : dir + "identity_ca.pem", "identity_ca");
  resolve_file(r.identity_certificate, own.empty() ? "" : own + "cert.pem",
               "identity_certificate");
  resolve_file(r.private_key, own.empty() ? "" : own + "key.pem", "private_key");
  resolve_file(r.permissions_ca, dir.empty() ? "" : dir + "permissions_ca.pem", "permissions_ca");
  resolve_file(r.governance, dir.empty() ? "" : dir + "governance.p7s", "governance");
  resolve_file(r.permissions, dir.empty() ? "" : dir + "permissions.p7s", "permissions");
  return r;
}

namespace {

constexpr const char* kWildcards = "*?[]\\";

std::string prefix_of(const std::string& partition) {
  return partition.empty() ? std::string() : partition + "/";
}

bool starts_with(const std::string& s, const std::string& prefix) {
  return s.size() >= prefix.size() && s.compare(0, prefix.size(), prefix) == 0;
}

// A partition name of `partition`'s tree, split: the environment ("" when unsharded) and the
// robot ("" when not a robot's partition); nullopt when the name is not in the tree.
struct PartitionParts {
  std::string environment;
  std::string robot;
};
std::optional<PartitionParts> split_partition(const std::string& partition,
                                              const std::string& name) {
  const std::string base = prefix_of(partition);
  if (!starts_with(name, base)) return std::nullopt;
  std::string rest = name.substr(base.size());
  PartitionParts parts;
  const std::string env = dds::kEnvironmentPartitionInfix;
  if (starts_with(rest, env)) {
    rest = rest.substr(env.size());
    const auto slash = rest.find('/');
    parts.environment = rest.substr(0, slash);
    if (parts.environment.empty()) return std::nullopt;
    if (slash == std::string::npos) return parts;
    rest = rest.substr(slash + 1);
  }
  const std::string robot = dds::kRobotPartitionInfix;
  if (!starts_with(rest, robot) || rest.size() == robot.size()) return std::nullopt;
  parts.robot = rest.substr(robot.size());
  return parts;
}

}  // namespace

std::string robot_partition(const std::string& partition, const std::string& robot_id) {
  if (robot_id.empty() || robot_id.find_first_of(kWildcards) != std::string::npos) {
    throw std::invalid_argument("robot id '" + robot_id +
                                "': not a DDS partition name (empty, or one of * ? [ ] \\)");
  }
  return prefix_of(partition) + dds::kRobotPartitionInfix + robot_id;
}

std::string environment_partition(const std::string& partition, const std::string& environment) {
  if (environment.empty() || environment.find_first_of("/*?[]\\") != std::string::npos) {
    throw std::invalid_argument("environment '" + environment +
                                "': not a DDS partition name (empty, or one of / * ? [ ] \\)");
  }
  return prefix_of(partition) + dds::kEnvironmentPartitionInfix + environment;
}

std::string robot_partition(const std::string& partition, const std::string& environment,
                            const std::string& robot_id) {
  if (environment.empty()) return robot_partition(partition, robot_id);
  return robot_partition(environment_partition(partition, environment), robot_id);
}

std::optional<std::string> robot_of_partitions(const std::string& partition,
                                               const std::vector<std::string>& partitions) {
  std::optional<std::string> robot;
  for (const std::string& p : partitions) {
    const auto parts = split_partition(partition, p);
    if (!parts || parts->robot.empty()) continue;
    if (parts->robot.find_first_of(kWildcards) != std::string::npos) return std::nullopt;
    if (robot && *robot != parts->robot) return std::nullopt;
    robot = parts->robot;
  }
  return robot;
}

std::optional<std::string> environment_of_partitions(const std::string& partition,
                                                     const std::vector<std::string>& partitions) {
  std::optional<std::string> environment;
  for (const std::string& p : partitions) {
    const auto parts = split_partition(partition, p);
    if (!parts || parts->environment.empty()) continue;
    if (parts->environment.find_first_of(kWildcards) != std::string::npos) return std::nullopt;
    if (environment && *environment != parts->environment) return std::nullopt;
    environment = parts->environment;
  }
  return environment;
}

std::vector<std::string> participant_partitions(const DdsConfig& config) {
  if (config.environments.empty()) return {config.partition};
  if (config.environments.size() == 1 && config.environments.front() == kAllEnvironments) {
    return {config.partition,
            prefix_of(config.partition) + dds::kEnvironmentPartitionInfix + "*"};
  }
  std::vector<std::string> out;
  for (const std::string& e : config.environments) {
    out.push_back(environment_partition(config.partition, e));
  }
  return out;
}

std::vector<std::string> robots_partitions(const DdsConfig& config) {
  const std::string robots = std::string(dds::kRobotPartitionInfix) + "*";
  if (config.environments.empty()) {
    return {config.partition, prefix_of(config.partition) + robots};
  }
  if (config.environments.size() == 1 && config.environments.front() == kAllEnvironments) {
    // fnmatch without FNM_PATHNAME: env/* covers env/<id>/robot/<robot> too.
    return {config.partition, prefix_of(config.partition) + robots,
            prefix_of(config.partition) + dds::kEnvironmentPartitionInfix + "*"};
  }
  std::vector<std::string> out;
  for (const std::string& e : config.environments) {
    const std::string env = environment_partition(config.partition, e);
    out.push_back(env);
    out.push_back(env + "/" + robots);
  }
  return out;
}

std::vector<std::string> split_list(const std::string& comma_separated) {
  std::vector<std::string> out;
  std::string item;
  auto flush = [&] {
    const auto first = item.find_first_not_of(" \t");
    const auto last = item.find_last_not_of(" \t");
    out.push_back(first == std::string::npos ? std::string()
                                             : item.substr(first, last - first + 1));
    item.clear();
  };
  if (comma_separated.find_first_not_of(" \t") == std::string::npos) return out;
  for (char c : comma_separated) {
    if (c == ',') {
      flush();
    } else {
      item += c;
    }
  }
  flush();
  return out;
}

namespace detail {

void WriterDirectory::on_publisher_discovery(fdds::DomainParticipant* /*participant*/,
                                             eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) {
  using Status = eprosima::fastrtps::rtps::WriterDiscoveryInfo::DISCOVERY_STATUS;
  WriterKey key{};
  const auto& guid = info.info.guid();
  std::memcpy(key.data(), guid.guidPrefix.value, 12);
  std::memcpy(key.data() + 12, guid.entityId.value, 4);
  std::lock_guard<std::mutex> lock(mutex_);
  if (info.status == Status::REMOVED_WRITER) {
    partitions_.erase(key);
    return;
  }
  std::vector<std::string> names;
  for (auto it = info.info.m_qos.m_partition.begin(); it != info.info.m_qos.m_partition.end();
       ++it) {
    names.emplace_back(it->name());
  }
  partitions_[key] = std::move(names);
}

void WriterDirectory::on_participant_discovery(
    fdds::DomainParticipant* /*participant*/,
    eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) {
  using Status = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERY_STATUS;
  if (info.status != Status::DROPPED_PARTICIPANT && info.status != Status::REMOVED_PARTICIPANT) {
    return;
  }
  ParticipantKey key{};
  std::memcpy(key.data(), info.info.m_guid.guidPrefix.value, key.size());
  departed(key, info.status == Status::DROPPED_PARTICIPANT);
}

void WriterDirectory::departed(const ParticipantKey& participant, bool dropped) {
  std::lock_guard<std::mutex> lock(watchers_mutex_);
  for (auto& [token, callback] : watchers_) callback(participant, dropped);
}

std::uint64_t WriterDirectory::watch_departures(DepartureCallback callback) {
  std::lock_guard<std::mutex> lock(watchers_mutex_);
  const std::uint64_t token = next_watcher_++;
  watchers_.emplace(token, std::move(callback));
  return token;
}

void WriterDirectory::unwatch_departures(std::uint64_t token) {
  std::lock_guard<std::mutex> lock(watchers_mutex_);
  watchers_.erase(token);
}

std::optional<std::vector<std::string>> WriterDirectory::partitions_of(
    const WriterKey& writer) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = partitions_.find(writer);
  if (it == partitions_.end()) return std::nullopt;
  return it->second;
}

}  // namespace detail

std::string default_profiles_file() {
  if (const char* env = std::getenv("FASTRTPS_DEFAULT_PROFILES_FILE"); env != nullptr && *env) {
    return env;
  }
  // Installed under another prefix than configured: <prefix>/bin/<exe> beside
  // <prefix>/share/punctual/qos.
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const std::filesystem::path beside =
        exe.parent_path().parent_path() / "share" / "punctual" / "qos" / "punctual_profiles.xml";
    if (readable(beside.string())) return beside.string();
  }
  if (readable(PUNCTUAL_QOS_INSTALL_FILE)) return PUNCTUAL_QOS_INSTALL_FILE;
  return PUNCTUAL_QOS_SOURCE_FILE;
}

void validate_config(const DdsConfig& config) {
  // 232 is the largest domain id whose well-known ports fit in 16 bits.
  if (config.domain_id < 0 || config.domain_id > 232) {
    throw std::invalid_argument("dds.domain_id: must be within 0..232, got " +
                                std::to_string(config.domain_id));
  }
  if (config.participant_profile.empty()) {
    throw std::invalid_argument("dds.participant_profile: must not be empty");
  }
  if (config.name.empty()) {
    throw std::invalid_argument("dds.name: must not be empty");
  }
  std::set<std::string> environments;
  for (const std::string& e : config.environments) {
    if (e == kAllEnvironments) {
      if (config.environments.size() != 1) {
        throw std::invalid_argument(
            "dds.environments: '*' (every environment) stands alone, got it among others");
      }
      continue;
    }
    if (e.empty() || e.find_first_of("/*?[]\\") != std::string::npos) {
      throw std::invalid_argument("dds.environments: '" + e +
                                  "' is not an environment id (empty, or one of / * ? [ ] \\)");
    }
    if (e.size() > dds::kMaxNameLength) {
      throw std::invalid_argument("dds.environments: '" + e + "' is longer than " +
                                  std::to_string(dds::kMaxNameLength) + " characters");
    }
    if (!environments.insert(e).second) {
      throw std::invalid_argument("dds.environments: '" + e + "' is given twice");
    }
  }
  discovery_servers(config);
  if (config.security) resolve_security(*config.security);
}

namespace {

// Makes `qos` a discovery-server client of config.discovery, with the transports they
// need; `qos` as it was when the list is empty.
void apply_discovery(const DdsConfig& config, fdds::DomainParticipantQos& qos) {
  if (config.discovery.empty()) return;
  // Server i has the GUID prefix `fastdds discovery -i i` gives it (ROS_DISCOVERY_SERVER's
  // convention: the position in the list is the server id).
  const std::vector<DiscoveryServerLocator> servers = discovery_servers(config);
  std::string list;
  for (const DiscoveryServerLocator& server : servers) {
    list += (list.empty() ? "" : ";") + fastdds_server_locator(server);
  }
  auto& discovery = qos.wire_protocol().builtin.discovery_config;
  discovery.m_DiscoveryServers.clear();
  if (!eprosima::fastdds::rtps::load_environment_server_info(list, discovery.m_DiscoveryServers) ||
      discovery.m_DiscoveryServers.size() != servers.size()) {
    throw std::invalid_argument("dds.discovery: Fast DDS could not read the servers '" + list +
                                "'");
  }
  // Fast DDS read each server as the family we did (its list also takes host names).
  auto server = servers.begin();
  for (const auto& read : discovery.m_DiscoveryServers) {
    const bool six = read.requires_transport<LOCATOR_KIND_UDPv6>();
    if (six != server->ipv6 || (!six && !read.requires_transport<LOCATOR_KIND_UDPv4>())) {
      throw std::invalid_argument("dds.discovery: Fast DDS read '" +
                                  fastdds_server_locator(*server) + "' as another kind of locator");
    }
    ++server;
  }
  discovery.discoveryProtocol = eprosima::fastrtps::rtps::DiscoveryProtocol_t::CLIENT;
  add_discovery_transports(qos, servers, config.participant_profile);
}

}  // namespace

void check_profiles(const DdsConfig& given) {
  DdsConfig config = given;
  validate_config(config);
  if (config.security) config.security = resolve_security(*config.security);
  if (config.profiles_file.empty()) config.profiles_file = default_profiles_file();
  const std::set<std::string> defined = ProfileRegistry::instance().load(config.profiles_file);
  if (defined.count(config.participant_profile) == 0) {
    throw std::runtime_error("dds.participant_profile: no profile '" +
                             config.participant_profile + "' in '" + config.profiles_file + "'");
  }
  for (const char* profile : dds::kEndpointProfiles) {
    if (defined.count(profile) == 0) {
      throw std::runtime_error("dds.profiles_file: no profile '" + std::string(profile) +
                               "' in '" + config.profiles_file + "'");
    }
  }
  fdds::DomainParticipantQos pqos;
  if (fdds::DomainParticipantFactory::get_instance()->get_participant_qos_from_profile(
          config.participant_profile, pqos) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("dds.participant_profile: no participant profile '" +
                             config.participant_profile + "' in '" + config.profiles_file + "'");
  }
  apply_discovery(config, pqos);
}

std::vector<DiscoveryServerLocator> discovery_servers(const DdsConfig& config) {
  std::vector<DiscoveryServerLocator> servers;
  for (const std::string& d : config.discovery) {
    ParsedDiscoveryServer parsed = parse_discovery_server(d);
    if (!parsed.locator) {
      throw std::invalid_argument("dds.discovery: '" + d + "': " + parsed.error +
                                  "; a server is udp://IPv4:PORT or udp://[IPv6]:PORT (e.g. "
                                  "udp://10.0.0.1:11811, udp://[2001:db8::1]:11811)");
    }
    servers.push_back(*parsed.locator);
  }
  return servers;
}

namespace {

using eprosima::fastdds::rtps::UDPTransportDescriptor;
using eprosima::fastdds::rtps::UDPv4TransportDescriptor;
using eprosima::fastdds::rtps::UDPv6TransportDescriptor;

bool loopback(const std::string& address, bool ipv6) {
  if (ipv6) {
    in6_addr a{};
    return ::inet_pton(AF_INET6, address.c_str(), &a) == 1 && IN6_IS_ADDR_LOOPBACK(&a);
  }
  in_addr a{};
  return ::inet_pton(AF_INET, address.c_str(), &a) == 1 && (ntohl(a.s_addr) >> 24) == 127;
}

// A transport of the other family than `from` (a UDPv4 or UDPv6 descriptor), as `from`.
template <typename To>
std::shared_ptr<To> mirrored(const UDPTransportDescriptor& from, bool from_ipv6,
                             const std::string& profile) {
  auto to = std::make_shared<To>();
  static_cast<UDPTransportDescriptor&>(*to) = from;
  to->interfaceWhiteList.clear();
  for (const std::string& address : from.interfaceWhiteList) {
    if (!loopback(address, from_ipv6)) {
      throw std::invalid_argument(
          "dds.participant_profile: '" + profile + "' restricts its UDPv" +
          (from_ipv6 ? "6" : "4") + " transport to interface " + address +
          ", which has no UDPv" + (from_ipv6 ? "4" : "6") + " counterpart, and dds.discovery "
          "names a UDPv" + (from_ipv6 ? "4" : "6") + " server: declare a UDPv" +
          (from_ipv6 ? "4" : "6") + " transport in that profile's userTransports");
    }
  }
  if (!from.interfaceWhiteList.empty()) {
    to->interfaceWhiteList.push_back(from_ipv6 ? "127.0.0.1" : "::1");
  }
  return to;
}

}  // namespace

void add_discovery_transports(fdds::DomainParticipantQos& qos,
                              const std::vector<DiscoveryServerLocator>& servers,
                              const std::string& profile) {
  const bool need6 = std::any_of(servers.begin(), servers.end(),
                                 [](const DiscoveryServerLocator& s) { return s.ipv6; });
  const bool need4 = std::any_of(servers.begin(), servers.end(),
                                 [](const DiscoveryServerLocator& s) { return !s.ipv6; });
  const UDPv4TransportDescriptor* v4 = nullptr;
  const UDPv6TransportDescriptor* v6 = nullptr;
  for (const auto& t : qos.transport().user_transports) {
    if (v4 == nullptr) v4 = dynamic_cast<const UDPv4TransportDescriptor*>(t.get());
    if (v6 == nullptr) v6 = dynamic_cast<const UDPv6TransportDescriptor*>(t.get());
  }
  const bool builtin = qos.transport().use_builtin_transports;  // UDPv4 and shared memory
  if (need6 && v6 == nullptr) {
    std::shared_ptr<UDPv6TransportDescriptor> added;
    if (v4 != nullptr) {
      added = mirrored<UDPv6TransportDescriptor>(*v4, false, profile);
    } else {
      // What Fast DDS itself adds for IPv6 servers in ROS_DISCOVERY_SERVER.
      added = std::make_shared<UDPv6TransportDescriptor>();
      added->sendBufferSize = qos.transport().send_socket_buffer_size;
      added->receiveBufferSize = qos.transport().listen_socket_buffer_size;
    }
    qos.transport().user_transports.push_back(added);
  }
  if (need4 && v4 == nullptr && !builtin && v6 != nullptr) {
    qos.transport().user_transports.push_back(
        mirrored<UDPv4TransportDescriptor>(*v6, true, profile));
  }
  if (!need6) return;
  // A UDPv6 transport restricted to interfaces, with discovery servers, works in Fast DDS
  // 2.9.1 only as ::1 reaching servers on ::1. Measured otherwise: restricted to a global
  // address, no match with a server on it; asked to reach a server off its interfaces, an
  // assertion in Fast DDS (OutputTrafficManager) aborts the process.
  for (const auto& t : qos.transport().user_transports) {
    const auto* six = dynamic_cast<const UDPv6TransportDescriptor*>(t.get());
    if (six == nullptr || six->interfaceWhiteList.empty()) continue;
    for (const std::string& address : six->interfaceWhiteList) {
      if (!loopback(address, true)) {
        throw std::invalid_argument(
            "dds.participant_profile: '" + profile + "' restricts its UDPv6 transport to "
            "interface " + address + ": with discovery servers Fast DDS 2.9 reaches them over "
            "UDPv6 only without an interface list, or with ::1 alone for servers on this host");
      }
    }
    for (const DiscoveryServerLocator& server : servers) {
      if (server.ipv6 && !loopback(server.address, true)) {
        throw std::invalid_argument(
            "dds.discovery: '" + fastdds_server_locator(server) + "' is not on the loopback "
            "interface, but participant profile '" + profile + "' keeps UDPv6 to it (::1): "
            "use a profile for the network (punctual_participant, punctual_participant_udp, "
            "punctual_participant_udp6)");
      }
    }
  }
}

namespace {

// The largest socket buffers a participant QoS asks for: the builtin transports take the
// participant's sizes, declared transports their own.
SocketBufferSizes asked_socket_buffers(const fdds::DomainParticipantQos& qos) {
  SocketBufferSizes s;
  if (qos.transport().use_builtin_transports) {
    s.receive = qos.transport().listen_socket_buffer_size;
    s.send = qos.transport().send_socket_buffer_size;
  }
  for (const auto& t : qos.transport().user_transports) {
    const auto* socket = dynamic_cast<const eprosima::fastdds::rtps::SocketTransportDescriptor*>(t.get());
    if (socket == nullptr) continue;
    s.receive = std::max(s.receive, socket->receiveBufferSize);
    s.send = std::max(s.send, socket->sendBufferSize);
  }
  return s;
}

}  // namespace

DdsParticipant::Impl::Impl(const DdsConfig& cfg) : config(cfg) {
  validate_config(config);
  if (config.security) config.security = resolve_security(*config.security);
  if (config.profiles_file.empty()) config.profiles_file = default_profiles_file();
  const std::set<std::string> defined = ProfileRegistry::instance().load(config.profiles_file);
  // Fail now, not at the first writer, when the file lacks a profile we use.
  auto require = [&](const std::string& profile) {
    if (defined.count(profile) == 0) {
      throw std::runtime_error("dds.profiles_file: no profile '" + profile + "' in '" +
                               config.profiles_file + "'");
    }
  };
  require(config.participant_profile);
  for (const char* profile : dds::kEndpointProfiles) require(profile);

  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos pqos;
  if (factory->get_participant_qos_from_profile(config.participant_profile, pqos) !=
      ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("dds.participant_profile: no participant profile '" +
                             config.participant_profile + "' in '" + config.profiles_file + "'");
  }
  pqos.name(config.name);
  apply_discovery(config, pqos);
  if (config.adjust_participant_qos) config.adjust_participant_qos(pqos);
  socket_buffers = asked_socket_buffers(pqos);
  if (config.security) {
    const DdsSecurityConfig& sec = *config.security;
    auto& props = pqos.properties().properties();
    auto set = [&props](const std::string& name, const std::string& value) {
      props.emplace_back(name, value);
    };
    set("dds.sec.auth.plugin", "builtin.PKI-DH");
    set(std::string(kAuthPrefix) + "identity_ca", file_uri(sec.identity_ca));
    set(std::string(kAuthPrefix) + "identity_certificate", file_uri(sec.identity_certificate));
    set(std::string(kAuthPrefix) + "private_key", file_uri(sec.private_key));
    set("dds.sec.access.plugin", "builtin.Access-Permissions");
    set(std::string(kAccessPrefix) + "permissions_ca", file_uri(sec.permissions_ca));
    set(std::string(kAccessPrefix) + "governance", file_uri(sec.governance));
    set(std::string(kAccessPrefix) + "permissions", file_uri(sec.permissions));
    set("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
  }
  participant = factory->create_participant(static_cast<fdds::DomainId_t>(config.domain_id), pqos,
                                            &directory, fdds::StatusMask::none());
  if (participant == nullptr) {
    if (config.security) {
      throw std::runtime_error(
          "dds.security: Fast DDS refused the credentials of '" +
          config.security->identity_certificate +
          "' (certificate not signed by the identity CA, key not matching, a document not "
          "signed by the permissions CA, no grant for this subject, or domain " +
          std::to_string(config.domain_id) + " not covered); its log above names the cause");
    }
    throw std::runtime_error("dds: could not create a participant on domain " +
                             std::to_string(config.domain_id));
  }
  if (config.security) SecureRegistry::instance().add(this);
  try {
    fdds::PublisherQos pub_qos = fdds::PUBLISHER_QOS_DEFAULT;
    fdds::SubscriberQos sub_qos = fdds::SUBSCRIBER_QOS_DEFAULT;
    for (const std::string& name : participant_partitions(config)) {
      if (name.empty() && config.environments.empty()) continue;  // the default partition
      pub_qos.partition().push_back(name.c_str());
      sub_qos.partition().push_back(name.c_str());
    }
    publisher = participant->create_publisher(pub_qos);
    subscriber = participant->create_subscriber(sub_qos);
    if (publisher == nullptr || subscriber == nullptr) {
      throw std::runtime_error("dds: could not create the publisher and subscriber");
    }
    // Each endpoint profile must also be of the right kind (data_writer / data_reader).
    for (const char* profile : dds::kEndpointProfiles) {
      fdds::DataWriterQos wq;
      fdds::DataReaderQos rq;
      if (publisher->get_datawriter_qos_from_profile(profile, wq) != ReturnCode_t::RETCODE_OK &&
          subscriber->get_datareader_qos_from_profile(profile, rq) != ReturnCode_t::RETCODE_OK) {
        throw std::runtime_error(std::string("dds.profiles_file: profile '") + profile +
                                 "' in '" + config.profiles_file +
                                 "' is neither a data_writer nor a data_reader profile");
      }
    }
  } catch (...) {
    if (config.security) SecureRegistry::instance().remove(this);
    destroy();
    throw;
  }
}

DdsParticipant::Impl::~Impl() {
  if (config.security) SecureRegistry::instance().remove(this);
  destroy();
}

void DdsParticipant::Impl::destroy() {
  if (participant == nullptr) return;
  participant->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant);
  participant = nullptr;
  publisher = nullptr;
  subscriber = nullptr;
  robot_publishers_.clear();
  robots_subscriber_ = nullptr;
  topics_.clear();
}

fdds::Publisher* DdsParticipant::Impl::robot_publisher(const std::string& robot_id) {
  const std::string name = robot_partition(config.partition, own_environment(), robot_id);
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = robot_publishers_.find(name);
  if (it != robot_publishers_.end()) return it->second;
  fdds::PublisherQos qos = fdds::PUBLISHER_QOS_DEFAULT;
  qos.partition().push_back(name.c_str());
  fdds::Publisher* p = participant->create_publisher(qos);
  if (p == nullptr) {
    throw std::runtime_error("dds: could not create a publisher in partition '" + name + "'" +
                             (config.security ? " (DDS Security: the grant of this identity "
                                                "must allow publishing in it)"
                                              : ""));
  }
  robot_publishers_.emplace(name, p);
  return p;
}

std::string DdsParticipant::Impl::own_environment() const {
  if (config.environments.empty()) return "";
  if (config.environments.size() != 1 || config.environments.front() == kAllEnvironments) {
    throw std::invalid_argument(
        "dds.environments: an agent's events go to one environment's partition; give exactly "
        "one environment, not '" + [this] {
          std::string all;
          for (const std::string& e : config.environments) all += (all.empty() ? "" : ",") + e;
          return all;
        }() + "'");
  }
  return config.environments.front();
}

fdds::Subscriber* DdsParticipant::Impl::robots_subscriber() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (robots_subscriber_ != nullptr) return robots_subscriber_;
  fdds::SubscriberQos qos = fdds::SUBSCRIBER_QOS_DEFAULT;
  std::string names;
  for (const std::string& name : robots_partitions(config)) {
    qos.partition().push_back(name.c_str());
    names += (names.empty() ? "'" : ", '") + name + "'";
  }
  robots_subscriber_ = participant->create_subscriber(qos);
  if (robots_subscriber_ == nullptr) {
    throw std::runtime_error("dds: could not create a subscriber in partitions " + names +
                             (config.security ? " (DDS Security: the grant of this identity "
                                                "must allow subscribing in all)"
                                              : ""));
  }
  return robots_subscriber_;
}

fdds::Topic& DdsParticipant::Impl::topic(const char* name, fdds::TypeSupport type) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = topics_.find(name);
  if (it != topics_.end()) return *it->second;
  const std::string type_name = type.get_type_name();
  if (type.register_type(participant) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("dds: could not register type '" + type_name + "'");
  }
  fdds::Topic* t = participant->create_topic(name, type_name, fdds::TOPIC_QOS_DEFAULT);
  if (t == nullptr) {
    throw std::runtime_error(std::string("dds: could not create topic '") + name + "'");
  }
  topics_.emplace(name, t);
  return *t;
}

fdds::DataWriterQos DdsParticipant::Impl::writer_qos(const char* profile) const {
  fdds::DataWriterQos qos;
  if (publisher->get_datawriter_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error(std::string("dds: no data_writer profile '") + profile + "' in '" +
                             config.profiles_file + "'");
  }
  return qos;
}

fdds::DataReaderQos DdsParticipant::Impl::reader_qos(const char* profile) const {
  fdds::DataReaderQos qos;
  if (subscriber->get_datareader_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error(std::string("dds: no data_reader profile '") + profile + "' in '" +
                             config.profiles_file + "'");
  }
  return qos;
}

DdsParticipant::DdsParticipant(const DdsConfig& config) : impl_(std::make_unique<Impl>(config)) {}

DdsParticipant::~DdsParticipant() = default;

const DdsConfig& DdsParticipant::config() const { return impl_->config; }

SocketBufferSizes DdsParticipant::socket_buffers() const { return impl_->socket_buffers; }

std::optional<SocketBufferSizes> kernel_socket_buffer_caps() {
  auto read = [](const char* path) -> std::optional<std::uint32_t> {
    std::ifstream in(path);
    unsigned long long v = 0;
    if (!(in >> v)) return std::nullopt;
    return static_cast<std::uint32_t>(std::min<unsigned long long>(v, UINT32_MAX));
  };
  const auto r = read("/proc/sys/net/core/rmem_max");
  const auto w = read("/proc/sys/net/core/wmem_max");
  if (!r || !w) return std::nullopt;
  return SocketBufferSizes{*r, *w};
}

std::optional<std::string> socket_buffer_warning(const SocketBufferSizes& asked,
                                                 const SocketBufferSizes& caps) {
  std::string settings;
  std::string what;
  if (asked.receive > caps.receive) {
    settings += " net.core.rmem_max=" + std::to_string(asked.receive);
    what += " receive asked=" + std::to_string(asked.receive) + " cap=" + std::to_string(caps.receive);
  }
  if (asked.send > caps.send) {
    settings += " net.core.wmem_max=" + std::to_string(asked.send);
    what += " send asked=" + std::to_string(asked.send) + " cap=" + std::to_string(caps.send);
  }
  if (settings.empty()) return std::nullopt;
  return "the kernel caps the DDS socket buffers below the QoS profile's (" + what.substr(1) +
         " bytes; datagrams are dropped under load): set sysctl -w" + settings;
}

fdds::DomainParticipant& DdsParticipant::native() { return *impl_->participant; }

DdsParticipant::Impl& DdsParticipant::impl() { return *impl_; }

}  // namespace punctual
