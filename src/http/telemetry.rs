//! The service's in-process metrics: HTTP requests counted by route
//! template, method and status, for `/metrics`.

use axum::extract::{MatchedPath, Request, State};
use axum::middleware::Next;
use axum::response::Response;
use prometheus_client::encoding::EncodeLabelSet;
use prometheus_client::metrics::counter::Counter;
use prometheus_client::metrics::family::Family;

#[derive(Clone, Debug, Hash, PartialEq, Eq, EncodeLabelSet)]
pub struct RequestLabels {
    method: String,
    /// The route's template (`/v1/jobs/{id}`), `unmatched` for none.
    route: String,
    status: u16,
}

/// The service's in-process metrics.
#[derive(Clone, Debug, Default)]
pub struct HttpMetrics {
    requests: Family<RequestLabels, Counter>,
}

impl HttpMetrics {
    /// The request counters (a handle on the same family).
    pub fn requests(&self) -> Family<RequestLabels, Counter> {
        self.requests.clone()
    }
}

/// Middleware: counts every answered request.
pub async fn count_request(
    State(m): State<HttpMetrics>,
    route: Option<MatchedPath>,
    request: Request,
    next: Next,
) -> Response {
    let method = request.method().to_string();
    let route = route.map_or("unmatched".to_string(), |p| p.as_str().to_string());
    let response = next.run(request).await;
    let labels = RequestLabels {
        method,
        route,
        status: response.status().as_u16(),
    };
    m.requests.get_or_create(&labels).inc();
    response
}
