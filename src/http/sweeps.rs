//! `/v1/sweeps`: submit (validated, idempotent by `Idempotency-Key`),
//! list (paged, newest first), show (counts, progress, time left), list
//! jobs, cancel.

use super::views::{job_view, now_secs, sweep_view, JobView, SweepView};
use super::{json, parse_id, redact_dir, ApiError, AppState, ErrorCode};
use crate::queue::store::{self, NewSweep};
use crate::sweep::SweepSpec;
use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::{Path, Query, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode};
use axum::response::IntoResponse;
use axum::Json;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use utoipa::{IntoParams, ToSchema};

/// The sweep made (or replayed) and its jobs' ids in sweep order.
#[derive(Serialize, ToSchema)]
pub struct Created {
    pub id: i64,
    pub jobs: Vec<i64>,
    pub count: usize,
}

/// `unknown field `x`, expected ...` -> `x`.
fn unknown_field(message: &str) -> Option<String> {
    let rest = message.strip_prefix("unknown field `")?;
    Some(rest.split('`').next()?.to_string())
}

/// Submit a sweep.
///
/// Every job is validated (SPEC section 1 ranges). A job whose parameters
/// and solver version match a succeeded job reuses its result.
#[utoipa::path(
    post,
    path = "/v1/sweeps",
    operation_id = "create_sweep",
    tag = "sweeps",
    params(
        ("Idempotency-Key" = Option<String>, Header, description = "A repeated POST with the same key and body returns the same sweep (header `idempotent-replayed: true`); the same key with another body is 422 `idempotency_key_reused`")
    ),
    request_body = SweepSpec,
    responses(
        (status = 201, description = "Created (or replayed)", body = Created,
            headers(("location" = String, description = "/v1/sweeps/{id}"))),
        (status = 400, description = "`bad_idempotency_key`", body = ApiError),
        (status = 413, description = "`sweep_too_large`, `body_too_large`", body = ApiError),
        (status = 422, description = "`invalid_params` (with `errors`), `unknown_field`, `invalid_body`, `empty_list`, `zip_length_mismatch`, `overlapping_field`, `invalid_name`, `idempotency_key_reused`", body = ApiError),
    )
)]
pub async fn create(
    State(state): State<AppState>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<impl IntoResponse, ApiError> {
    let limit = state.settings.max_body_bytes;
    let body = body.map_err(|r| ApiError::body_rejection(r, limit))?;
    let key = match headers.get("idempotency-key") {
        None => None,
        Some(v) => match v.to_str() {
            Ok(k) if !k.is_empty() && k.len() <= 255 => Some(k.to_string()),
            _ => {
                return Err(ApiError::new(
                    StatusCode::BAD_REQUEST,
                    ErrorCode::BadIdempotencyKey,
                    "the Idempotency-Key header must be 1 to 255 visible ASCII characters",
                ))
            }
        },
    };
    let spec: SweepSpec = json::typed(json::object(&body, "sweep spec")?).map_err(|e| {
        let message = e.to_string();
        let field = unknown_field(&message);
        let err = ApiError::unprocessable(
            if field.is_some() {
                ErrorCode::UnknownField
            } else {
                ErrorCode::InvalidBody
            },
            format!("the sweep spec is not valid: {message}"),
        );
        match field {
            Some(f) => err.with_field(f),
            None => err,
        }
    })?;
    let jobs = spec.expand(state.settings.max_jobs_per_sweep)?;
    let request_hash: String = Sha256::digest(&body)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    let submitted = store::submit(
        &state.db,
        NewSweep {
            name: spec.name.clone(),
            spec_json: serde_json::to_string(&spec).map_err(ApiError::internal)?,
            idempotency_key: key,
            request_hash,
            jobs,
        },
    )
    .await?;
    if !submitted.replayed {
        tracing::info!(
            sweep = submitted.sweep_id,
            jobs = submitted.job_ids.len(),
            "sweep submitted"
        );
        state.pool.wake.notify_one();
    }
    let mut headers = HeaderMap::new();
    let location = format!("/v1/sweeps/{}", submitted.sweep_id);
    headers.insert(
        "location",
        HeaderValue::from_str(&location).map_err(ApiError::internal)?,
    );
    if submitted.replayed {
        headers.insert("idempotent-replayed", HeaderValue::from_static("true"));
    }
    let body = Created {
        id: submitted.sweep_id,
        count: submitted.job_ids.len(),
        jobs: submitted.job_ids,
    };
    Ok((StatusCode::CREATED, headers, Json(body)))
}

#[derive(Deserialize, IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct Page {
    /// Sweeps per page, in [1, 100] (default 20).
    pub limit: Option<i64>,
    /// Only sweeps with smaller ids (`next_before` of the previous page).
    pub before: Option<i64>,
}

/// One page of sweeps, newest first; the entries without their jobs.
#[derive(Serialize, ToSchema)]
pub struct SweepPage {
    pub sweeps: Vec<SweepView>,
    /// Pass as `before` for the next (older) page; null on the last one.
    pub next_before: Option<i64>,
}

