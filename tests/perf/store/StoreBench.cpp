// punctual-bench-store: fills a PostgreSQL database with N main-history and N auxiliary rows
// spread over R routes, then prints median (and p90/p99) latencies of the store's calls.
//
//   pg_virtualenv -v 15 -- build/bin/punctual-bench-store --rows 1000000
//
// By default it creates a database punctual_bench_<pid> through libpq's PG* variables and
// drops it afterwards (--keep leaves it for EXPLAIN, see schema/README.md).

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <libpq-fe.h>

#include <punctual/store/PgHistoryStore.hpp>

namespace {

using Clock = std::chrono::steady_clock;

struct Options {
  long long rows = 1000000;
  int routes = 1000;
  int environments = 10;
  int iterations = 300;
  bool keep = false;
};

// A plain libpq connection for the bulk load (the store has no bulk API on purpose).
class Connection {
 public:
  explicit Connection(const std::string& dbname) {
    const char* keys[] = {"dbname", nullptr};
    const char* values[] = {dbname.c_str(), nullptr};
    conn_ = PQconnectdbParams(keys, values, 0);
    if (PQstatus(conn_) != CONNECTION_OK) {
      const std::string message = PQerrorMessage(conn_);
      PQfinish(conn_);
      throw std::runtime_error("cannot connect to " + dbname + ": " + message);
    }
  }
  ~Connection() { PQfinish(conn_); }
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  void exec(const std::string& sql) { check(PQexec(conn_, sql.c_str()), sql); }
  void prepare(const char* name, const std::string& sql) {
    check(PQprepare(conn_, name, sql.c_str(), 0, nullptr), name);
  }
  std::string value(const std::string& sql) {
    PGresult* r = PQexec(conn_, sql.c_str());
    const bool ok = PQresultStatus(r) == PGRES_TUPLES_OK && PQntuples(r) == 1;
    const std::string v = ok ? PQgetvalue(r, 0, 0) : "";
    const std::string message = PQresultErrorMessage(r);
    PQclear(r);
    if (!ok) throw std::runtime_error(sql + ": " + message);
    return v;
  }
  void run(const char* name, const std::vector<std::string>& params) {
    std::vector<const char*> values;
    for (const std::string& p : params) values.push_back(p.c_str());
    check(PQexecPrepared(conn_, name, static_cast<int>(values.size()), values.data(), nullptr,
                         nullptr, 0),
          name);
  }

 private:
  void check(PGresult* r, const std::string& what) {
    const ExecStatusType status = PQresultStatus(r);
    const std::string message = PQresultErrorMessage(r);
    PQclear(r);
    if (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK) {
      throw std::runtime_error(what + ": " + message);
    }
  }

  PGconn* conn_ = nullptr;
};

punctual::RouteKey bench_route(const Options& o, int j) {
  punctual::RouteKey key;
  key.environment = "bench-" + std::to_string(j % o.environments);
  key.home = punctual::Station{"", punctual::Point{3.0 * j, 0.0}};
  key.goal = punctual::Station{"", punctual::Point{3.0 * j, 50.0}};
  key.obstacle_signature = "0123456789abcdef";
  return key;
}

struct Figures {
  std::string name;
  std::vector<double> micros;
};

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const auto index = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
  return v[index];
}

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

