//! `POST /v1/discrepancy`: the discrepancy workflow as a durable job. The
//! body carries the measured files (the server cannot read the client's
//! folder): `{"files": [{"name", "text"}], "mesh_size"?,
//! "substrate_element"?, "final_mesh_size"?, "final_substrate_element"?}`.
//! Everything is checked before the answer (`discrepancy::request`): 422
//! names the file and line, the header or the mesh option at fault; 413
//! past the file limit or when the workflow could run more simulations
//! than a sweep may have. Accepted, it is a `queued` row in the database
//! (202): the runner starts it when a workflow slot is free, and it
//! survives restarts (a workflow interrupted by a crash starts again; on
//! its third interrupted start it fails, with the reason).
//!
//! `GET /v1/discrepancy/{id}`: state (`queued`, `running`, `succeeded`,
//! `failed`), attempts, progress (fraction and stage), the verdict and
//! gaps when done, the error when failed; `/report.json` and `/report.md`:
//! 409 until done.

use super::{json, parse_id, redact_dir, ApiError, AppState, ErrorCode};
use crate::discrepancy::queue::{self, WorkflowRow};
use crate::discrepancy::request::{RequestError, RequestLimits, WorkflowRequest};
use crate::discrepancy::Settings;
use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::{Path, State};
use axum::http::{header, StatusCode};
use axum::response::IntoResponse;
use axum::Json;
use serde::Serialize;

/// A discrepancy workflow as the API shows it: `state` is `queued`,
/// `running`, `succeeded` or `failed`.
#[derive(Debug, Serialize, utoipa::ToSchema)]
#[schema(as = DiscrepancyJob)]
pub struct WorkflowView {
    pub id: i64,
    pub state: String,
    pub attempts: i64,
    pub progress: f64,
    pub stage: String,
    pub verdict: Option<String>,
    pub gap_before: Option<f64>,
    pub gap_after: Option<f64>,
    pub error: Option<String>,
    pub created_at: Option<String>,
    pub finished_at: Option<String>,
}

fn view(state: &AppState, row: WorkflowRow) -> WorkflowView {
    let data_dir = &state.settings.data_dir;
    WorkflowView {
        id: row.id,
        state: row.state,
        attempts: row.attempts,
        progress: row.progress,
        stage: row.stage,
        verdict: row.verdict,
        gap_before: row.gap_before,
        gap_after: row.gap_after,
        error: row.error.map(|e| redact_dir(&e, data_dir)),
        created_at: super::views::time(Some(row.created_at)),
        finished_at: super::views::time(row.finished_at),
    }
}

impl From<RequestError> for ApiError {
    fn from(e: RequestError) -> Self {
        let field = e.field();
        let code = match &e {
            RequestError::NoFiles => ErrorCode::NoMeasuredFiles,
            RequestError::TooManyFiles { .. } => ErrorCode::TooManyFiles,
            RequestError::TooManyJobs { .. } => ErrorCode::WorkflowTooLarge,
            RequestError::BadName { .. } | RequestError::DuplicateName { .. } => {
                ErrorCode::InvalidName
            }
            RequestError::File { .. } | RequestError::Radius { .. } => {
                ErrorCode::InvalidMeasuredFile
            }
            RequestError::Mesh { .. } | RequestError::Job { .. } => ErrorCode::InvalidParams,
        };
        let status = match &e {
            RequestError::TooManyFiles { .. } | RequestError::TooManyJobs { .. } => {
                StatusCode::PAYLOAD_TOO_LARGE
            }
            _ => StatusCode::UNPROCESSABLE_ENTITY,
        };
        let err = ApiError::new(status, code, e.to_string());
        match field {
            Some(f) => err.with_field(f),
            None => err,
        }
    }
}

/// The body as a request: a JSON object, no repeated keys, files as
/// objects, no unknown fields.
fn parse_request(body: &[u8]) -> Result<WorkflowRequest, ApiError> {
    const WHAT: &str = "discrepancy request";
    let object = json::object(body, WHAT)?;
    json::entries_are_objects(&object, "files", WHAT)?;
    json::typed(object).map_err(|e| {
        ApiError::unprocessable(
            ErrorCode::InvalidBody,
            format!("the {WHAT} is not valid: {e}"),
        )
    })
}

fn limits(state: &AppState) -> RequestLimits {
    RequestLimits {
        max_files: state.settings.limits.max_workflow_files,
        max_jobs: state.settings.max_jobs_per_sweep,
    }
}

/// Checks the request in full (parsing and aligning the files is CPU
/// work: on a blocking thread) and returns it as stored JSON.
async fn validate(request: WorkflowRequest, limits: RequestLimits) -> Result<String, ApiError> {
    tokio::task::spawn_blocking(move || {
        request.plan(&Settings::default(), &limits)?;
        serde_json::to_string(&request).map_err(ApiError::internal)
    })
    .await
    .map_err(ApiError::internal)?
}

