-- The lease holder (?1, ?2, ?3) runs as Slurm job ?4 (NULL outside Slurm);
-- returns the job's parameters as stored, for the worker.
UPDATE jobs
SET slurm_job_id = ?4
WHERE id = ?1 AND worker = ?2 AND attempts = ?3 AND state = 'running'
RETURNING params
