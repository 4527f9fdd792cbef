//! What the worker handlers share: their state, the lease a call names
//! (job id from the path, worker and attempt from the body or query), and
//! the answer a lease status gives (204, or 409 `lease_lost`).

use super::{parse_id, ApiError, ErrorCode};
use crate::config::Settings;
use crate::queue::{Lease, LeaseStatus, QueueError, SqliteQueue};
use crate::worker::PoolHandle;
use axum::extract::rejection::JsonRejection;
use axum::http::StatusCode;
use axum::Json;
use std::collections::HashSet;
use std::sync::{Arc, Mutex};

/// What the worker handlers share.
#[derive(Clone)]
pub struct WorkerApi {
    pub queue: SqliteQueue,
    pub settings: Arc<Settings>,
    /// Woken when a job is given back, so a local claimer looks at once.
    pub wake: Arc<PoolHandle>,
    /// Jobs whose result is being received now (one upload per job).
    pub uploads: Arc<Mutex<HashSet<i64>>>,
}

impl From<QueueError> for ApiError {
    fn from(e: QueueError) -> Self {
        match e {
            QueueError::Db(e) => e.into(),
            e => ApiError::internal(e),
        }
    }
}

pub(super) fn body<T>(body: Result<Json<T>, JsonRejection>) -> Result<T, ApiError> {
    body.map(|Json(t)| t)
        .map_err(|r| ApiError::new(r.status(), ErrorCode::InvalidBody, r.body_text()))
}

/// The lease named by the path and the worker's name and attempt.
pub(super) fn lease(raw_id: &str, worker: String, attempt: i64) -> Result<Lease, ApiError> {
    Ok(Lease {
        job_id: parse_id("job", raw_id)?,
        worker,
        attempt,
    })
}

/// The answers of a call made under a lease, as the OpenAPI document
/// lists them (`responses(LeaseAnswers)`): what [`lease`], [`body`] and
/// [`answer`] give. Never built: its variants describe the answers.
#[derive(utoipa::IntoResponses)]
#[allow(dead_code)]
pub(super) enum LeaseAnswers {
    #[response(status = 204, description = "Done; the lease holds")]
    Held,
    #[response(status = 404, description = "`not_found`: no such job id")]
    NoJob(ApiError),
    #[response(status = 409, description = "`lease_lost`: drop the job")]
    Lost(ApiError),
    #[response(
        status = 422,
        description = "`invalid_body`; `bad_progress` (progress), `invalid_error_code` (fail)"
    )]
    Invalid(ApiError),
}

/// 204 while the lease holds, else 409 `lease_lost`.
pub(super) fn answer(status: LeaseStatus, lease: &Lease) -> Result<StatusCode, ApiError> {
    match status {
        LeaseStatus::Held => Ok(StatusCode::NO_CONTENT),
        LeaseStatus::Lost => Err(ApiError::conflict(
            ErrorCode::LeaseLost,
            format!(
                "job {} is not held by worker {:?} on attempt {}: it was cancelled or \
                 finished, or its lease lapsed and it was queued again; drop it",
                lease.job_id, lease.worker, lease.attempt
            ),
        )),
    }
}
