-- The lease holder (?1, ?2, ?3) finished: result file ?4 (under
-- <data-dir>/results), solve time ?5 (s), ?6 increments, final u ?7 (mm).
UPDATE jobs
SET state = 'succeeded',
    finished_at = unixepoch('subsec'),
    heartbeat_at = unixepoch('subsec'),
    error = NULL,
    error_code = NULL,
    result_file = ?4,
    solve_seconds = ?5,
    increment = ?6,
    u = ?7
WHERE id = ?1 AND worker = ?2 AND attempts = ?3 AND state = 'running'
