#include <punctual/dashboard/MapFile.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

namespace punctual::dashboard {
namespace {

std::string read_file(const std::string& path, const std::string& field) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument(field + ": cannot read '" + path + "'");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// PGM header tokens: whitespace separated, '#' comments to the end of the line.
class Tokens {
 public:
  explicit Tokens(const std::string& bytes) : b_(bytes) {}
  std::string next() {
    for (;;) {
      while (pos_ < b_.size() && std::isspace(static_cast<unsigned char>(b_[pos_]))) ++pos_;
      if (pos_ < b_.size() && b_[pos_] == '#') {
        while (pos_ < b_.size() && b_[pos_] != '\n') ++pos_;
        continue;
      }
      break;
    }
    const std::size_t start = pos_;
    while (pos_ < b_.size() && !std::isspace(static_cast<unsigned char>(b_[pos_]))) ++pos_;
    return b_.substr(start, pos_ - start);
  }
  long number(const char* what) {
    const std::string t = next();
    if (t.empty() || t.size() > 9 || !std::all_of(t.begin(), t.end(), [](char c) {
          return std::isdigit(static_cast<unsigned char>(c)) != 0;
        })) {
      throw std::invalid_argument(std::string("PGM: ") + what + ": expected a number, got '" +
                                  t + "'");
    }
    return std::stol(t);
  }
  std::size_t pos() const { return pos_; }

 private:
  const std::string& b_;
  std::size_t pos_ = 0;
};

double number_field(const YAML::Node& root, const char* field) {
  const YAML::Node n = root[field];
  if (!n || !n.IsScalar()) throw std::invalid_argument(std::string(field) + ": must be given (a number)");
  double v = 0.0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    throw std::invalid_argument(std::string(field) + ": must be a number, got '" + n.Scalar() + "'");
  }
  if (!std::isfinite(v)) throw std::invalid_argument(std::string(field) + ": must be finite");
  return v;
}

}  // namespace

GreyImage parse_pgm(const std::string& bytes) {
  Tokens t(bytes);
  const std::string magic = t.next();
  if (magic != "P5" && magic != "P2") {
    throw std::invalid_argument("PGM: not a PGM image (magic '" + magic.substr(0, 8) +
                                "', expected P5 or P2)");
  }
  GreyImage img;
  const long w = t.number("width");
  const long h = t.number("height");
  const long maxval = t.number("maxval");
  if (w <= 0 || h <= 0) throw std::invalid_argument("PGM: width and height must be > 0");
  if (static_cast<std::int64_t>(w) * h > kMaxMapPixels) {
    throw std::invalid_argument("PGM: " + std::to_string(w) + " x " + std::to_string(h) +
                                " pixels, more than " + std::to_string(kMaxMapPixels));
  }
  if (maxval <= 0 || maxval > 65535) throw std::invalid_argument("PGM: maxval must be 1..65535");
  img.width = static_cast<int>(w);
  img.height = static_cast<int>(h);
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  img.pixels.resize(n);
  auto scale = [&](long v) {
    if (v > maxval) throw std::invalid_argument("PGM: a pixel exceeds maxval");
    return static_cast<std::uint8_t>((v * 255 + maxval / 2) / maxval);
  };
  if (magic == "P2") {
    for (std::size_t i = 0; i < n; ++i) img.pixels[i] = scale(t.number("pixel"));
    return img;
  }
  // One whitespace byte after maxval, then the raster.
  const std::size_t start = t.pos() + 1;
  const std::size_t bpp = maxval > 255 ? 2 : 1;
  if (bytes.size() < start + n * bpp) {
    throw std::invalid_argument("PGM: the raster is cut short (" +
                                std::to_string(bytes.size() - std::min(bytes.size(), start)) +
                                " bytes, expected " + std::to_string(n * bpp) + ")");
  }
  for (std::size_t i = 0; i < n; ++i) {
    long v = static_cast<unsigned char>(bytes[start + i * bpp]);
    if (bpp == 2) v = v * 256 + static_cast<unsigned char>(bytes[start + i * bpp + 1]);
    img.pixels[i] = scale(v);
  }
  return img;
}

std::string to_pgm(const GreyImage& image) {
  std::string out = "P5\n" + std::to_string(image.width) + " " + std::to_string(image.height) + "\n255\n";
  out.append(reinterpret_cast<const char*>(image.pixels.data()), image.pixels.size());
  return out;
}

