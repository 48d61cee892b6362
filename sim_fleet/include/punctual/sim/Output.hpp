#pragma once
/// Output of a run: one row per task (CSV or JSON Lines) and an SVG picture of the world.

#include <iosfwd>
#include <string>
#include <vector>

#include <punctual/sim/Simulation.hpp>

namespace punctual::sim {

/// Column names of the CSV output, in order.
std::vector<std::string> csv_columns();
/// Writes the CSV header line.
void write_csv_header(std::ostream& out);
/// Writes one task as a CSV line.
void write_csv_row(std::ostream& out, const TaskRecord& record);
/// Writes one task as a JSON object on one line.
void write_json_line(std::ostream& out, const TaskRecord& record);
/// Writes an SVG picture: the known map, stations, where unknown fixed obstacles stood,
/// the moving obstacles' tracks, each robot's path and the obstacles it met.
void write_svg(std::ostream& out, const Simulation& sim);

}  // namespace punctual::sim
