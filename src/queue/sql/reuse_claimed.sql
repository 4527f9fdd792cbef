-- A claimed job whose content hash matches a succeeded job takes that
-- job's result instead of being solved. ?1 job id, ?2 worker, ?3 attempts.
UPDATE jobs
SET state = 'succeeded',
    finished_at = unixepoch('subsec'),
    solve_seconds = 0,
    error = NULL,
    error_code = NULL,
    result_file = twin.result_file,
    reused_from = twin.source,
    increment = twin.increment,
    u = twin.u
FROM (
    SELECT result_file, COALESCE(reused_from, id) AS source, increment, u
    FROM jobs
    WHERE state = 'succeeded'
      AND content_hash = (SELECT content_hash FROM jobs WHERE id = ?1)
    ORDER BY id
    LIMIT 1) AS twin
WHERE jobs.id = ?1 AND jobs.worker = ?2 AND jobs.attempts = ?3 AND jobs.state = 'running'
