-- Live tasks whose latest job was cancelled (its sweep was) and that have
-- claimed nothing since.
SELECT t.slurm_job_id FROM slurm_tasks AS t
WHERE t.ended_at IS NULL
  AND t.cancelled_at IS NULL
  AND (SELECT j.state FROM jobs AS j
       WHERE j.slurm_job_id = t.slurm_job_id
       ORDER BY j.started_at DESC
       LIMIT 1) = 'cancelled'
