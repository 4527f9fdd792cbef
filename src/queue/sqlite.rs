//! [`JobQueue`] on the service's SQLite database, plus the reaper of
//! orphaned jobs. One statement per operation, from `queue/sql/`.

use super::state::{transition, Event, JobState};
use super::{ClaimedJob, Completion, JobQueue, Lease, LeaseStatus, Progress, QueueError};
use crate::params::JobParams;
use sqlx::sqlite::SqliteQueryResult;
use sqlx::{Row, SqlitePool};
use std::time::Duration;

/// The error code of a job whose worker stopped without a word (no
/// heartbeat, or a process that is gone).
pub const WORKER_LOST: &str = "worker_lost";

/// The local queue: a handle on the database pool.
#[derive(Clone, Debug)]
pub struct SqliteQueue {
    pool: SqlitePool,
}

pub(super) fn held(r: SqliteQueryResult) -> LeaseStatus {
    if r.rows_affected() == 1 {
        LeaseStatus::Held
    } else {
        LeaseStatus::Lost
    }
}

/// `sql/complete.sql` bound to `lease` and `c`: marks the job succeeded
/// if the lease holds (run on the pool, or inside a transaction).
pub(super) fn complete_query(
    lease: &Lease,
    c: Completion,
) -> sqlx::query::Query<'static, sqlx::Sqlite, sqlx::sqlite::SqliteArguments> {
    sqlx::query(include_str!("sql/complete.sql"))
        .bind(lease.job_id)
        .bind(lease.worker.clone())
        .bind(lease.attempt)
        .bind(c.result_file)
        .bind(c.solve_seconds)
        .bind(c.progress.increment)
        .bind(c.progress.u)
}

/// A job found orphaned by [`SqliteQueue::reap`], and what became of it.
#[derive(Clone, Debug, PartialEq)]
pub struct Reaped {
    pub job_id: i64,
    pub worker: String,
    pub attempts: i64,
    pub to: JobState,
}

impl SqliteQueue {
    pub fn new(pool: SqlitePool) -> Self {
        SqliteQueue { pool }
    }

    pub fn pool(&self) -> &SqlitePool {
        &self.pool
    }

    async fn leased(&self, sql: &'static str, lease: &Lease) -> Result<LeaseStatus, QueueError> {
        let r = sqlx::query(sql)
            .bind(lease.job_id)
            .bind(lease.worker.clone())
            .bind(lease.attempt)
            .execute(&self.pool)
            .await?;
        Ok(held(r))
    }

    /// Queues again (or fails, on the last attempt) every running job whose
    /// worker stopped sending heartbeats `lease_timeout` ago; with
    /// `at_start`, also every job of a local worker of an earlier process
    /// (`own_prefix` is this process's worker-name prefix).
    pub async fn reap(
        &self,
        lease_timeout: Duration,
        at_start: bool,
        own_prefix: &str,
    ) -> Result<Vec<Reaped>, QueueError> {
        let rows = sqlx::query(include_str!("sql/orphans.sql"))
            .bind(lease_timeout.as_secs_f64())
            .bind(at_start)
            .bind(own_prefix.to_string())
            .fetch_all(&self.pool)
            .await?;
        let mut reaped = Vec::new();
        for row in rows {
            let lease = Lease {
                job_id: row.try_get("id")?,
                worker: row.try_get("worker")?,
                attempt: row.try_get("attempts")?,
            };
            let heartbeat: Option<f64> = row.try_get("heartbeat_at")?;
            let event = Event::Orphaned {
                attempts: lease.attempt,
            };
            let to = transition(JobState::Running, event).expect("running jobs can be orphaned");
            let why = format!(
                "attempt {} lost: worker {} stopped (last heartbeat at {} s since the epoch)",
                lease.attempt,
                lease.worker,
                heartbeat.map_or("never".into(), |t| format!("{t:.0}"))
            );
            let r = match to {
                JobState::Queued => sqlx::query(include_str!("sql/requeue_orphan.sql")),
                _ => sqlx::query(include_str!("sql/fail.sql")),
            }
            .bind(lease.job_id)
            .bind(lease.worker.clone())
            .bind(lease.attempt)
            .bind(if to == JobState::Failed {
                format!("{why}; failed after {} attempts", lease.attempt)
            } else {
                why
            })
            .bind(WORKER_LOST)
            .execute(&self.pool)
            .await?;
            if r.rows_affected() == 1 {
                reaped.push(Reaped {
                    job_id: lease.job_id,
                    worker: lease.worker,
                    attempts: lease.attempt,
                    to,
                });
            }
        }
        Ok(reaped)
    }
}

impl JobQueue for SqliteQueue {
    async fn claim(&self, worker: &str) -> Result<Option<ClaimedJob>, QueueError> {
        loop {
            let Some(row) = sqlx::query(include_str!("sql/claim.sql"))
                .bind(worker.to_string())
                .fetch_optional(&self.pool)
                .await?
            else {
                return Ok(None);
            };
            let lease = Lease {
                job_id: row.try_get("id")?,
                worker: worker.to_string(),
                attempt: row.try_get("attempts")?,
            };
            // Content-hash reuse: a twin may have succeeded while this one
            // waited (twins are never claimed while one of them runs).
            let reused = self
                .leased(include_str!("sql/reuse_claimed.sql"), &lease)
                .await?;
            if reused == LeaseStatus::Held {
                continue;
            }
            let json: String = row.try_get("params")?;
            let params =
                serde_json::from_str::<JobParams>(&json).map_err(|source| QueueError::Params {
                    job_id: lease.job_id,
                    source,
                })?;
            return Ok(Some(ClaimedJob {
                sweep_id: row.try_get("sweep_id")?,
                u_max: row.try_get("u_max")?,
                params,
                lease,
            }));
        }
    }

    async fn heartbeat(&self, lease: &Lease) -> Result<LeaseStatus, QueueError> {
        self.leased(include_str!("sql/heartbeat.sql"), lease).await
    }

    async fn report_progress(
        &self,
        lease: &Lease,
        progress: Progress,
    ) -> Result<LeaseStatus, QueueError> {
        let r = sqlx::query(include_str!("sql/progress.sql"))
            .bind(lease.job_id)
            .bind(lease.worker.clone())
            .bind(lease.attempt)
            .bind(progress.increment)
            .bind(progress.u)
            .execute(&self.pool)
            .await?;
        Ok(held(r))
    }

    async fn complete(&self, lease: &Lease, c: Completion) -> Result<LeaseStatus, QueueError> {
        let r = complete_query(lease, c).execute(&self.pool).await?;
        Ok(held(r))
    }

    async fn fail(
        &self,
        lease: &Lease,
        code: &str,
        reason: &str,
    ) -> Result<LeaseStatus, QueueError> {
        let r = sqlx::query(include_str!("sql/fail.sql"))
            .bind(lease.job_id)
            .bind(lease.worker.clone())
            .bind(lease.attempt)
            .bind(reason.to_string())
            .bind(code.to_string())
            .execute(&self.pool)
            .await?;
        Ok(held(r))
    }

    async fn release(&self, lease: &Lease) -> Result<LeaseStatus, QueueError> {
        self.leased(include_str!("sql/release.sql"), lease).await
    }
}
