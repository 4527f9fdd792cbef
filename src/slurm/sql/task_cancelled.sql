-- This service asked Slurm to cancel task ?1.
UPDATE slurm_tasks
SET cancelled_at = COALESCE(cancelled_at, unixepoch('subsec'))
WHERE slurm_job_id = ?1
