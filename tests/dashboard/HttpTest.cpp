// The HTTP edge over real sockets, fed by the core directly (no DDS): the event stream's
// resume with Last-Event-ID, a client that never reads, the snapshot, metrics and the
// client limit.
#include <arpa/inet.h>
#include <malloc.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <iterator>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <punctual/dashboard/Dashboard.hpp>
#include <punctual/dashboard/DashboardServer.hpp>

namespace punctual::dashboard {
namespace {

using Clock = std::chrono::steady_clock;

// A bare HTTP/1.1 client: one request, then the raw bytes as they come.
class RawClient {
 public:
  RawClient(int port, const std::string& path, const std::string& headers = "", int rcvbuf = 0) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    if (rcvbuf > 0) ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) throw std::runtime_error("connect");
    const std::string req = "GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\n" + headers + "\r\n";
    if (::send(fd_, req.data(), req.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(req.size())) {
      throw std::runtime_error("send");
    }
  }
  ~RawClient() { ::close(fd_); }
  // Reads until `pattern` is found in what was received, at most `timeout`; true when found.
  bool read_until(const std::regex& pattern, std::chrono::milliseconds timeout) {
    return read_until([&](const std::string& r) { return std::regex_search(r, pattern); }, timeout);
  }
  // Reads until `done(received)`, at most `timeout`; true when done.
  bool read_until(const std::function<bool(const std::string&)>& done, std::chrono::milliseconds timeout) {
    const auto end = Clock::now() + timeout;
    while (!done(received)) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now()).count();
      if (left <= 0) return false;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left)) <= 0) continue;
      char buf[65536];
      const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
      if (n <= 0) return done(received);
      received.append(buf, static_cast<std::size_t>(n));
    }
    return true;
  }
  std::string received;

 private:
  int fd_ = -1;
};

std::string get(int port, const std::string& path) {
  RawClient c(port, path, "Connection: close\r\n");
  c.read_until([](const std::string&) { return false; }, std::chrono::seconds(5));  // until the server closes
  return c.received;
}

TaskProgress progress(const std::string& robot, double x) {
  TaskProgress p;
  p.robot_id = robot;
  p.task_id = "task-of-" + robot;
  p.pose = Point{x, 1.0};
  p.elapsed_s = x;
  return p;
}

class HttpTest : public ::testing::Test {
 protected:
  explicit HttpTest(DashboardLimits limits = {}) : dash(limits, [] { return std::int64_t{1}; }) {
    config.listen.port = 0;
    config.batch_interval_ms = 20;
    config.write_timeout_s = 30;  // the client that does not read stays connected through its test
    config.limits = limits;
    server = std::make_unique<DashboardServer>(dash, config);
  }
  // The ids of the frames of `type` in `text`, in order.
  static std::vector<std::uint64_t> ids(const std::string& text, const std::string& type) {
    std::vector<std::uint64_t> out;
    const std::regex frame("id: (\\d+)\nevent: " + type + "\n");
    for (auto it = std::sregex_iterator(text.begin(), text.end(), frame); it != std::sregex_iterator(); ++it) {
      out.push_back(std::stoull((*it)[1]));
    }
    return out;
  }
  bool wait_clients(std::size_t n) {
    const auto end = Clock::now() + std::chrono::seconds(10);
    while (dash.stats().clients != n && Clock::now() < end) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    return dash.stats().clients == n;
  }

  Dashboard dash;
  DashboardConfig config;
  std::unique_ptr<DashboardServer> server;
};

