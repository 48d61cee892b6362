-- EXPLAIN (ANALYZE, BUFFERS) of the store's hot statements on a database filled by
-- punctual-bench-store --keep. The statement texts are those of PgHistoryStore.cpp
-- (route_ids, route_stats, route_find, trip_ids, aux_latest, aux_window); each is executed
-- six times first, so that the plan shown is the one the server settles on for a prepared
-- statement (custom plans first, then possibly a generic one).
--   psql -d punctual_bench_<pid> -f tests/perf/store/explain.sql
\pset pager off

PREPARE route_ids(text, text, text, float8, float8, text, float8, float8, float8) AS
SELECT coalesce(array_agg(r.id ORDER BY r.id), '{}') AS route_ids FROM routes r WHERE
  r.environment_id = $1::text AND r.obstacle_signature = $2::text
  AND CASE WHEN $3::text <> '' AND r.home_name <> '' THEN r.home_name = $3::text
           WHEN $4::float8 = 'NaN'::float8 OR r.home_x = 'NaN'::float8 THEN false
           ELSE sqrt((r.home_x - $4::float8) * (r.home_x - $4::float8)
                   + (r.home_y - $5::float8) * (r.home_y - $5::float8)) <= $9::float8 END
  AND CASE WHEN $6::text <> '' AND r.goal_name <> '' THEN r.goal_name = $6::text
           WHEN $7::float8 = 'NaN'::float8 OR r.goal_x = 'NaN'::float8 THEN false
           ELSE sqrt((r.goal_x - $7::float8) * (r.goal_x - $7::float8)
                   + (r.goal_y - $8::float8) * (r.goal_y - $8::float8)) <= $9::float8 END;

PREPARE route_find(text, text, text, float8, float8, text, float8, float8, float8) AS
SELECT r.id FROM routes r WHERE
  r.environment_id = $1::text AND r.obstacle_signature = $2::text
  AND CASE WHEN $3::text <> '' AND r.home_name <> '' THEN r.home_name = $3::text
           WHEN $4::float8 = 'NaN'::float8 OR r.home_x = 'NaN'::float8 THEN false
           ELSE sqrt((r.home_x - $4::float8) * (r.home_x - $4::float8)
                   + (r.home_y - $5::float8) * (r.home_y - $5::float8)) <= $9::float8 END
  AND CASE WHEN $6::text <> '' AND r.goal_name <> '' THEN r.goal_name = $6::text
           WHEN $7::float8 = 'NaN'::float8 OR r.goal_x = 'NaN'::float8 THEN false
           ELSE sqrt((r.goal_x - $7::float8) * (r.goal_x - $7::float8)
                   + (r.goal_y - $8::float8) * (r.goal_y - $8::float8)) <= $9::float8 END
ORDER BY r.id LIMIT 1;

PREPARE route_stats(text) AS
SELECT count(*), avg(partial_time_s), avg(total_time_s),
       coalesce(stddev_samp(partial_time_s), 0), coalesce(stddev_samp(total_time_s), 0),
       min(partial_time_s), max(partial_time_s), min(total_time_s), max(total_time_s),
       avg(mean_velocity_mps)
FROM history h WHERE h.route_id = ANY($1::int8[]);

PREPARE trip_ids(text, text, float8, float8, text, float8, float8, float8) AS
SELECT coalesce(array_agg(t.id ORDER BY t.id), '{}') AS trip_ids FROM trips t WHERE
  t.environment_id = $1::text
  AND CASE WHEN $2::text <> '' AND t.home_name <> '' THEN t.home_name = $2::text
           WHEN $3::float8 = 'NaN'::float8 OR t.home_x = 'NaN'::float8 THEN false
           ELSE sqrt((t.home_x - $3::float8) * (t.home_x - $3::float8)
                   + (t.home_y - $4::float8) * (t.home_y - $4::float8)) <= $8::float8 END
  AND CASE WHEN $5::text <> '' AND t.goal_name <> '' THEN t.goal_name = $5::text
           WHEN $6::float8 = 'NaN'::float8 OR t.goal_x = 'NaN'::float8 THEN false
           ELSE sqrt((t.goal_x - $6::float8) * (t.goal_x - $6::float8)
                   + (t.goal_y - $7::float8) * (t.goal_y - $7::float8)) <= $8::float8 END;

PREPARE aux_latest(text, int8) AS
SELECT a.task_id, t.environment_id, t.home_name, t.home_x, t.home_y, t.goal_name, t.goal_x,
       t.goal_y, (extract(epoch FROM a.started_at) * 1000000)::int8, a.dif_obstacles,
       a.dif_time_s
FROM unnest($1::int8[]) AS m(id)
CROSS JOIN LATERAL (
  SELECT a.task_id, a.trip_id, a.started_at, a.dif_obstacles, a.dif_time_s
  FROM auxiliary a WHERE a.trip_id = m.id
  ORDER BY a.started_at DESC, a.task_id LIMIT $2) a
JOIN trips t ON t.id = a.trip_id
ORDER BY a.started_at DESC, a.task_id LIMIT $2;

