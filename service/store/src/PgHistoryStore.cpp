#include <punctual/store/PgHistoryStore.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "Journal.hpp"
#include "Migrations.hpp"
#include "PgConnection.hpp"
#include "StoreText.hpp"
#include "StoreValidation.hpp"

namespace punctual {

using namespace store_detail;

namespace {

// The plausibility ceilings (core Plausibility.hpp) as SQL literals.
const std::string kSqlCeilingCoordinate = "1e8::float8";
const std::string kSqlCeilingTime = "1e9::float8";
const std::string kSqlCeilingSpeed = "1e4::float8";

// Main-history rows whose values are within the ceilings: every row the store writes. A
// row beyond them (written before the store checked them, or by hand) is left out of the
// statistics and the records, so that it can never overflow the aggregates (float8
// overflow is an error in PostgreSQL) and fail every later load of its route.
const std::string kHistoryInRange =
    "h.partial_time_s BETWEEN 0 AND " + kSqlCeilingTime + " AND h.total_time_s BETWEEN 0 AND " +
    kSqlCeilingTime + " AND h.mean_velocity_mps BETWEEN 0 AND " + kSqlCeilingSpeed;

// pg_advisory_xact_lock key that serialises migrations of one database ("punct" + 1).
constexpr std::int64_t kMigrationLockKey = 0x70756e637401;

// Station matching (Matching.hpp) in SQL: both named, the names decide; otherwise both
// need coordinates (a name-only station has NaN ones, and 'NaN' = 'NaN' holds in
// PostgreSQL) within the tolerance. A stored coordinate beyond the ceiling (a row written
// before the store checked them) never matches and is never squared: float8 arithmetic
// that overflows is an error in PostgreSQL (SQLSTATE 22003), which would fail every lookup
// of the environment. The query's own coordinates are within the ceiling (validated).
std::string station_match(const std::string& column, const std::string& name,
                          const std::string& x, const std::string& y,
                          const std::string& tolerance) {
  const std::string cx = column + "_x";
  const std::string cy = column + "_y";
  return "CASE WHEN " + name + "::text <> '' AND " + column + "_name <> '' THEN " + column +
         "_name = " + name + "::text\n"
         "           WHEN " + x + "::float8 = 'NaN'::float8 OR " + cx +
         " = 'NaN'::float8 THEN false\n"
         "           WHEN NOT (abs(" + cx + ") <= " + kSqlCeilingCoordinate + " AND abs(" + cy +
         ") <= " + kSqlCeilingCoordinate + ") THEN false\n"
         "           ELSE sqrt((" + cx + " - " + x + "::float8) * (" + cx + " - " + x +
         "::float8)\n"
         "                   + (" + cy + " - " + y + "::float8) * (" + cy + " - " + y +
         "::float8)) <= " + tolerance + "::float8 END";
}

// Route matching over the routes table `r`.
// $1 environment, $2 signature, $3..$5 home name/x/y, $6..$8 goal name/x/y, $9 tolerance.
const std::string kRouteMatch =
    "r.environment_id = $1::text AND r.obstacle_signature = $2::text\n  AND " +
    station_match("r.home", "$3", "$4", "$5", "$9") + "\n  AND " +
    station_match("r.goal", "$6", "$7", "$8", "$9");

// Auxiliary matching over the trips table `t`: environment, home and goal, no signature.
// $1 environment, $2..$4 home name/x/y, $5..$7 goal name/x/y, $8 tolerance.
const std::string kTripMatch = "t.environment_id = $1::text\n  AND " +
                               station_match("t.home", "$2", "$3", "$4", "$8") + "\n  AND " +
                               station_match("t.goal", "$5", "$6", "$7", "$8");

// The writes of one task's history, done in the server in one call each, so that the
// write-behind writer can pipeline many of them (PgConnection::pipeline). They are
// created in every session's pg_temp (from the same matching text as the lookups, so the
// two cannot drift apart), before the statements that call them are prepared.
std::vector<std::string> make_session_functions() {
  const std::string route_match =
      "r.environment_id = p_env AND r.obstacle_signature = p_sig\n  AND " +
      station_match("r.home", "p_hn", "p_hx", "p_hy", "p_tol") + "\n  AND " +
      station_match("r.goal", "p_gn", "p_gx", "p_gy", "p_tol");
  const std::string trip_match = "t.environment_id = p_env\n  AND " +
                                 station_match("t.home", "p_hn", "p_hx", "p_hy", "p_tol") +
                                 "\n  AND " +
                                 station_match("t.goal", "p_gn", "p_gx", "p_gy", "p_tol");
  return {
      // A main-history record: the route's capacity first (replacing its own oldest
      // record), then the environment's; with the scope "route" the environment's capacity
      // bounds each route instead. Returns the ids of the routes whose records changed (the
      // record's, and those the environment's capacity took a record from); null when a
      // record of this task is kept already.
      R"(CREATE FUNCTION pg_temp.punctual_add_history(p_task text, p_env text, p_sig text,
    p_hn text, p_hx float8, p_hy float8, p_gn text, p_gx float8, p_gy float8, p_tol float8,
    p_partial float8, p_total float8, p_count int8, p_vel float8, p_known float8[],
    p_started int8) RETURNS int8[] LANGUAGE plpgsql AS $f$
DECLARE
  v_env_capacity int8; v_scope text; v_route int8; v_capacity int8; v_count int8;
  v_removed int8 := 0; v_env_count int8; v_more int8; v_changed int8[];
BEGIN
  IF EXISTS (SELECT 1 FROM history WHERE task_id = p_task) THEN RETURN NULL; END IF;
  INSERT INTO environments (id) VALUES (p_env) ON CONFLICT (id) DO NOTHING;
  SELECT history_capacity, history_capacity_scope INTO v_env_capacity, v_scope
    FROM environments WHERE id = p_env FOR UPDATE;
  SELECT r.id INTO v_route FROM routes r WHERE )" + route_match + R"( ORDER BY r.id LIMIT 1;
  IF v_route IS NULL THEN
    INSERT INTO routes (environment_id, obstacle_signature, home_name, home_x, home_y,
        goal_name, goal_x, goal_y)
      VALUES (p_env, p_sig, p_hn, p_hx, p_hy, p_gn, p_gx, p_gy) RETURNING id INTO v_route;
  END IF;
  INSERT INTO history (task_id, environment_id, route_id, partial_time_s, total_time_s,
      known_obstacle_count, mean_velocity_mps, known_obstacles, started_at)
    VALUES (p_task, p_env, v_route, p_partial, p_total, p_count, p_vel, p_known,
            timestamptz 'epoch' + p_started * interval '1 microsecond')
    ON CONFLICT (task_id) DO NOTHING;
  IF NOT FOUND THEN RETURN NULL; END IF;
  v_changed := ARRAY[v_route];
  UPDATE routes SET record_count = record_count + 1 WHERE id = v_route
    RETURNING capacity, record_count INTO v_capacity, v_count;
  IF v_scope = 'route' THEN v_capacity := least(v_capacity, v_env_capacity); END IF;
  IF v_capacity IS NOT NULL AND v_count > v_capacity THEN
    WITH gone AS (
      DELETE FROM history WHERE seq IN (
        SELECT seq FROM history WHERE route_id = v_route ORDER BY seq
        LIMIT v_count - v_capacity)
      RETURNING 1)
    SELECT count(*) INTO v_removed FROM gone;
    UPDATE routes SET record_count = record_count - v_removed WHERE id = v_route;
  END IF;
  UPDATE environments SET record_count = record_count + 1 - v_removed WHERE id = p_env
    RETURNING history_capacity, record_count INTO v_env_capacity, v_env_count;
  IF v_scope = 'environment' AND v_env_count > v_env_capacity THEN
    WITH gone AS (
      DELETE FROM history WHERE seq IN (
        SELECT seq FROM history WHERE environment_id = p_env ORDER BY seq
        LIMIT v_env_count - v_env_capacity)
      RETURNING route_id),
    per_route AS (SELECT route_id, count(*) AS n FROM gone GROUP BY route_id),
    fixed AS (UPDATE routes r SET record_count = r.record_count - p.n FROM per_route p
              WHERE r.id = p.route_id RETURNING r.id, p.n)
    SELECT coalesce(sum(n), 0)::int8, v_changed || coalesce(array_agg(id), '{}')
      INTO v_more, v_changed FROM fixed;
    IF v_more > 0 THEN
      UPDATE environments SET record_count = record_count - v_more WHERE id = p_env;
    END IF;
  END IF;
  RETURN (SELECT array_agg(DISTINCT c ORDER BY c) FROM unnest(v_changed) AS c);
END $f$)",
      // An auxiliary record; the environment's lock keeps two writers from making the same
      // trip twice. False when a record of this task is kept already.
      R"(CREATE FUNCTION pg_temp.punctual_add_auxiliary(p_task text, p_env text,
    p_hn text, p_hx float8, p_hy float8, p_gn text, p_gx float8, p_gy float8, p_tol float8,
    p_started int8, p_dif_obstacles int8, p_dif_time float8)
    RETURNS boolean LANGUAGE plpgsql AS $f$
DECLARE
  v_trip int8;
BEGIN
  IF EXISTS (SELECT 1 FROM auxiliary WHERE task_id = p_task) THEN RETURN false; END IF;
  INSERT INTO environments (id) VALUES (p_env) ON CONFLICT (id) DO NOTHING;
  PERFORM 1 FROM environments WHERE id = p_env FOR UPDATE;
  SELECT t.id INTO v_trip FROM trips t WHERE )" + trip_match + R"( ORDER BY t.id LIMIT 1;
  IF v_trip IS NULL THEN
    INSERT INTO trips (environment_id, home_name, home_x, home_y, goal_name, goal_x, goal_y)
      VALUES (p_env, p_hn, p_hx, p_hy, p_gn, p_gx, p_gy) RETURNING id INTO v_trip;
  END IF;
  INSERT INTO auxiliary (task_id, environment_id, trip_id, started_at, dif_obstacles,
      dif_time_s)
    VALUES (p_task, p_env, v_trip, timestamptz 'epoch' + p_started * interval '1 microsecond',
            p_dif_obstacles, p_dif_time)
    ON CONFLICT (task_id) DO NOTHING;
  RETURN FOUND;
END $f$)",
      // A task's end with its records, atomically. A task whose start was lost is recorded
      // as it ends, with what the result knows (its id entering task_ids, as task_insert
      // does); a task finished already stays as it is (null). Returns the ids of the routes
      // whose main history changed (see punctual_add_history).
      R"(CREATE FUNCTION pg_temp.punctual_finish_task(p_task text, p_partial float8,
    p_total float8, p_fixed_out int8, p_fixed_ret int8, p_moving_out int8, p_moving_ret int8,
    p_vel float8, p_end text, p_correct boolean,
    p_env text, p_sig text, p_hn text, p_hx float8, p_hy float8, p_gn text, p_gx float8,
    p_gy float8, p_known float8[], p_deadline float8, p_started int8,
    h_task text, h_env text, h_sig text, h_hn text, h_hx float8, h_hy float8, h_gn text,
    h_gx float8, h_gy float8, h_partial float8, h_total float8, h_count int8, h_vel float8,
    h_known float8[], h_started int8,
    a_task text, a_env text, a_hn text, a_hx float8, a_hy float8, a_gn text, a_gx float8,
    a_gy float8, a_started int8, a_dif_obstacles int8, a_dif_time float8, p_tol float8)
    RETURNS int8[] LANGUAGE plpgsql AS $f$
