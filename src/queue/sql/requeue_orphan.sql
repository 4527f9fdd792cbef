-- Queue an orphaned job (?1, ?2, ?3) again; the attempt counts. ?4 says
-- what happened and ?5 is its code, shown until the job finishes.
UPDATE jobs
SET state = 'queued',
    worker = NULL,
    slurm_job_id = NULL,
    heartbeat_at = NULL,
    started_at = NULL,
    increment = 0,
    u = 0,
    error = ?4,
    error_code = ?5
WHERE id = ?1 AND worker = ?2 AND attempts = ?3 AND state = 'running'
