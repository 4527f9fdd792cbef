//! Discrepancy workflows as durable jobs: the `workflows` table
//! (`migrations/20261221100000_discrepancy_workflows.sql`). A posted
//! workflow is a `queued` row holding its validated request; the runner
//! ([`super::runner`]) claims it (`running`, one more attempt), reports
//! progress, and stores the report (`succeeded`) or the reason
//! (`failed`). Every statement that moves a running workflow names its
//! lease (id, worker, attempt), so a stale runner changes nothing.
//!
//! One server owns a data directory, so at start every `running` row is an
//! earlier process's: [`recover`] queues it again (it resumes from the
//! start; its finished simulations are reused by content hash), or fails it
//! with the reason once it has been interrupted on [`MAX_ATTEMPTS`] starts.
//! A workflow stopped by a clean shutdown is released: queued again, the
//! attempt not counted.

use serde::Serialize;
use sqlx::{FromRow, SqlitePool};

/// A workflow interrupted (crash, kill) on this many starts fails.
pub const MAX_ATTEMPTS: i64 = 3;

/// Who runs a workflow: its id, the runner's worker name, the attempt.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WorkflowLease {
    pub id: i64,
    pub worker: String,
    pub attempt: i64,
}

/// A claimed workflow: its lease and its stored request (JSON).
#[derive(Clone, Debug)]
pub struct ClaimedWorkflow {
    pub lease: WorkflowLease,
    pub request: String,
}

/// A row of `workflows` without its request and report texts.
#[derive(Clone, Debug, FromRow, Serialize)]
pub struct WorkflowRow {
    pub id: i64,
    pub state: String,
    pub attempts: i64,
    pub progress: f64,
    pub stage: String,
    pub verdict: Option<String>,
    pub gap_before: Option<f64>,
    pub gap_after: Option<f64>,
    pub error: Option<String>,
    pub created_at: f64,
    pub started_at: Option<f64>,
    pub finished_at: Option<f64>,
}

/// What a succeeded workflow stores.
#[derive(Clone, Debug)]
pub struct Finished {
    pub verdict: String,
    pub gap_before: f64,
    pub gap_after: f64,
    pub report_json: String,
    pub report_md: String,
}

/// A workflow [`recover`] found running at start, and its new state.
#[derive(Clone, Debug, PartialEq)]
pub struct Recovered {
    pub id: i64,
    pub attempts: i64,
    pub state: String,
}

/// Stores a validated request as a queued workflow; its id.
pub async fn insert(db: &SqlitePool, request_json: &str) -> Result<i64, sqlx::Error> {
    sqlx::query_scalar("INSERT INTO workflows (request) VALUES (?1) RETURNING id")
        .bind(request_json)
        .fetch_one(db)
        .await
}

/// Takes the oldest queued workflow, or `None`.
pub async fn claim(db: &SqlitePool, worker: &str) -> Result<Option<ClaimedWorkflow>, sqlx::Error> {
    let row: Option<(i64, String, i64)> = sqlx::query_as(
        "UPDATE workflows SET state = 'running', attempts = attempts + 1, worker = ?1, \
         started_at = unixepoch('subsec'), progress = 0, stage = 'starting' \
         WHERE id IN (SELECT id FROM workflows WHERE state = 'queued' ORDER BY id LIMIT 1) \
         RETURNING id, request, attempts",
    )
    .bind(worker)
    .fetch_optional(db)
    .await?;
    Ok(row.map(|(id, request, attempt)| ClaimedWorkflow {
        lease: WorkflowLease {
            id,
            worker: worker.to_string(),
            attempt,
        },
        request,
    }))
}

/// Binds the lease as ?1, ?2, ?3 of `sql`.
fn leased(
    sql: &'static str,
    lease: &WorkflowLease,
) -> sqlx::query::Query<'static, sqlx::Sqlite, sqlx::sqlite::SqliteArguments> {
    sqlx::query(sql)
        .bind(lease.id)
        .bind(lease.worker.clone())
        .bind(lease.attempt)
}

