-- Progress of the lease holder (?1, ?2, ?3): ?4 converged increments,
-- driver displacement ?5 (mm). Counts as a heartbeat.
UPDATE jobs
SET heartbeat_at = unixepoch('subsec'),
    increment = ?4,
    u = ?5
WHERE id = ?1 AND worker = ?2 AND attempts = ?3 AND state = 'running'
