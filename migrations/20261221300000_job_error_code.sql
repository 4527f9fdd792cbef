-- A job's machine-readable error code beside its sentence (`error`), shown
-- as `error_code` by GET /v1/jobs/{id}: the solver's kind of failure
-- (diverged, stagnated, iteration_limit, line_search, evaluation,
-- linear_solver, active_set_pending, increment_limit), or what else ended
-- or interrupted the job (invalid_parameters, invalid_configuration,
-- threads, result_file, panic, worker_lost, internal). NULL while nothing went wrong,
-- and for jobs that failed before the column existed.
ALTER TABLE jobs ADD COLUMN error_code TEXT;
