// The tasks table partitioned by day (schema version 4) and its retention, on PostgreSQL:
// a database of version 3 with data migrates keeping every row; the retention drops old
// partitions (or detaches them) and the default partition's old rows, keeps recent ones,
// and leaves the histories alone.

#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <libpq-fe.h>

#include <punctual/core/Outcome.hpp>
#include <punctual/store/PgHistoryStore.hpp>

#include "Migrations.hpp"
#include "PgTestSupport.hpp"
#include "StoreText.hpp"
#include "StoreTestData.hpp"

namespace punctual::test {
namespace {

// Runs a script of several statements on `db` (PQexec: the test connection's query() takes
// one statement).
void run_script(const TestDatabase& db, const std::string& sql) {
  PGconn* c = PQconnectdb(db.conninfo().c_str());
  ASSERT_EQ(PQstatus(c), CONNECTION_OK) << PQerrorMessage(c);
  PGresult* r = PQexec(c, sql.c_str());
  const ExecStatusType status = PQresultStatus(r);
  EXPECT_TRUE(status == PGRES_COMMAND_OK || status == PGRES_TUPLES_OK) << PQresultErrorMessage(r);
  PQclear(r);
  PQfinish(c);
}

PgHistoryStore open_store(const TestDatabase& db) {
  PgStoreConfig c;
  c.conninfo = db.conninfo();
  return PgHistoryStore(c);
}

// Every column of version 3's tasks table, one text line per row in task id order.
const char* kTaskDump = R"(SELECT concat_ws('|', task_id, seq, robot_id, environment_id,
  home_name, home_x, home_y, goal_name, goal_x, goal_y, obstacle_signature, known_obstacles,
  deadline_s, started_at, state, goal_robot_id, cet_s, goal_fixed_unknown,
  goal_moving_unknown, goal_fixed_avoidance_s, goal_moving_avoidance_s,
  goal_mean_velocity_mps, prediction_mode, prediction, partial_time_s, total_time_s,
  fixed_unknown_outbound, fixed_unknown_return, moving_unknown_outbound,
  moving_unknown_return, mean_velocity_mps, end_reason, prediction_correct, snapshot)
  FROM tasks ORDER BY task_id)";
const char* kHistoryDump = R"(SELECT concat_ws('|', h.seq, h.task_id, h.route_id,
  h.partial_time_s, h.total_time_s, h.started_at) FROM history h ORDER BY h.seq)";
const char* kAuxiliaryDump = R"(SELECT concat_ws('|', task_id, trip_id, started_at,
  dif_obstacles, dif_time_s) FROM auxiliary ORDER BY task_id)";
const char* kFigures = R"(SELECT concat_ws('|', id, tasks_started, tasks_finished,
  predictions, learning, judged, correct, abandoned, record_count) FROM environments
  ORDER BY id)";