DECLARE
  v_state text; v_recorded timestamptz; v_changed int8[];
BEGIN
  SELECT t.state, t.recorded_at INTO v_state, v_recorded FROM tasks t
    WHERE t.task_id = p_task
      AND t.recorded_at = (SELECT k.recorded_at FROM task_ids k WHERE k.task_id = p_task)
    FOR UPDATE;
  IF NOT FOUND THEN
    INSERT INTO environments (id) VALUES (p_env) ON CONFLICT (id) DO NOTHING;
    INSERT INTO task_ids AS k (task_id, recorded_at) VALUES (p_task, now())
      ON CONFLICT (task_id) DO UPDATE SET recorded_at = EXCLUDED.recorded_at
      RETURNING k.recorded_at INTO v_recorded;
    INSERT INTO tasks (task_id, robot_id, environment_id, home_name, home_x, home_y,
        goal_name, goal_x, goal_y, obstacle_signature, known_obstacles, deadline_s,
        started_at, state, snapshot, recorded_at)
      VALUES (p_task, '', p_env, p_hn, p_hx, p_hy, p_gn, p_gx, p_gy, p_sig, p_known,
              p_deadline, timestamptz 'epoch' + p_started * interval '1 microsecond',
              'started', NULL, v_recorded);
    v_state := 'started';
  END IF;
  IF v_state = 'finished' THEN RETURN NULL; END IF;
  UPDATE tasks SET state = 'finished', partial_time_s = p_partial, total_time_s = p_total,
      fixed_unknown_outbound = p_fixed_out, fixed_unknown_return = p_fixed_ret,
      moving_unknown_outbound = p_moving_out, moving_unknown_return = p_moving_ret,
      mean_velocity_mps = p_vel, end_reason = p_end, prediction_correct = p_correct
    WHERE task_id = p_task AND recorded_at = v_recorded;
  IF h_task IS NOT NULL THEN
    v_changed := pg_temp.punctual_add_history(h_task, h_env, h_sig, h_hn, h_hx, h_hy, h_gn,
        h_gx, h_gy, p_tol, h_partial, h_total, h_count, h_vel, h_known, h_started);
  END IF;
  IF a_task IS NOT NULL THEN
    PERFORM pg_temp.punctual_add_auxiliary(a_task, a_env, a_hn, a_hx, a_hy, a_gn, a_gx, a_gy,
        p_tol, a_started, a_dif_obstacles, a_dif_time);
  END IF;
  RETURN coalesce(v_changed, '{}');
END $f$)",
  };
}

const std::string kHistoryColumns = R"(h.task_id, r.environment_id, r.obstacle_signature,
  r.home_name, r.home_x, r.home_y, r.goal_name, r.goal_x, r.goal_y,
  h.partial_time_s, h.total_time_s, h.known_obstacle_count, h.mean_velocity_mps,
  h.known_obstacles, (extract(epoch FROM h.started_at) * 1000000)::int8)";

const std::string kAuxiliaryColumns = R"(a.task_id, t.environment_id,
  t.home_name, t.home_x, t.home_y, t.goal_name, t.goal_x, t.goal_y,
  (extract(epoch FROM a.started_at) * 1000000)::int8, a.dif_obstacles, a.dif_time_s)";

const std::string kTaskColumns = R"(task_id, robot_id, environment_id,
  home_name, home_x, home_y, goal_name, goal_x, goal_y, obstacle_signature, known_obstacles,
  deadline_s, (extract(epoch FROM started_at) * 1000000)::int8, state,
  goal_robot_id, cet_s, goal_fixed_unknown, goal_moving_unknown, goal_fixed_avoidance_s,
  goal_moving_avoidance_s, goal_mean_velocity_mps, prediction::text,
  partial_time_s, total_time_s, fixed_unknown_outbound, fixed_unknown_return,
  moving_unknown_outbound, moving_unknown_return, mean_velocity_mps, end_reason,
  prediction_correct, snapshot::text)";

// "$1, $2, ..., $n".
std::string placeholders(int n) {
  std::string text;
  for (int i = 1; i <= n; ++i) text += (i > 1 ? ", $" : "$") + std::to_string(i);
  return text;
}

