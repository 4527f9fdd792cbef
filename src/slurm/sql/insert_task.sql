-- A task sbatch just accepted: Slurm job id ?1.
INSERT INTO slurm_tasks (slurm_job_id, state) VALUES (?1, 'PENDING')
