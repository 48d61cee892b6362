#pragma once
/// Network-namespace "hosts" for the fleet-load bench: K namespaces, each joined by a veth
/// pair to one bridge in a namespace of its own (the switch), addresses 10.215.<n>.<i+1>/24,
/// a multicast route on each host's link (so that DDS discovery crosses the bridge), and
/// loopback up. Made with `ip` (iproute2; needs root), removed on destruction.

#include <unistd.h>

#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

namespace punctual::bench {

/// See the file comment.
class NetnsHosts {
 public:
  /// Why hosts cannot be made here (not root, no `ip`); empty when they can.
  static std::string unusable() {
    if (::geteuid() != 0) return "network namespaces need root";
    if (run("command -v ip") != 0) return "network namespaces need ip (iproute2)";
    return "";
  }

  /// Makes `count` hosts (1..200); throws std::runtime_error naming the step that failed.
  explicit NetnsHosts(int count) {
    if (count < 1 || count > 200) throw std::invalid_argument("NetnsHosts: 1..200 hosts");
    const std::string tag = std::to_string(::getpid() % 100000);
    net_ = "10.215." + std::to_string(::getpid() % 250) + ".";
    hub_ = "pq-lhub-" + tag;
    const std::string bridge = "pqbr" + tag;
    std::vector<std::string> steps = {
        "ip netns add " + hub_,
        ns(hub_) + "ip link add " + bridge + " type bridge mcast_snooping 0",
        ns(hub_) + "ip link set " + bridge + " up",
    };
    for (int i = 0; i < count; ++i) {
      const std::string name = "pq-lh" + std::to_string(i) + "-" + tag;
      const std::string link = "pql" + std::to_string(i) + "h" + tag;
      const std::string port = "pql" + std::to_string(i) + "b" + tag;
      names_.push_back(name);
      steps.push_back("ip netns add " + name);
      steps.push_back("ip link add " + link + " type veth peer name " + port);
      steps.push_back("ip link set " + link + " netns " + name);
      steps.push_back("ip link set " + port + " netns " + hub_);
      steps.push_back(ns(hub_) + "ip link set " + port + " master " + bridge);
      steps.push_back(ns(hub_) + "ip link set " + port + " up");
      steps.push_back(ns(name) + "ip addr add " + address(i) + "/24 dev " + link);
      steps.push_back(ns(name) + "ip link set " + link + " up");
      steps.push_back(ns(name) + "ip link set lo up");
      steps.push_back(ns(name) + "ip route add 224.0.0.0/4 dev " + link);
    }
    for (const std::string& step : steps) {
      if (run(step) != 0) {
        remove();
        throw std::runtime_error("network namespaces: set-up failed at: " + step);
      }
    }
  }
  ~NetnsHosts() { remove(); }
  NetnsHosts(const NetnsHosts&) = delete;
  NetnsHosts& operator=(const NetnsHosts&) = delete;

  /// `argv` run in host `i` (`ip netns exec <host> ...`).
  std::vector<std::string> in(int i, std::vector<std::string> argv) const {
    argv.insert(argv.begin(), {"ip", "netns", "exec", names_.at(static_cast<std::size_t>(i))});
    return argv;
  }
  /// Host `i`'s name and address.
  const std::string& name(int i) const { return names_.at(static_cast<std::size_t>(i)); }
  std::string address(int i) const { return net_ + std::to_string(i + 1); }

 private:
  static int run(const std::string& command) {
    return std::system((command + " >/dev/null 2>&1").c_str());
  }
  static std::string ns(const std::string& name) { return "ip netns exec " + name + " "; }
  void remove() {
    for (const std::string& n : names_) run("ip netns del " + n);
    if (!hub_.empty()) run("ip netns del " + hub_);
  }
  std::vector<std::string> names_;
  std::string hub_;
  std::string net_;
};

}  // namespace punctual::bench