// The partition of the task $1 (schema version 4): known from task_ids, so that a lookup by
// id reads one partition's primary key instead of every partition's.
const std::string kTaskPartition =
    "recorded_at = (SELECT k.recorded_at FROM task_ids k WHERE k.task_id = $1)";

std::vector<Statement> make_statements() {
  return {
      {"env_ensure", "INSERT INTO environments (id) VALUES ($1) ON CONFLICT (id) DO NOTHING"},
      {"env_lock", R"(SELECT history_capacity, record_count, history_capacity_scope
         FROM environments WHERE id = $1 FOR UPDATE)"},
      {"env_put", R"(INSERT INTO environments (id, time_zone, history_capacity,
           history_capacity_scope)
         VALUES ($1, $2, $3, $4)
         ON CONFLICT (id) DO UPDATE
           SET time_zone = EXCLUDED.time_zone, history_capacity = EXCLUDED.history_capacity,
               history_capacity_scope = EXCLUDED.history_capacity_scope
         RETURNING history_capacity, record_count, history_capacity_scope)"},
      {"env_get", R"(SELECT time_zone, history_capacity, history_capacity_scope
         FROM environments WHERE id = $1)"},
      {"env_size", "SELECT record_count FROM environments WHERE id = $1"},
      {"env_count_add", R"(UPDATE environments SET record_count = record_count + $2
         WHERE id = $1 RETURNING history_capacity, record_count, history_capacity_scope)"},
      // Routes of an environment holding more than $2 records (capacity scope "route").
      {"env_routes_over", R"(SELECT id, record_count FROM routes
         WHERE environment_id = $1 AND record_count > $2 ORDER BY id)"},
      {"env_summary", R"(SELECT tasks_started, tasks_finished, predictions, learning, judged,
         correct, abandoned FROM environments WHERE id = $1)"},

      {"route_find", "SELECT r.id FROM routes r WHERE " + kRouteMatch + " ORDER BY r.id LIMIT 1"},
      {"route_insert", R"(INSERT INTO routes (environment_id, obstacle_signature,
           home_name, home_x, home_y, goal_name, goal_x, goal_y)
         VALUES ($1, $2, $3, $4, $5, $6, $7, $8) RETURNING id)"},
      {"route_set_capacity",
       "UPDATE routes SET capacity = $2 WHERE id = $1 RETURNING record_count"},
      // Lookups run in two steps: the matching route (or trip) ids first, then the rows by
      // `= ANY(ids)`. The planner cannot estimate the distance test, but it estimates an id
      // array exactly, so the second step always walks the index (see schema/README.md).
      {"route_ids", "SELECT coalesce(array_agg(r.id ORDER BY r.id), '{}') FROM routes r WHERE " +
                        kRouteMatch},
      {"route_stats", R"(SELECT count(*), avg(partial_time_s), avg(total_time_s),
           coalesce(stddev_samp(partial_time_s), 0), coalesce(stddev_samp(total_time_s), 0),
           min(partial_time_s), max(partial_time_s), min(total_time_s), max(total_time_s),
           avg(mean_velocity_mps),
           coalesce(stddev_samp(total_time_s - partial_time_s), 0),
           coalesce(covar_samp(partial_time_s, total_time_s - partial_time_s), 0)
         FROM history h WHERE h.route_id = ANY($1::int8[]) AND )" + kHistoryInRange},
      {"route_records", "SELECT " + kHistoryColumns +
                            " FROM history h JOIN routes r ON r.id = h.route_id"
                            " WHERE h.route_id = ANY($1::int8[]) AND " + kHistoryInRange +
                            " ORDER BY h.seq"},

      // Capacity: delete the oldest $2 records and keep the route counts in step.
      {"route_trim", R"(WITH gone AS (
           DELETE FROM history WHERE seq IN (
             SELECT seq FROM history WHERE route_id = $1 ORDER BY seq LIMIT $2)
           RETURNING 1),
         n AS (SELECT count(*) AS n FROM gone),
         fixed AS (UPDATE routes SET record_count = record_count - n.n FROM n
                   WHERE id = $1 RETURNING n.n)
         SELECT coalesce((SELECT n FROM fixed), 0)::int8)"},
      // One row per route that lost records: how many.
      {"env_trim", R"(WITH gone AS (
           DELETE FROM history WHERE seq IN (
             SELECT seq FROM history WHERE environment_id = $1 ORDER BY seq LIMIT $2)
           RETURNING route_id),
         per_route AS (SELECT route_id, count(*) AS n FROM gone GROUP BY route_id)
         UPDATE routes r SET record_count = r.record_count - p.n FROM per_route p
           WHERE r.id = p.route_id
           RETURNING p.n::int8)"},

      {"env_routes", R"(SELECT obstacle_signature, home_name, home_x, home_y, goal_name,
           goal_x, goal_y, record_count FROM routes
           WHERE environment_id = $1 AND record_count > 0 ORDER BY id)"},

      {"trip_ids", "SELECT coalesce(array_agg(t.id ORDER BY t.id), '{}') FROM trips t WHERE " +
                       kTripMatch},
      // Latest N: per trip a backward walk of auxiliary_trip that stops after N rows.
      {"aux_latest", "SELECT " + kAuxiliaryColumns + R"(
         FROM unnest($1::int8[]) AS m(id)
         CROSS JOIN LATERAL (
           SELECT a.task_id, a.trip_id, a.started_at, a.dif_obstacles, a.dif_time_s
           FROM auxiliary a WHERE a.trip_id = m.id
           ORDER BY a.started_at DESC, a.task_id LIMIT $2) a
         JOIN trips t ON t.id = a.trip_id
         ORDER BY a.started_at DESC, a.task_id LIMIT $2)"},
      {"aux_all", "SELECT " + kAuxiliaryColumns +
                      " FROM auxiliary a JOIN trips t ON t.id = a.trip_id"
                      " WHERE a.trip_id = ANY($1::int8[]) ORDER BY a.started_at DESC, a.task_id"},
      // Time window in the environment's zone. $2/$3 start/end minute (start == end: the
      // whole day; start > end wraps midnight), $4 weekday mask (bit 0 = Monday), $5 month
      // mask (bit 0 = January); a mask of 0 accepts any.
      {"aux_window", "SELECT " + kAuxiliaryColumns + R"(
         FROM auxiliary a
         JOIN trips t ON t.id = a.trip_id
         JOIN environments e ON e.id = t.environment_id
         CROSS JOIN LATERAL (SELECT a.started_at AT TIME ZONE e.time_zone AS at) l
         CROSS JOIN LATERAL (
           SELECT (extract(hour FROM l.at) * 60 + extract(minute FROM l.at))::int AS minute,
                  extract(isodow FROM l.at)::int AS dow,
                  extract(month FROM l.at)::int AS month) f
         WHERE a.trip_id = ANY($1::int8[])
           AND ($2::int = $3::int
                OR ($2::int < $3::int AND f.minute >= $2::int AND f.minute < $3::int)
                OR ($2::int > $3::int AND (f.minute >= $2::int OR f.minute < $3::int)))
           AND ($4::int = 0 OR ($4::int & (1 << (f.dow - 1))) <> 0)
           AND ($5::int = 0 OR ($5::int & (1 << (f.month - 1))) <> 0)
         ORDER BY a.started_at DESC, a.task_id)"},

      // The task id enters task_ids first (the tasks table is partitioned by recorded_at
      // and cannot keep it unique itself): a known id inserts nothing, unless its row is
      // gone (deleted by hand without its id), which frees the id.
      {"task_insert", R"(WITH id AS (
           INSERT INTO task_ids AS k (task_id, recorded_at) VALUES ($1, now())
           ON CONFLICT (task_id) DO UPDATE SET recorded_at = EXCLUDED.recorded_at
             WHERE NOT EXISTS (SELECT 1 FROM tasks t
                               WHERE t.task_id = k.task_id AND t.recorded_at = k.recorded_at)
           RETURNING recorded_at)
         INSERT INTO tasks (task_id, robot_id, environment_id,
           home_name, home_x, home_y, goal_name, goal_x, goal_y, obstacle_signature,
           known_obstacles, deadline_s, started_at, state, snapshot, recorded_at)
         SELECT $1::text, $2::text, $3::text, $4::text, $5::float8, $6::float8, $7::text,
                $8::float8, $9::float8, $10::text, $11::float8[], $12::float8,
                timestamptz 'epoch' + $13::int8 * interval '1 microsecond', 'started',
                $14::jsonb, id.recorded_at
         FROM id RETURNING task_id)"},
      // A task by id: its partition through task_ids (pruned at execution).
      {"task_goal", R"(UPDATE tasks SET state = 'at_goal', goal_robot_id = $2, cet_s = $3,
           goal_fixed_unknown = $4, goal_moving_unknown = $5, goal_fixed_avoidance_s = $6,
           goal_moving_avoidance_s = $7, goal_mean_velocity_mps = $8, prediction_mode = $9,
           prediction = $10::jsonb
         WHERE task_id = $1 AND )" + kTaskPartition + R"( AND state = 'started'
         RETURNING task_id)"},
      // The session functions (make_session_functions).
      {"history_add", "SELECT pg_temp.punctual_add_history(" + placeholders(16) + ")"},
      {"aux_add", "SELECT pg_temp.punctual_add_auxiliary(" + placeholders(12) + ")"},
      {"task_finish_all", "SELECT pg_temp.punctual_finish_task(" + placeholders(48) + ")"},
      // The keys of routes by id (those a finish reports as changed).
      {"route_keys", R"(SELECT obstacle_signature, home_name, home_x, home_y, goal_name,
           goal_x, goal_y FROM routes WHERE id = ANY($1::int8[]) ORDER BY id)"},
      {"task_abandon", R"(UPDATE tasks SET state = 'abandoned'
         WHERE task_id = $1 AND )" + kTaskPartition + R"( AND state IN ('started', 'at_goal')
         RETURNING task_id)"},
      {"task_get", "SELECT " + kTaskColumns + " FROM tasks WHERE task_id = $1 AND " +
                       kTaskPartition},
      // The partition of the UTC day $1 days from today.
      {"task_partition",
       "SELECT punctual_tasks_partition((now() AT TIME ZONE 'UTC')::date + $1::int)"},
      {"task_retention", R"(SELECT partitions, tasks_removed, open_removed
         FROM punctual_tasks_retention(now() - $1::int * interval '1 day', $2::boolean))"},
      // $1 the cutoff in microseconds since the epoch or null, $2 max_per_trip or null, $3
      // the environments as a JSON array of strings or null (all).
      {"aux_retention", R"(SELECT punctual_auxiliary_retention(
           timestamptz 'epoch' + $1::int8 * interval '1 microsecond', $2::int,
           CASE WHEN $3::jsonb IS NULL THEN NULL
                ELSE ARRAY(SELECT jsonb_array_elements_text($3::jsonb)) END))"},
      {"task_open", "SELECT " + kTaskColumns +
                        " FROM tasks WHERE state IN ('started', 'at_goal')"
                        " ORDER BY started_at, seq"},
  };
}

