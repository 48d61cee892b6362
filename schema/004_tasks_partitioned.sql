-- Punctual schema, version 4: the tasks table partitioned by the day its rows were
-- recorded (UTC), so that a retention drops old tasks a partition at a time instead of
-- keeping every task forever. The main and auxiliary histories (history, auxiliary), from
-- which predictions are made, are not touched.
--
-- - recorded_at: when the server first wrote the row (now() at insert), the partition key.
--   The robots' own clocks (started_at) are not: a simulation's clock starting at 0 would
--   put every task in 1970. Rows of earlier versions get least(started_at, now()).
-- - A partitioned table cannot keep task_id unique across partitions, so task_ids holds
--   each task id once (its primary key), with the row's recorded_at: the store inserts
--   both in one statement, and finds a task's partition through it.
-- - tasks_default takes every row no daily partition covers. Without a retention
--   configured no daily partition is made and tasks_default is the whole table, as before.
-- - punctual_tasks_partition(day) makes one day's partition (moving that day's rows out of
--   tasks_default), punctual_tasks_retention(cutoff, detach) drops (or detaches) the
--   partitions wholly before the cutoff and deletes the default partition's older rows.
-- - The environments' running figures (tasks_started ...) are lifetime totals: dropping
--   old tasks does not change them.

ALTER TABLE tasks RENAME TO tasks_v3;
ALTER TABLE tasks_v3 RENAME CONSTRAINT tasks_pkey TO tasks_v3_pkey;
ALTER TABLE tasks_v3 RENAME CONSTRAINT tasks_seq_key TO tasks_v3_seq_key;
ALTER INDEX tasks_open RENAME TO tasks_v3_open;
DROP TRIGGER tasks_count ON tasks_v3;

CREATE TABLE task_ids (
  task_id     text PRIMARY KEY,
  recorded_at timestamptz NOT NULL
);
CREATE INDEX task_ids_recorded ON task_ids (recorded_at);

CREATE SEQUENCE tasks_seq_v4;
CREATE TABLE tasks (
  task_id                     text NOT NULL CHECK (task_id <> ''),
  seq                         bigint NOT NULL DEFAULT nextval('tasks_seq_v4'),
  robot_id                    text NOT NULL,
  environment_id              text NOT NULL REFERENCES environments (id),
  home_name                   text NOT NULL,
  home_x                      float8 NOT NULL,
  home_y                      float8 NOT NULL,
  goal_name                   text NOT NULL,
  goal_x                      float8 NOT NULL,
  goal_y                      float8 NOT NULL,
  obstacle_signature          text NOT NULL,
  known_obstacles             float8[] NOT NULL,
  deadline_s                  float8 NOT NULL,
  started_at                  timestamptz NOT NULL,
  state                       text NOT NULL
    CHECK (state IN ('started', 'at_goal', 'finished', 'abandoned')),
  goal_robot_id               text,
  cet_s                       float8,
  goal_fixed_unknown          integer,
  goal_moving_unknown         integer,
  goal_fixed_avoidance_s      float8,
  goal_moving_avoidance_s     float8,
  goal_mean_velocity_mps      float8,
  prediction_mode             text CHECK (prediction_mode IN ('learning', 'prediction')),
  prediction                  jsonb,
  partial_time_s              float8,
  total_time_s                float8,
  fixed_unknown_outbound      integer,
  fixed_unknown_return        integer,
  moving_unknown_outbound     integer,
  moving_unknown_return       integer,
  mean_velocity_mps           float8,
  end_reason                  text CHECK (end_reason IN ('completed', 'cancelled', 'aborted', 'abandoned')),
  prediction_correct          boolean,
  snapshot                    jsonb,
  recorded_at                 timestamptz NOT NULL DEFAULT now(),
  PRIMARY KEY (task_id, recorded_at)
) PARTITION BY RANGE (recorded_at);
ALTER SEQUENCE tasks_seq_v4 OWNED BY tasks.seq;
CREATE INDEX tasks_seq ON tasks (seq);
CREATE INDEX tasks_open ON tasks (started_at, seq) WHERE state IN ('started', 'at_goal');
CREATE TABLE tasks_default PARTITION OF tasks DEFAULT;

-- Every row of version 3, as it was (the running figures already count them: the trigger
-- is made after the copy).
INSERT INTO tasks (task_id, seq, robot_id, environment_id, home_name, home_x, home_y,
  goal_name, goal_x, goal_y, obstacle_signature, known_obstacles, deadline_s, started_at,
  state, goal_robot_id, cet_s, goal_fixed_unknown, goal_moving_unknown,
  goal_fixed_avoidance_s, goal_moving_avoidance_s, goal_mean_velocity_mps, prediction_mode,
  prediction, partial_time_s, total_time_s, fixed_unknown_outbound, fixed_unknown_return,
  moving_unknown_outbound, moving_unknown_return, mean_velocity_mps, end_reason,
  prediction_correct, snapshot, recorded_at)