void fill(const Options& o, const std::string& dbname, punctual::PgHistoryStore& store) {
  const punctual::MatchingRule rule;
  for (int e = 0; e < o.environments; ++e) {
    store.put_environment(punctual::Environment{"bench-" + std::to_string(e),
                                                e % 2 == 0 ? "UTC" : "America/Sao_Paulo",
                                                2 * o.rows + 1000});
  }
  // One record of each kind per route through the store: it makes the routes and trips.
  for (int j = 0; j < o.routes; ++j) {
    const punctual::RouteKey key = bench_route(o, j);
    punctual::HistoryRecord h;
    h.task_id = "seed-" + std::to_string(j);
    h.route = key;
    h.partial_time_s = 50;
    h.total_time_s = 110;
    h.mean_velocity_mps = 0.8;
    h.started_at_s = 1.6e9;
    store.add_history(h, rule);
    punctual::AuxiliaryRecord a;
    a.task_id = h.task_id;
    a.environment = key.environment;
    a.home = key.home;
    a.goal = key.goal;
    a.started_at_s = 1.6e9;
    store.add_auxiliary(a, rule);
  }

  Connection db(dbname);
  // Deterministic values from the row number; started_at spread over about a year and a
  // half (37 s apart at 1M rows), round robin over routes and trips.
  db.prepare("fill_history", R"(
    WITH r AS (SELECT array_agg(id ORDER BY id) AS ids, array_agg(environment_id ORDER BY id) AS envs
               FROM routes)
    INSERT INTO history (task_id, environment_id, route_id, partial_time_s, total_time_s,
                         known_obstacle_count, mean_velocity_mps, known_obstacles, started_at)
    SELECT 'bulk-' || g, r.envs[1 + g % cardinality(r.ids)], r.ids[1 + g % cardinality(r.ids)],
           40 + (g * 7919 % 2000) / 100.0, 100 + (g * 104729 % 2000) / 100.0, 2,
           0.5 + (g % 100) / 100.0, '{1.5,2.5,3.5,4.5}',
           timestamptz '2022-01-01 00:00:00+00' + g * (interval '48000000 seconds' / $1::int8)
    FROM generate_series(1, $1::int8) AS g, r)");
  db.prepare("fill_auxiliary", R"(
    WITH t AS (SELECT array_agg(id ORDER BY id) AS ids, array_agg(environment_id ORDER BY id) AS envs
               FROM trips)
    INSERT INTO auxiliary (task_id, environment_id, trip_id, started_at, dif_obstacles, dif_time_s)
    SELECT 'bulk-' || g, t.envs[1 + g % cardinality(t.ids)], t.ids[1 + g % cardinality(t.ids)],
           timestamptz '2022-01-01 00:00:00+00' + g * (interval '48000000 seconds' / $1::int8),
           (g % 5) - 2, ((g * 7919) % 2000) / 100.0 - 10
    FROM generate_series(1, $1::int8) AS g, t)");

  const std::string rows = std::to_string(o.rows);
  auto start = Clock::now();
  db.run("fill_history", {rows});
  // The store keeps counts incrementally; a bulk load sets them once.
  db.exec(R"(UPDATE routes r SET record_count = c.n
             FROM (SELECT route_id, count(*) AS n FROM history GROUP BY route_id) c
             WHERE r.id = c.route_id)");
  db.exec(R"(UPDATE environments e SET record_count = c.n
             FROM (SELECT environment_id, count(*) AS n FROM history GROUP BY environment_id) c
             WHERE e.id = c.environment_id)");
  std::printf("filled %lld history rows in %.1f s\n", o.rows, seconds_since(start));
  start = Clock::now();
  db.run("fill_auxiliary", {rows});
  std::printf("filled %lld auxiliary rows in %.1f s\n", o.rows, seconds_since(start));
  start = Clock::now();
  db.exec("VACUUM ANALYZE");
  std::printf("vacuum analyze in %.1f s\n", seconds_since(start));
}

