#include "HistoryInspect.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <ostream>
#include <set>
#include <stdexcept>
#include <vector>

#include <nlohmann/json.hpp>

#include <punctual/core/Auxiliary.hpp>
#include <punctual/core/Matching.hpp>
#include <punctual/core/Printable.hpp>

namespace punctual {

namespace {

bool parse_number(const std::string& text, double& value) {
  if (text.empty()) return false;
  char* end = nullptr;
  value = std::strtod(text.c_str(), &end);
  return end == text.c_str() + text.size() && std::isfinite(value);
}

std::string station_text(const Station& s) {
  std::string out = s.name.empty() ? std::string() : printable(s.name);
  if (s.has_position) {
    char xy[64];
    std::snprintf(xy, sizeof xy, "(%.2f, %.2f)", s.position.x_m, s.position.y_m);
    out += out.empty() ? xy : std::string(" ") + xy;
  }
  return out;
}

std::string utc_text(double epoch_s) {
  const std::time_t t = static_cast<std::time_t>(std::floor(epoch_s));
  std::tm utc{};
  gmtime_r(&t, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

/// The routes of the query, in the order the store made them; `all_routes`, when given,
/// is set to the number of the environment's routes (one listing for both).
std::vector<RouteSummary> selected_routes(HistoryStore& store, const RouteQuery& q,
                                          const MatchingRule& rule,
                                          std::size_t* all_routes = nullptr) {
  if (q.environment.empty()) throw std::invalid_argument("--environment: must be given");
  validate_rule(rule);
  if (!store.environment(q.environment)) {
    throw std::invalid_argument("environment '" + printable(q.environment) +
                                "' is not in the store");
  }
  std::vector<RouteSummary> out;
  std::vector<RouteSummary> listed = store.routes(q.environment);
  if (all_routes != nullptr) *all_routes = listed.size();
  for (RouteSummary& r : listed) {
    if (q.home && !station_matches(*q.home, r.route.home, rule)) continue;
    if (q.goal && !station_matches(*q.goal, r.route.goal, rule)) continue;
    if (!q.obstacle_signature.empty() && r.route.obstacle_signature != q.obstacle_signature) {
      continue;
    }
    out.push_back(std::move(r));
  }
  return out;
}

AuxiliaryCriterion every_record() {
  AuxiliaryCriterion all;
  all.kind = CriterionKind::All;
  return all;
}

std::string csv_field(const std::string& value) {
  const std::string shown = printable(value);
  if (shown.find_first_of(",\"") == std::string::npos) return shown;
  std::string quoted = "\"";
  for (char c : shown) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

std::string number(double v);

/// "name,x,y" for CSV; the coordinates are empty for a station given by name only.
std::string csv_station(const Station& s) {
  return csv_field(s.name) + ',' + (s.has_position ? number(s.position.x_m) : "") + ',' +
         (s.has_position ? number(s.position.y_m) : "");
}

std::string number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6f", v);
  return text;
}

nlohmann::json station_json(const Station& s) {
  nlohmann::json j = {{"name", s.name}};
  if (s.has_position) {
    j["x_m"] = s.position.x_m;
    j["y_m"] = s.position.y_m;
  }
  return j;
}

}  // namespace

Station parse_station_spec(const std::string& text, const char* field) {
  const auto bad = [&] {
    return std::invalid_argument(std::string(field) + ": must be NAME, X,Y or NAME@X,Y, got '" +
                                 printable(text) + "'");
  };
  if (text.empty()) throw bad();
  const std::size_t at = text.rfind('@');
  const std::string name = at == std::string::npos ? std::string() : text.substr(0, at);
  const std::string rest = at == std::string::npos ? text : text.substr(at + 1);
  const std::size_t comma = rest.find(',');
  if (comma == std::string::npos) {
    if (at != std::string::npos) throw bad();
    return station_by_name(text);
  }
  double x = 0.0;
  double y = 0.0;
  if (!parse_number(rest.substr(0, comma), x) || !parse_number(rest.substr(comma + 1), y)) {
    if (at == std::string::npos) return station_by_name(text);  // a name with a comma
    throw bad();
  }
  if (at != std::string::npos && name.empty()) throw bad();
  return Station{name, Point{x, y}, true};
}

void run_history_inspect(HistoryStore& store, const RouteQuery& q, std::size_t latest,
                         std::ostream& out) {
  const MatchingRule rule{q.tolerance_m};
  std::size_t all_routes = 0;
  const std::vector<RouteSummary> routes = selected_routes(store, q, rule, &all_routes);
  const Environment env = *store.environment(q.environment);
  const EnvironmentSummary s = store.summary(q.environment);
  char line[512];
  std::snprintf(line, sizeof line,
                "environment %s (%s): capacity %lld (per %s), %lld main-history records on %zu "
                "route%s\n",
                printable(env.id).c_str(), printable(env.time_zone).c_str(),
                static_cast<long long>(env.history_capacity),
                to_string(env.history_capacity_scope),
                static_cast<long long>(store.history_size(q.environment)), all_routes,
                all_routes == 1 ? "" : "s");
  out << line;
  std::snprintf(line, sizeof line,
                "tasks: %llu started, %llu finished, %llu abandoned; at goal %llu predicted, "
                "%llu learning; %llu of %llu judged predictions right",
                static_cast<unsigned long long>(s.tasks_started),
                static_cast<unsigned long long>(s.tasks_finished),
                static_cast<unsigned long long>(s.abandoned),
                static_cast<unsigned long long>(s.predictions),
                static_cast<unsigned long long>(s.learning),
                static_cast<unsigned long long>(s.correct),
                static_cast<unsigned long long>(s.judged));
  out << line;
  if (s.judged > 0) {
    std::snprintf(line, sizeof line, " (%.1f %%)", 100.0 * s.correct_rate);
    out << line;
  }
  out << '\n';
  if (routes.empty()) {
    out << (q.home || q.goal || !q.obstacle_signature.empty()
                ? "no route of this environment matches the given home, goal and signature\n"
                : "no route has records yet\n");
    return;
  }
  out << "\n  # records  PAT s (sd)       TAT s (sd)       signature         home -> goal\n";
  for (std::size_t i = 0; i < routes.size(); ++i) {
    const RouteSummary& r = routes[i];
    const auto st = store.route_statistics(r.route, rule);
    std::snprintf(line, sizeof line, "%3zu %7lld  %7.2f (%5.2f)  %7.2f (%5.2f)  %-16s  %s -> %s\n",
                  i + 1, static_cast<long long>(r.records), st ? st->pat_s : NAN,
                  st ? st->pt_stddev_s : NAN, st ? st->tat_s : NAN, st ? st->tt_stddev_s : NAN,
                  printable(r.route.obstacle_signature).c_str(),
                  station_text(r.route.home).c_str(), station_text(r.route.goal).c_str());
    out << line;
  }
  if (!q.home && !q.goal) {
    out << "\n(--home and --goal show a route's latest records and its auxiliary records)\n";
    return;
  }
  for (std::size_t i = 0; i < routes.size(); ++i) {
    const RouteSummary& r = routes[i];
    const std::vector<HistoryRecord> records = store.route_records(r.route, rule);
    const std::size_t first = records.size() > latest ? records.size() - latest : 0;
    std::snprintf(line, sizeof line, "\nroute %zu: latest %zu of %zu records\n", i + 1,
                  records.size() - first, records.size());
    out << line << "  started (UTC)         PT s      TT s   NKO  v m/s   task\n";
    for (std::size_t k = first; k < records.size(); ++k) {
      const HistoryRecord& h = records[k];
      std::snprintf(line, sizeof line, "  %s  %8.2f  %8.2f  %4d  %5.3f  %s\n",
                    utc_text(h.started_at_s).c_str(), h.partial_time_s, h.total_time_s,
                    h.known_obstacle_count, h.mean_velocity_mps, printable(h.task_id).c_str());
      out << line;
    }
    const std::vector<AuxiliaryRecord> aux = store.auxiliary_records(r.route, rule, every_record());
    const std::size_t shown = std::min(aux.size(), latest);
    std::snprintf(line, sizeof line, "route %zu: auxiliary records of its home and goal: %zu",
                  i + 1, aux.size());
    out << line << (aux.empty() ? "\n" : ", the latest:\n");
    if (!aux.empty()) out << "  started (UTC)         DifObstacles  DifTime s  task\n";
    for (std::size_t k = 0; k < shown; ++k) {
      const AuxiliaryRecord& a = aux[k];
      std::snprintf(line, sizeof line, "  %s  %12d  %9.2f  %s\n", utc_text(a.started_at_s).c_str(),
                    a.dif_obstacles, a.dif_time_s, printable(a.task_id).c_str());
      out << line;
    }
  }
}

ExportFormat parse_export_format(const std::string& name) {
  if (name == "csv") return ExportFormat::Csv;
  if (name == "jsonl") return ExportFormat::Jsonl;
  throw std::invalid_argument("--format: must be csv or jsonl, got '" + printable(name) + "'");
}

std::size_t run_history_export(HistoryStore& store, const RouteQuery& q, bool auxiliary,
                               ExportFormat format, std::ostream& out) {
  const MatchingRule rule{q.tolerance_m};
  const std::vector<RouteSummary> routes = selected_routes(store, q, rule);
  const bool csv = format == ExportFormat::Csv;
  std::size_t written = 0;
  if (!auxiliary) {
    if (csv) {
      out << "task_id,started_at,home,home_x_m,home_y_m,goal,goal_x_m,goal_y_m,"
             "obstacle_signature,partial_time_s,total_time_s,known_obstacle_count,"
             "mean_velocity_mps\n";
    }
    for (const RouteSummary& r : routes) {
      for (const HistoryRecord& h : store.route_records(r.route, rule)) {
        if (csv) {
          out << csv_field(h.task_id) << ',' << utc_text(h.started_at_s) << ','
              << csv_station(h.route.home) << ',' << csv_station(h.route.goal)
              << ',' << csv_field(h.route.obstacle_signature) << ',' << number(h.partial_time_s)
              << ',' << number(h.total_time_s) << ',' << h.known_obstacle_count << ','
              << number(h.mean_velocity_mps) << '\n';
        } else {
          nlohmann::json obstacles = nlohmann::json::array();
          for (const Point& p : h.known_obstacles) obstacles.push_back({p.x_m, p.y_m});
          out << nlohmann::json{{"task_id", h.task_id},
                                {"started_at", utc_text(h.started_at_s)},
                                {"started_at_s", h.started_at_s},
                                {"environment", h.route.environment},
                                {"home", station_json(h.route.home)},
                                {"goal", station_json(h.route.goal)},
                                {"obstacle_signature", h.route.obstacle_signature},
                                {"partial_time_s", h.partial_time_s},
                                {"total_time_s", h.total_time_s},
                                {"known_obstacle_count", h.known_obstacle_count},
                                {"known_obstacles", obstacles},
                                {"mean_velocity_mps", h.mean_velocity_mps}}
                     .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)
              << '\n';
        }
        ++written;
      }
    }
    return written;
  }
  if (csv) {
    out << "task_id,started_at,home,home_x_m,home_y_m,goal,goal_x_m,goal_y_m,dif_obstacles,"
           "dif_time_s\n";
  }
  std::set<std::string> seen;  // routes of one home and goal share their auxiliary records
  for (const RouteSummary& r : routes) {
    std::vector<AuxiliaryRecord> aux = store.auxiliary_records(r.route, rule, every_record());
    std::reverse(aux.begin(), aux.end());  // oldest first
    for (const AuxiliaryRecord& a : aux) {
      if (!seen.insert(a.task_id).second) continue;
      if (csv) {
        out << csv_field(a.task_id) << ',' << utc_text(a.started_at_s) << ','
            << csv_station(a.home) << ',' << csv_station(a.goal) << ','
            << a.dif_obstacles << ',' << number(a.dif_time_s) << '\n';
      } else {
        out << nlohmann::json{{"task_id", a.task_id},
                              {"started_at", utc_text(a.started_at_s)},
                              {"started_at_s", a.started_at_s},
                              {"environment", a.environment},
                              {"home", station_json(a.home)},
                              {"goal", station_json(a.goal)},
                              {"dif_obstacles", a.dif_obstacles},
                              {"dif_time_s", a.dif_time_s}}
                   .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)
            << '\n';
      }
      ++written;
    }
  }
  return written;
}

}  // namespace punctual