// A name-only station's coordinates are stored and sent as NaN.
constexpr double kNoCoordinate = std::numeric_limits<double>::quiet_NaN();
double x_of(const Station& s) { return s.has_position ? s.position.x_m : kNoCoordinate; }
double y_of(const Station& s) { return s.has_position ? s.position.y_m : kNoCoordinate; }

PgParams route_params(const RouteKey& route, const MatchingRule& rule) {
  PgParams p;
  p.text(route.environment)
      .text(route.obstacle_signature)
      .text(route.home.name)
      .real(x_of(route.home))
      .real(y_of(route.home))
      .text(route.goal.name)
      .real(x_of(route.goal))
      .real(y_of(route.goal))
      .real(rule.tolerance_m);
  return p;
}

PgParams trip_params(const std::string& environment, const Station& home, const Station& goal,
                     const MatchingRule& rule) {
  PgParams p;
  p.text(environment)
      .text(home.name)
      .real(x_of(home))
      .real(y_of(home))
      .text(goal.name)
      .real(x_of(goal))
      .real(y_of(goal))
      .real(rule.tolerance_m);
  return p;
}

// A station as three parameters: name, x, y.
PgParams& station(PgParams& p, const Station& s) {
  return p.text(s.name).real(x_of(s)).real(y_of(s));
}

// Arguments of punctual_add_history; without the tolerance ($10) when `rule` is null
// (punctual_finish_task takes it once, at the end).
PgParams& history_arguments(PgParams& p, const HistoryRecord& r, const MatchingRule* rule) {
  p.text(r.task_id).text(r.route.environment).text(r.route.obstacle_signature);
  station(p, r.route.home);
  station(p, r.route.goal);
  if (rule) p.real(rule->tolerance_m);
  return p.real(r.partial_time_s)
      .real(r.total_time_s)
      .integer(r.known_obstacle_count)
      .real(r.mean_velocity_mps)
      .text(format_points(r.known_obstacles))
      .integer(to_micros(r.started_at_s));
}

// Arguments of punctual_add_auxiliary (without the tolerance, as above).
PgParams& auxiliary_arguments(PgParams& p, const AuxiliaryRecord& a, const MatchingRule* rule) {
  p.text(a.task_id).text(a.environment);
  station(p, a.home);
  station(p, a.goal);
  if (rule) p.real(rule->tolerance_m);
  return p.integer(to_micros(a.started_at_s)).integer(a.dif_obstacles).real(a.dif_time_s);
}

PgParams history_add_params(const HistoryRecord& record, const MatchingRule& rule) {
  PgParams p;
  history_arguments(p, record, &rule);
  return p;
}

PgParams auxiliary_add_params(const AuxiliaryRecord& record, const MatchingRule& rule) {
  PgParams p;
  auxiliary_arguments(p, record, &rule);
  return p;
}

PgParams task_insert_params(const TaskStarted& s, const std::optional<HistorySnapshot>& snapshot) {
  PgParams p;
  p.text(s.task_id).text(s.robot_id).text(s.route.environment);
  station(p, s.route.home);
  station(p, s.route.goal);
  p.text(s.route.obstacle_signature)
      .text(format_points(s.known_obstacles))
      .real(s.deadline_s)
      .integer(to_micros(s.started_at_s));
  if (snapshot) {
    p.text(snapshot_to_json(*snapshot));
  } else {
    p.null();
  }
  return p;
}

PgParams task_goal_params(const GoalReached& goal, const Prediction& prediction) {
  PgParams p;
  p.text(goal.task_id)
      .text(goal.robot_id)
      .real(goal.cet_s)
      .integer(goal.fixed_unknown_outbound)
      .integer(goal.moving_unknown_outbound)
      .real(goal.fixed_avoidance_outbound_s)
      .real(goal.moving_avoidance_outbound_s)
      .real(goal.mean_velocity_outbound_mps)
      .text(to_string(prediction.mode))
      .text(prediction_to_json(prediction));
  return p;
}

