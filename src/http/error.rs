//! `ApiError`: every failed request answers with a status, a
//! machine-readable `code` and a `message` a person understands, plus
//! `errors` (one per offending field) or `field` where they apply.

use crate::queue::store::StoreError;
use crate::sweep::{ParamError, SpecError};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde::Serialize;
use utoipa::ToSchema;

pub use super::error_code::ErrorCode;

/// Every error answer, of any route and method: `{code, message}`, plus
/// `field` (the request field at fault) or `errors` (one per offending
/// job parameter) where they apply.
#[derive(Debug, Serialize, ToSchema)]
#[schema(as = Error)]
pub struct ApiError {
    #[serde(skip)]
    pub status: StatusCode,
    pub code: ErrorCode,
    pub message: String,
    /// The request field at fault.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
    /// Each offending field of each job (`invalid_params`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub errors: Option<Vec<ParamError>>,
    /// Seconds for a `Retry-After` header (429: busy).
    #[serde(skip)]
    pub retry_after: Option<u32>,
}

impl ApiError {
    pub fn new(status: StatusCode, code: ErrorCode, message: impl Into<String>) -> Self {
        ApiError {
            status,
            code,
            message: message.into(),
            field: None,
            errors: None,
            retry_after: None,
        }
    }

    pub fn not_found(code: ErrorCode, message: impl Into<String>) -> Self {
        Self::new(StatusCode::NOT_FOUND, code, message)
    }

    pub fn conflict(code: ErrorCode, message: impl Into<String>) -> Self {
        Self::new(StatusCode::CONFLICT, code, message)
    }

    /// A request body that could not be read: 413 over `limit` bytes, else
    /// 400 with the extractor's reason.
    pub fn body_rejection(r: axum::extract::rejection::BytesRejection, limit: usize) -> Self {
        if r.status() == StatusCode::PAYLOAD_TOO_LARGE {
            ApiError::new(
                StatusCode::PAYLOAD_TOO_LARGE,
                ErrorCode::BodyTooLarge,
                format!("the request body is larger than the limit of {limit} bytes"),
            )
        } else {
            ApiError::new(
                StatusCode::BAD_REQUEST,
                ErrorCode::UnreadableBody,
                r.body_text(),
            )
        }
    }

    pub fn unprocessable(code: ErrorCode, message: impl Into<String>) -> Self {
        Self::new(StatusCode::UNPROCESSABLE_ENTITY, code, message)
    }

    /// A failure of the server's own: the detail (which may name files of
    /// the data directory) goes to the log, not to the client.
    pub fn internal(e: impl std::fmt::Display) -> Self {
        tracing::error!("internal error: {e}");
        Self::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            ErrorCode::Internal,
            "the server failed to handle the request; its log has the details",
        )
    }

    /// 429 with `Retry-After: seconds`: a limit on what clients may ask of
    /// the server at once (a 4xx: the server is well, the request is to be
    /// repeated later).
    pub fn busy(code: ErrorCode, message: impl Into<String>, seconds: u32) -> Self {
        let mut e = Self::new(StatusCode::TOO_MANY_REQUESTS, code, message);
        e.retry_after = Some(seconds);
        e
    }

    pub fn with_field(mut self, field: impl Into<String>) -> Self {
        self.field = Some(field.into());
        self
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let mut r = (self.status, Json(&self)).into_response();
        if let Some(s) = self.retry_after {
            r.headers_mut()
                .insert(axum::http::header::RETRY_AFTER, s.into());
        }
        r
    }
}

/// `text` with every occurrence of the data directory `dir` (as given and
/// as its absolute path) written `<data-dir>`: messages the API shows
/// (a job's or workflow's error) never name the server's files.
pub fn redact_dir(text: &str, dir: &std::path::Path) -> String {
    let mut out = text.to_string();
    let mut forms = vec![dir.display().to_string()];
    if let Ok(abs) = std::fs::canonicalize(dir) {
        forms.push(abs.display().to_string());
    }
    forms.sort_by_key(|f| std::cmp::Reverse(f.len()));
    for f in forms.iter().filter(|f| !f.is_empty() && f.as_str() != ".") {
        out = out.replace(f.as_str(), "<data-dir>");
    }
    out
}

impl From<sqlx::Error> for ApiError {
    fn from(e: sqlx::Error) -> Self {
        ApiError::internal(format!("database: {e}"))
    }
}

impl From<StoreError> for ApiError {
    fn from(e: StoreError) -> Self {
        match e {
            StoreError::Db(e) => e.into(),
            e @ StoreError::IdempotencyConflict { .. } => {
                ApiError::unprocessable(ErrorCode::IdempotencyKeyReused, e.to_string())
            }
        }
    }
}

impl From<SpecError> for ApiError {
    fn from(e: SpecError) -> Self {
        let message = e.to_string();
        match e {
            SpecError::UnknownField { field, .. } => {
                ApiError::unprocessable(ErrorCode::UnknownField, message).with_field(field)
            }
            SpecError::EmptyList { field, .. } => {
                ApiError::unprocessable(ErrorCode::EmptyList, message).with_field(field)
            }
            SpecError::ZipLengths { .. } => {
                ApiError::unprocessable(ErrorCode::ZipLengthMismatch, message)
            }
            SpecError::BadName { .. } => {
                ApiError::unprocessable(ErrorCode::InvalidName, message).with_field("name")
            }
            SpecError::Overlap { field, .. } => {
                ApiError::unprocessable(ErrorCode::OverlappingField, message).with_field(field)
            }
            SpecError::TooMany { .. } => ApiError::new(
                StatusCode::PAYLOAD_TOO_LARGE,
                ErrorCode::SweepTooLarge,
                message,
            ),
            SpecError::Invalid { errors } => {
                let first: Vec<String> = errors
                    .iter()
                    .take(3)
                    .map(|e| format!("{} = {} is outside {}", e.field, e.value, e.allowed))
                    .collect();
                let mut err = ApiError::unprocessable(
                    ErrorCode::InvalidParams,
                    format!("invalid job parameters: {}", first.join("; ")),
                );
                err.errors = Some(errors);
                err
            }
        }
    }
}
