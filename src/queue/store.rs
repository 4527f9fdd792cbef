//! The service side of the database: submitting sweeps (in one
//! transaction, idempotent by key) and the reads behind the API.

use super::state::JobState;
use crate::params::JobParams;
use crate::sweep::content_hash;
use sqlx::{FromRow, SqlitePool};

#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error("database: {0}")]
    Db(#[from] sqlx::Error),
    #[error("Idempotency-Key {key:?} was already used for sweep {sweep_id} with a different body")]
    IdempotencyConflict { key: String, sweep_id: i64 },
}

/// A sweep to insert: its expanded, validated jobs.
#[derive(Clone, Debug)]
pub struct NewSweep {
    pub name: String,
    pub spec_json: String,
    pub idempotency_key: Option<String>,
    pub request_hash: String,
    pub jobs: Vec<JobParams>,
}

/// The sweep a submission created, or found under its idempotency key.
#[derive(Clone, Debug, PartialEq)]
pub struct Submitted {
    pub sweep_id: i64,
    pub job_ids: Vec<i64>,
    pub replayed: bool,
}

async fn job_ids(
    conn: &mut sqlx::SqliteConnection,
    sweep_id: i64,
) -> Result<Vec<i64>, sqlx::Error> {
    sqlx::query_scalar("SELECT id FROM jobs WHERE sweep_id = ?1 ORDER BY position")
        .bind(sweep_id)
        .fetch_all(conn)
        .await
}

/// Inserts the sweep and its jobs, and lets jobs whose content hash matches
/// a succeeded job reuse its result; all or nothing.
pub async fn submit(pool: &SqlitePool, new: NewSweep) -> Result<Submitted, StoreError> {
    // IMMEDIATE: take the write lock up front, so the idempotency check and
    // the insert cannot interleave with another submission.
    let mut tx = pool.begin_with("BEGIN IMMEDIATE").await?;
    if let Some(key) = &new.idempotency_key {
        let found: Option<(i64, String)> =
            sqlx::query_as("SELECT id, request_hash FROM sweeps WHERE idempotency_key = ?1")
                .bind(key.clone())
                .fetch_optional(&mut *tx)
                .await?;
        if let Some((sweep_id, hash)) = found {
            if hash != new.request_hash {
                return Err(StoreError::IdempotencyConflict {
                    key: key.clone(),
                    sweep_id,
                });
            }
            let job_ids = job_ids(&mut tx, sweep_id).await?;
            return Ok(Submitted {
                sweep_id,
                job_ids,
                replayed: true,
            });
        }
    }
    let sweep_id: i64 = sqlx::query_scalar(
        "INSERT INTO sweeps (name, spec, idempotency_key, request_hash) \
         VALUES (?1, ?2, ?3, ?4) RETURNING id",
    )
    .bind(new.name)
    .bind(new.spec_json)
    .bind(new.idempotency_key)
    .bind(new.request_hash)
    .fetch_one(&mut *tx)
    .await?;
    for (position, p) in new.jobs.iter().enumerate() {
        sqlx::query(
            "INSERT INTO jobs (sweep_id, position, params, content_hash, u_max) \
             VALUES (?1, ?2, ?3, ?4, ?5)",
        )
        .bind(sweep_id)
        .bind(position as i64)
        .bind(p.to_json())
        .bind(content_hash(p))
        .bind(p.to_spp(1).u_max())
        .execute(&mut *tx)
        .await?;
    }
    sqlx::query(include_str!("sql/reuse_sweep.sql"))
        .bind(sweep_id)
        .execute(&mut *tx)
        .await?;
    let job_ids = job_ids(&mut tx, sweep_id).await?;
    tx.commit().await?;
    Ok(Submitted {
        sweep_id,
        job_ids,
        replayed: false,
    })
}

/// A row of `jobs`.
#[derive(Clone, Debug, FromRow)]
pub struct JobRow {
    pub id: i64,
    pub sweep_id: i64,
    pub position: i64,
    pub params: String,
    pub content_hash: String,
    pub state: String,
    pub attempts: i64,
    pub worker: Option<String>,
    pub heartbeat_at: Option<f64>,
    pub increment: i64,
    pub u: f64,
    pub u_max: f64,
    pub created_at: f64,
    pub started_at: Option<f64>,
    pub finished_at: Option<f64>,
    pub solve_seconds: Option<f64>,
    pub error: Option<String>,
    /// The machine-readable kind of `error`.
    pub error_code: Option<String>,
    pub result_file: Option<String>,
    pub reused_from: Option<i64>,
    /// The Slurm task that holds (or last held) the job.
    pub slurm_job_id: Option<String>,
}

