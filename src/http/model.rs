//! `GET /v1/jobs/{id}/model.inp`: the job as an Abaqus/CalculiX input deck
//! (`src/peer/inp.rs`), for a job in any state: the deck needs only the
//! stored parameters. Query `element` (C3D8I, C3D8, C3D8R), `procedure`
//! (static, dynamic), `field_output` (true, false) as `spp export-inp`.
//! A heavy download (`super::limits`): the mesh is built on a blocking
//! thread, then the deck is written from it straight into the streamed
//! body (an s = 0.1 mm deck is hundreds of MB; it is never held whole).

use super::jobs::find;
use super::limits::streamed;
use super::{ApiError, AppState, ErrorCode};
use crate::params::JobParams;
use crate::peer::inp::{
    job_model as deck_model, write_job_deck, DeckOptions, ElementType, ExportError, Procedure,
};
use axum::extract::rejection::QueryRejection;
use axum::extract::{Path, Query, State};
use axum::http::header;
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use utoipa::IntoParams;

#[derive(Debug, Deserialize, IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct DeckQuery {
    /// Element type of every brick: C3D8I (default), C3D8, C3D8R.
    #[param(value_type = Option<String>)]
    element: Option<ElementType>,
    /// `static` (*STATIC, step time 1; default) or `dynamic` (*DYNAMIC,
    /// step time u_max / speed, with density).
    #[param(value_type = Option<String>)]
    procedure: Option<Procedure>,
    /// Also write U every increment to the results file.
    field_output: Option<bool>,
}

/// The job as an Abaqus/CalculiX input deck (any job state; docs/peers.md).
#[utoipa::path(
    get,
    path = "/v1/jobs/{id}/model.inp",
    operation_id = "get_job_model",
    tag = "jobs",
    params(("id" = u64, Path, description = "Job id"), DeckQuery),
    responses(
        (status = 200, description = "The input deck; Content-Disposition names it `spp-job-<id>.inp`", body = String, content_type = "text/plain"),
        (status = 404, description = "`not_found`", body = ApiError),
        (status = 422, description = "`bad_query`, or `not_exportable`: the job uses adhesion or a shear strength tau0, which have no standard keyword", body = ApiError),
        (status = 429, description = "`busy`: too many heavy downloads at once (Retry-After)", body = ApiError),
    )
)]
pub async fn job_model(
    State(state): State<AppState>,
    Path(id): Path<String>,
    query: Result<Query<DeckQuery>, QueryRejection>,
) -> Result<Response, ApiError> {
    let Query(q) =
        query.map_err(|e| ApiError::unprocessable(ErrorCode::BadQuery, e.body_text()))?;
    let job = find(&state, &id).await?;
    let params: JobParams = serde_json::from_str(&job.params).map_err(ApiError::internal)?;
    let defaults = DeckOptions::default();
    let options = DeckOptions {
        element: q.element.unwrap_or(defaults.element),
        procedure: q.procedure.unwrap_or(defaults.procedure),
        field_output: q.field_output.unwrap_or(defaults.field_output),
    };
    let permit = state.heavy.acquire("the input deck")?;
    let (body, mut out) = streamed(state.settings.limits.download_stall, permit);
    let (meshed_tx, meshed) = tokio::sync::oneshot::channel();
    // Meshing and writing are CPU work: off the async runtime. The answer
    // starts once the mesh exists, so a job that cannot be meshed still
    // gets an error status.
    tokio::task::spawn_blocking(move || match deck_model(&params) {
        Err(e) => {
            let _ = meshed_tx.send(Err(e));
        }
        Ok((mesh, spp)) => {
            let _ = meshed_tx.send(Ok(()));
            if write_job_deck(&mut out, &params, &mesh, &spp, &options).is_ok() {
                out.finish();
            } else {
                out.abort("the deck's reader went away");
            }
        }
    });
    meshed
        .await
        .map_err(ApiError::internal)?
        .map_err(|e| match e {
            e @ ExportError::NotExportable { .. } => {
                ApiError::unprocessable(ErrorCode::NotExportable, format!("job {}: {e}", job.id))
            }
            e => ApiError::internal(e),
        })?;
    let headers = [
        (
            header::CONTENT_TYPE,
            "text/plain; charset=utf-8".to_string(),
        ),
        (
            header::CONTENT_DISPOSITION,
            format!("attachment; filename=\"spp-job-{}.inp\"", job.id),
        ),
    ];
    Ok((headers, body).into_response())
}
