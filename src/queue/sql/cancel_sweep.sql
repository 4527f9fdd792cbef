-- Cancel every job of sweep ?1 that has not finished. A running job's
-- worker sees its lease gone at its next heartbeat and stops the solve.
UPDATE jobs
SET state = 'cancelled',
    finished_at = unixepoch('subsec')
WHERE sweep_id = ?1 AND state IN ('queued', 'running')
