-- Whether the lease (?1 job, ?2 worker, ?3 attempt) still holds a running job.
SELECT 1 FROM jobs
WHERE id = ?1 AND worker = ?2 AND attempts = ?3 AND state = 'running'
