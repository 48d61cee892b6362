#include <punctual/sim/MapExport.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <ostream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace punctual::sim {
namespace {

struct Grid {
  int width = 0;
  int height = 0;
};

Grid grid_of(const Scenario& sc, double res) {
  if (!(res > 0.0) || !std::isfinite(res)) throw std::invalid_argument("resolution: must be > 0");
  const double w = sc.bounds_max.x() - sc.bounds_min.x();
  const double h = sc.bounds_max.y() - sc.bounds_min.y();
  const double cells = std::ceil(w / res) * std::ceil(h / res);
  if (!(cells > 0.0) || cells > 1e8) {
    throw std::invalid_argument("resolution: " + std::to_string(res) + " m gives " +
                                std::to_string(cells) + " pixels (at most 1e8)");
  }
  return Grid{static_cast<int>(std::ceil(w / res)), static_cast<int>(std::ceil(h / res))};
}

// A YAML scalar written as a JSON string is valid YAML and escapes everything.
std::string quoted(const std::string& s) { return nlohmann::json(s).dump(); }

}  // namespace

void write_map_pgm(std::ostream& out, const Scenario& sc, double res) {
  const Grid g = grid_of(sc, res);
  std::vector<unsigned char> pixels(static_cast<std::size_t>(g.width) * static_cast<std::size_t>(g.height), 254);
  auto paint = [&](const OrientedRect& r) {
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    for (const Vec2& c : r.corners()) {
      x0 = std::min(x0, c.x()); x1 = std::max(x1, c.x());
      y0 = std::min(y0, c.y()); y1 = std::max(y1, c.y());
    }
    const int cx0 = std::max(0, static_cast<int>(std::floor((x0 - sc.bounds_min.x()) / res)));
    const int cx1 = std::min(g.width - 1, static_cast<int>(std::floor((x1 - sc.bounds_min.x()) / res)));
    const int cy0 = std::max(0, static_cast<int>(std::floor((y0 - sc.bounds_min.y()) / res)));
    const int cy1 = std::min(g.height - 1, static_cast<int>(std::floor((y1 - sc.bounds_min.y()) / res)));
    for (int cy = cy0; cy <= cy1; ++cy) {
      for (int cx = cx0; cx <= cx1; ++cx) {
        const Vec2 centre = sc.bounds_min + Vec2((cx + 0.5) * res, (cy + 0.5) * res);
        if (r.contains(centre)) {
          // Row 0 of the image is the top of the map.
          pixels[static_cast<std::size_t>(g.height - 1 - cy) * static_cast<std::size_t>(g.width) +
                 static_cast<std::size_t>(cx)] = 0;
        }
      }
    }
  };
  for (const KnownRect& w : sc.walls) paint(w.rect);
  for (const KnownRect& s : sc.shelves) paint(s.rect);
  out << "P5\n# " << sc.name << ": walls and shelves of punctual-sim's known map\n"
      << g.width << ' ' << g.height << "\n255\n";
  out.write(reinterpret_cast<const char*>(pixels.data()), static_cast<std::streamsize>(pixels.size()));
}

void write_map_yaml(std::ostream& out, const Scenario& sc, double res, const std::string& image_file) {
  (void)grid_of(sc, res);
  out << std::setprecision(10);
  out << "# " << sc.name << " (environment " << sc.environment
      << "): ROS map_server map written by punctual-sim --export-map\n";
  out << "image: " << quoted(image_file) << '\n'
      << "resolution: " << res << '\n'
      << "origin: [" << sc.bounds_min.x() << ", " << sc.bounds_min.y() << ", 0.0]\n"
      << "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n";
  out << "# Not map_server's: the stations, for punctual-dashboard (metres, map frame).\n";
  out << "stations:\n";
  for (const StationDef& s : sc.stations) {
    out << "  - {name: " << quoted(s.name) << ", x: " << s.position.x() << ", y: " << s.position.y() << "}\n";
  }
}

std::vector<std::string> export_map(const Scenario& sc, const std::string& folder, double res) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (!fs::is_directory(folder, ec)) throw std::invalid_argument("export_map: cannot create folder '" + folder + "'");
  if (sc.environment.empty() || sc.environment.find('/') != std::string::npos || sc.environment[0] == '.') {
    throw std::invalid_argument("export_map: environment '" + sc.environment + "' cannot name a file");
  }
  const fs::path pgm = fs::path(folder) / (sc.environment + ".pgm");
  const fs::path yaml = fs::path(folder) / (sc.environment + ".yaml");
  {
    std::ofstream o(pgm, std::ios::binary);
    if (!o) throw std::invalid_argument("export_map: cannot write '" + pgm.string() + "'");
    write_map_pgm(o, sc, res);
    if (!o) throw std::invalid_argument("export_map: cannot write '" + pgm.string() + "'");
  }
  {
    std::ofstream o(yaml);
    if (!o) throw std::invalid_argument("export_map: cannot write '" + yaml.string() + "'");
    write_map_yaml(o, sc, res, pgm.filename().string());
    if (!o) throw std::invalid_argument("export_map: cannot write '" + yaml.string() + "'");
  }
  return {yaml.string(), pgm.string()};
}

}  // namespace punctual::sim
