-- Punctual schema, version 2: what an environment's history_capacity bounds.
--   environment: all its routes together (version 1's rule, the paper's single history);
--   route:       each route on its own, so a busy route evicts only its own oldest record.
-- Also from this version on, a station given by name only is stored with NaN coordinates
-- (home_x/home_y, goal_x/goal_y = 'NaN') and never matches by distance. Rows written
-- before it kept (0, 0) for such stations and are left as they are: a named station at
-- the origin cannot be told apart from one without coordinates.
ALTER TABLE environments
  ADD COLUMN history_capacity_scope text NOT NULL DEFAULT 'environment'
    CHECK (history_capacity_scope IN ('environment', 'route'));
