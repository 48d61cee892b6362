// The retention of the auxiliary history (schema version 5) on PostgreSQL: a database of
// version 4 with auxiliary rows migrates keeping every row; punctual_auxiliary_retention
// then keeps each trip's latest K (as an independent window query ranks them) and the
// records since the cutoff, of the environments it is given, and nothing else changes.

#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <libpq-fe.h>

#include <punctual/store/PgHistoryStore.hpp>

#include "Migrations.hpp"
#include "PgTestSupport.hpp"

namespace punctual::test {
namespace {

void run_script(const TestDatabase& db, const std::string& sql) {
  PGconn* c = PQconnectdb(db.conninfo().c_str());
  ASSERT_EQ(PQstatus(c), CONNECTION_OK) << PQerrorMessage(c);
  PGresult* r = PQexec(c, sql.c_str());
  const ExecStatusType status = PQresultStatus(r);
  EXPECT_TRUE(status == PGRES_COMMAND_OK || status == PGRES_TUPLES_OK) << PQresultErrorMessage(r);
  PQclear(r);
  PQfinish(c);
}

const char* kAuxiliaryDump = R"(SELECT concat_ws('|', task_id, environment_id, trip_id,
  started_at, dif_obstacles, dif_time_s) FROM auxiliary ORDER BY task_id)";
const char* kOthersDump = R"(SELECT concat_ws('|', (SELECT count(*) FROM history),
  (SELECT count(*) FROM tasks), (SELECT count(*) FROM trips), (SELECT count(*) FROM routes),
  (SELECT string_agg(id || ':' || record_count, ',' ORDER BY id) FROM environments)))";

// The rows of `auxiliary` a retention with these bounds keeps, by a window query of its own.
std::string kept_query(const std::string& cutoff, const std::string& k,
                       const std::string& environments) {
  return "SELECT concat_ws('|', task_id, environment_id, trip_id, started_at, dif_obstacles, "
         "dif_time_s) FROM (SELECT a.*, row_number() OVER (PARTITION BY trip_id ORDER BY "
         "started_at DESC, task_id) AS rank FROM auxiliary a) r WHERE NOT (environment_id = "
         "ANY (" + environments + ") AND (started_at < " + cutoff + " OR rank > " + k +
         ")) ORDER BY task_id";
}

