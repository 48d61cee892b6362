#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include <punctual/dashboard/DashboardConfig.hpp>

namespace punctual::dashboard {
namespace {

std::string message(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(DashboardConfigTest, ListenIsHostColonPort) {
  EXPECT_EQ(parse_listen("127.0.0.1:8090").host, "127.0.0.1");
  EXPECT_EQ(parse_listen("127.0.0.1:8090").port, 8090);
  EXPECT_EQ(parse_listen("0.0.0.0:0").port, 0);
  EXPECT_EQ(parse_listen("[::1]:80").host, "::1");
  EXPECT_EQ(parse_listen("dash.example:443").host, "dash.example");
  for (const char* bad : {"8090", "127.0.0.1", ":8090", "127.0.0.1:", "127.0.0.1:65536", "127.0.0.1:-1",
                          "::1:80", "a b:80", "127.0.0.1:80x"}) {
    EXPECT_EQ(message([&] { parse_listen(bad); }).rfind("--listen: ", 0), 0u) << bad;
  }
}

TEST(DashboardConfigTest, TheDefaultWebRootHasThePage) {
  EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(default_web_root()) / "index.html"));
  DashboardConfig c;
  EXPECT_NO_THROW(validate_config(c));
}

TEST(DashboardConfigTest, BadFlagsAreNamed) {
  const auto tmp = std::filesystem::temp_directory_path() / ("punctual-dash-config-" + std::to_string(::getpid()));
  std::filesystem::create_directories(tmp);
  DashboardConfig c1;
  c1.web_root = tmp.string();
  EXPECT_NE(message([&] { validate_config(c1); }).find("--web-root: '" + tmp.string() + "' has no readable index.html"),
            std::string::npos);
  DashboardConfig c2;
  c2.maps = (tmp / "missing").string();
  EXPECT_EQ(message([&] { validate_config(c2); }).rfind("--maps: ", 0), 0u);
  DashboardConfig c3;
  c3.limits.max_clients = 0;
  EXPECT_EQ(message([&] { validate_config(c3); }).rfind("--max-clients: ", 0), 0u);
  DashboardConfig c4;
  c4.dds.domain_id = 300;
  EXPECT_NE(message([&] { validate_config(c4); }).find("domain_id"), std::string::npos);
  std::filesystem::remove_all(tmp);
}

}  // namespace
}  // namespace punctual::dashboard