TEST(TaskRetention, MigrationFromVersionThreeKeepsEveryRow) {
  PUNCTUAL_NEED_PG(shared);
  TestDatabase db;
  // The schema as version 3 left it.
  for (const store_detail::Migration& m : store_detail::embedded_migrations()) {
    if (m.version > 3) break;
    run_script(db, std::string("BEGIN;\n") + m.sql + "\nINSERT INTO schema_version VALUES (" +
                       std::to_string(m.version) + ", '" + m.name + "');\nCOMMIT;");
  }
  // 300 tasks in every state over the last 90 days, with their goal, prediction, result
  // and snapshot columns, and histories beside them.
  run_script(db, R"(
    INSERT INTO environments (id) VALUES ('w'), ('x');
    INSERT INTO routes (environment_id, obstacle_signature, home_name, home_x, home_y,
                        goal_name, goal_x, goal_y, record_count)
      VALUES ('w', 'sig', 'dock', 0, 0, 'shelf', 10, 0, 40);
    INSERT INTO history (task_id, environment_id, route_id, partial_time_s, total_time_s,
                         known_obstacle_count, mean_velocity_mps, known_obstacles, started_at)
      SELECT 'h' || g, 'w', 1, 40 + g % 5, 100 + g % 7, 0, 0.8, '{}',
             now() - g * interval '3 days' FROM generate_series(1, 40) g;
    UPDATE environments SET record_count = 40 WHERE id = 'w';
    INSERT INTO trips (environment_id, home_name, home_x, home_y, goal_name, goal_x, goal_y)
      VALUES ('w', 'dock', 0, 0, 'shelf', 10, 0);
    INSERT INTO auxiliary (task_id, environment_id, trip_id, started_at, dif_obstacles,
                           dif_time_s)
      SELECT 'a' || g, 'w', 1, now() - g * interval '5 days', g % 3 - 1, g * 0.5
      FROM generate_series(1, 20) g;
    INSERT INTO tasks (task_id, robot_id, environment_id, home_name, home_x, home_y,
                       goal_name, goal_x, goal_y, obstacle_signature, known_obstacles,
                       deadline_s, started_at, state)
      SELECT 't' || lpad(g::text, 3, '0'), 'robot-' || g % 7, CASE WHEN g % 4 = 0 THEN 'x' ELSE 'w' END,
             'dock', 0, 0, 'shelf', 10, 0, 'sig', '{1.5,2.5}', 120,
             now() - g * interval '7 hours', 'started'
      FROM generate_series(1, 300) g;
    UPDATE tasks SET state = 'at_goal', goal_robot_id = robot_id, cet_s = 41.5,
        goal_fixed_unknown = 1, goal_moving_unknown = 0, goal_fixed_avoidance_s = 3.5,
        goal_moving_avoidance_s = 0, goal_mean_velocity_mps = 0.75,
        prediction_mode = CASE WHEN seq % 3 = 0 THEN 'learning' ELSE 'prediction' END,
        prediction = '{}', snapshot = '{}'
      WHERE seq % 5 <> 0;
    UPDATE tasks SET state = 'finished', partial_time_s = 41.5, total_time_s = 101 + seq % 9,
        fixed_unknown_outbound = 1, fixed_unknown_return = 0, moving_unknown_outbound = 0,
        moving_unknown_return = 0, mean_velocity_mps = 0.8, end_reason = 'completed',
        prediction_correct = seq % 2 = 0
      WHERE seq % 5 IN (1, 2);
    UPDATE tasks SET state = 'abandoned' WHERE seq % 5 = 3;
  )");
  // The prediction and snapshot JSON as the store writes them, varied per row.
  Prediction p;
  p.mode = Mode::Prediction;
  p.verdict = Verdict::Meet;
  p.history_count = 12;
  p.min_history = 10;
  p.deadline_s = 120.0;
  p.cet_s = 41.5;
  p.pat_s = 40.25;
  p.tat_s = 100.5;
  p.slack_s = 3.75;
  HistorySnapshot snap;
  RouteStatistics stats;
  stats.count = 12;
  stats.pat_s = 40.25;
  stats.tat_s = 100.5;
  snap.statistics = stats;
  db.query(R"(UPDATE tasks SET prediction = jsonb_set($1::jsonb, '{slack_s}', to_jsonb(seq * 0.25)),
                snapshot = $2::jsonb WHERE prediction IS NOT NULL)",
           {store_detail::prediction_to_json(p), store_detail::snapshot_to_json(snap)});
  const auto tasks_before = db.query(kTaskDump);
  const auto history_before = db.query(kHistoryDump);
  const auto auxiliary_before = db.query(kAuxiliaryDump);
  const auto figures_before = db.query(kFigures);
  ASSERT_EQ(tasks_before.size(), 300u);
  ASSERT_EQ(db.query("SELECT max(version) FROM schema_version"), std::vector<std::string>{"3"});

  PgHistoryStore store = open_store(db);
  EXPECT_EQ(db.query("SELECT max(version) FROM schema_version"),
            std::vector<std::string>{std::to_string(PgHistoryStore::known_schema_version())});
  EXPECT_EQ(db.query("SELECT relkind::text FROM pg_class WHERE relname = 'tasks'"),
            std::vector<std::string>{"p"});
  EXPECT_EQ(db.query(kTaskDump), tasks_before);
  EXPECT_EQ(db.query(kHistoryDump), history_before);
  EXPECT_EQ(db.query(kAuxiliaryDump), auxiliary_before);
  EXPECT_EQ(db.query(kFigures), figures_before);  // not counted twice by the copy
  EXPECT_EQ(db.query("SELECT count(*) FROM task_ids"), std::vector<std::string>{"300"});

  // The store reads the migrated rows and keeps task ids unique and starts idempotent.
  const std::optional<TaskRow> open = store.task("t005");
  ASSERT_TRUE(open.has_value());
  EXPECT_EQ(open->state, TaskState::Started);
  EXPECT_EQ(open->started.robot_id, "robot-5");
  EXPECT_EQ(store.open_tasks().size(),
            static_cast<std::size_t>(std::stoi(db.query(
                "SELECT count(*) FROM tasks WHERE state IN ('started', 'at_goal')")[0])));
  TaskStarted again = started("t005", route("w", named("dock", 0, 0), named("shelf", 10, 0), "sig"),
                              1.7e9);
  EXPECT_FALSE(store.start_task(again));
  EXPECT_EQ(db.query("SELECT count(*) FROM tasks WHERE task_id = 't005'"),
            std::vector<std::string>{"1"});
  EXPECT_FALSE(store.abandon_task("t003"));  // abandoned already
  EXPECT_TRUE(store.abandon_task("t005"));
  TaskStarted fresh = again;
  fresh.task_id = "after-migration";
  ASSERT_TRUE(store.start_task(fresh));
  EXPECT_GT(std::stol(db.query("SELECT seq FROM tasks WHERE task_id = 'after-migration'")[0]),
            300);
  const TaskResult result = result_of(fresh, 40, 100);
  EXPECT_TRUE(store.finish_task(result, book_outcome(result, std::nullopt), MatchingRule{}));
  EXPECT_FALSE(store.finish_task(result, book_outcome(result, std::nullopt), MatchingRule{}));
  EXPECT_EQ(store.task("after-migration")->state, TaskState::Finished);
  const EnvironmentSummary w = store.summary("w");
  EXPECT_EQ(w.tasks_started, 226u);  // 225 migrated + 1
}

