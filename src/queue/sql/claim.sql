-- Claim the oldest queued job whose twin (same content hash) is not being
-- solved right now, in one statement: SQLite serializes writers, so two
-- claimers never get the same row.
UPDATE jobs
SET state = 'running',
    attempts = attempts + 1,
    worker = ?1,
    started_at = unixepoch('subsec'),
    heartbeat_at = unixepoch('subsec'),
    increment = 0,
    u = 0
WHERE id IN (
    SELECT q.id FROM jobs AS q
    WHERE q.state = 'queued'
      AND NOT EXISTS (
          SELECT 1 FROM jobs AS r
          WHERE r.state = 'running' AND r.content_hash = q.content_hash)
    ORDER BY q.id
    LIMIT 1)
RETURNING id, sweep_id, params, content_hash, attempts, u_max
