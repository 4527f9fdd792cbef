//! The JSON API (`/v1/...`, `/metrics`), one file per resource; every
//! error is an [`ApiError`] (status, machine-readable `code`, a sentence).
//! The OpenAPI document `openapi.json` describes every route below. The
//! worker routes (`/v1/worker/...`, `worker_api.rs`) need the worker
//! token; the others need the API token when there is one (`auth.rs`).
//! [`guard`] checks every request to the others (Host, Origin,
//! Content-Type, body); every error answer gets a JSON body; [`serve`] is
//! the server with its connection limits and timeouts.

pub mod auth;
mod discrepancy;
mod error;
mod files;
pub mod guard;
mod health;
mod jobs;
mod json;
pub mod limits;
mod metrics;
mod model;
pub mod serve;
mod sweeps;
mod views;
mod worker_api;
mod worker_lease;
mod worker_upload;

pub use error::{redact_dir, ApiError};

use crate::config::Settings;
use crate::discrepancy::runner::WorkflowHandle;
use crate::worker::PoolHandle;
use axum::extract::DefaultBodyLimit;
use axum::routing::{get, post};
use axum::{middleware, Router};
use sqlx::SqlitePool;
use std::sync::Arc;

/// What every handler gets.
#[derive(Clone)]
pub struct AppState {
    pub db: SqlitePool,
    pub settings: Arc<Settings>,
    pub pool: Arc<PoolHandle>,
    /// Wakes the discrepancy workflow runner.
    pub workflows: Arc<WorkflowHandle>,
    /// Permits of downloads built on request.
    pub heavy: limits::HeavyDownloads,
}

impl AppState {
    pub fn new(db: SqlitePool, settings: Settings, pool: Arc<PoolHandle>) -> Self {
        AppState {
            db,
            heavy: limits::HeavyDownloads::new(settings.limits.heavy_downloads),
            settings: Arc::new(settings),
            pool,
            workflows: Default::default(),
        }
    }
}

/// The served OpenAPI 3 document.
pub const OPENAPI: &str = include_str!("openapi.json");

/// Every route: (method, path), as in [`OPENAPI`].
pub const ROUTES: [(&str, &str); 26] = [
    ("get", "/v1/health"),
    ("get", "/metrics"),
    ("get", "/v1/openapi.json"),
    ("post", "/v1/sweeps"),
    ("get", "/v1/sweeps"),
    ("get", "/v1/sweeps/{id}"),
    ("post", "/v1/sweeps/{id}/cancel"),
    ("get", "/v1/sweeps/{id}/results.h5"),
    ("get", "/v1/sweeps/{id}/plot.svg"),
    ("get", "/v1/jobs/{id}"),
    ("get", "/v1/jobs/{id}/result.h5"),
    ("get", "/v1/jobs/{id}/history.csv"),
    ("get", "/v1/jobs/{id}/plot.svg"),
    ("get", "/v1/jobs/{id}/model.inp"),
    ("get", "/v1/sweeps/{id}/jobs"),
    ("post", "/v1/discrepancy"),
    ("get", "/v1/discrepancy/{id}"),
    ("get", "/v1/discrepancy/{id}/report.json"),
    ("get", "/v1/discrepancy/{id}/report.md"),
    ("get", "/v1/worker/config"),
    ("post", "/v1/worker/claim"),
    ("post", "/v1/worker/jobs/{id}/heartbeat"),
    ("post", "/v1/worker/jobs/{id}/progress"),
    ("put", "/v1/worker/jobs/{id}/result"),
    ("post", "/v1/worker/jobs/{id}/fail"),
    ("post", "/v1/worker/jobs/{id}/release"),
];

