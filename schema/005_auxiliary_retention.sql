-- Punctual schema, version 5: a bounded retention of the auxiliary history (paper Table II),
-- which otherwise keeps every record of every trip forever. Nothing is removed by the
-- migration itself: the service calls the function at start and every
-- store.retention_interval_s when store.auxiliary_retention_days or
-- store.auxiliary_max_per_trip is set (schema/README.md, "Retention of the auxiliary
-- history (version 5)"). The main history, trips, routes and tasks are not touched; a trip
-- whose records all went stays, so that its next record joins the same trip.

-- Removes the auxiliary records started before `cutoff` and, of each trip, those beyond its
-- latest `max_per_trip` (by started_at, newest first, then task id: the order of the index
-- auxiliary_trip, which both deletes walk per trip). A null bound is off; both null remove
-- nothing. `environment_ids`, when given, limits it to those environments' trips (a
-- shard's own). Returns how many records it removed.
CREATE FUNCTION punctual_auxiliary_retention(cutoff timestamptz, max_per_trip integer,
  environment_ids text[] DEFAULT NULL) RETURNS bigint
LANGUAGE plpgsql AS $$
DECLARE
  removed bigint;
BEGIN
  IF max_per_trip IS NOT NULL AND max_per_trip < 1 THEN
    RAISE EXCEPTION 'punctual_auxiliary_retention: max_per_trip must be >= 1, got %',
      max_per_trip USING ERRCODE = 'invalid_parameter_value';
  END IF;
  IF cutoff IS NULL AND max_per_trip IS NULL THEN
    RETURN 0;
  END IF;
  -- The doomed task ids are collected first, walking the index auxiliary_trip per trip,
  -- then deleted by primary key: as one join, the planner (which cannot estimate either
  -- walk) merges with a scan of the whole primary key.
  DELETE FROM auxiliary a WHERE a.task_id = ANY (ARRAY(
    WITH kept_trips AS (
      SELECT t.id FROM trips t
      WHERE environment_ids IS NULL OR t.environment_id = ANY (environment_ids))
    -- Beyond the latest max_per_trip: the trip's index walked newest first, past its K.
    SELECT x.task_id FROM kept_trips k
    CROSS JOIN LATERAL (
      SELECT b.task_id FROM auxiliary b
      WHERE b.trip_id = k.id AND max_per_trip IS NOT NULL
      ORDER BY b.started_at DESC, b.task_id
      OFFSET coalesce(max_per_trip, 0)) x
    UNION
    -- Older than the cutoff: the range of the trip's index after it.
    SELECT y.task_id FROM kept_trips k
    CROSS JOIN LATERAL (
      SELECT b.task_id FROM auxiliary b
      WHERE b.trip_id = k.id AND b.started_at < cutoff) y));
  GET DIAGNOSTICS removed = ROW_COUNT;
  RETURN removed;
END
$$;
