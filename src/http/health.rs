//! `GET /v1/health`: the database answers; the pool's size and load.

use super::{ApiError, AppState};
use crate::sweep::SOLVER_VERSION;
use axum::extract::State;
use axum::Json;
use serde::Serialize;
use utoipa::ToSchema;

/// The service is up: its database answers.
#[derive(Serialize, ToSchema)]
pub struct Health {
    /// `ok`.
    pub status: &'static str,
    /// `ok` when the database answered as expected.
    pub database: &'static str,
    /// The build's solver version (part of every content hash).
    pub solver_version: &'static str,
    /// Cores of the local pool.
    pub cores: usize,
    /// Local pool slots running a job now.
    pub busy: usize,
}

/// Liveness: the database is reachable; the pool's size and load.
#[utoipa::path(
    get,
    path = "/v1/health",
    operation_id = "get_health",
    tag = "service",
    responses((status = 200, description = "Up", body = Health))
)]
pub async fn health(State(state): State<AppState>) -> Result<Json<Health>, ApiError> {
    let one: i64 = sqlx::query_scalar("SELECT 1").fetch_one(&state.db).await?;
    Ok(Json(Health {
        status: "ok",
        database: if one == 1 { "ok" } else { "unexpected" },
        solver_version: SOLVER_VERSION,
        cores: state.settings.cores,
        busy: state.pool.busy(),
    }))
}
