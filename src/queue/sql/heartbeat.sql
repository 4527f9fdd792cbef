-- The lease holder (?1 job, ?2 worker, ?3 attempt) is alive; no row
-- updated means the lease is gone (cancelled, or reaped as orphaned).
UPDATE jobs
SET heartbeat_at = unixepoch('subsec')
WHERE id = ?1 AND worker = ?2 AND attempts = ?3 AND state = 'running'