// Tasks recorded at `days_ago` (a test-side backdating of recorded_at).
void backdate(TestDatabase& db, const std::string& task_id, int days_ago) {
  const std::string at = "now() - interval '" + std::to_string(days_ago) + " days'";
  db.query("UPDATE task_ids SET recorded_at = " + at + " WHERE task_id = $1", {task_id});
  db.query(R"(UPDATE tasks t SET recorded_at = k.recorded_at FROM task_ids k
              WHERE k.task_id = t.task_id AND t.task_id = $1)",
           {task_id});
}

TEST(TaskRetention, DropsOldPartitionsKeepsRecentOnesAndLeavesTheHistories) {
  PUNCTUAL_NEED_PG(shared);
  TestDatabase db;
  PgHistoryStore store = open_store(db);
  const MatchingRule rule;
  const RouteKey r = route("w", named("dock", 0, 0), named("shelf", 10, 0));
  // Daily partitions for the last 40 days (a service that ran its retention daily).
  db.query(R"(SELECT count(*) FROM generate_series(1, 40) d,
              LATERAL punctual_tasks_partition((now() AT TIME ZONE 'UTC')::date - d))");
  // Tasks of 45 days ago (before the partitions: in the default partition), 35 days ago
  // (a partition past the retention) and 5 days ago and today (kept). Finished ones bring
  // main-history records; one of 35 days ago never ended.
  struct Planted {
    std::string id;
    int days_ago;
    bool finish;
  };
  const std::vector<Planted> planted = {
      {"d45-a", 45, true}, {"d45-b", 45, true}, {"d35-a", 35, true}, {"d35-b", 35, true},
      {"d35-open", 35, false}, {"d5-a", 5, true}, {"d5-open", 5, false}, {"d0-a", 0, true}};
  double at_s = 1.7e9;
  for (const Planted& p : planted) {
    const TaskStarted st = started(p.id, r, at_s += 100.0);
    ASSERT_TRUE(store.start_task(st));
    if (p.finish) {
      const TaskResult res = result_of(st, 40, 100);
      ASSERT_TRUE(store.finish_task(res, book_outcome(res, std::nullopt), rule));
    }
    if (p.days_ago > 0) backdate(db, p.id, p.days_ago);
  }
  EXPECT_EQ(db.query("SELECT tableoid::regclass::text FROM tasks WHERE task_id = 'd45-a'"),
            std::vector<std::string>{"tasks_default"});
  const auto history_before = db.query(kHistoryDump);
  ASSERT_EQ(history_before.size(), 6u);
  const auto figures_before = db.query(kFigures);

  const TaskRetention done = store.apply_task_retention(30);
  // Partitions of 31..40 days ago are wholly before the cutoff; that of 30 days ago is not.
  EXPECT_EQ(done.partitions_removed, 10);
  EXPECT_EQ(done.tasks_removed, 5);  // d45-a, d45-b (default), d35-a, d35-b, d35-open
  EXPECT_EQ(done.open_removed, 1);
  EXPECT_GE(done.partitions_made, 2);  // tomorrow and the day after (today's may exist)
  for (const char* gone : {"d45-a", "d45-b", "d35-a", "d35-b", "d35-open"}) {
    EXPECT_FALSE(store.task(gone).has_value()) << gone;
  }
  for (const char* kept : {"d5-a", "d5-open", "d0-a"}) {
    EXPECT_TRUE(store.task(kept).has_value()) << kept;
  }
  EXPECT_EQ(db.query("SELECT count(*) FROM tasks"), std::vector<std::string>{"3"});
  EXPECT_EQ(db.query("SELECT count(*) FROM task_ids"), std::vector<std::string>{"3"});
  EXPECT_EQ(db.query(R"(SELECT count(*) FROM pg_inherits WHERE inhparent = 'tasks'::regclass
                        AND inhrelid::regclass::text <> 'tasks_default')"),
            std::vector<std::string>{std::to_string(40 - 10 + done.partitions_made)});
  // The histories the predictions come from, and the running figures, are untouched.
  EXPECT_EQ(db.query(kHistoryDump), history_before);
  EXPECT_EQ(db.query(kFigures), figures_before);
  EXPECT_EQ(store.route_statistics(r, rule)->count, 6u);
  // The open task of 5 days ago still finishes normally.
  const TaskResult late = result_of(started("d5-open", r, 1.7e9 + 700.0), 40, 100);
  EXPECT_TRUE(store.finish_task(late, book_outcome(late, std::nullopt), rule));
  EXPECT_EQ(store.task("d5-open")->state, TaskState::Finished);

  // Again: nothing more to remove.
  const TaskRetention twice = store.apply_task_retention(30);
  EXPECT_EQ(twice.partitions_removed, 0);
  EXPECT_EQ(twice.tasks_removed, 0);
  EXPECT_EQ(twice.partitions_made, 0);

  // Archiving: a partition past a shorter retention is detached, its rows kept in it.
  const TaskRetention archived = store.apply_task_retention(3, /*detach=*/true);
  EXPECT_EQ(archived.tasks_removed, 2);  // d5-a, d5-open
  EXPECT_FALSE(store.task("d5-a").has_value());
  const std::string day = db.query(
      "SELECT to_char((now() AT TIME ZONE 'UTC')::date - 5, 'YYYYMMDD')")[0];
  EXPECT_EQ(db.query("SELECT count(*) FROM tasks_" + day), std::vector<std::string>{"2"});
  EXPECT_TRUE(store.task("d0-a").has_value());

  EXPECT_THROW(store.apply_task_retention(0), std::invalid_argument);
}

}  // namespace
}  // namespace punctual::test