pub fn router(state: AppState, access: auth::Access) -> Router {
    let limit = state.settings.max_body_bytes;
    let guard = guard::Guard::new(
        state.settings.bind,
        &state.settings.limits,
        limit,
        access.api.is_none(),
    );
    let workers = worker_api::router(worker_lease::WorkerApi {
        queue: crate::queue::SqliteQueue::new(state.db.clone()),
        settings: state.settings.clone(),
        wake: state.pool.clone(),
        uploads: Default::default(),
    })
    .route_layer(axum::middleware::from_fn_with_state(
        auth::Required {
            token: access.worker,
            what: "worker token",
        },
        auth::require,
    ));
    let mut api = Router::new()
        .route("/v1/health", get(health::health))
        .route("/metrics", get(metrics::metrics))
        .route(
            "/v1/openapi.json",
            get(|| async { ([("content-type", "application/json")], OPENAPI) }),
        )
        .route("/v1/sweeps", post(sweeps::create).get(sweeps::list))
        .route("/v1/sweeps/{id}", get(sweeps::show))
        .route("/v1/sweeps/{id}/jobs", get(sweeps::jobs))
        .route("/v1/sweeps/{id}/cancel", post(sweeps::cancel))
        .route("/v1/sweeps/{id}/results.h5", get(files::sweep_results))
        .route("/v1/sweeps/{id}/plot.svg", get(files::sweep_plot))
        .route("/v1/jobs/{id}", get(jobs::show))
        .route("/v1/jobs/{id}/result.h5", get(files::job_result))
        .route("/v1/jobs/{id}/history.csv", get(files::job_history))
        .route("/v1/jobs/{id}/plot.svg", get(files::job_plot))
        .route("/v1/jobs/{id}/model.inp", get(model::job_model))
        .route("/v1/discrepancy", post(discrepancy::create))
        .route("/v1/discrepancy/{id}", get(discrepancy::show))
        .route(
            "/v1/discrepancy/{id}/report.json",
            get(discrepancy::report_json),
        )
        .route(
            "/v1/discrepancy/{id}/report.md",
            get(discrepancy::report_md),
        );
    if let Some(token) = access.api {
        api = api.route_layer(axum::middleware::from_fn_with_state(
            auth::Required {
                token,
                what: "API token",
            },
            auth::require,
        ));
    }
    // The guard's body limit and timeout are for the API's JSON bodies; the
    // worker routes have their token, their lease checks and a streamed
    // upload of their own.
    api.layer(DefaultBodyLimit::max(limit))
        .layer(middleware::from_fn_with_state(guard, guard::check))
        .nest("/v1/worker", workers)
        .fallback(|| async {
            ApiError::not_found("no_route", "there is no such route; see /v1/openapi.json")
        })
        .method_not_allowed_fallback(|| async {
            ApiError::new(
                axum::http::StatusCode::METHOD_NOT_ALLOWED,
                "method_not_allowed",
                "this route does not take this method; see /v1/openapi.json",
            )
        })
        .layer(middleware::map_response(guard::json_errors))
        .with_state(state)
}

/// Parses an `{id}` path segment: digits only, no sign, no leading zero
/// (`+1` and `01` are not names of job 1); anything else names nothing.
pub(crate) fn parse_id(kind: &str, raw: &str) -> Result<i64, ApiError> {
    let canonical = !raw.is_empty()
        && raw.bytes().all(|b| b.is_ascii_digit())
        && (raw == "0" || !raw.starts_with('0'));
    canonical
        .then(|| raw.parse().ok())
        .flatten()
        .ok_or_else(|| {
            ApiError::not_found(
                "not_found",
                format!("there is no {kind} {raw:?}: {kind} ids are positive integers"),
            )
        })
}

#[cfg(test)]
mod tests {
    #[test]
    fn ids_are_canonical_integers() {
        assert_eq!(super::parse_id("job", "12").unwrap(), 12);
        for bad in [
            "+1",
            "01",
            "-1",
            "1.0",
            "",
            " 1",
            "1e3",
            "99999999999999999999",
        ] {
            assert!(super::parse_id("job", bad).is_err(), "{bad:?}");
        }
    }
}
