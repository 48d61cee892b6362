-- Punctual schema, version 1: environments, routes, the main and auxiliary histories, tasks.
-- Applied by PgHistoryStore on connect, inside one transaction under an advisory lock.
-- Times are timestamptz (kept to the microsecond); durations in seconds (float8);
-- positions in metres. An empty station name means "no name" (coordinates only).

CREATE TABLE schema_version (
  version    integer PRIMARY KEY,
  name       text NOT NULL,
  applied_at timestamptz NOT NULL DEFAULT now()
);

-- A mapped building. record_count is the number of its main-history rows, kept in the
-- transaction that inserts or deletes them, so that capacity checks never count rows.
-- The tasks_* columns are running figures of its tasks, kept by the trigger on tasks.
CREATE TABLE environments (
  id               text PRIMARY KEY CHECK (id <> ''),
  time_zone        text NOT NULL DEFAULT 'UTC',
  history_capacity bigint NOT NULL DEFAULT 1000 CHECK (history_capacity >= 1),
  record_count     bigint NOT NULL DEFAULT 0 CHECK (record_count >= 0),
  tasks_started    bigint NOT NULL DEFAULT 0,
  tasks_finished   bigint NOT NULL DEFAULT 0,
  predictions      bigint NOT NULL DEFAULT 0,
  learning         bigint NOT NULL DEFAULT 0,
  judged           bigint NOT NULL DEFAULT 0,
  correct          bigint NOT NULL DEFAULT 0,
  abandoned        bigint NOT NULL DEFAULT 0
);

-- One row per distinct route of the main history: environment, home, goal, known-obstacle
-- signature. A record is attached on insert to the first route (lowest id) that matches it
-- under the matching rule; otherwise a new route is made from the record's own stations.
CREATE TABLE routes (
  id                 bigint GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
  environment_id     text NOT NULL REFERENCES environments (id),
  home_name          text NOT NULL,
  home_x             float8 NOT NULL,
  home_y             float8 NOT NULL,
  goal_name          text NOT NULL,
  goal_x             float8 NOT NULL,
  goal_y             float8 NOT NULL,
  obstacle_signature text NOT NULL,
  capacity           bigint CHECK (capacity IS NULL OR capacity >= 1),
  record_count       bigint NOT NULL DEFAULT 0 CHECK (record_count >= 0)
);
-- Route lookup: equality on environment and signature, then the few candidates are
-- compared by name or distance; id orders them for "the first that matches".
CREATE INDEX routes_lookup ON routes (environment_id, obstacle_signature, id);

-- One row per distinct home/goal pair of the auxiliary history (signature not part of it).
-- Attached the same way as routes.
CREATE TABLE trips (
  id             bigint GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
  environment_id text NOT NULL REFERENCES environments (id),
  home_name      text NOT NULL,
  home_x         float8 NOT NULL,
  home_y         float8 NOT NULL,
  goal_name      text NOT NULL,
  goal_x         float8 NOT NULL,
  goal_y         float8 NOT NULL
);
CREATE INDEX trips_lookup ON trips (environment_id, id);

-- The main history (paper Table I). seq is the insertion order: capacity replaces the
-- lowest seq. environment_id repeats the route's, so the oldest record of an environment
-- is one index probe away.
CREATE TABLE history (
  seq                  bigint GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
  task_id              text NOT NULL UNIQUE CHECK (task_id <> ''),
  environment_id       text NOT NULL REFERENCES environments (id),
  route_id             bigint NOT NULL REFERENCES routes (id),
  partial_time_s       float8 NOT NULL,
  total_time_s         float8 NOT NULL,
  known_obstacle_count integer NOT NULL,
  mean_velocity_mps    float8 NOT NULL,
  known_obstacles      float8[] NOT NULL,  -- x0, y0, x1, y1, ... metres
  started_at           timestamptz NOT NULL
);
-- Statistics, records in insertion order and the route's oldest record: the covered
-- columns let the aggregate run as an index-only scan.
CREATE INDEX history_route ON history (route_id, seq)
  INCLUDE (partial_time_s, total_time_s, mean_velocity_mps);
-- The environment's oldest record.
CREATE INDEX history_environment ON history (environment_id, seq);

