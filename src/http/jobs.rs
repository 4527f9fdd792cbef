//! `GET /v1/jobs/{id}`: state, parameters, progress, timings, attempts and
//! the error of a failed job.

use super::views::{job_view, now_secs, JobView};
use super::{parse_id, ApiError, AppState};
use crate::queue::store::{self, JobRow};
use axum::extract::{Path, State};
use axum::Json;

pub(super) async fn find(state: &AppState, raw: &str) -> Result<JobRow, ApiError> {
    let id = parse_id("job", raw)?;
    store::job(&state.db, id)
        .await?
        .ok_or_else(|| ApiError::not_found("not_found", format!("there is no job {id}")))
}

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
