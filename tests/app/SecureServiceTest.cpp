// DDS Security end to end, through the executables' flags: punctual-service, punctual-agent
// and punctual-monitor with credentials from deploy/security/make-pki.sh exchange a task,
// its prediction and its outcome; a monitor without credentials on the same domain and
// partition receives nothing.
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "AppTestSupport.hpp"

namespace punctual {
namespace {

using namespace std::chrono_literals;
using test::Child;

// A PKI made by make-pki.sh in a fresh temporary directory, removed afterwards.
class Pki {
 public:
  Pki() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "punctual-app-pki-XXXXXX").string();
    if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    dir_ = tmpl;
    const std::string log = dir_ + ".log";
    const std::string command =
        std::string("bash '") + PUNCTUAL_MAKE_PKI + "' '" + dir_ + "' --agents 1 >'" + log + "' 2>&1";
    const int rc = std::system(command.c_str());
    std::ifstream in(log);
    const std::string output((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::filesystem::remove(log);
    if (rc != 0) throw std::runtime_error("make-pki.sh failed: " + output);
  }
  ~Pki() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  Pki(const Pki&) = delete;
  Pki& operator=(const Pki&) = delete;
  const std::string& dir() const { return dir_; }

 private:
  std::string dir_;
};

std::vector<std::string> with(std::vector<std::string> argv, const std::vector<std::string>& more) {
  argv.insert(argv.end(), more.begin(), more.end());
  return argv;
}

/// A monitor whose stdout is read as its stderr (Child collects stderr lines).
std::vector<std::string> monitor_argv(const std::vector<std::string>& args) {
  return with({"/bin/sh", "-c", "exec \"$0\" \"$@\" 1>&2", PUNCTUAL_MONITOR_BIN}, args);
}

bool any_line_has(const Child& c, const std::string& text) {
  for (const std::string& l : c.lines()) {
    if (l.find(text) != std::string::npos) return true;
  }
  return false;
}

TEST(SecureService, CredentialedPiecesTalkAndAnOutsiderHearsNothing) {
  PUNCTUAL_NEED_PG();
  const Pki pki;
  test::FreshDatabase db;
  const std::vector<std::string> dds = {"--domain", std::to_string(test::test_domain()),
                                        "--partition", test::unique_partition(),
                                        "--qos-profiles", test::profiles_file(),
                                        "--participant-profile", "punctual_participant_local"};
  // One secure participant at a time: each handshake is done before the next one starts.
  Child service(with({PUNCTUAL_SERVICE_BIN, "--config", test::environments_config({"warehouse-a"}),
                      "--database", db.conninfo(), "--security-dir", pki.dir(),
                      "--log-level", "info"},
                     dds));
  ASSERT_TRUE(service.wait_for_line("event=ready", 30s));
  Child monitor(monitor_argv(with(dds, {"--security-dir", pki.dir(), "--until-outcomes", "1", "--duration", "60"})));
  Child outsider(monitor_argv(with(dds, {"--duration", "60"})));
  Child agent(with({PUNCTUAL_AGENT_BIN, "--robot-id", "robot-1", "--security-dir", pki.dir(),
                    "--security-identity", "agent-1", "--wait-for-service", "20", "--linger", "2"},
                   dds),
              PUNCTUAL_AGENT_EXAMPLE);
  EXPECT_EQ(agent.wait_exit(40s), 0);
  EXPECT_TRUE(agent.wait_for_line("errors=0", 1s));
  // The service handled the whole task and the secure dashboard saw its outcome.
  EXPECT_TRUE(test::eventually(
      [&] { return db.rows("SELECT state FROM tasks WHERE task_id = 'wa-0001'") ==
                   std::vector<std::vector<std::string>>{{"finished"}}; },
      20s));
  EXPECT_EQ(monitor.wait_exit(30s), 0);
  EXPECT_TRUE(any_line_has(monitor, "wa-0001"));
  EXPECT_TRUE(any_line_has(monitor, "1 outcomes"));
  // Plain participants never match secure ones: the outsider saw nothing.
  EXPECT_EQ(outsider.terminate(10s), 0);
  EXPECT_FALSE(any_line_has(outsider, "wa-0001"));
  EXPECT_TRUE(any_line_has(outsider, "0 outcomes"));
  EXPECT_EQ(service.terminate(15s), 0);
}

TEST(SecureService, MissingCredentialsAreNamedAtStart) {
  Child service({PUNCTUAL_SERVICE_BIN, "--security-dir", "/nonexistent/pki", "--check-config"});
  EXPECT_NE(service.wait_exit(20s), 0);
  EXPECT_TRUE(any_line_has(service, "dds.security.") && any_line_has(service, "/nonexistent/pki")) << [&] {
    std::string all;
    for (const auto& l : service.lines()) all += l + "\n";
    return all;
  }();
  Child agent({PUNCTUAL_AGENT_BIN, "--robot-id", "robot-1", "--security-dir", "/nonexistent/pki"});
  EXPECT_EQ(agent.wait_exit(20s), 2);
  EXPECT_TRUE(any_line_has(agent, "--security-identity: required with --security-dir"));
}

}  // namespace
}  // namespace punctual