impl JobRow {
    pub fn state(&self) -> JobState {
        JobState::parse(&self.state).unwrap_or(JobState::Failed)
    }
}

/// A row of `sweeps`.
#[derive(Clone, Debug, FromRow)]
pub struct SweepRow {
    pub id: i64,
    pub name: String,
    pub created_at: f64,
    pub cancelled_at: Option<f64>,
}

pub async fn job(pool: &SqlitePool, id: i64) -> Result<Option<JobRow>, sqlx::Error> {
    sqlx::query_as("SELECT * FROM jobs WHERE id = ?1")
        .bind(id)
        .fetch_optional(pool)
        .await
}

pub async fn sweep_jobs(pool: &SqlitePool, sweep_id: i64) -> Result<Vec<JobRow>, sqlx::Error> {
    sqlx::query_as("SELECT * FROM jobs WHERE sweep_id = ?1 ORDER BY position")
        .bind(sweep_id)
        .fetch_all(pool)
        .await
}

pub async fn sweep(pool: &SqlitePool, id: i64) -> Result<Option<SweepRow>, sqlx::Error> {
    sqlx::query_as("SELECT id, name, created_at, cancelled_at FROM sweeps WHERE id = ?1")
        .bind(id)
        .fetch_optional(pool)
        .await
}

/// The spec sweep `id` was submitted with (JSON, as received).
pub async fn sweep_spec(pool: &SqlitePool, id: i64) -> Result<Option<String>, sqlx::Error> {
    sqlx::query_scalar("SELECT spec FROM sweeps WHERE id = ?1")
        .bind(id)
        .fetch_optional(pool)
        .await
}

/// Sweeps newest first, `limit` of them with ids below `before`.
pub async fn sweeps(
    pool: &SqlitePool,
    limit: i64,
    before: Option<i64>,
) -> Result<Vec<SweepRow>, sqlx::Error> {
    sqlx::query_as(
        "SELECT id, name, created_at, cancelled_at FROM sweeps \
         WHERE id < ?1 ORDER BY id DESC LIMIT ?2",
    )
    .bind(before.unwrap_or(i64::MAX))
    .bind(limit)
    .fetch_all(pool)
    .await
}

/// Jobs per state, of one sweep or (None) of all.
pub async fn state_counts(
    pool: &SqlitePool,
    sweep_id: Option<i64>,
) -> Result<Vec<(JobState, i64)>, sqlx::Error> {
    let rows: Vec<(String, i64)> = sqlx::query_as(
        "SELECT state, COUNT(*) FROM jobs WHERE ?1 IS NULL OR sweep_id = ?1 GROUP BY state",
    )
    .bind(sweep_id)
    .fetch_all(pool)
    .await?;
    Ok(JobState::ALL
        .into_iter()
        .map(|s| {
            let n = rows.iter().find(|(name, _)| name == s.as_str());
            (s, n.map_or(0, |(_, n)| *n))
        })
        .collect())
}

/// Number of succeeded jobs whose result is a twin's (content-hash reuse).
pub async fn reused_count(pool: &SqlitePool) -> Result<i64, sqlx::Error> {
    sqlx::query_scalar(
        "SELECT COUNT(*) FROM jobs WHERE state = 'succeeded' AND reused_from IS NOT NULL",
    )
    .fetch_one(pool)
    .await
}

/// Wall time (s) of every solve of a succeeded job, reused results excluded.
pub async fn solve_seconds(pool: &SqlitePool) -> Result<Vec<f64>, sqlx::Error> {
    sqlx::query_scalar(
        "SELECT COALESCE(solve_seconds, 0.0) FROM jobs \
         WHERE state = 'succeeded' AND reused_from IS NULL",
    )
    .fetch_all(pool)
    .await
}

/// Cancels the sweep's unfinished jobs; `None` if there is no such sweep.
pub async fn cancel_sweep(pool: &SqlitePool, sweep_id: i64) -> Result<Option<u64>, sqlx::Error> {
    let mut tx = pool.begin_with("BEGIN IMMEDIATE").await?;
    let found = sqlx::query(
        "UPDATE sweeps SET cancelled_at = COALESCE(cancelled_at, unixepoch('subsec')) \
         WHERE id = ?1",
    )
    .bind(sweep_id)
    .execute(&mut *tx)
    .await?;
    if found.rows_affected() == 0 {
        return Ok(None);
    }
    let n = sqlx::query(include_str!("sql/cancel_sweep.sql"))
        .bind(sweep_id)
        .execute(&mut *tx)
        .await?
        .rows_affected();
    tx.commit().await?;
    Ok(Some(n))
}
