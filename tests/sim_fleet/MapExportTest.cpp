#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <regex>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "RunBinary.hpp"

#include <punctual/sim/MapExport.hpp>
#include <punctual/sim/Scenario.hpp>

namespace punctual::sim {
namespace {

// The pixel of map point (x, y) in a P5 image of `width` x `height` at `res`, origin `o`.
unsigned char pixel(const std::string& pgm, int width, int height, double res, const Vec2& o, double x, double y) {
  const std::size_t header = pgm.find("\n255\n") + 5;
  const int cx = static_cast<int>((x - o.x()) / res);
  const int cy = static_cast<int>((y - o.y()) / res);
  return static_cast<unsigned char>(pgm[header + static_cast<std::size_t>((height - 1 - cy) * width + cx)]);
}

TEST(MapExport, TheWarehouseBecomesAMapServerMapWithItsShelvesAndStations) {
  const Scenario sc = load_scenario(std::string(PUNCTUAL_SIM_TEST_SCENARIOS) + "/warehouse.yaml");
  const auto dir = std::filesystem::temp_directory_path() / ("punctual-export-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  const auto files = export_map(sc, dir.string());
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(std::filesystem::path(files[0]).filename().string(), sc.environment + ".yaml");

  const YAML::Node y = YAML::LoadFile(files[0]);
  EXPECT_EQ(y["image"].as<std::string>(), sc.environment + ".pgm");
  const double res = y["resolution"].as<double>();
  EXPECT_DOUBLE_EQ(res, 0.05);
  EXPECT_DOUBLE_EQ(y["origin"][0].as<double>(), sc.bounds_min.x());
  EXPECT_DOUBLE_EQ(y["origin"][1].as<double>(), sc.bounds_min.y());
  ASSERT_EQ(y["stations"].size(), sc.stations.size());
  EXPECT_EQ(y["stations"][0]["name"].as<std::string>(), sc.stations[0].name);

  std::ifstream in(dir / (sc.environment + ".pgm"), std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  const std::string pgm = s.str();
  ASSERT_EQ(pgm.rfind("P5\n", 0), 0u);
  const int width = static_cast<int>(std::ceil((sc.bounds_max.x() - sc.bounds_min.x()) / res));
  const int height = static_cast<int>(std::ceil((sc.bounds_max.y() - sc.bounds_min.y()) / res));
  EXPECT_NE(pgm.find("\n" + std::to_string(width) + " " + std::to_string(height) + "\n255\n"), std::string::npos);
  ASSERT_FALSE(sc.shelves.empty());
  const Vec2 shelf = sc.shelves[0].rect.center;
  EXPECT_EQ(pixel(pgm, width, height, res, sc.bounds_min, shelf.x(), shelf.y()), 0) << "a shelf is occupied";
  const Vec2 st = sc.stations[0].position;
  EXPECT_EQ(pixel(pgm, width, height, res, sc.bounds_min, st.x(), st.y()), 254) << "a station is free";
  std::filesystem::remove_all(dir);
}

TEST(MapExport, TheCommandWritesTheFilesOrSaysWhyNot) {
  using namespace std::chrono_literals;
  const auto dir = std::filesystem::temp_directory_path() / ("punctual-export-cli-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  const test::RunResult ok = test::run_binary({PUNCTUAL_SIM_BIN, "paper_c1", "--export-map", dir.string()}, 30s);
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_TRUE(std::filesystem::exists(dir / "paper-room-c1.yaml")) << ok.err;
  EXPECT_TRUE(std::filesystem::exists(dir / "paper-room-c1.pgm")) << ok.err;
  EXPECT_NE(ok.err.find("wrote"), std::string::npos) << ok.err;
  const test::RunResult bad = test::run_binary({PUNCTUAL_SIM_BIN, "paper_c1", "--export-map", "/dev/null/maps"}, 30s);
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("cannot create folder '/dev/null/maps'"), std::string::npos) << bad.err;
  std::filesystem::remove_all(dir);
}

// --pace N: never ahead of N simulated seconds per wall-clock second.
TEST(SimPace, APacedRunKeepsToItsPace) {
  using namespace std::chrono_literals;
  const std::regex line("simulated ([0-9.]+) s in ([0-9.]+) s");
  std::smatch m;
  const test::RunResult fast =
      test::run_binary({PUNCTUAL_SIM_BIN, "paper_c1", "-n", "3", "--no-service", "--no-progress", "-o", "/dev/null"}, 60s);
  ASSERT_EQ(fast.exit_code, 0) << fast.err;
  ASSERT_TRUE(std::regex_search(fast.err, m, line)) << fast.err;
  const double sim_s = std::stod(m[1]);
  const double pace = sim_s / 1.5;  // about 1.5 s of wall time
  const test::RunResult paced = test::run_binary({PUNCTUAL_SIM_BIN, "paper_c1", "-n", "3", "--no-service", "--no-progress",
                                                  "-o", "/dev/null", "--pace", std::to_string(pace)},
                                                 60s);
  ASSERT_EQ(paced.exit_code, 0) << paced.err;
  ASSERT_TRUE(std::regex_search(paced.err, m, line)) << paced.err;
  EXPECT_DOUBLE_EQ(std::stod(m[1]), sim_s) << "the same run, only slower";
  EXPECT_GE(std::stod(m[2]), 0.95 * sim_s / pace) << paced.err;
  EXPECT_LT(std::stod(m[2]), 10.0) << paced.err;
  const test::RunResult bad = test::run_binary({PUNCTUAL_SIM_BIN, "paper_c1", "--pace", "-1", "--no-service"}, 10s);
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("--pace"), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace punctual::sim