// Arguments of punctual_finish_task: the end, the start (for a task whose start was lost),
// the main record or 15 nulls, the auxiliary record or 11 nulls, the tolerance.
PgParams task_finish_params(const TaskResult& result, const Bookkeeping& booking,
                            const MatchingRule& rule) {
  PgParams p;
  p.text(result.task_id)
      .real(result.partial_time_s)
      .real(result.total_time_s)
      .integer(result.fixed_unknown_outbound)
      .integer(result.fixed_unknown_return)
      .integer(result.moving_unknown_outbound)
      .integer(result.moving_unknown_return)
      .real(result.mean_velocity_mps)
      .text(to_string(result.end))
      .optional_boolean(booking.prediction_correct);
  p.text(result.route.environment).text(result.route.obstacle_signature);
  station(p, result.route.home);
  station(p, result.route.goal);
  p.text(format_points(result.known_obstacles))
      .real(result.deadline_s)
      .integer(to_micros(result.started_at_s));
  if (booking.main_record) {
    history_arguments(p, *booking.main_record, nullptr);
  } else {
    for (int i = 0; i < 15; ++i) p.null();
  }
  if (booking.auxiliary_record) {
    auxiliary_arguments(p, *booking.auxiliary_record, nullptr);
  } else {
    for (int i = 0; i < 11; ++i) p.null();
  }
  return p.real(rule.tolerance_m);
}

Station read_station(const PgResult& r, int row, int column) {
  Station s;
  s.name = r.text(row, column);
  const double x = r.real(row, column + 1);
  const double y = r.real(row, column + 2);
  if (std::isnan(x) && std::isnan(y)) {
    s.has_position = false;
  } else {
    s.position = Point{x, y};
  }
  return s;
}

// A route's key from its columns obstacle_signature, home_name/x/y, goal_name/x/y.
RouteKey read_route_key(const std::string& environment, const PgResult& r, int row,
                        int column) {
  RouteKey key;
  key.environment = environment;
  key.obstacle_signature = r.text(row, column);
  key.home = read_station(r, row, column + 1);
  key.goal = read_station(r, row, column + 4);
  return key;
}

int read_int(const PgResult& r, int row, int column) {
  return static_cast<int>(r.integer(row, column));
}

HistoryRecord read_history(const PgResult& r, int row) {
  HistoryRecord h;
  h.task_id = r.text(row, 0);
  h.route.environment = r.text(row, 1);
  h.route.obstacle_signature = r.text(row, 2);
  h.route.home = read_station(r, row, 3);
  h.route.goal = read_station(r, row, 6);
  h.partial_time_s = r.real(row, 9);
  h.total_time_s = r.real(row, 10);
  h.known_obstacle_count = read_int(r, row, 11);
  h.mean_velocity_mps = r.real(row, 12);
  h.known_obstacles = parse_points(r.text(row, 13));
  h.started_at_s = from_micros(r.integer(row, 14));
  return h;
}

AuxiliaryRecord read_auxiliary(const PgResult& r, int row) {
  AuxiliaryRecord a;
  a.task_id = r.text(row, 0);
  a.environment = r.text(row, 1);
  a.home = read_station(r, row, 2);
  a.goal = read_station(r, row, 5);
  a.started_at_s = from_micros(r.integer(row, 8));
  a.dif_obstacles = read_int(r, row, 9);
  a.dif_time_s = r.real(row, 10);
  return a;
}

TaskRow read_task(const PgResult& r, int row) {
  TaskRow t;
  TaskStarted& s = t.started;
  s.task_id = r.text(row, 0);
  s.robot_id = r.text(row, 1);
  s.route.environment = r.text(row, 2);
  s.route.home = read_station(r, row, 3);
  s.route.goal = read_station(r, row, 6);
  s.route.obstacle_signature = r.text(row, 9);
  s.known_obstacles = parse_points(r.text(row, 10));
  s.deadline_s = r.real(row, 11);
  s.started_at_s = from_micros(r.integer(row, 12));
  t.state = parse_task_state(r.text(row, 13));
  if (!r.is_null(row, 15)) {
    GoalReached g;
    g.task_id = s.task_id;
    g.robot_id = r.text(row, 14);
    g.cet_s = r.real(row, 15);
    g.fixed_unknown_outbound = read_int(r, row, 16);
    g.moving_unknown_outbound = read_int(r, row, 17);
    g.fixed_avoidance_outbound_s = r.real(row, 18);
    g.moving_avoidance_outbound_s = r.real(row, 19);
    g.mean_velocity_outbound_mps = r.real(row, 20);
    t.goal = std::move(g);
  }
  if (!r.is_null(row, 21)) t.prediction = prediction_from_json(r.text(row, 21));
  if (!r.is_null(row, 31)) t.snapshot = snapshot_from_json(r.text(row, 31));
  if (!r.is_null(row, 29)) {
    TaskResult res;
    res.task_id = s.task_id;
    res.route = s.route;
    res.started_at_s = s.started_at_s;
    res.deadline_s = s.deadline_s;
    res.known_obstacles = s.known_obstacles;
    res.partial_time_s = r.real(row, 22);
    res.total_time_s = r.real(row, 23);
    res.fixed_unknown_outbound = read_int(r, row, 24);
    res.fixed_unknown_return = read_int(r, row, 25);
    res.moving_unknown_outbound = read_int(r, row, 26);
    res.moving_unknown_return = read_int(r, row, 27);
    res.mean_velocity_mps = r.real(row, 28);
    res.end = parse_end_reason(r.text(row, 29));
    t.result = std::move(res);
  }
  if (!r.is_null(row, 30)) t.prediction_correct = r.boolean(row, 30);
  return t;
}

// BEGIN on construction; ROLLBACK on destruction unless committed.
class Transaction {
 public:
  explicit Transaction(PgConnection& connection) : connection_(connection) {
    connection_.exec_sql("BEGIN", "BEGIN");
  }
  ~Transaction() {
    if (done_ || !connection_.ok()) return;
    try {
      connection_.exec_sql("ROLLBACK", "ROLLBACK");
    } catch (const StoreError&) {
      // The connection is going away; the server rolls back on its own.
    }
  }
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;

  void commit() {
    done_ = true;
    connection_.exec_sql("COMMIT", "COMMIT");
  }
  void rollback() {
    done_ = true;
    connection_.exec_sql("ROLLBACK", "ROLLBACK");
  }

 private:
  PgConnection& connection_;
  bool done_ = false;
};

}  // namespace

void validate_config(const PgStoreConfig& config) {
  if (config.connect_timeout_s < 1) {
    throw std::invalid_argument("store.connect_timeout_s must be >= 1");
  }
  if (config.application_name.empty()) {
    throw std::invalid_argument("store.application_name must not be empty");
  }
  // The syntax only, without connecting: what PQconnectdb would refuse before trying.
  char* error = nullptr;
  PQconninfoOption* options = PQconninfoParse(config.conninfo.c_str(), &error);
  if (options == nullptr) {
    std::string why = error != nullptr ? error : "out of memory";
    PQfreemem(error);
    while (!why.empty() && (why.back() == '\n' || why.back() == ' ')) why.pop_back();
    std::replace(why.begin(), why.end(), '\n', ' ');
    std::replace(why.begin(), why.end(), '"', '\'');
    throw std::invalid_argument("database.conninfo: not a libpq connection string: " + why);
  }
  PQconninfoFree(options);
}

class PgHistoryStore::Impl {
 public:
  explicit Impl(const PgStoreConfig& config)
      : connection_(config),
        statements_(make_statements()),
        session_functions_(make_session_functions()) {
    migrate();
    set_up_session();
  }

  // Runs `body` under the mutex. A broken connection is reset and its statements prepared
  // again, then `body` runs once more. A transaction cut by the break was rolled back by
  // the server; one whose COMMIT was sent but not answered may have committed, which the
  // retry meets as an existing task id (idempotent, reported as "already recorded").
  template <typename Body>
  decltype(auto) call(Body&& body) {
    std::lock_guard<std::mutex> lock(mutex_);
    try {
      if (!connection_.ok()) reconnect();
      try {
        return body();
      } catch (const ConnectionLost&) {
        reconnect();
      }
      return body();
    } catch (const StoreError&) {
      throw;
    } catch (const std::runtime_error& e) {
      throw StoreError(std::string("PostgreSQL: unexpected data: ") + e.what());
    }
  }

