//! `GET /v1/jobs/{id}`: state, parameters, progress, timings, attempts and
//! the error of a failed job.

use super::views::{job_view, now_secs, JobView};
use super::{parse_id, ApiError, AppState, ErrorCode};
use crate::queue::store::{self, JobRow};
use axum::extract::{Path, State};
use axum::Json;

pub(super) async fn find(state: &AppState, raw: &str) -> Result<JobRow, ApiError> {
    let id = parse_id("job", raw)?;
    store::job(&state.db, id)
        .await?
        .ok_or_else(|| ApiError::not_found(ErrorCode::NotFound, format!("there is no job {id}")))
}

/// A job: state, parameters, progress, timings, attempts, error.
#[utoipa::path(
    get,
    path = "/v1/jobs/{id}",
    operation_id = "get_job",
    tag = "jobs",
    params(("id" = u64, Path, description = "Job id")),
    responses(
        (status = 200, description = "The job", body = JobView),
        (status = 404, description = "`not_found`", body = ApiError),
    )
)]
pub async fn show(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<JobView>, ApiError> {
    let job = find(&state, &id).await?;
    Ok(Json(super::sweeps::redacted(
        job_view(&job, now_secs()),
        &state,
    )))
}