/// Start the discrepancy workflow on posted measured files.
///
/// Everything is checked before the answer: 422 names the file and line,
/// the header or the mesh option at fault; 413 past the file limit or when
/// the workflow could run more simulations than a sweep may have.
/// Accepted, the workflow is queued and survives restarts.
#[utoipa::path(
    post,
    path = "/v1/discrepancy",
    operation_id = "create_discrepancy",
    tag = "discrepancy",
    request_body = WorkflowRequest,
    responses(
        (status = 202, description = "The workflow job, queued", body = WorkflowView,
            headers(("location" = String, description = "/v1/discrepancy/{id}"))),
        (status = 413, description = "`too_many_files`, `workflow_too_large`, `body_too_large`", body = ApiError),
        (status = 422, description = "`no_measured_files`, `invalid_measured_file`, `invalid_name`, `invalid_params`, `invalid_body`", body = ApiError),
    )
)]
pub async fn create(
    State(state): State<AppState>,
    body: Result<Bytes, BytesRejection>,
) -> Result<impl IntoResponse, ApiError> {
    let body = body.map_err(|r| ApiError::body_rejection(r, state.settings.max_body_bytes))?;
    let request = parse_request(&body)?;
    let stored = validate(request, limits(&state)).await?;
    let id = queue::insert(&state.db, &stored).await?;
    tracing::info!(workflow = id, "discrepancy workflow queued");
    state.workflows.wake.notify_one();
    let row = find(&state, &id.to_string()).await?;
    let location = format!("/v1/discrepancy/{id}");
    Ok((
        StatusCode::ACCEPTED,
        [(header::LOCATION, location)],
        Json(view(&state, row)),
    ))
}

async fn find(state: &AppState, raw: &str) -> Result<WorkflowRow, ApiError> {
    let id = parse_id("discrepancy job", raw)?;
    queue::get(&state.db, id).await?.ok_or_else(|| {
        ApiError::not_found(
            ErrorCode::NotFound,
            format!("there is no discrepancy job {id}"),
        )
    })
}

/// State, progress, verdict and gaps of a discrepancy job.
#[utoipa::path(
    get,
    path = "/v1/discrepancy/{id}",
    operation_id = "get_discrepancy",
    tag = "discrepancy",
    params(("id" = u64, Path, description = "Discrepancy job id")),
    responses(
        (status = 200, description = "The workflow job", body = WorkflowView),
        (status = 404, description = "`not_found`", body = ApiError),
    )
)]
pub async fn show(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<WorkflowView>, ApiError> {
    let row = find(&state, &id).await?;
    Ok(Json(view(&state, row)))
}

/// The report of a succeeded workflow, or 409 with its state.
async fn report_of(state: &AppState, raw: &str, markdown: bool) -> Result<String, ApiError> {
    let v = view(state, find(state, raw).await?);
    match v.state.as_str() {
        "succeeded" => queue::report(&state.db, v.id, markdown)
            .await?
            .ok_or_else(|| ApiError::internal(format!("workflow {} has no report", v.id))),
        "failed" => Err(ApiError::conflict(
            ErrorCode::WorkflowFailed,
            format!(
                "discrepancy job {} failed: {}",
                v.id,
                v.error.as_deref().unwrap_or("no reason recorded")
            ),
        )),
        _ => Err(ApiError::conflict(
            ErrorCode::NotFinished,
            format!("discrepancy job {} is {} ({})", v.id, v.state, v.stage),
        )),
    }
}

/// report.json of a finished discrepancy job (verdict, ranking, fitted
/// parameters, gaps before and after, per configuration).
#[utoipa::path(
    get,
    path = "/v1/discrepancy/{id}/report.json",
    operation_id = "get_discrepancy_report_json",
    tag = "discrepancy",
    params(("id" = u64, Path, description = "Discrepancy job id")),
    responses(
        (status = 200, description = "The report", body = Object, content_type = "application/json"),
        (status = 404, description = "`not_found`", body = ApiError),
        (status = 409, description = "`not_finished`, `workflow_failed`", body = ApiError),
    )
)]
pub async fn report_json(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<impl IntoResponse, ApiError> {
    let text = report_of(&state, &id, false).await?;
    Ok(([(header::CONTENT_TYPE, "application/json")], text))
}

/// report.md of a finished discrepancy job (verdict, ranking, fitted
/// parameters, gaps before and after, per configuration).
#[utoipa::path(
    get,
    path = "/v1/discrepancy/{id}/report.md",
    operation_id = "get_discrepancy_report_md",
    tag = "discrepancy",
    params(("id" = u64, Path, description = "Discrepancy job id")),
    responses(
        (status = 200, description = "The report", body = String, content_type = "text/markdown"),
        (status = 404, description = "`not_found`", body = ApiError),
        (status = 409, description = "`not_finished`, `workflow_failed`", body = ApiError),
    )
)]
pub async fn report_md(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<impl IntoResponse, ApiError> {
    let text = report_of(&state, &id, true).await?;
    Ok((
        [(header::CONTENT_TYPE, "text/markdown; charset=utf-8")],
        text,
    ))
}
