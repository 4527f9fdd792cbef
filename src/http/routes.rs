//! The routes: the router with its layers, the served OpenAPI document
//! and the list of (method, path) it describes.

use super::{
    auth, discrepancy, files, guard, health, jobs, metrics, model, sweeps, telemetry, web,
    worker_api, worker_lease, ApiError, AppState,
};
use axum::extract::DefaultBodyLimit;
use axum::routing::{get, post};
use axum::{middleware, Router};

/// The served OpenAPI 3 document.
pub const OPENAPI: &str = include_str!("openapi.json");

/// Every route: (method, path), as in [`OPENAPI`].
pub const ROUTES: [(&str, &str); 28] = [
    ("get", "/"),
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
    ("get", "/v1/jobs/{id}/result.vtkhdf"),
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
        .route("/v1/jobs/{id}/result.vtkhdf", get(files::job_result_vtkhdf))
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
        .route("/", get(web::index))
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
        .layer(middleware::from_fn_with_state(
            state.http_metrics.clone(),
            telemetry::count_request,
        ))
        .with_state(state)
}
