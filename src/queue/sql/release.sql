-- The lease holder (?1, ?2, ?3) gives the job back unfinished (shutdown):
-- queued again, and the attempt does not count.
UPDATE jobs
SET state = 'queued',
    attempts = attempts - 1,
    worker = NULL,
    slurm_job_id = NULL,
    heartbeat_at = NULL,
    started_at = NULL,
    increment = 0,
    u = 0
WHERE id = ?1 AND worker = ?2 AND attempts = ?3 AND state = 'running'
