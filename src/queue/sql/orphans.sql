-- Running jobs whose worker is gone: no heartbeat for ?1 seconds, or, when
-- ?2 is true (at start), held by a local worker of an earlier process
-- (one server owns a data directory: worker names 'local:<pid>:...', ?3 is
-- this process's prefix).
SELECT id, worker, attempts, heartbeat_at
FROM jobs
WHERE state = 'running'
  AND (heartbeat_at < unixepoch('subsec') - ?1
       OR (?2 AND worker LIKE 'local:%' AND worker NOT LIKE ?3 || '%'))
ORDER BY id