fn held(r: sqlx::sqlite::SqliteQueryResult) -> bool {
    r.rows_affected() == 1
}

/// `... WHERE` the lease holds: the statements below end with it.
macro_rules! held_by_lease {
    ($head:literal) => {
        concat!(
            $head,
            " WHERE id = ?1 AND worker = ?2 AND attempts = ?3 AND state = 'running'"
        )
    };
}

/// Progress of a running workflow; false if the lease is gone.
pub async fn progress(
    db: &SqlitePool,
    lease: &WorkflowLease,
    fraction: f64,
    stage: &str,
) -> Result<bool, sqlx::Error> {
    let sql = held_by_lease!("UPDATE workflows SET progress = ?4, stage = ?5");
    let r = leased(sql, lease).bind(fraction).bind(stage.to_string());
    Ok(held(r.execute(db).await?))
}

/// The workflow succeeded with `done`.
pub async fn succeed(
    db: &SqlitePool,
    lease: &WorkflowLease,
    done: &Finished,
) -> Result<bool, sqlx::Error> {
    let sql = held_by_lease!(
        "UPDATE workflows SET state = 'succeeded', progress = 1, stage = 'done', worker = NULL, \
         verdict = ?4, gap_before = ?5, gap_after = ?6, report_json = ?7, report_md = ?8, \
         error = NULL, finished_at = unixepoch('subsec')"
    );
    let r = leased(sql, lease)
        .bind(done.verdict.clone())
        .bind(done.gap_before)
        .bind(done.gap_after)
        .bind(done.report_json.clone())
        .bind(done.report_md.clone());
    Ok(held(r.execute(db).await?))
}

/// The workflow failed for `reason` (not retried: the same data fail again).
pub async fn fail(
    db: &SqlitePool,
    lease: &WorkflowLease,
    reason: &str,
) -> Result<bool, sqlx::Error> {
    let sql = held_by_lease!(
        "UPDATE workflows SET state = 'failed', stage = 'failed', worker = NULL, error = ?4, \
         finished_at = unixepoch('subsec')"
    );
    let r = leased(sql, lease).bind(reason.to_string());
    Ok(held(r.execute(db).await?))
}

/// The server stops: the workflow is queued again, the attempt not counted.
pub async fn release(db: &SqlitePool, lease: &WorkflowLease) -> Result<bool, sqlx::Error> {
    let sql = held_by_lease!(
        "UPDATE workflows SET state = 'queued', attempts = attempts - 1, worker = NULL, \
         progress = 0, stage = 'queued (the server stopped while it ran; it starts again)'"
    );
    Ok(held(leased(sql, lease).execute(db).await?))
}

/// At start: every running workflow of an earlier process (any worker but
/// `own`) is queued again, or failed after [`MAX_ATTEMPTS`] starts.
pub async fn recover(db: &SqlitePool, own: &str) -> Result<Vec<Recovered>, sqlx::Error> {
    let mut tx = db.begin_with("BEGIN IMMEDIATE").await?;
    let failed: Vec<(i64, i64)> = sqlx::query_as(
        "UPDATE workflows SET state = 'failed', stage = 'failed', worker = NULL, \
         finished_at = unixepoch('subsec'), \
         error = 'interrupted on ' || attempts || ' starts (the server stopped without \
         finishing it each time); not started again' \
         WHERE state = 'running' AND worker IS NOT ?1 AND attempts >= ?2 RETURNING id, attempts",
    )
    .bind(own)
    .bind(MAX_ATTEMPTS)
    .fetch_all(&mut *tx)
    .await?;
    let queued: Vec<(i64, i64)> = sqlx::query_as(
        "UPDATE workflows SET state = 'queued', worker = NULL, progress = 0, \
         stage = 'queued (the server stopped while it ran; it starts again)' \
         WHERE state = 'running' AND worker IS NOT ?1 RETURNING id, attempts",
    )
    .bind(own)
    .fetch_all(&mut *tx)
    .await?;
    tx.commit().await?;
    let tag = |state: &'static str| {
        move |(id, attempts): (i64, i64)| Recovered {
            id,
            attempts,
            state: state.to_string(),
        }
    };
    let mut all: Vec<Recovered> = failed.into_iter().map(tag("failed")).collect();
    all.extend(queued.into_iter().map(tag("queued")));
    all.sort_by_key(|r| r.id);
    Ok(all)
}

