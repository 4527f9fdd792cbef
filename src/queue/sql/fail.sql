-- The lease holder (?1, ?2, ?3) gave up, or the reaper failed an orphan
-- on its last attempt: ?4 is the reason, ?5 its code.
UPDATE jobs
SET state = 'failed',
    finished_at = unixepoch('subsec'),
    error = ?4,
    error_code = ?5
WHERE id = ?1 AND worker = ?2 AND attempts = ?3 AND state = 'running'
