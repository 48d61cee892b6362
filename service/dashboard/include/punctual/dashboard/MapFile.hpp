#pragma once
/// Map backgrounds in the ROS map_server convention: a YAML file (`image`, `resolution`,
/// `origin`, optionally `negate`, `occupied_thresh`, `free_thresh`) next to a PGM image, one
/// per environment (DIR/<environment>.yaml). An extra `stations` list of {name, x, y} (which
/// map_server ignores) names the stations drawn on the map; `punctual-sim --export-map`
/// writes one.

#include <cstdint>
#include <string>
#include <vector>

namespace punctual::dashboard {

/// A station drawn on the map, metres in the map frame.
struct MapStation {
  std::string name;
  double x_m = 0.0;  ///< metres
  double y_m = 0.0;  ///< metres
};

/// A grey image, 8 bits a pixel, the first row at the top (as in the file).
struct GreyImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;  ///< width * height, row-major
};

/// Most pixels a map image may have (a 500 m x 500 m building at 5 cm).
constexpr std::int64_t kMaxMapPixels = 100'000'000;

/// Occupancy as the dashboard serves it, one byte a cell.
enum MapCell : std::uint8_t { kOccupied = 0, kUnknown = 205, kFree = 254 };

/// One environment's map, ready to serve.
struct MapInfo {
  std::string environment;     ///< from the file name
  std::string source;          ///< the YAML file it came from
  double resolution_m = 0.05;  ///< metres per pixel
  double origin_x_m = 0.0;     ///< map frame position of the lower-left pixel, metres
  double origin_y_m = 0.0;     ///< metres
  double origin_yaw_rad = 0.0; ///< radians (map_server: usually 0)
  std::vector<MapStation> stations;
  /// The image classified into MapCell values (occupied, unknown, free), first row at the top.
  GreyImage occupancy;
};

/// Parses a PGM image (P2 text or P5 binary, maxval up to 65535) into 8 bits a pixel (scaled
/// to 0..255). Throws std::invalid_argument saying what is wrong.
GreyImage parse_pgm(const std::string& bytes);

/// The PGM (P5, maxval 255) of `image`.
std::string to_pgm(const GreyImage& image);

/// Parses a map_server YAML file's text and the image bytes it names (read by `read_file`
/// with the path as written in `image`, resolved against `folder`). Throws
/// std::invalid_argument naming the field ("resolution: must be > 0").
MapInfo parse_map(const std::string& yaml_text, const std::string& folder,
                  const std::string& environment);

/// Loads DIR/<environment>.yaml for every YAML file in `folder` (sorted by name). Throws
/// std::invalid_argument naming the file and the field when one is malformed, and when
/// `folder` is not a readable folder.
std::vector<MapInfo> load_maps(const std::string& folder);

}  // namespace punctual::dashboard
