-- Punctual schema, version 3: each task keeps the history snapshot it is predicted from.
-- The paper reads the history when a task starts (III-A); the snapshot (route statistics
-- and the auxiliary corrections of the criterion in force, as JSON) is written with the
-- task's row, so that a restarted service predicts a task in flight from the same numbers.
-- NULL for rows written before this version, or when the route could not be read at start.
ALTER TABLE tasks ADD COLUMN snapshot jsonb;
