//! The worker API's wire format, shared by the server (`http::worker_api`)
//! and the remote worker (`worker::http_queue`). Every call but `config`
//! and `claim` names a job in its path and carries the lease (worker name
//! and attempt) in its body or query; a lease that no longer holds gets
//! 409 `lease_lost` and changes nothing. All calls need
//! `Authorization: Bearer <worker token>`.
//!
//! ```text
//! GET  /v1/worker/config                 -> WorkerConfig
//! POST /v1/worker/claim        ClaimRequest -> 200 ClaimResponse | 204 (nothing queued)
//! POST /v1/worker/jobs/{id}/heartbeat  LeaseBody    -> 204 | 409
//! POST /v1/worker/jobs/{id}/progress   ProgressBody -> 204 | 409
//! PUT  /v1/worker/jobs/{id}/result?ResultQuery  body: the HDF5 file -> 204 | 409 | 422
//! POST /v1/worker/jobs/{id}/fail       FailBody     -> 204 | 409
//! POST /v1/worker/jobs/{id}/release    LeaseBody    -> 204 | 409
//! ```

use serde::{Deserialize, Serialize};
use serde_json::value::RawValue;
use utoipa::{IntoParams, ToSchema};

/// What a worker must match or use: it refuses a server of another solver
/// version (content hashes would name results it did not compute), and
/// writes result files with the server's frame stride, so they are the
/// files the local pool would write.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
pub struct WorkerConfig {
    pub solver_version: String,
    pub frame_stride: usize,
    pub progress_interval_seconds: f64,
    pub lease_timeout_seconds: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ClaimRequest {
    /// Unique per worker process; names starting `local:` are the
    /// server's own pool's and refused.
    pub worker: String,
    pub solver_version: String,
    /// `SLURM_JOB_ID` (or `<array job>_<task>`) of the task, inside Slurm.
    #[serde(default)]
    pub slurm_job_id: Option<String>,
}

#[derive(Debug, Serialize, Deserialize, ToSchema)]
pub struct ClaimResponse {
    pub job_id: i64,
    pub attempt: i64,
    pub sweep_id: i64,
    pub u_max: f64,
    /// The job's parameters exactly as stored (the text the local pool
    /// parses), so both parse the same numbers.
    #[schema(value_type = crate::params::JobParams)]
    pub params: Box<RawValue>,
}

/// The lease a call is made under.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(as = Lease)]
pub struct LeaseBody {
    pub worker: String,
    pub attempt: i64,
}

/// The lease and the job's progress.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(as = LeaseProgress)]
pub struct ProgressBody {
    pub worker: String,
    pub attempt: i64,
    pub increment: i64,
    /// Driver displacement (mm).
    pub u: f64,
}

/// The lease and why the job failed.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(as = LeaseFailure)]
pub struct FailBody {
    pub worker: String,
    pub attempt: i64,
    pub reason: String,
    /// The failure's machine-readable kind (`simulation::error_code`),
    /// stored as the job's `error_code`; a worker that sends none says
    /// `internal`.
    #[serde(default = "internal")]
    pub code: String,
}

fn internal() -> String {
    "internal".into()
}

/// Query of the upload; the body is the finished result file.
#[derive(Clone, Debug, Serialize, Deserialize, IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct ResultQuery {
    /// The lease's worker name.
    pub worker: String,
    /// The lease's attempt.
    pub attempt: i64,
    /// SHA-256 of the body, 64 lowercase hex digits; the server stores the
    /// file only if its own digest of what arrived matches.
    pub sha256: String,
    /// Wall time of the solve (s).
    pub solve_seconds: f64,
    /// Converged increments.
    pub increment: i64,
    /// Final driver displacement (mm).
    pub u: f64,
}

/// Lowercase hex of a digest.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}
