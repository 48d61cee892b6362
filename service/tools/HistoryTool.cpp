#include "HistoryTool.hpp"

#include "Terms.hpp"

#include <cmath>
#include <cstdio>
#include <ostream>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <punctual/core/Auxiliary.hpp>
#include <punctual/core/Formula.hpp>
#include <punctual/core/Matching.hpp>
#include <punctual/core/Printable.hpp>

namespace punctual {

namespace {

struct DemoRoute {
  const char* goal;
  double pat_s;   // Table III mean partial time
  double tat_s;   // Table III mean total time
  std::vector<Point> obstacles;
};

std::vector<DemoRoute> demo_routes() {
  return {
      {"goal-c1", 42.56, 102.24, {{2, 1}, {3, 4}, {5, 2}, {6, 5}, {8, 3}}},
      {"goal-c2", 44.23, 104.32, {{2, 3}, {3, 1}, {5, 4}, {6, 2}, {8, 5}}},
      {"goal-c3", 46.33, 108.77, {{1, 2}, {4, 4}, {4, 1}, {7, 3}, {8, 1}}},
  };
}

RouteKey key_of(const std::string& env, const DemoRoute& r) {
  RouteKey k;
  k.environment = env;
  k.home.name = "home";
  k.home.position = {0.0, 0.0};
  k.goal.name = r.goal;
  k.goal.position = {10.0, 0.0};
  k.obstacle_signature = obstacle_signature(r.obstacles);
  return k;
}

std::string fmt(double v) { return format_term(v, "%8.2f", 8); }

struct Situation {
  const char* what;
  std::size_t route;
  GoalState state;
};

}  // namespace

void run_history_demo(HistoryStore& store, const HistoryDemoOptions& o, std::ostream& out) {
  if (o.records_per_route < 1) throw std::invalid_argument("records_per_route must be >= 1");
  if (o.min_history < 1) throw std::invalid_argument("min_history must be >= 1");
  Environment env;
  env.id = o.environment;
  env.time_zone = o.time_zone;
  env.history_capacity = 3 * static_cast<std::int64_t>(o.records_per_route);
  store.put_environment(env);
  const MatchingRule rule;
  const auto routes = demo_routes();

  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> jitter(0.0, 1.0);
  const double day0 = 1765526400.0;  // 2025-12-12 08:00 UTC
  int inserted = 0;
  for (std::size_t r = 0; r < routes.size(); ++r) {
    const RouteKey key = key_of(o.environment, routes[r]);
    for (int i = 0; i < o.records_per_route; ++i) {
      HistoryRecord h;
      h.task_id = o.environment + "-r" + std::to_string(r) + "-" + std::to_string(i);
      h.route = key;
      h.partial_time_s = routes[r].pat_s + 0.9 * jitter(rng);
      h.total_time_s = h.partial_time_s + (routes[r].tat_s - routes[r].pat_s) + 1.1 * jitter(rng);
      h.known_obstacles = routes[r].obstacles;
      h.known_obstacle_count = static_cast<int>(h.known_obstacles.size());
      h.mean_velocity_mps = 20.0 / h.total_time_s;
      h.started_at_s = day0 + 600.0 * (i + o.records_per_route * static_cast<double>(r));
      inserted += store.add_history(h, rule) ? 1 : 0;
    }
    // Route 1 lately finds an extra box on the way back: +1 obstacle, about +8 s.
    for (int i = 0; i < 6; ++i) {
      AuxiliaryRecord a;
      a.task_id = o.environment + "-aux" + std::to_string(r) + "-" + std::to_string(i);
      a.environment = o.environment;
      a.home = key.home;
      a.goal = key.goal;
      a.started_at_s = day0 + 3600.0 * i;
      a.dif_obstacles = (r == 0 && i != 2) ? 1 : 0;
      a.dif_time_s = a.dif_obstacles ? 8.0 + 0.5 * jitter(rng) : 0.3 * jitter(rng);
      store.add_auxiliary(a, rule);
    }
  }
  out << "environment " << printable(o.environment) << " (" << printable(o.time_zone)
      << "): " << inserted
      << " new main-history records, " << store.history_size(o.environment) << " kept\n\n";

  for (const DemoRoute& r : routes) print_route_statistics(store, key_of(o.environment, r), out);
  out << '\n';

  auto goal = [](double dl, double cet, int fixed, int moving, double moving_s) {
    GoalState g;
    g.deadline_s = dl;
    g.current_execution_time_s = cet;
    g.fixed_unknown_outbound = fixed;
    g.moving_unknown_outbound = moving;
    g.moving_avoidance_outbound_s = moving_s;
    return g;
  };
  const std::vector<Situation> situations = {
      {"clean run, DL = TAT", 0, goal(102.24, 42.1, 0, 0, 0)},
      {"clean but slow run, DL = TAT", 0, goal(102.24, 43.9, 0, 0, 0)},
      {"a box on the way out", 1, goal(120.0, 51.5, 1, 0, 0)},
      {"two people crossed", 2, goal(115.0, 48.0, 0, 2, 3.1)},
      {"deadline already passed", 2, goal(40.0, 46.0, 0, 0, 0)},
  };
  PredictionConfig config;
  config.min_history = static_cast<std::size_t>(o.min_history);
  AuxiliaryCriterion latest4;
  latest4.kind = CriterionKind::LatestN;
  latest4.latest_n = 4;

  out << "situation                       aux       mode        verdict     DL     CET     PAT"
         "     TAT    TAFO  (corr)     TMO   slack  hist\n";
  for (const Situation& s : situations) {
    const RouteKey key = key_of(o.environment, routes[s.route]);
    const auto stats = store.route_statistics(key, rule);
    for (bool aux_on : {false, true}) {
      std::optional<AuxiliaryCorrection> corr;
      if (aux_on) corr = apply_majority_rule(store.auxiliary_records(key, rule, latest4));
      const Prediction p = predict(s.state, stats, config, corr,
                                   aux_on ? CriterionKind::LatestN : CriterionKind::None);
      char line[256];
      std::snprintf(line, sizeof line, "%-31s %-9s %-11s %-7s", s.what,
                    aux_on ? "latest-4" : "off", to_string(p.mode), to_string(p.verdict));
      out << line << fmt(p.deadline_s) << fmt(p.cet_s) << fmt(p.pat_s) << fmt(p.tat_s)
          << fmt(p.tafo_s) << fmt(p.auxiliary_correction_s) << fmt(p.tmo_s) << fmt(p.slack_s)
          << "  " << p.history_count << (p.reduced ? "  (3)" : "  (1)") << '\n';
    }
  }

  // A route never driven: learning mode, never a silent guess.
  RouteKey unknown = key_of(o.environment, routes[0]);
  unknown.goal.name = "goal-new";
  const Prediction p = predict(goal(100, 40, 0, 0, 0), store.route_statistics(unknown, rule), config);
  out << "\nunknown route home -> goal-new: mode " << to_string(p.mode) << ", " << p.history_count
      << " of " << p.min_history << " records; DL" << fmt(p.deadline_s) << "  CET"
      << fmt(p.cet_s) << "  PAT" << fmt(p.pat_s) << "  TAT" << fmt(p.tat_s) << "  TAFO"
      << fmt(p.tafo_s) << "  TMO" << fmt(p.tmo_s) << "  slack" << fmt(p.slack_s) << '\n';
}

bool print_route_statistics(HistoryStore& store, const RouteKey& route, std::ostream& out) {
  const auto s = store.route_statistics(route, MatchingRule{});
  if (!s) return false;
  char line[1024];
  std::snprintf(line, sizeof line,
                "%s -> %s: n=%zu  PAT %.2f s (sd %.2f, %.2f..%.2f)  TAT %.2f s (sd %.2f, "
                "%.2f..%.2f)  v %.3f m/s\n",
                printable(route.home.name).c_str(), printable(route.goal.name).c_str(), s->count,
                s->pat_s,
                s->pt_stddev_s, s->pt_min_s, s->pt_max_s, s->tat_s, s->tt_stddev_s, s->tt_min_s,
                s->tt_max_s, s->mean_velocity_mps);
  out << line;
  return true;
}

std::int64_t run_auxiliary_retention(HistoryStore& store, const AuxiliaryRetentionOptions& options,
                                     double now_s, std::ostream& out) {
  if (options.days && *options.days < 1) {
    throw std::invalid_argument("--auxiliary-days: must be >= 1");
  }
  if (options.max_per_trip && *options.max_per_trip < 1) {
    throw std::invalid_argument("--auxiliary-max-per-trip: must be >= 1");
  }
  AuxiliaryRetention r;
  if (options.days) r.cutoff_s = now_s - 86400.0 * *options.days;
  r.max_per_trip = options.max_per_trip;
  r.environments = options.environments;
  const std::int64_t removed = store.apply_auxiliary_retention(r);
  std::string scope = "every environment";
  if (!options.environments.empty()) {
    scope.clear();
    for (const std::string& e : options.environments) {
      scope += (scope.empty() ? "" : ", ") + printable(e);
    }
  }
  out << "auxiliary history of " << scope << ": "
      << (options.days ? "records of the last " + std::to_string(*options.days) + " days"
                       : std::string("records of any age"))
      << ", "
      << (options.max_per_trip ? "at most " + std::to_string(*options.max_per_trip) + " per trip"
                               : std::string("any number per trip"))
      << " kept; " << removed << " records removed\n";
  return removed;
}

}  // namespace punctual
