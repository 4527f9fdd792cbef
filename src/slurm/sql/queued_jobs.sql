-- Jobs waiting for a worker.
SELECT COUNT(*) FROM jobs WHERE state = 'queued'
