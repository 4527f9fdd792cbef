-- At submission: every queued job of sweep ?1 whose content hash matches a
-- succeeded job takes that job's result instead of being solved.
UPDATE jobs
SET state = 'succeeded',
    finished_at = unixepoch('subsec'),
    solve_seconds = 0,
    result_file = twin.result_file,
    reused_from = twin.source,
    increment = twin.increment,
    u = twin.u
FROM (
    SELECT content_hash, MIN(id) AS first, result_file,
           COALESCE(reused_from, id) AS source, increment, u
    FROM jobs
    WHERE state = 'succeeded'
    GROUP BY content_hash) AS twin
WHERE jobs.content_hash = twin.content_hash
  AND jobs.state = 'queued'
  AND jobs.sweep_id = ?1