TEST_F(HttpTest, TheStreamResumesFromLastEventIdWithOnlyWhatChangedSince) {
  dash.on_progress(progress("a", 1.0));
  dash.on_progress(progress("b", 1.0));
  std::uint64_t resume_from = 0;
  {
    RawClient first(server->port(), "/api/v1/events");
    ASSERT_TRUE(first.read_until(std::regex("event: snapshot\n"), std::chrono::seconds(5))) << first.received;
    EXPECT_NE(first.received.find("Content-Type: text/event-stream"), std::string::npos);
    dash.on_progress(progress("b", 2.0));
    ASSERT_TRUE(first.read_until(std::regex("event: robot\ndata: [^\n]*\"robot\":\"b\""), std::chrono::seconds(5)))
        << first.received;
    resume_from = ids(first.received, "robot").back();
    EXPECT_EQ(resume_from, dash.seq());
  }
  ASSERT_TRUE(wait_clients(0));
  // While the browser is away: c appears, b moves twice, a does not change.
  dash.on_progress(progress("c", 1.0));
  dash.on_progress(progress("b", 3.0));
  dash.on_progress(progress("b", 4.0));
  RawClient again(server->port(), "/api/v1/events", "Last-Event-ID: " + std::to_string(resume_from) + "\r\n");
  ASSERT_TRUE(again.read_until(std::regex("\"robot\":\"b\"[^\n]*\n\n"), std::chrono::seconds(5))) << again.received;
  EXPECT_EQ(again.received.find("event: snapshot"), std::string::npos) << "a known id resumes without a snapshot";
  const std::vector<std::uint64_t> got = ids(again.received, "robot");
  ASSERT_EQ(got.size(), 2u) << again.received;  // c, then b's latest only
  EXPECT_GT(got[0], resume_from);
  EXPECT_LT(got[0], got[1]);
  EXPECT_EQ(got[1], dash.seq());
  EXPECT_EQ(again.received.find("\"robot\":\"a\""), std::string::npos);
  EXPECT_NE(again.received.find("\"x\":4.0"), std::string::npos);
  EXPECT_EQ(again.received.find("\"x\":3.0"), std::string::npos);
}

TEST_F(HttpTest, AnIdThisDashboardNeverIssuedGetsASnapshot) {
  dash.on_progress(progress("a", 1.0));
  RawClient c(server->port(), "/api/v1/events", "Last-Event-ID: 987654321\r\n");
  ASSERT_TRUE(c.read_until(std::regex("event: snapshot\ndata: \\{"), std::chrono::seconds(5))) << c.received;
  RawClient junk(server->port(), "/api/v1/events", "Last-Event-ID: not-a-number\r\n");
  ASSERT_TRUE(junk.read_until(std::regex("event: snapshot\n"), std::chrono::seconds(5))) << junk.received;
}

TEST_F(HttpTest, AClientThatDoesNotReadNeitherStallsTheFeedNorGrowsMemory) {
  // A browser that stopped reading: a small receive buffer, never read.
  RawClient stuck(server->port(), "/api/v1/events", "", 4096);
  ASSERT_TRUE(wait_clients(1));
  const std::size_t heap_before = mallinfo2().uordblks;
  // 200 robots, 100000 updates of about 300 bytes: 30 MB of events for that client.
  const auto t0 = Clock::now();
  for (int i = 0; i < 100000; ++i) dash.on_progress(progress("robot-" + std::to_string(i % 200), i * 0.001));
  const double feed_s = std::chrono::duration<double>(Clock::now() - t0).count();
  const DashboardStats s = dash.stats();
  const std::size_t heap_after = mallinfo2().uordblks;
  const double grown_mb = (static_cast<double>(heap_after) - static_cast<double>(heap_before)) / 1e6;
  std::cout << "[ measured ] 100000 updates in " << feed_s << " s with a client that does not read; heap "
            << grown_mb << " MB more; queued " << s.queued << ", dropped " << s.dropped << '\n';
  EXPECT_LT(feed_s, 20.0) << "the feed must never wait for a client";
  EXPECT_LE(s.queued, 200u) << "at most one event per robot is queued";
  EXPECT_GT(s.dropped, 75000u);
  EXPECT_LT(grown_mb, 16.0);
  // Counted in the dashboard's own metrics.
  const std::string metrics = get(server->port(), "/metrics");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(metrics, m, std::regex("\npunctual_dashboard_events_dropped_total (\\d+)\n"))) << metrics;
  EXPECT_GT(std::stoull(m[1]), 75000u);
  EXPECT_NE(metrics.find("\npunctual_dashboard_clients 1\n"), std::string::npos) << metrics;
  // A reading client is served all the same, with the latest state.
  RawClient fresh(server->port(), "/api/v1/events");
  ASSERT_TRUE(fresh.read_until(
      [](const std::string& r) {
        const std::size_t at = r.find("event: snapshot\n");
        return at != std::string::npos && r.find("\n\n", at) != std::string::npos &&
               r.find("robot-199", at) < r.find("\n\n", at);
      },
      std::chrono::seconds(5)));
}