/// List sweeps, newest first.
#[utoipa::path(
    get,
    path = "/v1/sweeps",
    operation_id = "list_sweeps",
    tag = "sweeps",
    params(Page),
    responses(
        (status = 200, description = "A page", body = SweepPage),
        (status = 422, description = "`bad_query`", body = ApiError),
    )
)]
pub async fn list(
    State(state): State<AppState>,
    page: Result<Query<Page>, axum::extract::rejection::QueryRejection>,
) -> Result<Json<SweepPage>, ApiError> {
    let Query(page) =
        page.map_err(|e| ApiError::unprocessable(ErrorCode::BadQuery, e.body_text()))?;
    let limit = page.limit.unwrap_or(20);
    if !(1..=100).contains(&limit) {
        return Err(ApiError::unprocessable(
            ErrorCode::BadQuery,
            format!("limit = {limit} is outside [1, 100]"),
        )
        .with_field("limit"));
    }
    let rows = store::sweeps(&state.db, limit, page.before).await?;
    let now = now_secs();
    let mut sweeps = Vec::with_capacity(rows.len());
    for s in &rows {
        let jobs = store::sweep_jobs(&state.db, s.id).await?;
        let mut view = sweep_view(s, &jobs, now, state.settings.job_slots());
        view.jobs = None;
        sweeps.push(view);
    }
    let next_before = (rows.len() as i64 == limit)
        .then(|| rows.last().map(|s| s.id))
        .flatten();
    Ok(Json(SweepPage {
        sweeps,
        next_before,
    }))
}

/// A sweep: counts per state, progress, estimated seconds left, its jobs.
#[utoipa::path(
    get,
    path = "/v1/sweeps/{id}",
    operation_id = "get_sweep",
    tag = "sweeps",
    params(("id" = u64, Path, description = "Sweep id")),
    responses(
        (status = 200, description = "The sweep", body = SweepView),
        (status = 404, description = "`not_found`", body = ApiError),
    )
)]
pub async fn show(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<SweepView>, ApiError> {
    let id = parse_id("sweep", &id)?;
    let s = store::sweep(&state.db, id).await?.ok_or_else(|| {
        ApiError::not_found(ErrorCode::NotFound, format!("there is no sweep {id}"))
    })?;
    let jobs = store::sweep_jobs(&state.db, id).await?;
    Ok(Json(sweep_view(
        &s,
        &jobs,
        now_secs(),
        state.settings.job_slots(),
    )))
}

/// The sweep's jobs in full, in sweep order.
#[utoipa::path(
    get,
    path = "/v1/sweeps/{id}/jobs",
    operation_id = "list_sweep_jobs",
    tag = "sweeps",
    params(("id" = u64, Path, description = "Sweep id")),
    responses(
        (status = 200, description = "The jobs", body = Vec<JobView>),
        (status = 404, description = "`not_found`", body = ApiError),
    )
)]
pub async fn jobs(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<Vec<JobView>>, ApiError> {
    let id = parse_id("sweep", &id)?;
    store::sweep(&state.db, id).await?.ok_or_else(|| {
        ApiError::not_found(ErrorCode::NotFound, format!("there is no sweep {id}"))
    })?;
    let now = now_secs();
    let jobs = store::sweep_jobs(&state.db, id).await?;
    Ok(Json(
        jobs.iter()
            .map(|j| redacted(job_view(j, now), &state))
            .collect(),
    ))
}

/// The view with the data directory's path out of the job's error.
pub(super) fn redacted(mut v: JobView, state: &AppState) -> JobView {
    v.error = v.error.map(|e| redact_dir(&e, &state.settings.data_dir));
    v
}

/// The cancel request's body: no fields.
#[derive(ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CancelRequest {}

#[derive(Serialize, ToSchema)]
pub struct Cancelled {
    pub id: i64,
    /// Jobs this request cancelled (queued or running until now).
    pub cancelled: u64,
}

/// Cancel the sweep's queued and running jobs (running solves stop at
/// their next increment).
///
/// The body is empty or `{}`, sent as application/json: the guard refuses
/// other content types, so a web page cannot cancel cross-site.
#[utoipa::path(
    post,
    path = "/v1/sweeps/{id}/cancel",
    operation_id = "cancel_sweep",
    tag = "sweeps",
    params(("id" = u64, Path, description = "Sweep id")),
    request_body(content = Option<CancelRequest>, description = "Empty or `{}`"),
    responses(
        (status = 200, description = "Cancelled", body = Cancelled),
        (status = 404, description = "`not_found`", body = ApiError),
        (status = 422, description = "`unknown_field`, `invalid_body`", body = ApiError),
    )
)]
pub async fn cancel(
    State(state): State<AppState>,
    Path(id): Path<String>,
    body: Result<Bytes, BytesRejection>,
) -> Result<Json<Cancelled>, ApiError> {
    let body = body.map_err(|r| ApiError::body_rejection(r, state.settings.max_body_bytes))?;
    if !body.iter().all(u8::is_ascii_whitespace) {
        let fields = json::object(&body, "cancel request")?;
        if let Some(k) = fields.keys().next() {
            return Err(ApiError::unprocessable(
                ErrorCode::UnknownField,
                format!("the cancel request takes no fields, got `{k}`"),
            )
            .with_field(k.clone()));
        }
    }
    let id = parse_id("sweep", &id)?;
    let n = store::cancel_sweep(&state.db, id).await?.ok_or_else(|| {
        ApiError::not_found(ErrorCode::NotFound, format!("there is no sweep {id}"))
    })?;
    tracing::info!(sweep = id, cancelled = n, "sweep cancelled");
    // The Slurm executor cancels the tasks that worked on it (if idle).
    state.pool.wake.notify_one();
    Ok(Json(Cancelled { id, cancelled: n }))
}