SELECT task_id, seq, robot_id, environment_id, home_name, home_x, home_y,
  goal_name, goal_x, goal_y, obstacle_signature, known_obstacles, deadline_s, started_at,
  state, goal_robot_id, cet_s, goal_fixed_unknown, goal_moving_unknown,
  goal_fixed_avoidance_s, goal_moving_avoidance_s, goal_mean_velocity_mps, prediction_mode,
  prediction, partial_time_s, total_time_s, fixed_unknown_outbound, fixed_unknown_return,
  moving_unknown_outbound, moving_unknown_return, mean_velocity_mps, end_reason,
  prediction_correct, snapshot, least(started_at, now())
FROM tasks_v3;
INSERT INTO task_ids (task_id, recorded_at) SELECT task_id, recorded_at FROM tasks;
SELECT setval('tasks_seq_v4', coalesce((SELECT max(seq) FROM tasks_v3), 0) + 1, false);
DROP TABLE tasks_v3;

CREATE TRIGGER tasks_count AFTER INSERT OR UPDATE ON tasks
  FOR EACH ROW EXECUTE FUNCTION punctual_count_tasks();

-- The partition of tasks for one UTC day, tasks_YYYYMMDD; false when it exists already.
-- Rows of that day in tasks_default move into it (a default partition may not overlap).
CREATE FUNCTION punctual_tasks_partition(day date) RETURNS boolean
LANGUAGE plpgsql AS $$
DECLARE
  name text := 'tasks_' || to_char(day, 'YYYYMMDD');
  lo timestamptz := day::timestamp AT TIME ZONE 'UTC';
  hi timestamptz := (day + 1)::timestamp AT TIME ZONE 'UTC';
BEGIN
  IF to_regclass(name) IS NOT NULL THEN
    RETURN false;
  END IF;
  EXECUTE format('CREATE TABLE %I (LIKE tasks INCLUDING DEFAULTS INCLUDING CONSTRAINTS)', name);
  EXECUTE format('WITH moved AS (DELETE FROM tasks_default WHERE recorded_at >= $1 AND '
                 'recorded_at < $2 RETURNING *) INSERT INTO %I SELECT * FROM moved', name)
    USING lo, hi;
  EXECUTE format('ALTER TABLE tasks ATTACH PARTITION %I FOR VALUES FROM (%L) TO (%L)',
                 name, lo, hi);
  RETURN true;
END
$$;

-- Removes the tasks recorded before `cutoff`: each daily partition that ends at or before
-- it is dropped (or, with `detach`, detached and kept as a table of its own for archiving),
-- older rows of tasks_default are deleted, and their ids leave task_ids. Returns how many
-- partitions and tasks went, and how many of those tasks were still open.
CREATE FUNCTION punctual_tasks_retention(cutoff timestamptz, detach boolean,
  OUT partitions integer, OUT tasks_removed bigint, OUT open_removed bigint)
LANGUAGE plpgsql AS $$
DECLARE
  p record;
  n bigint;
  o bigint;
BEGIN
  partitions := 0;
  tasks_removed := 0;
  open_removed := 0;
  FOR p IN
    SELECT c.relname AS name FROM pg_inherits i JOIN pg_class c ON c.oid = i.inhrelid
    WHERE i.inhparent = 'tasks'::regclass AND c.relname ~ '^tasks_[0-9]{8}$'
      AND (to_date(substr(c.relname, 7), 'YYYYMMDD') + 1)::timestamp AT TIME ZONE 'UTC' <= cutoff
    ORDER BY c.relname
  LOOP
    EXECUTE format('SELECT count(*), count(*) FILTER (WHERE state IN (''started'', ''at_goal''))'
                   ' FROM %I', p.name) INTO n, o;
    EXECUTE format('DELETE FROM task_ids k USING %I t WHERE k.task_id = t.task_id', p.name);
    IF detach THEN
      EXECUTE format('ALTER TABLE tasks DETACH PARTITION %I', p.name);
    ELSE
      EXECUTE format('DROP TABLE %I', p.name);
    END IF;
    partitions := partitions + 1;
    tasks_removed := tasks_removed + n;
    open_removed := open_removed + o;
  END LOOP;
  WITH gone AS (
    DELETE FROM tasks_default WHERE recorded_at < cutoff RETURNING task_id, state),
  ids AS (DELETE FROM task_ids k USING gone WHERE k.task_id = gone.task_id)
  SELECT count(*), count(*) FILTER (WHERE state IN ('started', 'at_goal')) INTO n, o FROM gone;
  tasks_removed := tasks_removed + n;
  open_removed := open_removed + o;
END
$$;
