//! The JSON API (`/v1/...`, `/metrics`), one file per resource; every
//! error is an [`ApiError`] (status, machine-readable `code`, a sentence).
//! The OpenAPI document (`openapi.rs`, served at /v1/openapi.json) is
//! made from the handlers and the types they take and give. The
//! worker routes (`/v1/worker/...`, `worker_api.rs`) need the worker
//! token; the others need the API token when there is one (`auth.rs`).
//! [`guard`] checks every request to the others (Host, Origin,
//! Content-Type, body); every error answer gets a JSON body; [`serve`] is
//! the server with its connection limits and timeouts.

pub mod auth;
mod discrepancy;
mod error;
mod error_code;
mod files;
pub mod guard;
mod health;
mod jobs;
mod json;
pub mod limits;
mod metrics;
mod model;
mod openapi;
mod path_id;
mod routes;
pub mod serve;
mod state;
mod sweeps;
mod telemetry;
mod views;
mod web;
mod worker_api;
mod worker_lease;
mod worker_upload;

pub use error::{redact_dir, ApiError, ErrorCode};
pub(crate) use path_id::parse_id;
pub use routes::{openapi_document, router, ROUTES};
pub use state::AppState;
