#include <punctual/sim/Output.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iomanip>
#include <limits>
#include <map>
#include <optional>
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

const std::vector<std::string>& robot_palette() {
  // Twenty distinct colours (after Trubetskoy's list), the pale ones darkened for the light
  // floor: 20 robots, 20 colours.
  static const std::vector<std::string> palette = {
      "#e6194b", "#3cb44b", "#4363d8", "#f58231", "#911eb4", "#1fb5c9", "#f032e6",
      "#8fbf1f", "#469990", "#9a6324", "#800000", "#808000", "#000075", "#7f7f7f",
      "#c9a800", "#e58fb0", "#a47fd8", "#00d084", "#2f4f4f", "#000000"};
  return palette;
}

std::vector<double> trajectory_sample_times(double time_step_s, std::size_t samples) {
  // SimRobot::think() keeps a sample when t >= next and sets next = t + 0.5, with t the
  // simulation time steps * time_step_s of every step from 0.
  std::vector<double> times;
  times.reserve(samples);
  double next = 0.0;
  for (std::uint64_t step = 0; times.size() < samples; ++step) {
    const double t = static_cast<double>(step) * time_step_s;
    if (t >= next) {
      times.push_back(t);
      next = t + 0.5;
    }
  }
  return times;
}

namespace {

// Text for SVG content and attribute values.
std::string escaped(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

// A length of 1, 2 or 5 times a power of ten near a fifth of `extent`, metres.
double scale_bar_length(double extent_m) {
  const double target = extent_m / 5.0;
  double best = 1.0;
  for (double p = 0.01; p <= 1e6; p *= 10.0) {
    for (double m : {1.0, 2.0, 5.0}) {
      if (m * p <= target) best = m * p;
    }
  }
  return best;
}

}  // namespace

void write_svg(std::ostream& out, const Simulation& sim, const FleetLookup& fleet) {
  const Scenario& sc = sim.scenario();
  const double extent_x = sc.bounds_max.x() - sc.bounds_min.x();
  const double extent_y = sc.bounds_max.y() - sc.bounds_min.y();
  const double scale = std::min(60.0, 1600.0 / std::max(extent_x, extent_y));
  const double w = extent_x * scale;
  const double h = extent_y * scale;
  auto X = [&](double x) { return num((x - sc.bounds_min.x()) * scale, 1); };
  auto Y = [&](double y) { return num((sc.bounds_max.y() - y) * scale, 1); };
  auto polygon = [&](const OrientedRect& r, const std::string& style) {
    out << "<polygon points=\"";
    for (const Vec2& c : r.corners()) {
      out << X(c.x()) << ',' << Y(c.y()) << ' ';
    }
    out << "\" " << style << "/>\n";
  };

  // Which robot is which colour; robots past the palette's size get a dash pattern.
  const std::vector<std::string>& palette = robot_palette();
  std::map<std::string, std::size_t> robot_index;
  for (std::size_t i = 0; i < sim.robots().size(); ++i) robot_index[sim.robots()[i]->name()] = i;
  auto colour = [&](std::size_t i) { return palette[i % palette.size()]; };
  auto dash = [&](std::size_t i) {
    const std::size_t cycle = i / palette.size();
    return cycle == 0 ? std::string() : " stroke-dasharray=\"" + std::to_string(2 + 2 * cycle) + ",3\"";
  };

  // The tasks: late ones (completed past their deadline) and MISS predictions per goal.
  struct Late {
    std::size_t robot;
    double from_s, to_s, deadline_at_s;
  };
  std::vector<Late> late;
  std::map<std::size_t, std::size_t> late_of_robot;
  std::map<std::string, std::size_t> miss_at_goal;
  std::map<std::string, std::size_t> late_at_goal;
  std::size_t predicted = 0;
  std::size_t predicted_miss = 0;
  for (const TaskRecord& r : sim.results()) {
    auto robot = robot_index.find(r.robot);
    if (fleet) {
      if (const std::optional<TaskFleetInfo> info = fleet(r.task_id)) {
        if (info->prediction && info->prediction->mode == Mode::Prediction) {
          ++predicted;
          if (info->prediction->verdict == Verdict::Miss) {
            ++predicted_miss;
            ++miss_at_goal[r.goal];
          }
        }
      }
    }
    if (r.end == EndReason::Completed && !r.deadline_met && robot != robot_index.end()) {
      late.push_back({robot->second, r.start_sim_s, r.start_sim_s + r.total_time_s,
                      r.start_sim_s + r.deadline_s});
      ++late_of_robot[robot->second];
      ++late_at_goal[r.goal];
    }
  }

  // Legend geometry below the map.
  const std::size_t robots = sim.robots().size();
  const std::size_t columns = std::max<std::size_t>(1, static_cast<std::size_t>(w / 190.0));
  const std::size_t rows = (robots + columns - 1) / columns;
  const double legend_top = h + 16.0;
  const double legend_h = 46.0 + 4.0 * 18.0 + 20.0 + static_cast<double>(rows) * 18.0;

  out << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << num(w + 20, 0) << "\" height=\""
      << num(h + legend_h + 30, 0) << "\" viewBox=\"-10 -10 " << num(w + 20, 0) << ' '
      << num(h + legend_h + 30, 0) << "\" font-family=\"sans-serif\" font-size=\"12\">\n";
  out << "<title>" << escaped(sc.name) << " (" << sim.results().size() << " tasks, "
      << num(sim.time_s(), 0) << " s simulated)</title>\n";
  out << "<rect x=\"-10\" y=\"-10\" width=\"" << num(w + 20, 0) << "\" height=\""
      << num(h + legend_h + 30, 0) << "\" fill=\"#ffffff\"/>\n";
  out << "<rect x=\"0\" y=\"0\" width=\"" << num(w, 1) << "\" height=\"" << num(h, 1)
      << "\" fill=\"#f6f6f4\" stroke=\"#bbb\"/>\n";
  for (const auto& wall : sc.walls) {
    polygon(wall.rect, "fill=\"#444\"");
  }
  for (const auto& sh : sc.shelves) {
    polygon(sh.rect, "fill=\"#d4d4d0\" stroke=\"#a8a8a4\"");
  }
  // Candidate places of unknown fixed obstacles, and where they stood.
  for (const auto& f : sc.fixed_obstacles) {
    for (const Pose& c : f.candidates) {
      OrientedRect r{c.position, f.size_m, c.heading_rad};
      polygon(r, "fill=\"none\" stroke=\"#e0a060\" stroke-opacity=\"0.6\" stroke-dasharray=\"3,2\"");
    }
  }
  for (const Placement& pl : sim.obstacles().placements()) {
    polygon(pl.rect, "fill=\"#e08000\" fill-opacity=\"0.12\" stroke=\"none\"");
  }
  // People's and forklifts' tracks, faint.
  for (const auto& track : sim.obstacles().walker_tracks()) {
    bool open = false;
    for (const Vec2& pt : track) {
      if (std::isnan(pt.x())) {
        if (open) {
          out << "\"/>\n";
        }
        open = false;
        continue;
      }
      if (!open) {
        out << "<polyline fill=\"none\" stroke=\"#3070d0\" stroke-opacity=\"0.12\" points=\"";
        open = true;
      }
      out << X(pt.x()) << ',' << Y(pt.y()) << ' ';
    }
    if (open) {
      out << "\"/>\n";
    }
  }
  // Every path, faint; obstacles met, small.
  for (std::size_t i = 0; i < robots; ++i) {
    const SimRobot& r = *sim.robots()[i];
    out << "<polyline class=\"path\" fill=\"none\" stroke=\"" << colour(i)
        << "\" stroke-width=\"1\" stroke-opacity=\"0.10\"" << dash(i) << " points=\"";
    for (const Vec2& pt : r.trajectory()) {
      out << X(pt.x()) << ',' << Y(pt.y()) << ' ';
    }
    out << "\"/>\n";
  }
  for (std::size_t i = 0; i < robots; ++i) {
    for (const auto& [pt, moving] : sim.robots()[i]->met_obstacles()) {
      if (moving) {
        out << "<circle cx=\"" << X(pt.x()) << "\" cy=\"" << Y(pt.y())
            << "\" r=\"2.5\" fill=\"none\" stroke=\"#3070d0\" stroke-opacity=\"0.5\"/>\n";
      } else {
        out << "<rect x=\"" << num((pt.x() - sc.bounds_min.x()) * scale - 2.0, 1) << "\" y=\""
            << num((sc.bounds_max.y() - pt.y()) * scale - 2.0, 1)
            << "\" width=\"4\" height=\"4\" fill=\"#c06000\" fill-opacity=\"0.6\"/>\n";
      }
    }
  }
  // Late tasks: their path, bold, in the robot's colour; a red cross where the deadline
  // passed.
  const std::vector<double> times =
      trajectory_sample_times(sc.time_step_s, kMaxPictureSamples);
  auto sample_at = [&](const SimRobot& r, double t_s) -> std::optional<Vec2> {
    const std::vector<Vec2>& path = r.trajectory();
    const auto it = std::lower_bound(times.begin(), times.begin() + static_cast<std::ptrdiff_t>(path.size()), t_s);
    const auto k = static_cast<std::size_t>(it - times.begin());
    if (k >= path.size()) return std::nullopt;  // past the picture's samples
    return path[k];
  };
  // Many late tasks: thinner lines and smaller marks, so that the map stays visible.
  const bool crowded = late.size() > 30;
  const char* late_width = crowded ? "1.6" : "2.5";
  const char* late_opacity = crowded ? "0.6" : "0.85";
  const std::string cross = crowded ? "M-4,-4 L4,4 M-4,4 L4,-4" : "M-5,-5 L5,5 M-5,5 L5,-5";
  for (const Late& l : late) {
    const SimRobot& r = *sim.robots()[l.robot];
    const std::vector<Vec2>& path = r.trajectory();
    std::ostringstream points;
    std::size_t n = 0;
    for (std::size_t k = 0; k < path.size() && k < times.size(); ++k) {
      if (times[k] < l.from_s || times[k] > l.to_s) continue;
      points << X(path[k].x()) << ',' << Y(path[k].y()) << ' ';
      ++n;
    }
    if (n >= 2) {
      out << "<polyline class=\"late\" fill=\"none\" stroke=\"" << colour(l.robot)
          << "\" stroke-width=\"" << late_width << "\" stroke-opacity=\"" << late_opacity
          << "\" stroke-linejoin=\"round\""
          << dash(l.robot) << " points=\"" << points.str() << "\"/>\n";
    }
  }
  for (const Late& l : late) {
    if (const auto at = sample_at(*sim.robots()[l.robot], l.deadline_at_s)) {
      const std::string x = X(at->x()), y = Y(at->y());
      out << "<g class=\"deadline\" transform=\"translate(" << x << ',' << y
          << ")\"><path d=\"" << cross << "\" stroke=\"#fff\" stroke-width=\"4.5\"/><path d=\""
          << cross << "\" stroke=\"#d00000\" stroke-width=\"2.2\"/></g>\n";
    }
  }
  // Robots where they are now.
  for (std::size_t i = 0; i < robots; ++i) {
    const Pose pose = sim.robots()[i]->pose();
    out << "<circle cx=\"" << X(pose.position.x()) << "\" cy=\"" << Y(pose.position.y())
        << "\" r=\"" << num(std::max(4.0, 0.26 * scale), 1) << "\" fill=\"" << colour(i)
        << "\" stroke=\"#fff\" stroke-width=\"1.5\"/>\n";
  }
  // Stations; labels below them, turned when the stations stand closer than a label.
  double spacing = std::numeric_limits<double>::infinity();
  std::size_t longest = 0;
  for (std::size_t a = 0; a < sc.stations.size(); ++a) {
    longest = std::max(longest, sc.stations[a].name.size());
    for (std::size_t b = a + 1; b < sc.stations.size(); ++b) {
      const Vec2 d = sc.stations[a].position - sc.stations[b].position;
      if (std::fabs(d.y()) * scale < 14.0) spacing = std::min(spacing, std::fabs(d.x()) * scale);
    }
  }
  const bool turned = spacing < 6.5 * static_cast<double>(longest);
  for (const auto& st : sc.stations) {
    const std::string x = X(st.position.x()), y = Y(st.position.y());
    out << "<circle cx=\"" << x << "\" cy=\"" << y << "\" r=\"3\" fill=\"#000\"/>\n";
    std::string label = st.name;
    const std::size_t misses = miss_at_goal.count(st.name) ? miss_at_goal.at(st.name) : 0;
    const std::size_t lates = late_at_goal.count(st.name) ? late_at_goal.at(st.name) : 0;
    out << "<text class=\"station\" x=\"" << x << "\" y=\"" << y << "\" font-size=\"11\" "
        << "stroke=\"#fff\" stroke-width=\"3\" paint-order=\"stroke\" ";
    if (turned) {
      out << "text-anchor=\"end\" transform=\"rotate(-50 " << x << ' ' << y
          << ") translate(-6 4)\">";
    } else {
      out << "text-anchor=\"middle\" dy=\"15\">";
    }
    out << escaped(label) << "</text>\n";
    if (misses + lates > 0) {
      std::ostringstream badge;
      if (lates > 0) badge << lates << " late";
      if (misses > 0) badge << (lates > 0 ? ", " : "") << misses << " MISS";
      // Near the east edge the badge stands to the left of its station.
      const bool east = (st.position.x() - sc.bounds_min.x()) * scale > w - 160.0;
      out << "<text class=\"badge\" x=\"" << x << "\" y=\"" << y << "\" dx=\""
          << (east ? "-7" : "7") << "\" dy=\"-7\"" << (east ? " text-anchor=\"end\"" : "")
          << " font-size=\"12\" font-weight=\"bold\" fill=\"#b00000\" "
             "stroke=\"#fff\" stroke-width=\"3\" paint-order=\"stroke\">"
          << badge.str() << "</text>\n";
    }
  }

  // Legend: scale bar, what the marks mean, one entry per robot.
  const double bar_m = scale_bar_length(extent_x);
  double y = legend_top + 14.0;
  out << "<g class=\"legend\">\n";
  out << "<path d=\"M0," << num(y, 1) << " h" << num(bar_m * scale, 1)
      << "\" stroke=\"#000\" stroke-width=\"3\"/>\n";
  out << "<path d=\"M0," << num(y - 5, 1) << " v10 M" << num(bar_m * scale, 1) << ','
      << num(y - 5, 1) << " v10\" stroke=\"#000\" stroke-width=\"1.5\"/>\n";
  out << "<text x=\"" << num(bar_m * scale + 8, 1) << "\" y=\"" << num(y + 4, 1) << "\">"
      << num(bar_m, bar_m < 1.0 ? 2 : 0) << " m</text>\n";
  out << "<text x=\"" << num(bar_m * scale + 60, 1) << "\" y=\"" << num(y + 4, 1)
      << "\" font-weight=\"bold\">" << escaped(sc.name) << ": " << sim.results().size()
      << " tasks in " << num(sim.time_s(), 0) << " s simulated; " << late.size()
      << " late (completed past the deadline)";
  if (fleet) {
    out << "; " << predicted << " predicted, " << predicted_miss << " MISS";
  } else {
    out << "; no service, no predictions";
  }
  out << "</text>\n";
  y += 26.0;
  auto item = [&](double x, const std::string& mark, const std::string& text) {
    out << "<g transform=\"translate(" << num(x, 1) << ',' << num(y, 1) << ")\">" << mark
        << "<text x=\"26\" y=\"4\">" << text << "</text></g>\n";
  };
  const double col = std::max(w / 2.0, 300.0);
  item(0, "<path d=\"M0,0 h20\" stroke=\"#555\" stroke-opacity=\"0.3\"/>",
       "every path driven (faint, in the robot's colour)");
  item(col, "<path d=\"M0,0 h20\" stroke=\"#555\" stroke-width=\"2.5\"/>",
       "path of a late task (bold, in the robot's colour)");
  y += 18.0;
  item(0, "<path d=\"M5,-5 L15,5 M5,5 L15,-5\" stroke=\"#d00000\" stroke-width=\"2.5\"/>",
       "where a late task's robot was when its deadline passed");
  item(col, "<text x=\"0\" y=\"4\" font-weight=\"bold\" fill=\"#b00000\">n</text>",
       "at a goal: its late tasks and MISS predictions");
  y += 18.0;
  item(0, "<rect x=\"8\" y=\"-2\" width=\"4\" height=\"4\" fill=\"#c06000\"/>",
       "unknown fixed obstacle met");
  item(col, "<circle cx=\"10\" cy=\"0\" r=\"2.5\" fill=\"none\" stroke=\"#3070d0\"/>",
       "moving obstacle met");
  y += 18.0;
  item(0, "<rect x=\"2\" y=\"-5\" width=\"16\" height=\"10\" fill=\"none\" stroke=\"#e0a060\" "
          "stroke-dasharray=\"3,2\"/>",
       "places where unknown obstacles may stand (filled: stood there)");
  item(col, "<path d=\"M0,0 h20\" stroke=\"#3070d0\" stroke-opacity=\"0.4\"/>",
       "people and forklifts");
  y += 24.0;
  const double entry_w = w / static_cast<double>(columns);
  for (std::size_t i = 0; i < robots; ++i) {
    const double ex = static_cast<double>(i % columns) * entry_w;
    const double ey = y + static_cast<double>(i / columns) * 18.0;
    const std::size_t n = late_of_robot.count(i) ? late_of_robot.at(i) : 0;
    out << "<g class=\"robot\" transform=\"translate(" << num(ex, 1) << ',' << num(ey, 1)
        << ")\"><path d=\"M0,0 h20\" stroke=\"" << colour(i) << "\" stroke-width=\"3\""
        << dash(i) << "/><circle cx=\"10\" cy=\"0\" r=\"4\" fill=\"" << colour(i)
        << "\"/><text x=\"26\" y=\"4\">" << escaped(sim.robots()[i]->name());
    if (n > 0) out << " (" << n << " late)";
    out << "</text></g>\n";
  }
  out << "</g>\n</svg>\n";
}

}  // namespace punctual::sim
