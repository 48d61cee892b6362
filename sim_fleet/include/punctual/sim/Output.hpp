#pragma once
/// Output of a run: one row per task (CSV or JSON Lines) and an SVG picture of the world.

#include <iosfwd>
#include <string>
#include <vector>

#include <punctual/sim/FleetManager.hpp>
#include <punctual/sim/Simulation.hpp>

namespace punctual::sim {

/// Column names of the CSV output, in order: the task as simulated, then what the fleet
/// knows of it (deadline_source, action, the prediction's terms pred_*, and the service's
/// judgement prediction_correct; empty when there is none).
std::vector<std::string> csv_columns();
/// Writes the CSV header line.
void write_csv_header(std::ostream& out);
/// Writes one task as a CSV line; `fleet` is what the fleet manager knows of it (nullptr:
/// the fleet columns are empty).
void write_csv_row(std::ostream& out, const TaskRecord& record, const TaskFleetInfo* fleet = nullptr);
/// Writes one task as a JSON object on one line; with `fleet`, objects "prediction" and
/// "outcome" and the fields "action" and "deadline_source" are added.
void write_json_line(std::ostream& out, const TaskRecord& record,
                     const TaskFleetInfo* fleet = nullptr);
/// Writes one task as one human-readable line (what a terminal shows when no -o is given):
/// robot, route, TT against DL, obstacles met, and the prediction (mode, verdict, slack,
/// records) with its judgement; "no prediction" without a service.
void write_text_line(std::ostream& out, const TaskRecord& record,
                     const TaskFleetInfo* fleet = nullptr);
/// The output format to use: `format` as given ("csv", "jsonl", "text"), or for "auto" text
/// when the rows go to a terminal (`to_terminal`) and CSV otherwise.
std::string resolve_format(const std::string& format, bool to_terminal);
/// Writes an SVG picture: the known map, stations, where unknown fixed obstacles stood,
/// the moving obstacles' tracks, each robot's path and the obstacles it met.
void write_svg(std::ostream& out, const Simulation& sim);

}  // namespace punctual::sim
