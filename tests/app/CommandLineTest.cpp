// The executables' command lines as a careless user meets them: durations that are not
// numbers of seconds, and an agent socket path that names something else.

#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "AppTestSupport.hpp"

namespace punctual {
namespace {

using namespace std::chrono_literals;
using test::Child;

bool any_line_has(const Child& c, const std::string& text) {
  for (const std::string& l : c.lines()) {
    if (l.find(text) != std::string::npos) return true;
  }
  return false;
}

TEST(CommandLine, DurationsThatAreNotSecondsAreRefused) {
  const std::vector<std::vector<std::string>> cases = {
      {PUNCTUAL_MONITOR_BIN, "--duration", "nan"},
      {PUNCTUAL_MONITOR_BIN, "--duration", "inf"},
      {PUNCTUAL_MONITOR_BIN, "--duration", "-1"},
      {PUNCTUAL_AGENT_BIN, "--robot-id", "r", "--wait-for-service", "nan"},
      {PUNCTUAL_AGENT_BIN, "--robot-id", "r", "--linger", "inf"},
      {PUNCTUAL_AGENT_BIN, "--robot-id", "r", "--ack-timeout", "-3"},
      {PUNCTUAL_AGENT_BIN, "--robot-id", "r", "--back-pressure-limit", "nan"},
  };
  for (const auto& argv : cases) {
    SCOPED_TRACE(argv[1] + " " + argv.back());
    Child c(argv);
    const int code = c.wait_exit(10s);
    EXPECT_NE(code, 0);
    EXPECT_NE(code, -1) << "did not exit";
    EXPECT_TRUE(any_line_has(c, "finite number of seconds")) << "no reason given";
  }
}

std::string scratch_path(const std::string& name) {
  return ::testing::TempDir() + "punctual-cli-" + std::to_string(::getpid()) + "-" + name;
}

TEST(CommandLine, TheAgentNeverReplacesAFileWithItsSocket) {
  const std::string path = scratch_path("not-a-socket");
  { std::ofstream(path) << "database:\n  conninfo: keep me\n"; }
  Child c({PUNCTUAL_AGENT_BIN, "--robot-id", "r", "--socket", path, "--wait-for-service", "0"});
  EXPECT_NE(c.wait_exit(20s), 0);
  EXPECT_TRUE(any_line_has(c, "is not a socket; refusing to replace it"));
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(), "database:\n  conninfo: keep me\n") << "the file was touched";
  ::unlink(path.c_str());
}

TEST(CommandLine, TheAgentRefusesASocketAnotherProcessListensOn) {
  const std::string path = scratch_path("live.sock");
  const int live = ::socket(AF_UNIX, SOCK_STREAM, 0);
  ASSERT_GE(live, 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::strncpy(address.sun_path, path.c_str(), sizeof address.sun_path - 1);
  ::unlink(path.c_str());
  ASSERT_EQ(::bind(live, reinterpret_cast<const sockaddr*>(&address), sizeof address), 0);
  ASSERT_EQ(::listen(live, 1), 0);
  Child c({PUNCTUAL_AGENT_BIN, "--robot-id", "r", "--socket", path, "--wait-for-service", "0"});
  EXPECT_NE(c.wait_exit(20s), 0);
  EXPECT_TRUE(any_line_has(c, "in use by a listening process"));
  struct stat st {};
  EXPECT_EQ(::lstat(path.c_str(), &st), 0) << "the live socket was removed";
  ::close(live);
  ::unlink(path.c_str());
}

TEST(CommandLine, AnOverLongStreamLineIsSkippedWithAReason) {
  const std::string path = scratch_path("long.jsonl");
  {
    std::ofstream out(path);
    out << std::string(3u << 20, 'x') << "\n" << "{\"type\":\"nonsense\"}\n";
  }
  Child c({PUNCTUAL_AGENT_BIN, "--robot-id", "r", "--wait-for-service", "0", "--ack-timeout",
           "0"},
          path);
  EXPECT_NE(c.wait_exit(20s), -1) << "did not exit";
  EXPECT_TRUE(any_line_has(c, "line 1: longer than 1048576 bytes (3145728); skipped"));
  EXPECT_TRUE(any_line_has(c, "line 2:")) << "the line after it was not read";
  ::unlink(path.c_str());
}

TEST(CommandLine, AnAgentWhoseLinesWereAllRejectedDoesNotExitZero) {
  const std::string path = scratch_path("all-bad.jsonl");
  {
    std::ofstream out(path);
    out << "{\"type\":\"nonsense\"}\n" << "not json\n" << "{\"type\":\"goal_reached\"}\n";
  }
  Child c({PUNCTUAL_AGENT_BIN, "--robot-id", "r", "--wait-for-service", "0", "--ack-timeout",
           "0", "--domain", std::to_string(test::test_domain())},
          path);
  EXPECT_EQ(c.wait_exit(20s), 4);
  EXPECT_TRUE(any_line_has(c, "3 of 3 input lines were rejected"));
  ::unlink(path.c_str());
}

TEST(CommandLine, TheAgentSaysOnWhichDomainAndPartitionItTalks) {
  Child c({PUNCTUAL_AGENT_BIN, "--robot-id", "r", "--wait-for-service", "0", "--ack-timeout", "0",
           "--domain", std::to_string(test::test_domain()), "--partition", "site-7"},
          "/dev/null");
  EXPECT_NE(c.wait_exit(20s), -1) << "did not exit";
  EXPECT_TRUE(any_line_has(c, "domain=" + std::to_string(test::test_domain()) +
                                  " partition='site-7'"));
}

}  // namespace
}  // namespace punctual
