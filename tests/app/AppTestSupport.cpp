#include "AppTestSupport.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <random>
#include <stdexcept>

#include <libpq-fe.h>

#include <punctual/dds/Names.hpp>

namespace punctual::test {

namespace {

// Keeps a libpq connection for the lifetime of a scope.
struct Connection {
  explicit Connection(const std::string& conninfo) : conn(PQconnectdb(conninfo.c_str())) {}
  ~Connection() { PQfinish(conn); }
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;
  bool ok() const { return PQstatus(conn) == CONNECTION_OK; }
  std::string error() const { return PQerrorMessage(conn); }
  PGconn* conn;
};

std::string admin_conninfo() { return "dbname=postgres connect_timeout=3"; }

void exec_or_throw(PGconn* conn, const std::string& sql) {
  PGresult* r = PQexec(conn, sql.c_str());
  const bool ok = PQresultStatus(r) == PGRES_COMMAND_OK || PQresultStatus(r) == PGRES_TUPLES_OK;
  const std::string error = ok ? "" : PQresultErrorMessage(r);
  PQclear(r);
  if (!ok) throw std::runtime_error(sql + ": " + error);
}

}  // namespace

std::optional<std::string> pg_unreachable() {
  Connection c(admin_conninfo());
  if (!c.ok()) return c.error();
  return std::nullopt;
}

bool pg_required() {
  const char* v = std::getenv("PUNCTUAL_REQUIRE_PG");
  return v != nullptr && std::string(v) == "1";
}

FreshDatabase::FreshDatabase() {
  static std::atomic<int> counter{0};
  std::random_device rd;
  name_ = "punctual_app_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + "_" +
          std::to_string(rd() % 100000);
  Connection c(admin_conninfo());
  if (!c.ok()) throw std::runtime_error("PostgreSQL: " + c.error());
  exec_or_throw(c.conn, "CREATE DATABASE " + name_);
  conninfo_ = "dbname=" + name_ + " connect_timeout=5";
}

FreshDatabase::~FreshDatabase() {
  Connection c(admin_conninfo());
  if (!c.ok()) return;
  PGresult* r = PQexec(c.conn, ("DROP DATABASE IF EXISTS " + name_ + " WITH (FORCE)").c_str());
  PQclear(r);
}

namespace {

std::vector<std::vector<std::string>> query_rows(const std::string& conninfo,
                                                const std::string& sql) {
  Connection c(conninfo);
  if (!c.ok()) throw std::runtime_error("PostgreSQL: " + c.error());
  PGresult* r = PQexec(c.conn, sql.c_str());
  if (PQresultStatus(r) != PGRES_TUPLES_OK) {
    const std::string error = PQresultErrorMessage(r);
    PQclear(r);
    throw std::runtime_error(sql + ": " + error);
  }
  std::vector<std::vector<std::string>> out;
  for (int i = 0; i < PQntuples(r); ++i) {
    std::vector<std::string> row;
    for (int j = 0; j < PQnfields(r); ++j) row.emplace_back(PQgetvalue(r, i, j));
    out.push_back(std::move(row));
  }
  PQclear(r);
  return out;
}

long long query_scalar(const std::string& conninfo, const std::string& sql) {
  const auto r = query_rows(conninfo, sql);
  if (r.size() != 1 || r[0].size() != 1) throw std::runtime_error(sql + ": not one value");
  return std::stoll(r[0][0]);
}

}  // namespace

std::vector<std::vector<std::string>> FreshDatabase::rows(const std::string& sql) const {
  return query_rows(conninfo_, sql);
}

void FreshDatabase::execute(const std::string& sql) const {
  Connection c(conninfo_);
  if (!c.ok()) throw std::runtime_error("PostgreSQL: " + c.error());
  PGresult* r = PQexec(c.conn, sql.c_str());
  const bool ok = PQresultStatus(r) == PGRES_COMMAND_OK || PQresultStatus(r) == PGRES_TUPLES_OK;
  const std::string error = ok ? "" : PQresultErrorMessage(r);
  PQclear(r);
  if (!ok) throw std::runtime_error(sql + ": " + error);
}

long long FreshDatabase::scalar(const std::string& sql) const {
  return query_scalar(conninfo_, sql);
}

// ---- OwnCluster --------------------------------------------------------------------------

namespace {

int run_quiet(const std::string& command) {
  const int status = std::system((command + " >/dev/null 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

bool port_taken(int port) {
  if (::access(("/var/run/postgresql/.s.PGSQL." + std::to_string(port)).c_str(), F_OK) == 0) {
    return true;
  }
  return run_quiet("bash -c 'exec 3<>/dev/tcp/127.0.0.1/" + std::to_string(port) + "'") == 0;
}

}  // namespace

std::optional<std::string> OwnCluster::unavailable() {
  if (::geteuid() != 0) return std::string("pg_createcluster needs root");
  if (run_quiet("command -v pg_createcluster") != 0) {
    return std::string("pg_createcluster not found (package postgresql-common)");
  }
  return std::nullopt;
}

OwnCluster::OwnCluster() {
  if (auto why = unavailable()) throw std::runtime_error(*why);
  std::random_device rd;
  name_ = "punctual_test_" + std::to_string(::getpid()) + "_" + std::to_string(rd() % 100000);
  int port = 20000 + static_cast<int>(rd() % 20000);
  while (port_taken(port)) ++port;
  port_ = port;
  // trust: the test connects as postgres from root over the cluster's own socket.
  if (run_quiet("pg_createcluster 15 " + name_ + " -p " + std::to_string(port_) +
                " --start -- --auth=trust") != 0) {
    throw std::runtime_error("pg_createcluster 15 " + name_ + " failed");
  }
  if (!eventually([&] { return run_quiet("pg_isready -q -h /var/run/postgresql -p " +
                                         std::to_string(port_)) == 0; },
                  std::chrono::seconds(30))) {
    throw std::runtime_error("cluster " + name_ + " did not start");
  }
  Connection c("host=/var/run/postgresql port=" + std::to_string(port_) +
               " user=postgres dbname=postgres");
  if (!c.ok()) throw std::runtime_error("PostgreSQL: " + c.error());
  exec_or_throw(c.conn, "CREATE DATABASE punctual");
  conninfo_ = "host=/var/run/postgresql port=" + std::to_string(port_) +
              " user=postgres dbname=punctual connect_timeout=2";
}

OwnCluster::~OwnCluster() {
  if (!name_.empty()) run_quiet("pg_dropcluster --stop 15 " + name_);
}

void OwnCluster::stop() {
  if (run_quiet("pg_ctlcluster 15 " + name_ + " stop -m fast") != 0) {
    throw std::runtime_error("pg_ctlcluster stop " + name_ + " failed");
  }
}

void OwnCluster::start() {
  if (run_quiet("pg_ctlcluster 15 " + name_ + " start") != 0) {
    throw std::runtime_error("pg_ctlcluster start " + name_ + " failed");
  }
}

long long OwnCluster::scalar(const std::string& sql) const { return query_scalar(conninfo_, sql); }

int test_domain() {
  const char* v = std::getenv("PUNCTUAL_TEST_DOMAIN");
  return v != nullptr ? std::atoi(v) : 143;
}

int isolated_domain() { return (test_domain() + 1) % 233; }

std::string unique_partition() {
  static std::atomic<int> counter{0};
  std::random_device rd;
  return "punctual_app_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + "_" +
         std::to_string(rd() % 100000);
}

std::string profiles_file() { return PUNCTUAL_QOS_FILE; }

std::string environments_config(const std::vector<std::string>& environments) {
  const std::string path = ::testing::TempDir() + "punctual-service-" + unique_partition() + ".yaml";
  std::ofstream out(path);
  out << "environments:\n";
  for (const std::string& id : environments) out << "  - id: " << id << "\n";
  return path;
}

std::string write_task_file(const std::string& robot, const std::string& environment,
                            int tasks) {
  const std::string path = ::testing::TempDir() + "punctual-tasks-" + robot + "-" +
                           unique_partition() + ".jsonl";
  std::ofstream out(path);
  out.precision(12);
  double t = 1750000000.0;
  const auto pose = [&](double at, double x) {
    out << R"({"type":"pose","time":)" << at << R"(,"x":)" << x << R"(,"y":0,"velocity":1})"
        << "\n";
  };
  const auto status = [&](double at, const char* s) {
    out << R"({"type":"status","time":)" << at << R"(,"status":")" << s << "\"}\n";
  };
  for (int i = 0; i < tasks; ++i) {
    out << R"({"type":"task","time":)" << t << R"(,"task_id":")" << robot << "-" << i
        << R"(","environment":")" << environment
        << R"(","home":{"name":"dock-1","x":0,"y":0},)"
        << R"("goal":{"name":"shelf-4","x":20,"y":0},"deadline_s":100})" << "\n";
    pose(t + 5, 5);
    pose(t + 10, 10);
    status(t + 20, "goal_reached");
    status(t + 21, "leaving_goal");
    pose(t + 30, 10);
    pose(t + 40, 0);
    status(t + 41, "home_reached");
    t += 100.0;
  }
  return path;
}

long long logged_value(const std::vector<std::string>& lines, const std::string& marker,
                       const std::string& key) {
  long long value = -1;
  for (const std::string& l : lines) {
    if (l.find(marker) == std::string::npos) continue;
    const auto at = l.find(" " + key + "=");
    if (at == std::string::npos) continue;
    value = std::atoll(l.c_str() + at + key.size() + 2);
  }
  return value;
}

DdsConfig local_dds(const std::string& partition, const std::string& name, int domain) {
  DdsConfig c;
  c.domain_id = domain;
  c.profiles_file = profiles_file();
  c.participant_profile = dds::kProfileParticipantLocal;
  c.partition = partition;
  c.name = name;
  return c;
}

ServiceConfig service_config(const std::string& conninfo, const std::string& partition,
                             std::size_t min_history, int domain) {
  ServiceConfig c = parse_service_config("");
  c.database.conninfo = conninfo;
  c.dds = local_dds(partition, "punctual-service-test", domain);
  c.engine.prediction.min_history = min_history;
  c.log_level = "info";  // shown by ctest --output-on-failure only
  return c;
}

bool eventually(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (done()) return true;
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

// ---- Child -----------------------------------------------------------------------------

Child::Child(const std::vector<std::string>& argv, const std::string& stdin_file) {
  int in_pipe[2] = {-1, -1};
  int err_pipe[2];
  if (stdin_file.empty() && ::pipe2(in_pipe, O_CLOEXEC) != 0) throw std::runtime_error("pipe");
  if (::pipe2(err_pipe, O_CLOEXEC) != 0) throw std::runtime_error("pipe");
  int file_fd = -1;
  if (!stdin_file.empty()) {
    file_fd = ::open(stdin_file.c_str(), O_RDONLY | O_CLOEXEC);
    if (file_fd < 0) throw std::runtime_error("cannot open " + stdin_file);
  }
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);

  pid_ = ::fork();
  if (pid_ < 0) throw std::runtime_error("fork");
  if (pid_ == 0) {
    ::dup2(file_fd >= 0 ? file_fd : in_pipe[0], STDIN_FILENO);
    ::dup2(err_pipe[1], STDERR_FILENO);
    ::dup2(err_pipe[1], STDOUT_FILENO);
    ::close_range(3, ~0U, 0);  // the test's DDS sockets stay with the test
    ::execv(args[0], args.data());
    std::fprintf(stderr, "exec %s: %s\n", args[0], std::strerror(errno));
    ::_exit(127);
  }
  if (file_fd >= 0) ::close(file_fd);
  if (in_pipe[0] >= 0) ::close(in_pipe[0]);
  stdin_fd_ = in_pipe[1];
  ::close(err_pipe[1]);
  stderr_fd_ = err_pipe[0];
  reader_ = std::thread([this] { read_stderr(); });
}

Child::~Child() {
  kill_now();
  close_stdin();
  if (reader_.joinable()) reader_.join();
  if (stderr_fd_ >= 0) ::close(stderr_fd_);
}

void Child::read_stderr() {
  std::string pending;
  char buffer[4096];
  for (;;) {
    const ssize_t n = ::read(stderr_fd_, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    pending.append(buffer, static_cast<std::size_t>(n));
    std::size_t nl;
    while ((nl = pending.find('\n')) != std::string::npos) {
      const std::string line = pending.substr(0, nl);
      pending.erase(0, nl + 1);
      std::cerr << "[child " << pid_ << "] " << line << "\n";
      {
        std::lock_guard<std::mutex> lock(mutex_);
        lines_.push_back(line);
      }
      changed_.notify_all();
    }
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stderr_closed_ = true;
  }
  changed_.notify_all();
}

void Child::write_stdin(const std::string& text) {
  if (stdin_fd_ < 0) throw std::runtime_error("stdin is not a pipe");
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(stdin_fd_, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw std::runtime_error("write to child stdin failed");
    done += static_cast<std::size_t>(n);
  }
}

void Child::close_stdin() {
  if (stdin_fd_ >= 0) ::close(stdin_fd_);
  stdin_fd_ = -1;
}

bool Child::wait_for_line(const std::string& text, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  return changed_.wait_for(lock, timeout, [&] {
    for (const std::string& l : lines_) {
      if (l.find(text) != std::string::npos) return true;
    }
    return false;
  });
}

std::vector<std::string> Child::lines() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return lines_;
}

void Child::kill_now() {
  if (pid_ <= 0 || exited_) return;
  ::kill(pid_, SIGKILL);
  wait_exit(std::chrono::seconds(10));
}

int Child::terminate(std::chrono::milliseconds timeout) {
  if (pid_ <= 0) return -1;
  if (!exited_) ::kill(pid_, SIGTERM);
  return wait_exit(timeout);
}

int Child::wait_exit(std::chrono::milliseconds timeout) {
  if (pid_ <= 0) return -1;
  if (!exited_) {
    const bool done = eventually(
        [&] {
          const pid_t r = ::waitpid(pid_, &status_, WNOHANG);
          return r == pid_;
        },
        timeout);
    if (!done) return -1;
    exited_ = true;
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait_for(lock, std::chrono::seconds(5), [&] { return stderr_closed_; });
  }
  return WIFEXITED(status_) ? WEXITSTATUS(status_) : -1;
}

}  // namespace punctual::test
