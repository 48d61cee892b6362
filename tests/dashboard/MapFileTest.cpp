#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include <punctual/dashboard/MapFile.hpp>

namespace punctual::dashboard {
namespace {

namespace fs = std::filesystem;

class MapFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::temp_directory_path() / ("punctual-maps-" + std::to_string(::getpid()) + "-" +
                                       ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  void TearDown() override { fs::remove_all(dir); }
  void write(const std::string& name, const std::string& text) {
    std::ofstream(dir / name, std::ios::binary) << text;
  }
  std::string message(const std::function<void()>& f) {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "(no error)";
  }
  fs::path dir;
};

// 3 x 2: occupied, unknown, free / free, free, occupied.
const std::string kPgm = std::string("P5\n# a comment\n3 2\n255\n") + std::string("\x00\xcd\xfe\xff\xff\x00", 6);

TEST_F(MapFileTest, ReadsBinaryAndTextPgm) {
  const GreyImage a = parse_pgm(kPgm);
  EXPECT_EQ(a.width, 3);
  EXPECT_EQ(a.height, 2);
  EXPECT_EQ(a.pixels, (std::vector<std::uint8_t>{0, 205, 254, 255, 255, 0}));
  const GreyImage b = parse_pgm("P2\n2 1\n15\n0 15\n");
  EXPECT_EQ(b.pixels, (std::vector<std::uint8_t>{0, 255}));
  EXPECT_EQ(parse_pgm(to_pgm(a)).pixels, a.pixels);
}

TEST_F(MapFileTest, RefusesWhatIsNotAWholePgm) {
  EXPECT_NE(message([] { parse_pgm("\x89PNG\r\n"); }).find("not a PGM"), std::string::npos);
  EXPECT_NE(message([] { parse_pgm("P5\n3 2\n255\n\x00\x01"); }).find("cut short"), std::string::npos);
  EXPECT_NE(message([] { parse_pgm("P5\n100000 100000\n255\n"); }).find("more than"), std::string::npos);
  EXPECT_NE(message([] { parse_pgm("P5\nx 2\n255\n"); }).find("width"), std::string::npos);
}

TEST_F(MapFileTest, AMapServerYamlGivesResolutionOriginStationsAndOccupancy) {
  write("floor.pgm", kPgm);
  write("floor.yaml",
        "image: floor.pgm\nresolution: 0.1\norigin: [-1.5, 2.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
        "stations:\n  - {name: dock-1, x: 0.5, y: 2.5}\n");
  const std::vector<MapInfo> maps = load_maps(dir.string());
  ASSERT_EQ(maps.size(), 1u);
  const MapInfo& m = maps[0];
  EXPECT_EQ(m.environment, "floor");
  EXPECT_DOUBLE_EQ(m.resolution_m, 0.1);
  EXPECT_DOUBLE_EQ(m.origin_x_m, -1.5);
  EXPECT_DOUBLE_EQ(m.origin_y_m, 2.0);
  ASSERT_EQ(m.stations.size(), 1u);
  EXPECT_EQ(m.stations[0].name, "dock-1");
  EXPECT_EQ(m.occupancy.pixels,
            (std::vector<std::uint8_t>{kOccupied, kUnknown, kFree, kFree, kFree, kOccupied}));
}

TEST_F(MapFileTest, NegateSwapsOccupiedAndFree) {
  write("floor.pgm", kPgm);
  const MapInfo m = parse_map("image: floor.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 1\n",
                              dir.string(), "floor");
  EXPECT_EQ(m.occupancy.pixels[0], kFree);
  EXPECT_EQ(m.occupancy.pixels[3], kOccupied);
}

TEST_F(MapFileTest, AMalformedMapNamesTheFileAndTheField) {
  write("floor.pgm", kPgm);
  auto parse = [&](const std::string& yaml) { return message([&] { parse_map(yaml, dir.string(), "floor"); }); };
  EXPECT_NE(parse("image: floor.pgm\norigin: [0, 0, 0]\n").find("resolution: must be given"), std::string::npos);
  EXPECT_NE(parse("image: floor.pgm\nresolution: -1\norigin: [0, 0, 0]\n").find("resolution: must be > 0"), std::string::npos);
  EXPECT_NE(parse("image: floor.pgm\nresolution: 0.1\norigin: [0, 0]\n").find("origin"), std::string::npos);
  EXPECT_NE(parse("image: floor.png\nresolution: 0.1\norigin: [0, 0, 0]\n").find("only PGM"), std::string::npos);
  EXPECT_NE(parse("image: gone.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n").find("cannot read"), std::string::npos);
  EXPECT_NE(parse("resolution: 0.1\norigin: [0, 0, 0]\n").find("image: must be given"), std::string::npos);
  EXPECT_NE(parse("image: floor.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nstations: [{name: a}]\n").find("stations[0]"),
            std::string::npos);
  write("bad.yaml", "image: floor.pgm\nresolution: zero\norigin: [0, 0, 0]\n");
  const std::string m = message([&] { load_maps(dir.string()); });
  EXPECT_NE(m.find("bad.yaml"), std::string::npos) << m;
  EXPECT_NE(m.find("resolution"), std::string::npos) << m;
  EXPECT_NE(message([&] { load_maps((dir / "nope").string()); }).find("not a folder"), std::string::npos);
}

}  // namespace
}  // namespace punctual::dashboard