-- The auxiliary history (paper Table II).
-- task_id sorts bytewise (COLLATE "C"): ties of started_at are broken the same way on
-- every server locale.
CREATE TABLE auxiliary (
  task_id        text COLLATE "C" PRIMARY KEY CHECK (task_id <> ''),
  environment_id text NOT NULL REFERENCES environments (id),
  trip_id        bigint NOT NULL REFERENCES trips (id),
  started_at     timestamptz NOT NULL,
  dif_obstacles  integer NOT NULL,
  dif_time_s     float8 NOT NULL
);
-- Latest N is a walk of this index that stops after N entries ("newest first, ties by task
-- id"); the covered columns let every criterion read the index alone.
CREATE INDEX auxiliary_trip ON auxiliary (trip_id, started_at DESC, task_id)
  INCLUDE (dif_obstacles, dif_time_s);

-- A task from start to outcome.
CREATE TABLE tasks (
  task_id                     text PRIMARY KEY CHECK (task_id <> ''),
  seq                         bigint GENERATED ALWAYS AS IDENTITY UNIQUE,
  robot_id                    text NOT NULL,
  environment_id              text NOT NULL REFERENCES environments (id),
  home_name                   text NOT NULL,
  home_x                      float8 NOT NULL,
  home_y                      float8 NOT NULL,
  goal_name                   text NOT NULL,
  goal_x                      float8 NOT NULL,
  goal_y                      float8 NOT NULL,
  obstacle_signature          text NOT NULL,
  known_obstacles             float8[] NOT NULL,  -- x0, y0, x1, y1, ... metres
  deadline_s                  float8 NOT NULL,
  started_at                  timestamptz NOT NULL,
  state                       text NOT NULL
    CHECK (state IN ('started', 'at_goal', 'finished', 'abandoned')),
  -- at goal
  goal_robot_id               text,
  cet_s                       float8,
  goal_fixed_unknown          integer,
  goal_moving_unknown         integer,
  goal_fixed_avoidance_s      float8,
  goal_moving_avoidance_s     float8,
  goal_mean_velocity_mps      float8,
  prediction_mode             text CHECK (prediction_mode IN ('learning', 'prediction')),
  prediction                  jsonb,  -- every term of the formula
  -- at the end
  partial_time_s              float8,
  total_time_s                float8,
  fixed_unknown_outbound      integer,
  fixed_unknown_return        integer,
  moving_unknown_outbound     integer,
  moving_unknown_return       integer,
  mean_velocity_mps           float8,
  end_reason                  text CHECK (end_reason IN ('completed', 'cancelled', 'aborted', 'abandoned')),
  prediction_correct          boolean
);
-- Open tasks for a restarted service, oldest first.
CREATE INDEX tasks_open ON tasks (started_at, seq) WHERE state IN ('started', 'at_goal');

-- Keeps the environment's running task figures: each row contributes to the counters by
-- its state, prediction mode and correctness; an update moves its contribution.
CREATE FUNCTION punctual_count_tasks() RETURNS trigger
LANGUAGE plpgsql AS $$
DECLARE
  d_started   bigint := 0;
  d_finished  bigint := (NEW.state = 'finished')::int;
  d_abandoned bigint := (NEW.state = 'abandoned')::int;
  d_predicted bigint := (coalesce(NEW.prediction_mode = 'prediction', false))::int;
  d_learning  bigint := (coalesce(NEW.prediction_mode = 'learning', false))::int;
  d_judged    bigint := (NEW.prediction_correct IS NOT NULL)::int;
  d_correct   bigint := (coalesce(NEW.prediction_correct, false))::int;
BEGIN
  IF TG_OP = 'INSERT' THEN
    d_started := 1;
  ELSE
    d_finished  := d_finished  - (OLD.state = 'finished')::int;
    d_abandoned := d_abandoned - (OLD.state = 'abandoned')::int;
    d_predicted := d_predicted - (coalesce(OLD.prediction_mode = 'prediction', false))::int;
    d_learning  := d_learning  - (coalesce(OLD.prediction_mode = 'learning', false))::int;
    d_judged    := d_judged    - (OLD.prediction_correct IS NOT NULL)::int;
    d_correct   := d_correct   - (coalesce(OLD.prediction_correct, false))::int;
  END IF;
  UPDATE environments
     SET tasks_started  = tasks_started + d_started,
         tasks_finished = tasks_finished + d_finished,
         abandoned      = abandoned + d_abandoned,
         predictions    = predictions + d_predicted,
         learning       = learning + d_learning,
         judged         = judged + d_judged,
         correct        = correct + d_correct
   WHERE id = NEW.environment_id;
  RETURN NULL;
END
$$;

CREATE TRIGGER tasks_count AFTER INSERT OR UPDATE ON tasks
  FOR EACH ROW EXECUTE FUNCTION punctual_count_tasks();
