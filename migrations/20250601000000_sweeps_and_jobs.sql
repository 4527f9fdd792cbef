-- Sweeps and their jobs: the durable queue of `spp serve`.
-- Times are Unix seconds (REAL, unixepoch('subsec')).

CREATE TABLE sweeps (
    id              INTEGER PRIMARY KEY,
    name            TEXT    NOT NULL,
    -- The submitted spec, as received (JSON).
    spec            TEXT    NOT NULL,
    -- Idempotency-Key header of the POST that created it, and a hash of its body.
    idempotency_key TEXT    UNIQUE,
    request_hash    TEXT    NOT NULL,
    created_at      REAL    NOT NULL DEFAULT (unixepoch('subsec')),
    cancelled_at    REAL
);

CREATE TABLE jobs (
    id            INTEGER PRIMARY KEY,
    sweep_id      INTEGER NOT NULL REFERENCES sweeps (id),
    -- Position of the job in its sweep's expansion, from 0.
    position      INTEGER NOT NULL,
    -- Canonical JobParams JSON and sha256(params JSON, solver version).
    params        TEXT    NOT NULL,
    content_hash  TEXT    NOT NULL,
    state         TEXT    NOT NULL DEFAULT 'queued'
                  CHECK (state IN ('queued', 'running', 'succeeded', 'failed', 'cancelled')),
    -- Claims so far; a job orphaned on its 3rd attempt fails.
    attempts      INTEGER NOT NULL DEFAULT 0,
    -- Worker holding the lease while running, and its last heartbeat.
    worker        TEXT,
    heartbeat_at  REAL,
    -- Progress: converged increments, driver displacement u (mm) of u_max (mm).
    increment     INTEGER NOT NULL DEFAULT 0,
    u             REAL    NOT NULL DEFAULT 0,
    u_max         REAL    NOT NULL,
    created_at    REAL    NOT NULL DEFAULT (unixepoch('subsec')),
    started_at    REAL,
    finished_at   REAL,
    solve_seconds REAL,
    error         TEXT,
    -- File name under <data-dir>/results of a succeeded job, and the job
    -- whose solve it reuses (content hash), if not its own.
    result_file   TEXT,
    reused_from   INTEGER REFERENCES jobs (id),
    UNIQUE (sweep_id, position)
);

CREATE INDEX jobs_by_state ON jobs (state, id);
CREATE INDEX jobs_by_hash ON jobs (content_hash, state);
CREATE INDEX jobs_by_sweep ON jobs (sweep_id, state);