MapInfo parse_map(const std::string& yaml_text, const std::string& folder,
                  const std::string& environment) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(std::string("not YAML: ") + e.what());
  }
  if (!root.IsMap()) throw std::invalid_argument("must be a YAML mapping (image, resolution, origin)");
  MapInfo m;
  m.environment = environment;
  const YAML::Node image = root["image"];
  if (!image || !image.IsScalar() || image.Scalar().empty()) {
    throw std::invalid_argument("image: must be given (the PGM file, relative to the YAML file)");
  }
  m.resolution_m = number_field(root, "resolution");
  if (!(m.resolution_m > 0.0)) throw std::invalid_argument("resolution: must be > 0 metres per pixel");
  const YAML::Node origin = root["origin"];
  if (!origin || !origin.IsSequence() || origin.size() != 3) {
    throw std::invalid_argument("origin: must be [x, y, yaw] (metres, metres, radians)");
  }
  try {
    m.origin_x_m = origin[0].as<double>();
    m.origin_y_m = origin[1].as<double>();
    m.origin_yaw_rad = origin[2].as<double>();
  } catch (const YAML::Exception&) {
    throw std::invalid_argument("origin: must be three numbers [x, y, yaw]");
  }
  if (!std::isfinite(m.origin_x_m) || !std::isfinite(m.origin_y_m) || !std::isfinite(m.origin_yaw_rad)) {
    throw std::invalid_argument("origin: must be finite");
  }
  const bool negate = root["negate"] ? number_field(root, "negate") != 0.0 : false;
  const double occupied = root["occupied_thresh"] ? number_field(root, "occupied_thresh") : 0.65;
  const double free = root["free_thresh"] ? number_field(root, "free_thresh") : 0.196;
  if (!(occupied > 0.0 && occupied <= 1.0)) throw std::invalid_argument("occupied_thresh: must be in (0, 1]");
  if (!(free >= 0.0 && free < occupied)) throw std::invalid_argument("free_thresh: must be in [0, occupied_thresh)");
  if (const YAML::Node st = root["stations"]) {
    if (!st.IsSequence()) throw std::invalid_argument("stations: must be a list of {name, x, y}");
    for (std::size_t i = 0; i < st.size(); ++i) {
      const std::string field = "stations[" + std::to_string(i) + "]";
      if (!st[i].IsMap() || !st[i]["name"] || !st[i]["x"] || !st[i]["y"]) {
        throw std::invalid_argument(field + ": must be {name, x, y}");
      }
      MapStation s;
      try {
        s.name = st[i]["name"].as<std::string>();
        s.x_m = st[i]["x"].as<double>();
        s.y_m = st[i]["y"].as<double>();
      } catch (const YAML::Exception&) {
        throw std::invalid_argument(field + ": name must be text, x and y numbers");
      }
      if (!std::isfinite(s.x_m) || !std::isfinite(s.y_m)) throw std::invalid_argument(field + ": x and y must be finite");
      m.stations.push_back(std::move(s));
    }
  }
  const std::string image_name = image.Scalar();
  const std::filesystem::path image_path =
      std::filesystem::path(image_name).is_absolute() ? std::filesystem::path(image_name)
                                                      : std::filesystem::path(folder) / image_name;
  const std::string ext = image_path.extension().string();
  if (ext != ".pgm" && ext != ".PGM") {
    throw std::invalid_argument("image: '" + image_name + "': only PGM images are read");
  }
  GreyImage grey;
  try {
    grey = parse_pgm(read_file(image_path.string(), "image"));
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("image: '" + image_path.string() + "': " + e.what());
  }
  // map_server's trinary interpretation: occupancy p = (255 - v) / 255 (v / 255 negated).
  for (std::uint8_t& v : grey.pixels) {
    const double p = negate ? v / 255.0 : (255.0 - v) / 255.0;
    v = p > occupied ? kOccupied : (p < free ? kFree : kUnknown);
  }
  m.occupancy = std::move(grey);
  return m;
}

std::vector<MapInfo> load_maps(const std::string& folder) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw std::invalid_argument("maps: '" + folder + "' is not a folder");
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    const fs::path& p = entry.path();
    if (p.extension() == ".yaml" || p.extension() == ".yml") files.push_back(p);
  }
  if (ec) throw std::invalid_argument("maps: cannot list '" + folder + "': " + ec.message());
  std::sort(files.begin(), files.end());
  std::vector<MapInfo> maps;
  for (const fs::path& p : files) {
    try {
      MapInfo m = parse_map(read_file(p.string(), "maps"), p.parent_path().string(), p.stem().string());
      m.source = p.string();
      maps.push_back(std::move(m));
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("maps: " + p.string() + ": " + e.what());
    }
  }
  return maps;
}

}  // namespace punctual::dashboard