/// One workflow's row, or `None`.
pub async fn get(db: &SqlitePool, id: i64) -> Result<Option<WorkflowRow>, sqlx::Error> {
    sqlx::query_as(
        "SELECT id, state, attempts, progress, stage, verdict, gap_before, gap_after, error, \
         created_at, started_at, finished_at FROM workflows WHERE id = ?1",
    )
    .bind(id)
    .fetch_optional(db)
    .await
}

/// A succeeded workflow's report: `markdown` false for the JSON one.
pub async fn report(
    db: &SqlitePool,
    id: i64,
    markdown: bool,
) -> Result<Option<String>, sqlx::Error> {
    let sql = if markdown {
        "SELECT report_md FROM workflows WHERE id = ?1"
    } else {
        "SELECT report_json FROM workflows WHERE id = ?1"
    };
    let text: Option<Option<String>> = sqlx::query_scalar(sql).bind(id).fetch_optional(db).await?;
    Ok(text.flatten())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Settings;
    use crate::data_dir::DataDir;

    async fn db(dir: &std::path::Path) -> SqlitePool {
        let settings = Settings {
            data_dir: dir.to_path_buf(),
            ..Settings::default()
        };
        DataDir::open(&settings).await.unwrap().db
    }

    #[tokio::test]
    async fn ids_never_repeat_and_stale_leases_change_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let db = db(dir.path()).await;
        let a = insert(&db, "{}").await.unwrap();
        let b = insert(&db, "{}").await.unwrap();
        sqlx::query("DELETE FROM workflows WHERE id = ?1")
            .bind(b)
            .execute(&db)
            .await
            .unwrap();
        let c = insert(&db, "{}").await.unwrap();
        assert_eq!((a, b, c), (1, 2, 3), "AUTOINCREMENT never reuses 2");
        let first = claim(&db, "w1").await.unwrap().unwrap();
        assert_eq!((first.lease.id, first.lease.attempt), (1, 1));
        let stale = WorkflowLease {
            worker: "w0".into(),
            ..first.lease.clone()
        };
        assert!(!progress(&db, &stale, 0.5, "x").await.unwrap());
        assert!(progress(&db, &first.lease, 0.5, "half").await.unwrap());
        assert!(release(&db, &first.lease).await.unwrap());
        let row = get(&db, 1).await.unwrap().unwrap();
        assert_eq!((row.state.as_str(), row.attempts), ("queued", 0));
        assert!(!fail(&db, &first.lease, "late").await.unwrap());
    }

    #[tokio::test]
    async fn a_crashed_run_resumes_and_fails_on_its_third_start() {
        let dir = tempfile::tempdir().unwrap();
        let db = db(dir.path()).await;
        let id = insert(&db, "{}").await.unwrap();
        for start in 1..=MAX_ATTEMPTS {
            let me = format!("local:{start}");
            let got = recover(&db, &me).await.unwrap();
            if start == 1 {
                assert!(got.is_empty());
            } else {
                assert_eq!(got[0].state, "queued", "start {start}: {got:?}");
            }
            let c = claim(&db, &me).await.unwrap().unwrap();
            assert_eq!((c.lease.id, c.lease.attempt), (id, start));
            // The process dies here: nothing is released.
        }
        let got = recover(&db, "local:last").await.unwrap();
        assert_eq!(
            got,
            [Recovered {
                id,
                attempts: MAX_ATTEMPTS,
                state: "failed".into()
            }]
        );
        let row = get(&db, id).await.unwrap().unwrap();
        assert!(
            row.error
                .as_deref()
                .unwrap()
                .contains("interrupted on 3 starts"),
            "{row:?}"
        );
        assert!(claim(&db, "local:last").await.unwrap().is_none());
    }
}
