//! The routes: the router with its layers, and the list of (method, path)
//! the service answers. Every route is registered with its handler's
//! `#[utoipa::path]` (`routes!`), so the OpenAPI document (`openapi.rs`)
//! is collected from the same registrations the router is built from.

use super::{
    auth, discrepancy, files, guard, health, jobs, metrics, model, openapi, sweeps, telemetry, web,
    worker_api, worker_lease, ApiError, AppState, ErrorCode,
};
use axum::extract::DefaultBodyLimit;
use axum::middleware;
use std::sync::LazyLock;
use utoipa::OpenApi;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

/// Every route: (method, path), as the OpenAPI document must list them.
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

/// The API's routes outside `/v1/worker`, each with its documentation.
fn api_routes() -> OpenApiRouter<AppState> {
    OpenApiRouter::with_openapi(openapi::ApiDoc::openapi())
        .routes(routes!(health::health))
        .routes(routes!(metrics::metrics))
        .routes(routes!(openapi_json))
        .routes(routes!(sweeps::create, sweeps::list))
        .routes(routes!(sweeps::show))
        .routes(routes!(sweeps::jobs))
        .routes(routes!(sweeps::cancel))
        .routes(routes!(files::sweep_results))
        .routes(routes!(files::sweep_plot))
        .routes(routes!(jobs::show))
        .routes(routes!(files::job_result))
        .routes(routes!(files::job_result_vtkhdf))
        .routes(routes!(files::job_history))
        .routes(routes!(files::job_plot))
        .routes(routes!(model::job_model))
        .routes(routes!(discrepancy::create))
        .routes(routes!(discrepancy::show))
        .routes(routes!(discrepancy::report_json))
        .routes(routes!(discrepancy::report_md))
}

/// The page at `/`, outside the API's token and guard.
fn page_routes() -> OpenApiRouter<AppState> {
    OpenApiRouter::new().routes(routes!(web::index))
}

/// The OpenAPI document of every route (before `openapi::finish`).
fn documented() -> utoipa::openapi::OpenApi {
    let mut doc = api_routes().into_openapi();
    doc.merge(page_routes().into_openapi());
    doc.nest("/v1/worker", worker_api::routes().into_openapi())
}

/// The document as served (built once).
pub fn openapi_document() -> &'static str {
    static DOC: LazyLock<String> = LazyLock::new(|| {
        let doc = openapi::finish(documented());
        serde_json::to_string_pretty(&doc).expect("the OpenAPI document serializes")
    });
    &DOC
}

/// This document.
#[utoipa::path(
    get,
    path = "/v1/openapi.json",
    operation_id = "get_openapi",
    tag = "service",
    responses((status = 200, description = "The OpenAPI 3.1 document", body = Object))
)]
pub async fn openapi_json() -> impl axum::response::IntoResponse {
    ([("content-type", "application/json")], openapi_document())
}

pub fn router(state: AppState, access: auth::Access) -> axum::Router {
    let limit = state.settings.max_body_bytes;
    let guard = guard::Guard::new(
        state.settings.bind,
        &state.settings.limits,
        limit,
        access.api.is_none(),
    );
    let (workers, _) = worker_api::routes()
        .with_state(worker_lease::WorkerApi {
            queue: crate::queue::SqliteQueue::new(state.db.clone()),
            settings: state.settings.clone(),
            wake: state.pool.clone(),
            uploads: Default::default(),
        })
        .split_for_parts();
    let workers = workers.route_layer(axum::middleware::from_fn_with_state(
        auth::Required {
            token: access.worker,
            what: "worker token",
        },
        auth::require,
    ));
    let (mut api, _) = api_routes().split_for_parts();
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
        .merge(page_routes().split_for_parts().0)
        .fallback(|| async {
            ApiError::not_found(
                ErrorCode::NoRoute,
                "there is no such route; see /v1/openapi.json",
            )
        })
        .method_not_allowed_fallback(|| async {
            ApiError::new(
                axum::http::StatusCode::METHOD_NOT_ALLOWED,
                ErrorCode::MethodNotAllowed,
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
