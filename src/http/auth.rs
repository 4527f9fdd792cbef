//! Bearer-token checks: the worker routes always need the worker token;
//! the other routes need the API token when the server has one (it must
//! have one to listen on a non-loopback address). A request without the
//! right token gets 401 and reaches no handler.

use super::{ApiError, ErrorCode};
use crate::token::Token;
use axum::extract::{Request, State};
use axum::http::{header, HeaderMap, HeaderValue, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

/// Which token a layer asks for, and where it lives (for the message).
#[derive(Clone, Debug)]
pub struct Required {
    pub token: Token,
    pub what: &'static str,
}

fn bearer(headers: &HeaderMap) -> Option<&[u8]> {
    let value = headers.get(header::AUTHORIZATION)?.as_bytes();
    let (scheme, rest) = value.split_at(value.iter().position(|&b| b == b' ')?);
    scheme
        .eq_ignore_ascii_case(b"bearer")
        .then(|| rest.trim_ascii())
}

pub async fn require(State(req): State<Required>, request: Request, next: Next) -> Response {
    let message = match bearer(request.headers()) {
        Some(t) if req.token.matches(t) => return next.run(request).await,
        Some(_) => format!("the bearer token is not the {}", req.what),
        None => format!(
            "this route needs the header `Authorization: Bearer <{}>`",
            req.what
        ),
    };
    let mut response =
        ApiError::new(StatusCode::UNAUTHORIZED, ErrorCode::Unauthorized, message).into_response();
    response
        .headers_mut()
        .insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
    response
}

/// The tokens the server checks.
#[derive(Clone, Debug)]
pub struct Access {
    pub worker: Token,
    /// Guards every route outside `/v1/worker`; `None` on a loopback
    /// address without `--api-token-file`.
    pub api: Option<Token>,
}
