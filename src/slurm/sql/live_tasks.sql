-- The tasks this service submitted that Slurm listed last time (or that
-- were just submitted), oldest first.
SELECT slurm_job_id, state FROM slurm_tasks
WHERE ended_at IS NULL
ORDER BY submitted_at, slurm_job_id
