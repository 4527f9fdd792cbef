//! `GET /v1/health`: the database answers; the pool's size and load.

use super::{ApiError, AppState};
use crate::sweep::SOLVER_VERSION;
use axum::extract::State;
use axum::Json;
use serde_json::{json, Value};

pub async fn health(State(state): State<AppState>) -> Result<Json<Value>, ApiError> {
    let one: i64 = sqlx::query_scalar("SELECT 1").fetch_one(&state.db).await?;
    Ok(Json(json!({
        "status": "ok",
        "database": if one == 1 { "ok" } else { "unexpected" },
        "solver_version": SOLVER_VERSION,
        "cores": state.settings.cores,
        "busy": state.pool.busy(),
    })))
}
