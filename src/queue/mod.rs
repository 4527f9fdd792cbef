//! The durable job queue: SQLite tables `sweeps` and `jobs`
//! (`migrations/`), job states as a pure transition function ([`state`]),
//! and the worker's contract with the queue ([`JobQueue`]).
//!
//! The contract is deliberately narrow (claim, heartbeat, report progress,
//! complete, fail, and release at shutdown) and speaks only plain data
//! (job id, parameters, a lease), so that a remote worker, for example a
//! Slurm array task pulling jobs over HTTP, can implement the same trait
//! against this service without a redesign. [`SqliteQueue`] is the local
//! implementation; each operation is one SQL statement in `queue/sql/`.
//! A remote worker (`spp worker`) implements the same trait over the
//! worker API (`worker::http_queue`), and the server side of that API
//! completes its jobs with the uploaded file ([`remote`]).

mod remote;
pub mod sqlite;
pub mod state;
pub mod store;
#[cfg(test)]
mod tests;

use crate::params::JobParams;
use std::future::Future;

pub use sqlite::SqliteQueue;
pub use state::{transition, Event, JobState};

/// A job a worker has claimed.
#[derive(Clone, Debug)]
pub struct ClaimedJob {
    pub lease: Lease,
    pub sweep_id: i64,
    pub params: JobParams,
    /// Driver travel of this job (mm), the end of its progress scale.
    pub u_max: f64,
}

/// Who holds a running job: the job, the worker's name and the attempt
/// number of this claim. Every later call must present it; a stale lease
/// (the job was cancelled, or reaped and claimed again) changes nothing.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Lease {
    pub job_id: i64,
    pub worker: String,
    pub attempt: i64,
}

/// How far a running job is.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Progress {
    /// Converged increments.
    pub increment: i64,
    /// Driver displacement (mm).
    pub u: f64,
}

/// A finished solve.
#[derive(Clone, Debug)]
pub struct Completion {
    /// File name of the result under `<data-dir>/results`.
    pub result_file: String,
    /// Wall time of the solve (s).
    pub solve_seconds: f64,
    pub progress: Progress,
}

/// Whether the caller still holds its lease.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LeaseStatus {
    Held,
    /// Cancelled, or reaped: stop working on the job.
    Lost,
}

#[derive(Debug, thiserror::Error)]
pub enum QueueError {
    #[error("database: {0}")]
    Db(#[from] sqlx::Error),
    #[error("job {job_id} has unreadable parameters in the database: {source}")]
    Params {
        job_id: i64,
        source: serde_json::Error,
    },
    #[error("{}: {source}", path.display())]
    File {
        path: std::path::PathBuf,
        source: std::io::Error,
    },
    /// A call of the worker API failed (`status` 0: no answer).
    #[error("{call} at the server: {}", remote_failure(*.status, .message))]
    Remote {
        call: &'static str,
        status: u16,
        message: String,
    },
}

fn remote_failure(status: u16, message: &str) -> String {
    match status {
        0 => format!("no answer: {message}"),
        s => format!("HTTP {s}: {message}"),
    }
}

/// What a worker needs from the queue, and nothing more.
pub trait JobQueue: Clone + Send + Sync + 'static {
    /// Takes the next queued job, or `None` when there is none.
    fn claim(
        &self,
        worker: &str,
    ) -> impl Future<Output = Result<Option<ClaimedJob>, QueueError>> + Send;
    /// The worker is alive and still on the job.
    fn heartbeat(
        &self,
        lease: &Lease,
    ) -> impl Future<Output = Result<LeaseStatus, QueueError>> + Send;
    /// Progress; also a heartbeat.
    fn report_progress(
        &self,
        lease: &Lease,
        progress: Progress,
    ) -> impl Future<Output = Result<LeaseStatus, QueueError>> + Send;
    /// The job succeeded; its result file is in place.
    fn complete(
        &self,
        lease: &Lease,
        completion: Completion,
    ) -> impl Future<Output = Result<LeaseStatus, QueueError>> + Send;
    /// The job failed for `reason`, of kind `code` (machine-readable, snake
    /// case); not retried: solver errors repeat.
    fn fail(
        &self,
        lease: &Lease,
        code: &str,
        reason: &str,
    ) -> impl Future<Output = Result<LeaseStatus, QueueError>> + Send;
    /// The worker gives the job back unfinished (shutdown); it is queued
    /// again and the attempt does not count.
    fn release(
        &self,
        lease: &Lease,
    ) -> impl Future<Output = Result<LeaseStatus, QueueError>> + Send;
}
