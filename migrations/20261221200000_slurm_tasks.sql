-- The Slurm executor: the worker tasks this service submitted with sbatch
-- (kept after they end, so that a restarted service adopts the ones Slurm
-- still lists instead of submitting new ones), and the Slurm job id of the
-- task that holds (or last held) each job.
CREATE TABLE slurm_tasks (
    slurm_job_id TEXT PRIMARY KEY,
    submitted_at REAL NOT NULL DEFAULT (unixepoch('subsec')),
    -- The state squeue last reported (PENDING, RUNNING, COMPLETING, ...).
    state TEXT NOT NULL DEFAULT 'SUBMITTED',
    -- When squeue stopped listing the task; NULL while it is live.
    ended_at REAL,
    -- When this service asked Slurm to cancel it.
    cancelled_at REAL
);
CREATE INDEX slurm_tasks_live ON slurm_tasks (ended_at, slurm_job_id);

ALTER TABLE jobs ADD COLUMN slurm_job_id TEXT;
CREATE INDEX jobs_slurm_job ON jobs (slurm_job_id, started_at) WHERE slurm_job_id IS NOT NULL;