int run(const Options& o) {
  const std::string dbname = "punctual_bench_" + std::to_string(::getpid());
  {
    Connection admin("postgres");
    admin.exec("CREATE DATABASE " + dbname);
  }
  std::printf("database %s: %lld rows, %d routes, %d environments\n", dbname.c_str(), o.rows,
              o.routes, o.environments);
  int status = 0;
  try {
    punctual::PgStoreConfig config;
    config.conninfo = "dbname=" + dbname;
    config.application_name = "punctual-bench-store";
    punctual::PgHistoryStore store(config);
    fill(o, dbname, store);

    const punctual::MatchingRule rule;
    std::mt19937 gen(1);
    std::uniform_int_distribution<int> pick(0, o.routes - 1);
    punctual::AuxiliaryCriterion latest, all, window;
    latest.kind = punctual::CriterionKind::LatestN;
    latest.latest_n = 5;
    all.kind = punctual::CriterionKind::All;
    window.kind = punctual::CriterionKind::TimeWindow;
    window.window = punctual::TimeWindow{22 * 60, 6 * 60, 0b0011111, 0};  // nights, Mon-Fri

    std::vector<Figures> figures = {{"route_statistics", {}},
                                    {"route_records", {}},
                                    {"auxiliary_records latest_n=5", {}},
                                    {"auxiliary_records all", {}},
                                    {"auxiliary_records time_window", {}},
                                    {"add_history (below capacity)", {}},
                                    {"add_history (at capacity)", {}}};
    std::size_t returned[7] = {};
    long long next_task = 0;
    auto timed = [](Figures& f, const std::function<std::size_t()>& call) {
      const auto start = Clock::now();
      const std::size_t n = call();
      f.micros.push_back(std::chrono::duration<double, std::micro>(Clock::now() - start).count());
      return n;
    };
    auto add = [&](const punctual::RouteKey& key) {
      punctual::HistoryRecord h;
      h.task_id = "bench-add-" + std::to_string(next_task++);
      h.route = key;
      h.partial_time_s = 51;
      h.total_time_s = 111;
      h.mean_velocity_mps = 0.8;
      h.started_at_s = 1.7e9 + static_cast<double>(next_task);
      return static_cast<std::size_t>(store.add_history(h, rule));
    };
    for (int i = 0; i < o.iterations; ++i) {
      const punctual::RouteKey key = bench_route(o, pick(gen));
      returned[0] += timed(figures[0], [&] { return store.route_statistics(key, rule)->count; });
      returned[1] += timed(figures[1], [&] { return store.route_records(key, rule).size(); });
      returned[2] += timed(figures[2],
                           [&] { return store.auxiliary_records(key, rule, latest).size(); });
      returned[3] += timed(figures[3],
                           [&] { return store.auxiliary_records(key, rule, all).size(); });
      returned[4] += timed(figures[4],
                           [&] { return store.auxiliary_records(key, rule, window).size(); });
      returned[5] += timed(figures[5], [&] { return add(key); });
    }
    // Every environment exactly full: each insert now replaces the environment's oldest.
    for (int e = 0; e < o.environments; ++e) {
      const std::string id = "bench-" + std::to_string(e);
      store.put_environment(punctual::Environment{id, e % 2 == 0 ? "UTC" : "America/Sao_Paulo",
                                                  store.history_size(id)});
    }
    for (int i = 0; i < o.iterations; ++i) {
      const punctual::RouteKey key = bench_route(o, pick(gen));
      returned[6] += timed(figures[6], [&] { return add(key); });
    }

    const std::string fsync = Connection(dbname).value("SHOW fsync");
    std::printf("\nserver: %s, fsync %s, %d timed calls each\n",
                Connection(dbname).value("SHOW server_version").c_str(), fsync.c_str(),
                o.iterations);
    std::printf("%-32s %10s %10s %10s %12s\n", "call", "median us", "p90 us",
                "p99 us", "rows/call");
    for (std::size_t k = 0; k < figures.size(); ++k) {
      const Figures& f = figures[k];
      std::printf("%-32s %10.0f %10.0f %10.0f %12.1f\n", f.name.c_str(),
                  percentile(f.micros, 0.5), percentile(f.micros, 0.9),
                  percentile(f.micros, 0.99),
                  static_cast<double>(returned[k]) / static_cast<double>(f.micros.size()));
    }
    std::printf("history rows after the run: %lld\n",
                static_cast<long long>([&] {
                  std::int64_t total = 0;
                  for (int e = 0; e < o.environments; ++e) {
                    total += store.history_size("bench-" + std::to_string(e));
                  }
                  return total;
                }()));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "punctual-bench-store: %s\n", e.what());
    status = 1;
  }
  if (o.keep) {
    std::printf("kept database %s\n", dbname.c_str());
  } else {
    Connection admin("postgres");
    admin.exec("DROP DATABASE " + dbname + " WITH (FORCE)");
  }
  return status;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"Fills a PostgreSQL history and times the store's queries"};
  app.add_option("--rows", o.rows, "main-history rows (and as many auxiliary rows)")
      ->check(CLI::Range(1LL, 100000000LL));
  app.add_option("--routes", o.routes, "distinct routes (and trips)")->check(CLI::Range(1, 1000000));
  app.add_option("--environments", o.environments, "environments")->check(CLI::Range(1, 1000));
  app.add_option("--iterations", o.iterations, "timed calls per figure")
      ->check(CLI::Range(10, 1000000));
  app.add_flag("--keep", o.keep, "keep the database afterwards (for EXPLAIN)");
  CLI11_PARSE(app, argc, argv);
  try {
    return run(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "punctual-bench-store: %s\n", e.what());
    return 1;
  }
}