  std::uint64_t reconnects() const { return reconnects_.load(); }
  std::uint64_t statements() {
    std::lock_guard<std::mutex> lock(mutex_);
    return connection_.statements();
  }

  PgConnection& db() { return connection_; }

  // ---- pieces run inside a caller's transaction ----

  std::int64_t find_or_insert_route(const RouteKey& route, const MatchingRule& rule) {
    PgResult found = connection_.exec("route_find", route_params(route, rule));
    if (found.rows() > 0) return found.integer(0, 0);
    PgParams p;
    p.text(route.environment)
        .text(route.obstacle_signature)
        .text(route.home.name)
        .real(x_of(route.home))
        .real(y_of(route.home))
        .text(route.goal.name)
        .real(x_of(route.goal))
        .real(y_of(route.goal));
    return connection_.exec("route_insert", p).integer(0, 0);
  }

  // The ids (an int8[] literal) that a route_ids/trip_ids statement finds; nullopt for none.
  std::optional<std::string> ids(const char* statement, const PgParams& params) {
    PgResult r = connection_.exec(statement, params);
    const std::string found = r.text(0, 0);
    if (found == "{}") return std::nullopt;
    return found;
  }

  // The environment's capacity and its scope (what it bounds).
  struct EnvCapacity {
    std::int64_t capacity = 0;
    HistoryCapacityScope scope = HistoryCapacityScope::Environment;
  };

  // Creates the environment if needed and locks its row; returns its capacity settings.
  EnvCapacity ensure_and_lock_environment(const std::string& id) {
    connection_.exec("env_ensure", PgParams().text(id));
    PgResult r = connection_.exec("env_lock", PgParams().text(id));
    return EnvCapacity{r.integer(0, 0), parse_history_capacity_scope(r.text(0, 2))};
  }

  // Deletes the oldest records beyond the environment's capacity: of the environment as a
  // whole, or of each of its routes (scope "route"). `count` is its current record count.
  void trim_environment(const std::string& id, std::int64_t capacity, std::int64_t count,
                        HistoryCapacityScope scope) {
    std::int64_t removed = 0;
    if (scope == HistoryCapacityScope::Route) {
      PgResult over = connection_.exec("env_routes_over", PgParams().text(id).integer(capacity));
      for (int i = 0; i < over.rows(); ++i) {
        removed += connection_
                       .exec("route_trim", PgParams()
                                               .integer(over.integer(i, 0))
                                               .integer(over.integer(i, 1) - capacity))
                       .integer(0, 0);
      }
    } else if (count > capacity) {
      PgResult trimmed =
          connection_.exec("env_trim", PgParams().text(id).integer(count - capacity));
      for (int i = 0; i < trimmed.rows(); ++i) removed += trimmed.integer(i, 0);
    }
    if (removed > 0) connection_.exec("env_count_add", PgParams().text(id).integer(-removed));
  }

 private:
  // What a new session needs before its statements are prepared.
  void set_up_session() {
    for (const std::string& sql : session_functions_) {
      connection_.exec_sql(sql.c_str(), "creating the session's functions");
    }
    connection_.prepare(statements_);
  }

  void reconnect() {
    connection_.reset();
    set_up_session();
    ++reconnects_;
  }

  void migrate() {
    const std::vector<Migration>& migrations = embedded_migrations();
    const int known = migrations.empty() ? 0 : migrations.back().version;
    Transaction tx(connection_);
    connection_.exec_params("SELECT pg_advisory_xact_lock($1)",
                            PgParams().integer(kMigrationLockKey));
    int current = 0;
    if (connection_.exec_sql("SELECT to_regclass('schema_version') IS NOT NULL",
                             "reading the schema version")
            .boolean(0, 0)) {
      current = static_cast<int>(
          connection_.exec_sql("SELECT coalesce(max(version), 0) FROM schema_version",
                               "reading the schema version")
              .integer(0, 0));
    }
    if (current > known) {
      throw StoreError("PostgreSQL: the database schema is at version " +
                       std::to_string(current) + ", newer than version " +
                       std::to_string(known) +
                       " known to this binary; refusing to use it (upgrade punctual)");
    }
    for (const Migration& m : migrations) {
      if (m.version <= current) continue;
      connection_.exec_sql(m.sql, (std::string("migration ") + m.name).c_str());
      connection_.exec_params("INSERT INTO schema_version (version, name) VALUES ($1, $2)",
                              PgParams().integer(m.version).text(m.name));
    }
    tx.commit();
  }

  PgConnection connection_;
  std::vector<Statement> statements_;
  std::vector<std::string> session_functions_;
  std::mutex mutex_;
  std::atomic<std::uint64_t> reconnects_{0};
};

PgHistoryStore::PgHistoryStore(const PgStoreConfig& config) {
  validate_config(config);
  impl_ = std::make_unique<Impl>(config);
}

PgHistoryStore::~PgHistoryStore() = default;

int PgHistoryStore::known_schema_version() {
  const std::vector<Migration>& migrations = embedded_migrations();
  return migrations.empty() ? 0 : migrations.back().version;
}

std::uint64_t PgHistoryStore::reconnect_count() const { return impl_->reconnects(); }

std::uint64_t PgHistoryStore::statement_count() const { return impl_->statements(); }

void PgHistoryStore::put_environment(const Environment& environment) {
  validate_environment(environment);
  impl_->call([&] {
    Transaction tx(impl_->db());
    PgResult r = impl_->db().exec("env_put",
                                  PgParams()
                                      .text(environment.id)
                                      .text(environment.time_zone)
                                      .integer(environment.history_capacity)
                                      .text(to_string(environment.history_capacity_scope)));
    impl_->trim_environment(environment.id, r.integer(0, 0), r.integer(0, 1),
                            parse_history_capacity_scope(r.text(0, 2)));
    tx.commit();
  });
}

std::optional<Environment> PgHistoryStore::environment(const std::string& id) {
  require_id(id, "environment");
  return impl_->call([&]() -> std::optional<Environment> {
    PgResult r = impl_->db().exec("env_get", PgParams().text(id));
    if (r.rows() == 0) return std::nullopt;
    Environment e;
    e.id = id;
    e.time_zone = r.text(0, 0);
    e.history_capacity = r.integer(0, 1);
    e.history_capacity_scope = parse_history_capacity_scope(r.text(0, 2));
    return e;
  });
}

void PgHistoryStore::set_route_capacity(const RouteKey& route, const MatchingRule& rule,
                                        std::optional<std::int64_t> capacity) {
  validate_rule(rule);
  validate_route_key(route);
  validate_capacity(capacity);
  impl_->call([&] {
    PgConnection& db = impl_->db();
    Transaction tx(db);
    impl_->ensure_and_lock_environment(route.environment);
    const std::int64_t id = impl_->find_or_insert_route(route, rule);
    const std::int64_t count =
        db.exec("route_set_capacity", PgParams().integer(id).optional_integer(capacity))
            .integer(0, 0);
    if (capacity && count > *capacity) {
      const std::int64_t removed =
          db.exec("route_trim", PgParams().integer(id).integer(count - *capacity)).integer(0, 0);
      db.exec("env_count_add", PgParams().text(route.environment).integer(-removed));
    }
    tx.commit();
  });
}

std::optional<RouteStatistics> PgHistoryStore::route_statistics(const RouteKey& route,
                                                                const MatchingRule& rule) {
  validate_rule(rule);
  validate_route_key(route);
  return impl_->call([&]() -> std::optional<RouteStatistics> {
    const std::optional<std::string> routes = impl_->ids("route_ids", route_params(route, rule));
    if (!routes) return std::nullopt;
    PgResult r = impl_->db().exec("route_stats", PgParams().text(*routes));
    const std::int64_t count = r.integer(0, 0);
    if (count == 0) return std::nullopt;
    RouteStatistics s;
    s.count = static_cast<std::size_t>(count);
    s.pat_s = r.real(0, 1);
    s.tat_s = r.real(0, 2);
    s.pt_stddev_s = r.real(0, 3);
    s.tt_stddev_s = r.real(0, 4);
    s.pt_min_s = r.real(0, 5);
    s.pt_max_s = r.real(0, 6);
    s.tt_min_s = r.real(0, 7);
    s.tt_max_s = r.real(0, 8);
    s.mean_velocity_mps = r.real(0, 9);
    s.rt_stddev_s = r.real(0, 10);
    s.pt_rt_covariance_s2 = r.real(0, 11);
    return s;
  });
}

