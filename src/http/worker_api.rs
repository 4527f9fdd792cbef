//! The worker API (`/v1/worker/...`, wire format in `worker::protocol`):
//! remote workers claim jobs, report heartbeats and progress, upload the
//! result (`worker_upload.rs`), fail or give a job back. Each call maps
//! onto one [`JobQueue`] operation on the server's own queue, under the
//! lease the worker presents (`worker_lease.rs`); a lease that no longer
//! holds gets 409 `lease_lost` and changes nothing.

use super::worker_lease::{answer, body, lease, LeaseAnswers, WorkerApi};
use super::{worker_upload, ApiError, ErrorCode};
use crate::queue::{JobQueue, LeaseStatus, Progress};
use crate::sweep::SOLVER_VERSION;
use crate::worker::protocol::{
    ClaimRequest, ClaimResponse, FailBody, LeaseBody, ProgressBody, WorkerConfig,
};
use axum::extract::rejection::JsonRejection;
use axum::extract::{Path, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde_json::value::RawValue;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

/// The routes under `/v1/worker`, each with its documentation
/// (authentication is layered on by the caller).
pub fn routes() -> OpenApiRouter<WorkerApi> {
    OpenApiRouter::new()
        .routes(routes!(config))
        .routes(routes!(claim))
        .routes(routes!(heartbeat))
        .routes(routes!(progress))
        .routes(routes!(worker_upload::put_result))
        .routes(routes!(fail))
        .routes(routes!(release))
}

/// What a remote worker must match or use: solver version, frame stride,
/// progress interval, lease timeout.
#[utoipa::path(
    get,
    path = "/config",
    operation_id = "get_worker_config",
    tag = "worker",
    responses((status = 200, description = "The server's worker settings", body = WorkerConfig))
)]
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
            ErrorCode::BadWorkerName,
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
            ErrorCode::SolverVersionMismatch,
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
                ErrorCode::BadSlurmJobId,
                format!("slurm_job_id = {id:?} is not 1 to 64 visible ASCII characters"),
            )
            .with_field("slurm_job_id"));
        }
    }
    Ok(())
}

/// Claim the next queued job under a lease (job id, worker, attempt).
#[utoipa::path(
    post,
    path = "/claim",
    operation_id = "claim_job",
    tag = "worker",
    request_body = ClaimRequest,
    responses(
        (status = 200, description = "Claimed", body = ClaimResponse),
        (status = 204, description = "No job is queued"),
        (status = 422, description = "`bad_worker_name`, `solver_version_mismatch`, `bad_slurm_job_id`, `invalid_body`", body = ApiError),
    )
)]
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

/// The lease holder is alive.
#[utoipa::path(
    post,
    path = "/jobs/{id}/heartbeat",
    operation_id = "heartbeat_job",
    tag = "worker",
    params(("id" = u64, Path, description = "Job id")),
    request_body = LeaseBody,
    responses(LeaseAnswers)
)]
async fn heartbeat(
    State(api): State<WorkerApi>,
    Path(id): Path<String>,
    b: Result<Json<LeaseBody>, JsonRejection>,
) -> Result<StatusCode, ApiError> {
    let b = body(b)?;
    let lease = lease(&id, b.worker, b.attempt)?;
    answer(api.queue.heartbeat(&lease).await?, &lease)
}

/// Progress of the lease holder (also a heartbeat).
#[utoipa::path(
    post,
    path = "/jobs/{id}/progress",
    operation_id = "report_job_progress",
    tag = "worker",
    params(("id" = u64, Path, description = "Job id")),
    request_body = ProgressBody,
    responses(LeaseAnswers)
)]
async fn progress(
    State(api): State<WorkerApi>,
    Path(id): Path<String>,
    b: Result<Json<ProgressBody>, JsonRejection>,
) -> Result<StatusCode, ApiError> {
    let b = body(b)?;
    if b.increment < 0 || !b.u.is_finite() {
        return Err(ApiError::unprocessable(
            ErrorCode::BadProgress,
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

/// The lease holder gives up: the job fails with the reason (not retried).
#[utoipa::path(
    post,
    path = "/jobs/{id}/fail",
    operation_id = "fail_job",
    tag = "worker",
    params(("id" = u64, Path, description = "Job id")),
    request_body = FailBody,
    responses(LeaseAnswers)
)]
async fn fail(
    State(api): State<WorkerApi>,
    Path(id): Path<String>,
    b: Result<Json<FailBody>, JsonRejection>,
) -> Result<StatusCode, ApiError> {
    let b = body(b)?;
    if !is_code(&b.code) {
        return Err(ApiError::unprocessable(
            ErrorCode::InvalidErrorCode,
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

/// The lease holder gives the job back unfinished (shutdown); it is queued
/// again and the attempt does not count.
#[utoipa::path(
    post,
    path = "/jobs/{id}/release",
    operation_id = "release_job",
    tag = "worker",
    params(("id" = u64, Path, description = "Job id")),
    request_body = LeaseBody,
    responses(LeaseAnswers)
)]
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
