// The executables' command lines as a careless user meets them: durations that are not
// numbers of seconds, and an agent socket path that names something else.

#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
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

std::string write_file(const std::string& name, const std::string& text) {
  const std::string path = scratch_path(name);
  std::ofstream(path) << text;
  return path;
}

TEST(CommandLine, CheckConfigRefusesWhatTheStartWouldRefuse) {
  const std::string qos = PUNCTUAL_QOS_FILE;
  // Loads, defines the participant profile, lacks every endpoint profile.
  const std::string partial_qos = write_file(
      "partial.xml",
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<dds xmlns=\"http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles\">\n"
      "  <profiles>\n"
      "    <participant profile_name=\"punctual_participant\"><rtps/></participant>\n"
      "  </profiles>\n"
      "</dds>\n");
  struct Case {
    const char* what;
    std::string yaml;
    std::string message;  // in the error line
  };
  const std::vector<Case> cases = {
      {"conninfo syntax", "database:\n  conninfo: \"host=localhost port\"\n",
       "database.conninfo"},
      {"participant profile missing",
       "dds:\n  profiles_file: " + qos + "\n  participant_profile: no_such_participant\n",
       "no_such_participant"},
      {"endpoint profile missing", "dds:\n  profiles_file: " + partial_qos + "\n",
       "punctual_lifecycle_writer"},
      {"latest_n of a disabled mechanism",
       "environments:\n  - id: wh\n    auxiliary:\n      enabled: false\n"
       "      criterion: latest_n\n      latest_n: -5\n",
       "latest_n"},
      {"max_string_length beyond the wire", "engine:\n  max_string_length: 100000\n",
       "engine.max_string_length: must be within 1..64"},
      {"duplicate key", "engine:\n  held_events: 10\nlogging:\n  level: info\nengine:\n  held_events: 20\n",
       "engine: duplicate key at lines 1 and 5"},
      {"nested duplicate key",
       "environments:\n  - id: wh\n    auxiliary:\n      enabled: false\n      enabled: true\n",
       "environments[0].auxiliary.enabled: duplicate key at lines 4 and 5"},
      {"accept_unknown_environments", "engine:\n  accept_unknown_environments: maybe\n",
       "engine.accept_unknown_environments"},
      {"commands.enabled", "commands:\n  enabled: sometimes\n", "commands.enabled"},
      {"journal under a file", "store:\n  journal_dir: " + partial_qos + "/journal\n",
       "store.journal_dir: '" + partial_qos + "' is not a folder"},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const Case& k = cases[i];
    SCOPED_TRACE(k.what);
    const std::string path = write_file("check-" + std::to_string(i) + ".yaml", k.yaml);
    Child c({PUNCTUAL_SERVICE_BIN, "--config", path, "--check-config"});
    const int code = c.wait_exit(20s);
    EXPECT_NE(code, 0) << "--check-config passed it";
    EXPECT_NE(code, -1) << "did not exit";
    EXPECT_TRUE(c.wait_for_line(k.message, 10s)) << "no line with: " << k.message;
    ::unlink(path.c_str());
  }
  ::unlink(partial_qos.c_str());

  // What does start passes.
  Child ok({PUNCTUAL_SERVICE_BIN, "--config", PUNCTUAL_EXAMPLE_CONFIG, "--check-config"});
  EXPECT_EQ(ok.wait_exit(20s), 0);
}

// stdout of a command, through stderr (Child reads stderr), once a line with `last` came.
std::vector<std::string> output_of(const std::string& command, const std::string& last) {
  Child c({"/bin/sh", "-c", command + " 1>&2"});
  EXPECT_NE(c.wait_exit(20s), -1) << "did not exit: " << command;
  EXPECT_TRUE(c.wait_for_line(last, 10s)) << command;
  return c.lines();
}

TEST(CommandLine, TheServiceHelpShowsTheDefaults) {
  const std::vector<std::string> help = output_of(std::string(PUNCTUAL_SERVICE_BIN) + " --help", "--check-config");
  auto line_of = [&](const std::string& flag) {
    for (const std::string& l : help) {
      if (l.find(flag + " ") != std::string::npos) return l;
    }
    return std::string();
  };
  EXPECT_NE(line_of("--min-history").find("INT=10"), std::string::npos) << line_of("--min-history");
  EXPECT_NE(line_of("--domain").find("INT=0"), std::string::npos) << line_of("--domain");
  EXPECT_NE(line_of("--tmo-policy").find("TEXT=fixed"), std::string::npos) << line_of("--tmo-policy");
  EXPECT_NE(line_of("--risk-threshold").find("FLOAT=0.5"), std::string::npos)
      << line_of("--risk-threshold");
  EXPECT_NE(line_of("--log-level").find("TEXT=info"), std::string::npos) << line_of("--log-level");
}

TEST(CommandLine, RangeErrorsPrintReadableNumbers) {
  const std::vector<std::vector<std::string>> cases = {
      {PUNCTUAL_AGENT_BIN, "--robot-id", "r", "--back-pressure-limit", "0"},
      {PUNCTUAL_AGENT_BIN, "--robot-id", "r", "--back-pressure-limit", "-1"},
      {PUNCTUAL_SERVICE_BIN, "--domain", "999"},
      {PUNCTUAL_SERVICE_BIN, "--risk-threshold", "7"},
  };
  for (const auto& argv : cases) {
    SCOPED_TRACE(argv[argv.size() - 2] + " " + argv.back());
    Child c(argv);
    const int code = c.wait_exit(10s);
    EXPECT_NE(code, 0);
    EXPECT_NE(code, -1) << "did not exit";
    ASSERT_TRUE(c.wait_for_line(argv[0] == PUNCTUAL_AGENT_BIN ? "--back-pressure-limit" : "error",
                                10s))
        << "no reason given";
    for (const std::string& l : c.lines()) {
      std::size_t run = 0, longest = 0;
      for (char ch : l) {
        run = std::isdigit(static_cast<unsigned char>(ch)) != 0 ? run + 1 : 0;
        longest = std::max(longest, run);
      }
      EXPECT_LT(longest, 20u) << l;
    }
  }
}

}  // namespace
}  // namespace punctual
