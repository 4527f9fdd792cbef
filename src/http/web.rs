//! `GET /`: a page to watch the sweeps in a browser: each sweep's progress,
//! ETA and state counts, the selected sweep's jobs with their downloads and
//! the plot of its finished jobs, refreshed every second from the JSON API.
//! One self-contained HTML file (no script or style from elsewhere), served
//! without the API token: it holds no data, and its requests for data carry
//! the token the user types into it.

use axum::response::IntoResponse;

const INDEX: &str = include_str!("web/index.html");

/// A page to watch the sweeps in a browser (progress, ETA, state counts,
/// jobs and their downloads, the plot of the finished jobs), refreshed
/// every second from this API; served without the API token.
#[utoipa::path(
    get,
    path = "/",
    operation_id = "get_page",
    tag = "service",
    responses((status = 200, description = "The page", body = String, content_type = "text/html"))
)]
pub async fn index() -> impl IntoResponse {
    (
        [
            ("content-type", "text/html; charset=utf-8"),
            ("cache-control", "no-cache"),
        ],
        INDEX,
    )
}
