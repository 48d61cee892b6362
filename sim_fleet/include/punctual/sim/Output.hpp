#pragma once
/// Output of a run: one row per task (CSV or JSON Lines) and an SVG picture of the world.

#include <cstddef>
#include <functional>
#include <iosfwd>
#include <optional>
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
/// What the fleet manager knows of a task (nullopt: nothing), for the picture.
using FleetLookup = std::function<std::optional<TaskFleetInfo>(const std::string& task_id)>;
/// Writes an SVG picture readable at fleet size: the known map, stations (each goal with
/// its count of late tasks and MISS predictions), where unknown fixed obstacles may stand
/// and stood, people's tracks, every robot's path faint and the paths of late tasks
/// (completed past their deadline) bold, a red cross where each late task's robot was when
/// its deadline passed, the robots where they are; below the map a scale bar, a legend of
/// the marks and one entry per robot. One colour per robot from robot_palette() (robots
/// beyond its size are dashed).
/// @param fleet the fleet manager's view of each task (MISS predictions); empty: none
void write_svg(std::ostream& out, const Simulation& sim, const FleetLookup& fleet = {});
/// The robots' colours: 20 distinct ones.
const std::vector<std::string>& robot_palette();
/// Simulation times, seconds, of a robot's first `samples` trajectory samples (a sample is
/// kept every 0.5 s of simulation time, on the first step at or past it).
std::vector<double> trajectory_sample_times(double time_step_s, std::size_t samples);

}  // namespace punctual::sim
