//! The OpenAPI 3.1 document, made from the code: each handler's
//! `#[utoipa::path]` (route, parameters, answers) and the `ToSchema` of its
//! request and response types, collected by the router that serves them
//! (`routes.rs`, which also serves it), so a route cannot be served
//! undocumented. What holds for every operation (the error answer, the
//! tokens) is added here.

use serde_json::{json, Value};
use utoipa::OpenApi;

#[derive(OpenApi)]
#[openapi(
    info(
        title = "spp sweep service",
        version = "1",
        description = "Sweeps of single-pillar-pair contact simulations: submit, poll, \
            download HDF5 results. Units: mm, N, MPa, s. Every error answer, of any route and \
            method, is JSON `{code, message}` (plus `field` or `errors`; schema Error). The \
            /v1/worker routes are for remote workers (`spp worker`) and need the worker token; \
            with --api-token-file every other route but `/` needs the API token. Without an API \
            token every request outside /v1/worker needs a Host that names this server (its \
            bound address, localhost, or an --allow-host name), else 421 `foreign_host`, and a \
            POST's Origin, if sent, must be this server's (else 403 `foreign_origin`). POST \
            outside /v1/worker: Content-Type application/json (else 415 \
            `unsupported_media_type`); the body within 1 MiB (413) and within the upload \
            timeout (408). Ids in paths are decimal digits without sign or leading zero. JSON \
            bodies: objects only, each key once (else 422 `invalid_body`). Request heads must \
            arrive within the header timeout (also the idle keep-alive timeout), else the \
            connection is closed. See docs/service-limits.md."
    ),
    tags(
        (name = "sweeps", description = "Submit, watch and cancel sweeps; their files"),
        (name = "jobs", description = "One job: its state and its files"),
        (name = "discrepancy", description = "The discrepancy workflow on measured curves"),
        (name = "worker", description = "Remote workers (worker token)"),
        (name = "service", description = "Health, metrics, this document, the page"),
    )
)]
pub struct ApiDoc;

/// The answer every operation can give besides its own: the guard's and
/// the token check's refusals, a busy server, a failure of its own.
const ANY_ERROR: &str = "Any other error answer: 401 `unauthorized`, 403 `foreign_origin`, \
    404 `no_route`, 405 `method_not_allowed`, 408 `request_timeout`, 413 `body_too_large`, \
    415 `unsupported_media_type`, 421 `foreign_host`, 429 `busy`, 500 `internal`, ...";

/// `doc` with the security schemes, each operation's token and the
/// `default` error answer.
pub fn finish(doc: utoipa::openapi::OpenApi) -> Value {
    let mut doc = serde_json::to_value(doc).expect("the OpenAPI document serializes");
    doc["components"]["securitySchemes"] = json!({
        "api_token": {"type": "http", "scheme": "bearer",
            "description": "With --api-token-file: every route outside /v1/worker but `/`"},
        "worker_token": {"type": "http", "scheme": "bearer",
            "description": "The worker token (--worker-token-file): the /v1/worker routes"},
    });
    let paths = doc["paths"]
        .as_object_mut()
        .expect("the document has paths");
    for (path, item) in paths.iter_mut() {
        let security = if path.starts_with("/v1/worker/") {
            json!([{"worker_token": []}])
        } else if path == "/" {
            json!([{}])
        } else {
            json!([{}, {"api_token": []}])
        };
        for operation in item
            .as_object_mut()
            .into_iter()
            .flat_map(|m| m.values_mut())
        {
            operation["security"] = security.clone();
            operation["responses"]["default"] = json!({
                "description": ANY_ERROR,
                "content": {"application/json": {"schema": {"$ref": "#/components/schemas/Error"}}},
            });
        }
    }
    doc
}
