#pragma once
/// The scenario's known map as a ROS map_server map: a PGM occupancy image (walls and
/// shelves occupied, the rest free) and its YAML (image, resolution, origin, thresholds),
/// plus the scenario's stations, which punctual-dashboard draws (map_server ignores them).

#include <iosfwd>
#include <string>
#include <vector>

#include <punctual/sim/Scenario.hpp>

namespace punctual::sim {

/// Writes the PGM (P5; 0 occupied, 254 free; the first row at the top, the map's largest y).
/// @param resolution_m metres per pixel, > 0
void write_map_pgm(std::ostream& out, const Scenario& scenario, double resolution_m);

/// Writes the YAML naming `image_file` (relative to the YAML file), with the stations.
void write_map_yaml(std::ostream& out, const Scenario& scenario, double resolution_m,
                    const std::string& image_file);

/// Writes FOLDER/<environment>.pgm and FOLDER/<environment>.yaml (the folder is created);
/// returns the paths written. Throws std::invalid_argument naming the file when it cannot.
std::vector<std::string> export_map(const Scenario& scenario, const std::string& folder,
                                    double resolution_m = 0.05);

}  // namespace punctual::sim
