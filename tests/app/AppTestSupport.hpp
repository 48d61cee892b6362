#pragma once
// End-to-end test pieces: a fresh PostgreSQL database per test, child processes, DDS
// settings on the test domain, bounded waits.

#include <sys/types.h>

#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <punctual/app/ServiceConfig.hpp>
#include <punctual/dds/DdsParticipant.hpp>

namespace punctual::test {

/// Why the PostgreSQL server (libpq PG* variables) cannot be reached; nullopt when it can.
std::optional<std::string> pg_unreachable();

/// True when PUNCTUAL_REQUIRE_PG=1: a missing server is then a failure, not a skip.
bool pg_required();

/// Skips (or, with PUNCTUAL_REQUIRE_PG=1, fails) the current test without a server.
#define PUNCTUAL_NEED_PG()                                                          \
  do {                                                                              \
    if (auto why_ = ::punctual::test::pg_unreachable()) {                           \
      if (::punctual::test::pg_required()) FAIL() << "PostgreSQL needed: " << *why_; \
      GTEST_SKIP() << "PostgreSQL unreachable: " << *why_;                           \
    }                                                                               \
  } while (false)

/// A database created for one test and dropped afterwards.
class FreshDatabase {
 public:
  FreshDatabase();
  ~FreshDatabase();
  FreshDatabase(const FreshDatabase&) = delete;
  FreshDatabase& operator=(const FreshDatabase&) = delete;

  /// libpq conninfo of the database (other settings from the PG* variables).
  const std::string& conninfo() const { return conninfo_; }
  /// Runs a statement that returns no rows (e.g. DDL); throws on failure.
  void execute(const std::string& sql) const;
  /// Runs a query returning one integer.
  long long scalar(const std::string& sql) const;
  /// Runs a query; rows of text values.
  std::vector<std::vector<std::string>> rows(const std::string& sql) const;

 private:
  std::string name_;
  std::string conninfo_;
};

/// A PostgreSQL 15 cluster of the test's own (pg_createcluster, as root, on a free port),
/// which the test can stop and start; dropped on destruction. For fault tests: the shared
/// server of the test run (pg_virtualenv) must not be stopped.
class OwnCluster {
 public:
  /// Why no such cluster can be made here; nullopt when it can.
  static std::optional<std::string> unavailable();
  /// Creates and starts the cluster and a database "punctual" in it; throws on failure.
  OwnCluster();
  ~OwnCluster();
  OwnCluster(const OwnCluster&) = delete;
  OwnCluster& operator=(const OwnCluster&) = delete;

  /// Stops the server (fast shutdown: connections are cut).
  void stop();
  /// Starts it again.
  void start();
  /// libpq conninfo of its database.
  const std::string& conninfo() const { return conninfo_; }
  /// Runs a query returning one integer (the server must be up).
  long long scalar(const std::string& sql) const;

 private:
  std::string name_;
  int port_ = 0;
  std::string conninfo_;
};

/// PUNCTUAL_TEST_DOMAIN, default 143.
int test_domain();
/// The domain after it (mod 233), for a test that must not share its domain with other
/// processes' participants coming and going (see the agent-loss test).
int isolated_domain();
/// A partition unique to this process and call.
std::string unique_partition();
/// The QoS profiles file of the source tree.
std::string profiles_file();

/// A service configuration file (in the test's temporary folder) that lists these
/// environments, for a punctual-service child (events of other environments are refused).
std::string environments_config(const std::vector<std::string>& environments);
/// A file (in the test's temporary folder) of `tasks` complete tasks of `robot` in
/// `environment` as a robot stack logs them (JSON Lines for punctual-agent), 9 lines each.
std::string write_task_file(const std::string& robot, const std::string& environment,
                            int tasks);
/// The value of `key=` in the last line of `lines` holding `marker` (e.g. the service's
/// "event=stopped" line); -1 when absent.
long long logged_value(const std::vector<std::string>& lines, const std::string& marker,
                       const std::string& key);
/// A loopback participant on `domain` in `partition`.
DdsConfig local_dds(const std::string& partition, const std::string& name,
                    int domain = test_domain());
/// A service config for tests: the database, the partition, info logs.
ServiceConfig service_config(const std::string& conninfo, const std::string& partition,
                             std::size_t min_history, int domain = test_domain());

/// Polls `done` every 5 ms until true or `timeout` (for state with no notification, such
/// as a row in PostgreSQL or an engine counter).
bool eventually(const std::function<bool()>& done,
                std::chrono::milliseconds timeout = std::chrono::seconds(10));

/// A child process; its stderr lines are collected. Killed and reaped on destruction.
class Child {
 public:
  /// Starts argv[0] (a path) with `argv`. stdin: `stdin_file` if given, else a pipe.
  explicit Child(const std::vector<std::string>& argv, const std::string& stdin_file = "");
  ~Child();
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  /// Writes to the child's stdin pipe.
  void write_stdin(const std::string& text);
  /// Closes the child's stdin pipe.
  void close_stdin();
  /// Waits for a stderr line containing `text`, at most `timeout`; true when seen.
  bool wait_for_line(const std::string& text,
                     std::chrono::milliseconds timeout = std::chrono::seconds(20));
  /// Every stderr line so far.
  std::vector<std::string> lines() const;
  /// SIGKILL and reap.
  void kill_now();
  /// SIGTERM; the exit code, or -1 when it did not exit within `timeout`.
  int terminate(std::chrono::milliseconds timeout = std::chrono::seconds(10));
  /// Waits for exit, then (up to 5 s) for the end of its stderr, so that lines() has every
  /// line it wrote; the exit code, or -1 on timeout or death by signal.
  int wait_exit(std::chrono::milliseconds timeout = std::chrono::seconds(10));

 private:
  void read_stderr();

  pid_t pid_ = -1;
  int stdin_fd_ = -1;
  int stderr_fd_ = -1;
  std::thread reader_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<std::string> lines_;
  bool stderr_closed_ = false;  ///< the reader saw the end of the pipe
  bool exited_ = false;
  int status_ = 0;
};

}  // namespace punctual::test