TaskRetention PgHistoryStore::apply_task_retention(int retention_days, bool detach,
                                                   int ahead_days) {
  if (retention_days < 1) throw std::invalid_argument("retention_days: must be >= 1");
  if (ahead_days < 0) throw std::invalid_argument("ahead_days: must be >= 0");
  return impl_->call([&] {
    PgConnection& db = impl_->db();
    TaskRetention done;
    Transaction tx(db);
    // Serialised with migrations and with other instances' retention: both make tables.
    db.exec_params("SELECT pg_advisory_xact_lock($1)", PgParams().integer(kMigrationLockKey));
    for (int day = 0; day <= ahead_days; ++day) {
      if (db.exec("task_partition", PgParams().integer(day)).boolean(0, 0)) ++done.partitions_made;
    }
    PgResult r = db.exec("task_retention", PgParams().integer(retention_days).boolean(detach));
    done.partitions_removed = static_cast<int>(r.integer(0, 0));
    done.tasks_removed = r.integer(0, 1);
    done.open_removed = r.integer(0, 2);
    tx.commit();
    return done;
  });
}

std::vector<HistoryRecord> PgHistoryStore::route_records(const RouteKey& route,
                                                         const MatchingRule& rule) {
  validate_rule(rule);
  validate_route_key(route);
  return impl_->call([&] {
    std::vector<HistoryRecord> records;
    const std::optional<std::string> routes = impl_->ids("route_ids", route_params(route, rule));
    if (!routes) return records;
    PgResult r = impl_->db().exec("route_records", PgParams().text(*routes));
    records.reserve(static_cast<std::size_t>(r.rows()));
    for (int i = 0; i < r.rows(); ++i) records.push_back(read_history(r, i));
    return records;
  });
}

std::int64_t PgHistoryStore::history_size(const std::string& environment) {
  require_id(environment, "environment");
  return impl_->call([&]() -> std::int64_t {
    PgResult r = impl_->db().exec("env_size", PgParams().text(environment));
    return r.rows() == 0 ? 0 : r.integer(0, 0);
  });
}

std::vector<RouteSummary> PgHistoryStore::routes(const std::string& environment) {
  require_id(environment, "environment");
  return impl_->call([&] {
    std::vector<RouteSummary> out;
    PgResult r = impl_->db().exec("env_routes", PgParams().text(environment));
    for (int i = 0; i < r.rows(); ++i) {
      RouteSummary s;
      s.route.environment = environment;
      s.route.obstacle_signature = r.text(i, 0);
      s.route.home = read_station(r, i, 1);
      s.route.goal = read_station(r, i, 4);
      s.records = r.integer(i, 7);
      out.push_back(std::move(s));
    }
    return out;
  });
}

std::vector<AuxiliaryRecord> PgHistoryStore::auxiliary_records(
    const RouteKey& route, const MatchingRule& rule, const AuxiliaryCriterion& criterion) {
  validate_rule(rule);
  validate_route_key(route);
  validate_criterion(criterion);
  if (criterion.kind == CriterionKind::None) return {};
  return impl_->call([&] {
    std::vector<AuxiliaryRecord> records;
    const std::optional<std::string> trips =
        impl_->ids("trip_ids", trip_params(route.environment, route.home, route.goal, rule));
    if (!trips) return records;
    PgParams p;
    p.text(*trips);
    const char* statement = "aux_all";
    if (criterion.kind == CriterionKind::LatestN) {
      statement = "aux_latest";
      p.integer(criterion.latest_n);
    } else if (criterion.kind == CriterionKind::TimeWindow) {
      statement = "aux_window";
      p.integer(criterion.window.start_minute)
          .integer(criterion.window.end_minute)
          .integer(criterion.window.weekday_mask)
          .integer(criterion.window.month_mask);
    }
    PgResult r = impl_->db().exec(statement, p);
    records.reserve(static_cast<std::size_t>(r.rows()));
    for (int i = 0; i < r.rows(); ++i) records.push_back(read_auxiliary(r, i));
    return records;
  });
}

bool PgHistoryStore::add_history(const HistoryRecord& record, const MatchingRule& rule) {
  validate_rule(rule);
  validate_history_record(record);
  return impl_->call([&] {
    return !impl_->db().exec("history_add", history_add_params(record, rule)).is_null(0, 0);
  });
}

bool PgHistoryStore::add_auxiliary(const AuxiliaryRecord& record, const MatchingRule& rule) {
  validate_rule(rule);
  validate_auxiliary_record(record);
  return impl_->call([&] {
    return impl_->db().exec("aux_add", auxiliary_add_params(record, rule)).boolean(0, 0);
  });
}

std::int64_t PgHistoryStore::apply_auxiliary_retention(const AuxiliaryRetention& retention) {
  validate_auxiliary_retention(retention);
  if (!retention.cutoff_s && !retention.max_per_trip) return 0;
  PgParams p;
  if (retention.cutoff_s) {
    p.integer(to_micros(*retention.cutoff_s));
  } else {
    p.null();
  }
  p.optional_integer(retention.max_per_trip);
  if (retention.environments.empty()) {
    p.null();
  } else {
    p.text(strings_to_json(retention.environments));
  }
  return impl_->call([&] { return impl_->db().exec("aux_retention", p).integer(0, 0); });
}

bool PgHistoryStore::start_task(const TaskStarted& started,
                                const std::optional<HistorySnapshot>& snapshot) {
  validate_started(started);
  if (snapshot) validate_snapshot(*snapshot);
  return impl_->call([&] {
    const std::vector<PgResult> results = impl_->db().pipeline(
        {{"env_ensure", PgParams().text(started.route.environment)},
         {"task_insert", task_insert_params(started, snapshot)}});
    return results[1].rows() == 1;
  });
}

bool PgHistoryStore::record_goal(const GoalReached& goal, const Prediction& prediction) {
  validate_goal(goal);
  validate_prediction(prediction);
  return impl_->call([&] {
    return impl_->db().exec("task_goal", task_goal_params(goal, prediction)).rows() == 1;
  });
}

bool PgHistoryStore::finish_task(const TaskResult& result, const Bookkeeping& booking,
                                 const MatchingRule& rule) {
  return finish_task_reporting(result, booking, rule).written;
}

FinishReport PgHistoryStore::finish_task_reporting(const TaskResult& result,
                                                   const Bookkeeping& booking,
                                                   const MatchingRule& rule) {
  validate_rule(rule);
  validate_booking(result, booking);
  return impl_->call([&] {
    FinishReport report;
    PgConnection& db = impl_->db();
    PgResult changed = db.exec("task_finish_all", task_finish_params(result, booking, rule));
    if (changed.is_null(0, 0)) return report;  // finished already
    report.written = true;
    const std::string ids = changed.text(0, 0);
    if (ids == "{}") return report;
    PgResult keys = db.exec("route_keys", PgParams().text(ids));
    for (int i = 0; i < keys.rows(); ++i) {
      report.changed_routes.push_back(read_route_key(result.route.environment, keys, i, 0));
    }
    return report;
  });
}

