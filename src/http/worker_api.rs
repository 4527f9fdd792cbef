//! The worker API (`/v1/worker/...`, wire format in `worker::protocol`):
//! remote workers claim jobs, report heartbeats and progress, upload the
//! result (`worker_upload.rs`), fail or give a job back. Each call maps
//! onto one [`JobQueue`] operation on the server's own queue, under the
//! lease the worker presents (`worker_lease.rs`); a lease that no longer
//! holds gets 409 `lease_lost` and changes nothing.

use super::worker_lease::{answer, body, lease, WorkerApi};
use super::{worker_upload, ApiError};
use crate::queue::{JobQueue, LeaseStatus, Progress};
use crate::sweep::SOLVER_VERSION;
use crate::worker::protocol::{
    ClaimRequest, ClaimResponse, FailBody, LeaseBody, ProgressBody, WorkerConfig,
};
use axum::extract::rejection::JsonRejection;
use axum::extract::{Path, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post, put};
use axum::{Json, Router};
use serde_json::value::RawValue;

/// The routes under `/v1/worker` (authentication is layered on by the
/// caller).
pub fn router<S>(api: WorkerApi) -> Router<S> {
    Router::new()
        .route("/config", get(config))
        .route("/claim", post(claim))
        .route("/jobs/{id}/heartbeat", post(heartbeat))
        .route("/jobs/{id}/progress", post(progress))
        .route("/jobs/{id}/result", put(worker_upload::put_result))
        .route("/jobs/{id}/fail", post(fail))
        .route("/jobs/{id}/release", post(release))
        .with_state(api)
}

async fn config(State(api): State<WorkerApi>) -> Json<WorkerConfig> {
    Json(WorkerConfig {
        solver_version: SOLVER_VERSION.into(),
        frame_stride: api.settings.frame_stride,
        progress_interval_seconds: api.settings.progress_interval.as_secs_f64(),
        lease_timeout_seconds: api.settings.lease_timeout.as_secs_f64(),
    })
}

fn check_claim(req: &ClaimRequest) -> Result<(), ApiError> {
    let visible = |s: &str, max: usize| {
        !s.is_empty() && s.len() <= max && s.chars().all(|c| c.is_ascii_graphic())
    };
    if !visible(&req.worker, 200) || req.worker.starts_with("local:") {
        return Err(ApiError::unprocessable(
            "bad_worker_name",
            format!(
                "worker = {:?}: a worker name is 1 to 200 visible ASCII characters and does \
                 not start with `local:` (the server's own pool)",
                req.worker
            ),
        )
        .with_field("worker"));
    }
    if req.solver_version != SOLVER_VERSION {
        return Err(ApiError::unprocessable(
            "solver_version_mismatch",
            format!(
                "the worker runs solver {} and the server {}: results of one would be \
                 filed under the other's content hashes; run the server's build",
                req.solver_version, SOLVER_VERSION
            ),
        )
        .with_field("solver_version"));
    }
    if let Some(id) = &req.slurm_job_id {
        if !visible(id, 64) {
            return Err(ApiError::unprocessable(
                "bad_slurm_job_id",
                format!("slurm_job_id = {id:?} is not 1 to 64 visible ASCII characters"),
            )
            .with_field("slurm_job_id"));
        }
    }
    Ok(())
}

async fn claim(
    State(api): State<WorkerApi>,
    req: Result<Json<ClaimRequest>, JsonRejection>,
) -> Result<Response, ApiError> {
    let req = body(req)?;
    check_claim(&req)?;
    // A claim whose lease is gone before its parameters are read (a sweep
    // cancelled in between) is simply not handed out; claim again.
    loop {
        let Some(job) = api.queue.claim(&req.worker).await? else {
            return Ok(StatusCode::NO_CONTENT.into_response());
        };
        let lease = job.lease;
        let Some(params) = api
            .queue
            .record_claim(&lease, req.slurm_job_id.as_deref())
            .await?
        else {
            continue;
        };
        tracing::info!(
            job = lease.job_id,
            attempt = lease.attempt,
            worker = lease.worker,
            slurm_job_id = ?req.slurm_job_id,
            "claimed by a remote worker"
        );
        let params = RawValue::from_string(params).map_err(ApiError::internal)?;
        return Ok(Json(ClaimResponse {
            job_id: lease.job_id,
            attempt: lease.attempt,
            sweep_id: job.sweep_id,
            u_max: job.u_max,
            params,
        })
        .into_response());
    }
}

async fn heartbeat(
    State(api): State<WorkerApi>,
    Path(id): Path<String>,
    b: Result<Json<LeaseBody>, JsonRejection>,
) -> Result<StatusCode, ApiError> {
    let b = body(b)?;
    let lease = lease(&id, b.worker, b.attempt)?;
    answer(api.queue.heartbeat(&lease).await?, &lease)
}

async fn progress(
    State(api): State<WorkerApi>,
    Path(id): Path<String>,
    b: Result<Json<ProgressBody>, JsonRejection>,
) -> Result<StatusCode, ApiError> {
    let b = body(b)?;
    if b.increment < 0 || !b.u.is_finite() {
        return Err(ApiError::unprocessable(
            "bad_progress",
            format!(
                "increment = {} and u = {} must be a count and a finite displacement",
                b.increment, b.u
            ),
        ));
    }
    let lease = lease(&id, b.worker, b.attempt)?;
    let p = Progress {
        increment: b.increment,
        u: b.u,
    };
    answer(api.queue.report_progress(&lease, p).await?, &lease)
}

/// Longest failure reason stored (bytes); the rest is cut.
const MAX_REASON: usize = 8 << 10;

async fn fail(
    State(api): State<WorkerApi>,
    Path(id): Path<String>,
    b: Result<Json<FailBody>, JsonRejection>,
) -> Result<StatusCode, ApiError> {
    let b = body(b)?;
    if !is_code(&b.code) {
        return Err(ApiError::unprocessable(
            "invalid_error_code",
            format!(
                "code {:?} is not an error code: 1 to 40 lowercase letters and underscores",
                b.code
            ),
        ));
    }
    let lease = lease(&id, b.worker, b.attempt)?;
    let mut reason = b.reason;
    if reason.len() > MAX_REASON {
        let mut cut = MAX_REASON;
        while !reason.is_char_boundary(cut) {
            cut -= 1;
        }
        reason.truncate(cut);
    }
    tracing::warn!(
        job = lease.job_id,
        worker = lease.worker,
        "failed remotely: {reason}"
    );
    answer(api.queue.fail(&lease, &b.code, &reason).await?, &lease)
}

/// An error code: 1 to 40 lowercase ASCII letters and underscores,
/// starting with a letter.
fn is_code(code: &str) -> bool {
    code.len() <= 40
        && code.starts_with(|c: char| c.is_ascii_lowercase())
        && code.chars().all(|c| c.is_ascii_lowercase() || c == '_')
}

async fn release(
    State(api): State<WorkerApi>,
    Path(id): Path<String>,
    b: Result<Json<LeaseBody>, JsonRejection>,
) -> Result<StatusCode, ApiError> {
    let b = body(b)?;
    let lease = lease(&id, b.worker, b.attempt)?;
    let status = api.queue.release(&lease).await?;
    if status == LeaseStatus::Held {
        tracing::info!(
            job = lease.job_id,
            worker = lease.worker,
            "given back by a remote worker"
        );
        api.wake.wake.notify_one();
    }
    answer(status, &lease)
}