PREPARE aux_window(text, int, int, int, int) AS
SELECT a.task_id, t.environment_id, t.home_name, t.home_x, t.home_y, t.goal_name, t.goal_x,
       t.goal_y, (extract(epoch FROM a.started_at) * 1000000)::int8, a.dif_obstacles,
       a.dif_time_s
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
ORDER BY a.started_at DESC, a.task_id;

-- The bench route with id 138: environment bench-7 (America/Sao_Paulo), home (411, 0), goal (411, 50).
SELECT count(*) AS history_rows FROM history;
SELECT count(*) AS auxiliary_rows FROM auxiliary;
\o /dev/null
EXECUTE route_ids('bench-7', '0123456789abcdef', '', 411, 0, '', 411, 50, 0.25);
EXECUTE route_ids('bench-7', '0123456789abcdef', '', 411, 0, '', 411, 50, 0.25);
EXECUTE route_ids('bench-7', '0123456789abcdef', '', 411, 0, '', 411, 50, 0.25);
EXECUTE route_ids('bench-7', '0123456789abcdef', '', 411, 0, '', 411, 50, 0.25);
EXECUTE route_ids('bench-7', '0123456789abcdef', '', 411, 0, '', 411, 50, 0.25);
EXECUTE route_find('bench-7', '0123456789abcdef', '', 411, 0, '', 411, 50, 0.25);
EXECUTE route_find('bench-7', '0123456789abcdef', '', 411, 0, '', 411, 50, 0.25);
EXECUTE route_find('bench-7', '0123456789abcdef', '', 411, 0, '', 411, 50, 0.25);
EXECUTE route_find('bench-7', '0123456789abcdef', '', 411, 0, '', 411, 50, 0.25);
EXECUTE route_find('bench-7', '0123456789abcdef', '', 411, 0, '', 411, 50, 0.25);
EXECUTE trip_ids('bench-7', '', 411, 0, '', 411, 50, 0.25);
EXECUTE trip_ids('bench-7', '', 411, 0, '', 411, 50, 0.25);
EXECUTE trip_ids('bench-7', '', 411, 0, '', 411, 50, 0.25);
EXECUTE trip_ids('bench-7', '', 411, 0, '', 411, 50, 0.25);
EXECUTE trip_ids('bench-7', '', 411, 0, '', 411, 50, 0.25);
\o
EXECUTE route_ids('bench-7', '0123456789abcdef', '', 411, 0, '', 411, 50, 0.25) \gset
EXECUTE trip_ids('bench-7', '', 411, 0, '', 411, 50, 0.25) \gset
\o /dev/null
EXECUTE route_stats(:'route_ids');
EXECUTE route_stats(:'route_ids');
EXECUTE route_stats(:'route_ids');
EXECUTE route_stats(:'route_ids');
EXECUTE route_stats(:'route_ids');
EXECUTE route_stats(:'route_ids');
EXECUTE aux_latest(:'trip_ids', 5);
EXECUTE aux_latest(:'trip_ids', 5);
EXECUTE aux_latest(:'trip_ids', 5);
EXECUTE aux_latest(:'trip_ids', 5);
EXECUTE aux_latest(:'trip_ids', 5);
EXECUTE aux_latest(:'trip_ids', 5);
EXECUTE aux_window(:'trip_ids', 1320, 360, 31, 0);
EXECUTE aux_window(:'trip_ids', 1320, 360, 31, 0);
EXECUTE aux_window(:'trip_ids', 1320, 360, 31, 0);
EXECUTE aux_window(:'trip_ids', 1320, 360, 31, 0);
EXECUTE aux_window(:'trip_ids', 1320, 360, 31, 0);
EXECUTE aux_window(:'trip_ids', 1320, 360, 31, 0);
\o

\echo '--- route lookup (route_ids), step 1 of route_statistics / route_records'
EXPLAIN (ANALYZE, BUFFERS, COSTS OFF)
EXECUTE route_ids('bench-7', '0123456789abcdef', '', 411, 0, '', 411, 50, 0.25);
\echo '--- route lookup on insert (route_find)'
EXPLAIN (ANALYZE, BUFFERS, COSTS OFF)
EXECUTE route_find('bench-7', '0123456789abcdef', '', 411, 0, '', 411, 50, 0.25);
\echo '--- route_statistics, step 2'
EXPLAIN (ANALYZE, BUFFERS, COSTS OFF) EXECUTE route_stats(:'route_ids');
\echo '--- auxiliary lookup (trip_ids), step 1 of auxiliary_records'
EXPLAIN (ANALYZE, BUFFERS, COSTS OFF)
EXECUTE trip_ids('bench-7', '', 411, 0, '', 411, 50, 0.25);
\echo '--- auxiliary_records latest N = 5, step 2'
EXPLAIN (ANALYZE, BUFFERS, COSTS OFF) EXECUTE aux_latest(:'trip_ids', 5);
\echo '--- auxiliary_records time window 22:00-06:00, Monday to Friday, step 2'
EXPLAIN (ANALYZE, BUFFERS, COSTS OFF) EXECUTE aux_window(:'trip_ids', 1320, 360, 31, 0);
