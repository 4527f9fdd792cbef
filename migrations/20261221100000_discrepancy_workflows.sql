-- Discrepancy workflows (`POST /v1/discrepancy`) as durable jobs: the
-- validated request, its state and progress, and its report once done.
-- AUTOINCREMENT: an id is never handed out twice, even after the newest
-- row is gone, so a report directory `discrepancy/<id>` is never reused.
-- Times are Unix seconds (REAL, unixepoch('subsec')).

CREATE TABLE workflows (
    id           INTEGER PRIMARY KEY AUTOINCREMENT,
    -- The request as validated at submission (JSON: files and mesh options).
    request      TEXT    NOT NULL,
    state        TEXT    NOT NULL DEFAULT 'queued'
                 CHECK (state IN ('queued', 'running', 'succeeded', 'failed')),
    -- Starts so far; a workflow interrupted by a crash on its 3rd start fails.
    attempts     INTEGER NOT NULL DEFAULT 0,
    -- The process running it (`local:<pid>:<start ms>`).
    worker       TEXT,
    progress     REAL    NOT NULL DEFAULT 0,
    stage        TEXT    NOT NULL DEFAULT 'queued',
    verdict      TEXT,
    gap_before   REAL,
    gap_after    REAL,
    error        TEXT,
    report_json  TEXT,
    report_md    TEXT,
    created_at   REAL    NOT NULL DEFAULT (unixepoch('subsec')),
    started_at   REAL,
    finished_at  REAL
);

CREATE INDEX workflows_by_state ON workflows (state, id);