TEST_F(HttpTest, TheSnapshotAndTheMapAreJsonAndPgm) {
  MapInfo m;
  m.environment = "floor";
  m.occupancy.width = 2;
  m.occupancy.height = 1;
  m.occupancy.pixels = {kOccupied, kFree};
  dash.add_map(m);
  dash.on_progress(progress("a", 1.0));
  const std::string snap = get(server->port(), "/api/v1/snapshot");
  EXPECT_NE(snap.find("Content-Type: application/json"), std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(snap.substr(snap.find("\r\n\r\n") + 4));
  EXPECT_EQ(j["robots"][0]["robot"], "a");
  EXPECT_EQ(j["environments"][0]["map"]["width"], 2);
  const std::string pgm = get(server->port(), "/api/v1/maps/floor.pgm");
  EXPECT_NE(pgm.find("\r\n\r\nP5\n2 1\n255\n"), std::string::npos);
  EXPECT_NE(get(server->port(), "/api/v1/maps/elsewhere.pgm").find(" 404 "), std::string::npos);
  EXPECT_NE(get(server->port(), "/").find("<title>Punctual"), std::string::npos);
}

// The dashboard's own /metrics is Prometheus' text format as promtool reads it, lint included.
TEST_F(HttpTest, TheMetricsPassPromtoolCheckMetrics) {
  ASSERT_STRNE(PUNCTUAL_PROMTOOL, "") << "promtool not found (Debian package prometheus)";
  dash.on_progress(progress("a", 1.0));
  RawClient reader(server->port(), "/api/v1/events");
  ASSERT_TRUE(wait_clients(1));
  const std::string response = get(server->port(), "/metrics");
  const std::size_t body = response.find("\r\n\r\n");
  ASSERT_NE(body, std::string::npos) << response;
  const std::string dir = ::testing::TempDir();
  std::ofstream(dir + "dashboard.prom") << response.substr(body + 4);
  const std::string command = std::string(PUNCTUAL_PROMTOOL) + " check metrics < " + dir +
                              "dashboard.prom > " + dir + "dashboard.promtool 2>&1";
  const int status = std::system(command.c_str());
  std::ifstream in(dir + "dashboard.promtool");
  const std::string said((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(status, 0) << said;
  EXPECT_EQ(said, "") << "promtool's lint found problems";
}

class HttpLimitTest : public HttpTest {
 protected:
  static DashboardLimits two() {
    DashboardLimits l;
    l.max_clients = 2;
    return l;
  }
  HttpLimitTest() : HttpTest(two()) {}
};

TEST_F(HttpLimitTest, StreamsPastMaxClientsAreRefusedAndTheRestServed) {
  RawClient a(server->port(), "/api/v1/events");
  RawClient b(server->port(), "/api/v1/events");
  ASSERT_TRUE(wait_clients(2));
  RawClient c(server->port(), "/api/v1/events");
  ASSERT_TRUE(c.read_until(std::regex("HTTP/1.1 503"), std::chrono::seconds(5))) << c.received;
  EXPECT_NE(get(server->port(), "/metrics").find("punctual_dashboard_refused_clients_total 1\n"), std::string::npos);
}

}  // namespace
}  // namespace punctual::dashboard