TEST(AuxiliaryRetention, MigrationFromVersionFourKeepsEveryRowAndTheRetentionKeepsTheLatest) {
  PUNCTUAL_NEED_PG(shared);
  TestDatabase db;
  for (const store_detail::Migration& m : store_detail::embedded_migrations()) {
    if (m.version > 4) break;
    run_script(db, std::string("BEGIN;\n") + m.sql + "\nINSERT INTO schema_version VALUES (" +
                       std::to_string(m.version) + ", '" + m.name + "');\nCOMMIT;");
  }
  // Three trips in two environments: 60 records a day apart with ties every 7th (trip 1),
  // 12 (trip 2), 40 in environment x (trip 3); a main history and tasks beside them.
  run_script(db, R"(
    INSERT INTO environments (id) VALUES ('w'), ('x');
    INSERT INTO trips (environment_id, home_name, home_x, home_y, goal_name, goal_x, goal_y)
      VALUES ('w', 'dock', 0, 0, 'shelf', 10, 0), ('w', 'dock', 0, 0, 'bay', 20, 0),
             ('x', 'dock', 0, 0, 'shelf', 10, 0);
    INSERT INTO auxiliary (task_id, environment_id, trip_id, started_at, dif_obstacles,
                           dif_time_s)
      SELECT 'a' || lpad(g::text, 3, '0'), 'w', 1,
             now() - (g - g % 7 / 6) * interval '1 day', g % 3 - 1, g * 0.5
      FROM generate_series(1, 60) g;
    INSERT INTO auxiliary (task_id, environment_id, trip_id, started_at, dif_obstacles,
                           dif_time_s)
      SELECT 'b' || lpad(g::text, 3, '0'), 'w', 2, now() - g * interval '2 days', 1, g
      FROM generate_series(1, 12) g;
    INSERT INTO auxiliary (task_id, environment_id, trip_id, started_at, dif_obstacles,
                           dif_time_s)
      SELECT 'c' || lpad(g::text, 3, '0'), 'x', 3, now() - g * interval '1 day', -1, -g
      FROM generate_series(1, 40) g;
    INSERT INTO routes (environment_id, obstacle_signature, home_name, home_x, home_y,
                        goal_name, goal_x, goal_y, record_count)
      VALUES ('w', 'sig', 'dock', 0, 0, 'shelf', 10, 0, 30);
    INSERT INTO history (task_id, environment_id, route_id, partial_time_s, total_time_s,
                         known_obstacle_count, mean_velocity_mps, known_obstacles, started_at)
      SELECT 'h' || g, 'w', 1, 40, 100, 0, 0.8, '{}', now() - g * interval '3 days'
      FROM generate_series(1, 30) g;
    UPDATE environments SET record_count = 30 WHERE id = 'w';
    INSERT INTO task_ids (task_id, recorded_at)
      SELECT 't' || g, now() - g * interval '1 day' FROM generate_series(1, 20) g;
    INSERT INTO tasks (task_id, robot_id, environment_id, home_name, home_x, home_y,
                       goal_name, goal_x, goal_y, obstacle_signature, known_obstacles,
                       deadline_s, started_at, state, recorded_at)
      SELECT 't' || g, 'r', 'w', 'dock', 0, 0, 'shelf', 10, 0, 'sig', '{}', 120,
             now() - g * interval '1 day', 'started', now() - g * interval '1 day'
      FROM generate_series(1, 20) g;
  )");
  const auto auxiliary_before = db.query(kAuxiliaryDump);
  const auto others_before = db.query(kOthersDump);
  ASSERT_EQ(auxiliary_before.size(), 112u);
  ASSERT_EQ(db.query("SELECT max(version) FROM schema_version"), std::vector<std::string>{"4"});

  PgStoreConfig config;
  config.conninfo = db.conninfo();
  PgHistoryStore store(config);
  EXPECT_EQ(db.query("SELECT max(version) FROM schema_version"), std::vector<std::string>{"5"});
  EXPECT_EQ(db.query(kAuxiliaryDump), auxiliary_before) << "the migration removes nothing";
  EXPECT_EQ(db.query(kOthersDump), others_before);

  // The latest 20 of each trip of w, as a window function over the whole table ranks them;
  // x is not given, so its 40 stay.
  const auto kept_20 = db.query(kept_query("'-infinity'", "20", "'{w}'"));
  AuxiliaryRetention cap;
  cap.max_per_trip = 20;
  cap.environments = {"w"};
  EXPECT_EQ(store.apply_auxiliary_retention(cap), 40);
  EXPECT_EQ(db.query(kAuxiliaryDump), kept_20);
  EXPECT_EQ(db.query("SELECT count(*) FROM auxiliary WHERE trip_id = 3"),
            std::vector<std::string>{"40"});

  // Then the last 10 days of every environment, with a cap of 8.
  const std::string cutoff_sql = "now() - interval '10 days'";
  const double cutoff_s = std::stod(db.query("SELECT extract(epoch FROM " + cutoff_sql + ")")[0]);
  const std::string cutoff_literal =
      "timestamptz 'epoch' + " + std::to_string(static_cast<long long>(cutoff_s * 1e6)) +
      " * interval '1 microsecond'";
  const auto kept_both = db.query(kept_query(cutoff_literal, "8", "'{w,x}'"));
  const std::size_t before = db.query(kAuxiliaryDump).size();
  AuxiliaryRetention both;
  both.cutoff_s = static_cast<double>(static_cast<long long>(cutoff_s * 1e6)) / 1e6;
  both.max_per_trip = 8;
  EXPECT_EQ(store.apply_auxiliary_retention(both),
            static_cast<std::int64_t>(before - kept_both.size()));
  EXPECT_EQ(db.query(kAuxiliaryDump), kept_both);
  EXPECT_EQ(db.query("SELECT count(*) FROM auxiliary WHERE started_at < " + cutoff_literal),
            std::vector<std::string>{"0"});
  EXPECT_EQ(db.query(kOthersDump), others_before) << "histories, trips and tasks untouched";
  EXPECT_EQ(store.apply_auxiliary_retention(both), 0);

  // The function refuses a cap below 1 by itself too.
  EXPECT_THROW(db.query("SELECT punctual_auxiliary_retention(NULL, 0)"), std::runtime_error);
  EXPECT_EQ(db.query("SELECT punctual_auxiliary_retention(NULL, NULL)"),
            std::vector<std::string>{"0"});
}

}  // namespace
}  // namespace punctual::test