namespace {

using PipelineSteps = std::vector<std::pair<const char*, PgParams>>;

// The statements of one entry in a pipeline, after the checks its call makes; false for
// the settings, which are not pipelined. Throws std::invalid_argument when malformed.
bool pipeline_steps(const JournalEntry& e, PipelineSteps& steps) {
  switch (e.op) {
    case JournalOp::PutEnvironment:
    case JournalOp::SetRouteCapacity:
    case JournalOp::AuxiliaryRetention:
      return false;
    case JournalOp::AddHistory:
      validate_rule(e.rule);
      validate_history_record(e.history);
      steps.emplace_back("history_add", history_add_params(e.history, e.rule));
      return true;
    case JournalOp::AddAuxiliary:
      validate_rule(e.rule);
      validate_auxiliary_record(e.auxiliary);
      steps.emplace_back("aux_add", auxiliary_add_params(e.auxiliary, e.rule));
      return true;
    case JournalOp::StartTask:
      validate_started(e.started);
      if (e.snapshot) validate_snapshot(*e.snapshot);
      steps.emplace_back("env_ensure", PgParams().text(e.started.route.environment));
      steps.emplace_back("task_insert", task_insert_params(e.started, e.snapshot));
      return true;
    case JournalOp::RecordGoal:
      validate_goal(e.goal);
      validate_prediction(e.prediction);
      steps.emplace_back("task_goal", task_goal_params(e.goal, e.prediction));
      return true;
    case JournalOp::FinishTask:
      validate_rule(e.rule);
      validate_booking(e.result, e.booking);
      steps.emplace_back("task_finish_all", task_finish_params(e.result, e.booking, e.rule));
      return true;
    case JournalOp::AbandonTask:
      require_id(e.task_id, "task_id");
      steps.emplace_back("task_abandon", PgParams().text(e.task_id));
      return true;
  }
  return false;
}

}  // namespace

std::vector<BatchOutcome> PgHistoryStore::apply_batch(const std::vector<JournalEntry>& entries) {
  std::vector<BatchOutcome> outcomes;
  outcomes.reserve(entries.size());
  std::size_t at = 0;
  while (at < entries.size()) {
    // A run of pipelined entries (each checked as its own call would check it).
    PipelineSteps steps;
    std::vector<BatchOutcome> run;
    std::size_t end = at;
    for (; end < entries.size(); ++end) {
      try {
        if (!pipeline_steps(entries[end], steps)) break;
        run.emplace_back();
      } catch (const std::exception& e) {
        run.push_back({BatchOutcome::Kind::Refused, e.what()});
      }
    }
    if (end == at) {
      outcomes.push_back(apply_one(*this, entries[at++]));
      if (outcomes.back().kind == BatchOutcome::Kind::Unavailable) return outcomes;
      continue;
    }
    bool written = steps.empty();
    if (!written) {
      try {
        impl_->call([&] { impl_->db().pipeline(steps); });
        written = true;
      } catch (const StoreError&) {
        // Nothing of the run was committed: one by one, to find out how far it goes.
      }
    }
    if (!written) {
      for (std::size_t i = at; i < end; ++i) {
        outcomes.push_back(apply_one(*this, entries[i]));
        if (outcomes.back().kind == BatchOutcome::Kind::Unavailable) return outcomes;
      }
    } else {
      for (BatchOutcome& o : run) outcomes.push_back(std::move(o));
    }
    at = end;
  }
  return outcomes;
}

bool PgHistoryStore::abandon_task(const std::string& task_id) {
  require_id(task_id, "task_id");
  return impl_->call(
      [&] { return impl_->db().exec("task_abandon", PgParams().text(task_id)).rows() == 1; });
}

std::optional<TaskRow> PgHistoryStore::task(const std::string& task_id) {
  require_id(task_id, "task_id");
  return impl_->call([&]() -> std::optional<TaskRow> {
    PgResult r = impl_->db().exec("task_get", PgParams().text(task_id));
    if (r.rows() == 0) return std::nullopt;
    return read_task(r, 0);
  });
}

std::vector<TaskRow> PgHistoryStore::open_tasks() {
  return impl_->call([&] {
    PgResult r = impl_->db().exec("task_open", PgParams());
    std::vector<TaskRow> rows;
    rows.reserve(static_cast<std::size_t>(r.rows()));
    for (int i = 0; i < r.rows(); ++i) rows.push_back(read_task(r, i));
    return rows;
  });
}

EnvironmentSummary PgHistoryStore::summary(const std::string& environment) {
  require_id(environment, "environment");
  return impl_->call([&] {
    EnvironmentSummary s;
    s.environment = environment;
    PgResult r = impl_->db().exec("env_summary", PgParams().text(environment));
    if (r.rows() == 0) return s;
    s.tasks_started = static_cast<std::uint64_t>(r.integer(0, 0));
    s.tasks_finished = static_cast<std::uint64_t>(r.integer(0, 1));
    s.predictions = static_cast<std::uint64_t>(r.integer(0, 2));
    s.learning = static_cast<std::uint64_t>(r.integer(0, 3));
    s.judged = static_cast<std::uint64_t>(r.integer(0, 4));
    s.correct = static_cast<std::uint64_t>(r.integer(0, 5));
    s.abandoned = static_cast<std::uint64_t>(r.integer(0, 6));
    s.correct_rate = s.judged == 0 ? 0.0 : static_cast<double>(s.correct) /
                                               static_cast<double>(s.judged);
    return s;
  });
}

StoreImage PgHistoryStore::image(std::size_t recent_ended) {
  StoreImage image;
  std::vector<std::string> ids;
  impl_->call([&] {
    PgConnection& db = impl_->db();
    Transaction tx(db);  // one consistent view of every table
    ids.clear();
    image = StoreImage{};
    PgResult envs = db.exec_params("SELECT id FROM environments ORDER BY id", PgParams());
    for (int i = 0; i < envs.rows(); ++i) ids.emplace_back(envs.text(i, 0));
    PgResult caps = db.exec_params(
        R"(SELECT environment_id, obstacle_signature, home_name, home_x, home_y, goal_name,
                  goal_x, goal_y, capacity FROM routes WHERE capacity IS NOT NULL ORDER BY id)",
        PgParams());
    for (int i = 0; i < caps.rows(); ++i) {
      RouteKey key;
      key.environment = caps.text(i, 0);
      key.obstacle_signature = caps.text(i, 1);
      key.home = read_station(caps, i, 2);
      key.goal = read_station(caps, i, 5);
      image.route_capacities.emplace_back(key, caps.integer(i, 8));
    }
    PgResult history = db.exec_params(
        ("SELECT " + kHistoryColumns +
         " FROM history h JOIN routes r ON r.id = h.route_id ORDER BY h.seq")
            .c_str(),
        PgParams());
    for (int i = 0; i < history.rows(); ++i) image.history.push_back(read_history(history, i));
    PgResult aux = db.exec_params(
        ("SELECT " + kAuxiliaryColumns +
         " FROM auxiliary a JOIN trips t ON t.id = a.trip_id ORDER BY a.started_at, a.task_id")
            .c_str(),
        PgParams());
    for (int i = 0; i < aux.rows(); ++i) image.auxiliary.push_back(read_auxiliary(aux, i));
    PgResult ended = db.exec_params(
        ("SELECT " + kTaskColumns +
         " FROM tasks WHERE state IN ('finished', 'abandoned') ORDER BY seq DESC LIMIT $1")
            .c_str(),
        PgParams().integer(static_cast<std::int64_t>(recent_ended)));
    for (int i = ended.rows() - 1; i >= 0; --i) image.tasks.push_back(read_task(ended, i));
    PgResult open = db.exec("task_open", PgParams());
    for (int i = 0; i < open.rows(); ++i) image.tasks.push_back(read_task(open, i));
    tx.commit();
    return true;
  });
  for (const std::string& id : ids) {
    if (auto env = environment(id)) image.environments.push_back(*env);
    image.summaries.push_back(summary(id));
  }
  return image;
}

}  // namespace punctual
