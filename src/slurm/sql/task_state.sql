-- squeue lists task ?1 in state ?2.
UPDATE slurm_tasks SET state = ?2 WHERE slurm_job_id = ?1 AND ended_at IS NULL
