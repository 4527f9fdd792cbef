-- squeue no longer lists task ?1: it has ended (completed, cancelled,
-- failed or timed out).
UPDATE slurm_tasks
SET ended_at = unixepoch('subsec'), state = 'ENDED'
WHERE slurm_job_id = ?1 AND ended_at IS NULL
