#include <punctual/sim/Output.hpp>

#include <cmath>
#include <iomanip>
#include <ostream>
#include <sstream>

#include <nlohmann/json.hpp>

namespace punctual::sim {
namespace {

std::string num(double v, int digits = 3) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

}  // namespace

std::vector<std::string> csv_columns() {
  return {"task_id", "robot", "home", "goal", "start_sim_s", "started_at_s", "time_of_day_s",
          "activity", "deadline_s", "partial_time_s", "total_time_s", "fixed_unknown_outbound",
          "fixed_unknown_return", "moving_unknown_outbound", "moving_unknown_return",
          "fixed_avoidance_outbound_s", "fixed_avoidance_return_s", "moving_avoidance_outbound_s",
          "moving_avoidance_return_s", "distance_m", "mean_velocity_mps",
          "mean_velocity_outbound_mps", "replans", "end", "deadline_met", "truth_fixed_outbound",
          "truth_moving_outbound", "truth_fixed_return", "truth_moving_return", "misclassified",
          "deadline_source", "action", "pred_mode", "pred_verdict", "pred_slack_s",
          "pred_deadline_s", "pred_cet_s", "pred_pat_s", "pred_tat_s", "pred_tafo_s",
          "pred_tmo_s", "pred_aux_correction_s", "pred_history_count", "prediction_correct"};
}

void write_csv_header(std::ostream& out) {
  const auto cols = csv_columns();
  for (std::size_t i = 0; i < cols.size(); ++i) {
    out << (i > 0 ? "," : "") << cols[i];
  }
  out << '\n';
}

void write_csv_row(std::ostream& out, const TaskRecord& r, const TaskFleetInfo* fleet) {
  out << r.task_id << ',' << r.robot << ',' << r.home << ',' << r.goal << ',' << num(r.start_sim_s)
      << ',' << num(r.started_at_s) << ',' << num(r.time_of_day_s, 1) << ',' << num(r.activity, 2)
      << ',' << num(r.deadline_s) << ',' << num(r.partial_time_s) << ',' << num(r.total_time_s)
      << ',' << r.fixed_unknown_outbound << ',' << r.fixed_unknown_return << ','
      << r.moving_unknown_outbound << ',' << r.moving_unknown_return << ','
      << num(r.fixed_avoidance_outbound_s) << ',' << num(r.fixed_avoidance_return_s) << ','
      << num(r.moving_avoidance_outbound_s) << ',' << num(r.moving_avoidance_return_s) << ','
      << num(r.distance_m) << ',' << num(r.mean_velocity_mps, 4) << ','
      << num(r.mean_velocity_outbound_mps, 4) << ',' << r.replans << ',' << to_string(r.end) << ','
      << (r.deadline_met ? 1 : 0) << ',' << r.truth_fixed_outbound << ',' << r.truth_moving_outbound
      << ',' << r.truth_fixed_return << ',' << r.truth_moving_return << ',' << r.misclassified;
  if (fleet == nullptr) {
    out << ",,,,,,,,,,,,,,\n";
    return;
  }
  out << ',' << fleet->deadline_source << ',' << fleet->action;
  if (const auto& p = fleet->prediction) {
    out << ',' << to_string(p->mode) << ',' << to_string(p->verdict) << ',' << num(p->slack_s, 4)
        << ',' << num(p->deadline_s) << ',' << num(p->cet_s, 4) << ',' << num(p->pat_s, 4) << ','
        << num(p->tat_s, 4) << ',' << num(p->tafo_s, 4) << ',' << num(p->tmo_s, 4) << ','
        << num(p->auxiliary_correction_s, 4) << ',' << p->history_count;
  } else {
    out << ",,,,,,,,,,,";
  }
  out << ',';
  if (fleet->outcome && fleet->outcome->has_correctness) {
    out << (fleet->outcome->prediction_correct ? 1 : 0);
  }
  out << '\n';
}

void write_text_line(std::ostream& out, const TaskRecord& r, const TaskFleetInfo* fleet) {
  std::ostringstream line;
  line << std::fixed << std::setprecision(1) << r.task_id << "  " << r.robot << " " << r.home
       << " -> " << r.goal << "  ";
  if (r.end == EndReason::Completed) {
    line << "TT " << r.total_time_s << " s (PT " << r.partial_time_s << ") DL " << r.deadline_s << " s "
         << (r.deadline_met ? "met" : "MISSED");
  } else {
    line << to_string(r.end) << " after " << r.total_time_s << " s";
  }
  const int fixed = r.fixed_unknown_outbound + r.fixed_unknown_return;
  const int moving = r.moving_unknown_outbound + r.moving_unknown_return;
  if (fixed + moving > 0) {
    line << ", obstacles " << fixed << " fixed " << moving << " moving";
  }
  line << "  |  ";
  if (fleet == nullptr || !fleet->prediction) {
    line << "no prediction";
  } else {
    const Prediction& p = *fleet->prediction;
    if (p.mode == Mode::Prediction) {
      line << "PREDICTION " << to_string(p.verdict) << " (slack " << std::showpos << p.slack_s
           << std::noshowpos << " s, " << p.history_count << " records)";
      if (fleet->outcome && fleet->outcome->has_correctness) {
        line << (fleet->outcome->prediction_correct ? " right" : " WRONG");
      }
    } else {
      line << "LEARNING (" << p.history_count << " records of the route)";
    }
  }
  if (!fleet || fleet->action.empty()) {
    out << line.str() << '\n';
    return;
  }
  out << line.str() << "  action " << fleet->action << '\n';
}

std::string resolve_format(const std::string& format, bool to_terminal) {
  if (format == "auto") {
    return to_terminal ? "text" : "csv";
  }
  return format;
}

void write_json_line(std::ostream& out, const TaskRecord& r, const TaskFleetInfo* fleet) {
  nlohmann::json j;
  j["task_id"] = r.task_id;
  j["robot"] = r.robot;
  j["home"] = r.home;
  j["goal"] = r.goal;
  j["start_sim_s"] = r.start_sim_s;
  j["started_at_s"] = r.started_at_s;
  j["time_of_day_s"] = r.time_of_day_s;
  j["activity"] = r.activity;
  j["deadline_s"] = r.deadline_s;
  j["partial_time_s"] = r.partial_time_s;
  j["total_time_s"] = r.total_time_s;
  j["fixed_unknown_outbound"] = r.fixed_unknown_outbound;
  j["fixed_unknown_return"] = r.fixed_unknown_return;
  j["moving_unknown_outbound"] = r.moving_unknown_outbound;
  j["moving_unknown_return"] = r.moving_unknown_return;
  j["fixed_avoidance_outbound_s"] = r.fixed_avoidance_outbound_s;
  j["fixed_avoidance_return_s"] = r.fixed_avoidance_return_s;
  j["moving_avoidance_outbound_s"] = r.moving_avoidance_outbound_s;
  j["moving_avoidance_return_s"] = r.moving_avoidance_return_s;
  j["distance_m"] = r.distance_m;
  j["mean_velocity_mps"] = r.mean_velocity_mps;
  j["mean_velocity_outbound_mps"] = r.mean_velocity_outbound_mps;
  j["replans"] = r.replans;
  j["end"] = to_string(r.end);
  j["deadline_met"] = r.deadline_met;
  j["truth"] = {{"fixed_outbound", r.truth_fixed_outbound},
                {"moving_outbound", r.truth_moving_outbound},
                {"fixed_return", r.truth_fixed_return},
                {"moving_return", r.truth_moving_return},
                {"misclassified", r.misclassified}};
  nlohmann::json obstacles = nlohmann::json::array();
  for (const UnknownObstacle& o : r.obstacles) {
    obstacles.push_back({{"id", o.id},
                         {"moving", o.moving},
                         {"leg", to_string(o.leg)},
                         {"x", o.position.x_m},
                         {"y", o.position.y_m},
                         {"avoidance_time_s", o.avoidance_time_s}});
  }
  j["obstacles"] = obstacles;
  if (fleet != nullptr) {
    j["deadline_source"] = fleet->deadline_source;
    j["action"] = fleet->action;
    if (const auto& p = fleet->prediction) {
      j["prediction"] = {{"mode", to_string(p->mode)},
                         {"verdict", to_string(p->verdict)},
                         {"slack_s", p->slack_s},
                         {"deadline_s", p->deadline_s},
                         {"cet_s", p->cet_s},
                         {"pat_s", p->pat_s},
                         {"tat_s", p->tat_s},
                         {"tafo_s", p->tafo_s},
                         {"tafo_formula_s", p->tafo_formula_s},
                         {"tmo_s", p->tmo_s},
                         {"auxiliary_correction_s", p->auxiliary_correction_s},
                         {"reduced", p->reduced},
                         {"history_count", p->history_count},
                         {"min_history", p->min_history}};
    } else {
      j["prediction"] = nullptr;
    }
    if (const auto& o = fleet->outcome) {
      j["outcome"] = {{"deadline_met", o->deadline_met},
                      {"judged", o->has_correctness},
                      {"prediction_correct", o->prediction_correct},
                      {"entered_main_history", o->entered_main_history},
                      {"entered_auxiliary_history", o->entered_auxiliary_history}};
    } else {
      j["outcome"] = nullptr;
    }
  }
  out << j.dump() << '\n';
}

void write_svg(std::ostream& out, const Simulation& sim) {
  const Scenario& sc = sim.scenario();
  const double scale = std::min(60.0, 1600.0 / std::max(sc.bounds_max.x() - sc.bounds_min.x(),
                                                        sc.bounds_max.y() - sc.bounds_min.y()));
  const double w = (sc.bounds_max.x() - sc.bounds_min.x()) * scale;
  const double h = (sc.bounds_max.y() - sc.bounds_min.y()) * scale;
  auto X = [&](double x) { return num((x - sc.bounds_min.x()) * scale, 1); };
  auto Y = [&](double y) { return num((sc.bounds_max.y() - y) * scale, 1); };
  auto polygon = [&](const OrientedRect& r, const std::string& style) {
    out << "<polygon points=\"";
    for (const Vec2& c : r.corners()) {
      out << X(c.x()) << ',' << Y(c.y()) << ' ';
    }
    out << "\" " << style << "/>\n";
  };
  out << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << num(w + 20, 0) << "\" height=\""
      << num(h + 40, 0) << "\" viewBox=\"-10 -10 " << num(w + 20, 0) << ' ' << num(h + 40, 0)
      << "\" font-family=\"sans-serif\" font-size=\"11\">\n";
  out << "<title>" << sc.name << " (" << sim.results().size() << " tasks, "
      << num(sim.time_s(), 0) << " s simulated)</title>\n";
  out << "<rect x=\"0\" y=\"0\" width=\"" << num(w, 1) << "\" height=\"" << num(h, 1)
      << "\" fill=\"#fafafa\" stroke=\"#ccc\"/>\n";
  for (const auto& wall : sc.walls) {
    polygon(wall.rect, "fill=\"#333\"");
  }
  for (const auto& s : sc.shelves) {
    polygon(s.rect, "fill=\"#8d8d8d\" stroke=\"#555\"");
  }
  // Candidate places of unknown fixed obstacles, and where they stood.
  for (const auto& f : sc.fixed_obstacles) {
    for (const Pose& c : f.candidates) {
      OrientedRect r{c.position, f.size_m, c.heading_rad};
      polygon(r, "fill=\"none\" stroke=\"#e08000\" stroke-dasharray=\"3,2\"");
    }
  }
  for (const Placement& p : sim.obstacles().placements()) {
    polygon(p.rect, "fill=\"#e08000\" fill-opacity=\"0.15\" stroke=\"none\"");
  }
  // Moving obstacles' tracks.
  for (const auto& track : sim.obstacles().walker_tracks()) {
    bool open = false;
    for (const Vec2& p : track) {
      if (std::isnan(p.x())) {
        if (open) {
          out << "\"/>\n";
        }
        open = false;
        continue;
      }
      if (!open) {
        out << "<polyline fill=\"none\" stroke=\"#3070d0\" stroke-opacity=\"0.25\" points=\"";
        open = true;
      }
      out << X(p.x()) << ',' << Y(p.y()) << ' ';
    }
    if (open) {
      out << "\"/>\n";
    }
  }
  static const char* colours[] = {"#d62728", "#2ca02c", "#9467bd", "#8c564b", "#e377c2",
                                  "#17becf", "#bcbd22", "#1f77b4", "#ff7f0e", "#7f7f7f"};
  std::size_t k = 0;
  for (const auto& r : sim.robots()) {
    const char* colour = colours[k++ % 10];
    out << "<polyline fill=\"none\" stroke=\"" << colour << "\" stroke-width=\"1\" stroke-opacity=\"0.6\" points=\"";
    for (const Vec2& p : r->trajectory()) {
      out << X(p.x()) << ',' << Y(p.y()) << ' ';
    }
    out << "\"/>\n";
    for (const auto& [p, moving] : r->met_obstacles()) {
      if (moving) {
        out << "<circle cx=\"" << X(p.x()) << "\" cy=\"" << Y(p.y())
            << "\" r=\"3\" fill=\"none\" stroke=\"#3070d0\"/>\n";
      } else {
        out << "<path d=\"M" << X(p.x() - 0.1) << ',' << Y(p.y() - 0.1) << " L" << X(p.x() + 0.1)
            << ',' << Y(p.y() + 0.1) << " M" << X(p.x() - 0.1) << ',' << Y(p.y() + 0.1) << " L"
            << X(p.x() + 0.1) << ',' << Y(p.y() - 0.1) << "\" stroke=\"#c00000\"/>\n";
      }
    }
    const Pose pose = r->pose();
    out << "<circle cx=\"" << X(pose.position.x()) << "\" cy=\"" << Y(pose.position.y()) << "\" r=\""
        << num(0.26 * scale, 1) << "\" fill=\"" << colour << "\"/>\n";
  }
  for (const auto& s : sc.stations) {
    out << "<circle cx=\"" << X(s.position.x()) << "\" cy=\"" << Y(s.position.y())
        << "\" r=\"4\" fill=\"#000\"/>\n<text x=\"" << X(s.position.x() + 0.15) << "\" y=\""
        << Y(s.position.y() + 0.15) << "\">" << s.name << "</text>\n";
  }
  out << "<text x=\"0\" y=\"" << num(h + 18, 0) << "\">" << sc.name
      << ": robots' paths (colours), unknown fixed obstacles met (red x), moving met (blue o), "
         "obstacle places (orange), people (blue lines)</text>\n";
  out << "</svg>\n";
}

}  // namespace punctual::sim
