//! Checks every request passes before a handler sees it, against what a
//! web page in the user's browser can make it send (cross-site requests,
//! DNS rebinding) and what a careless client sends:
//!
//! Without an API token (a loopback server, `--api-token-file` not given):
//!
//! - `Host` must name this server: its bound address (an IP literal is
//!   any of the machine's addresses when bound to a wildcard address),
//!   `localhost` when bound to a loopback or wildcard address, or a name of
//!   `--allow-host`; with the bound port. Otherwise 421: a rebound DNS name
//!   reaches the socket but not the API.
//! - A state-changing request (POST, PUT, PATCH, DELETE) with an `Origin`
//!   must come from such a host (`http://` or `https://`); `Origin: null`
//!   and foreign origins get 403. Clients that send no Origin (curl,
//!   scripts) are not browsers and pass.
//!
//! With an API token those two are not made: a page cannot send the
//! bearer token, and a server reached by its host name from other machines
//! must answer to it. Always:
//!
//! - Its body must be declared `application/json` (415 otherwise): a page
//!   can send `text/plain` or a form without asking, but `application/json`
//!   from another origin needs a CORS preflight this server never grants.
//! - Its body must arrive within `upload_timeout` (408) and within the body
//!   limit (413, at once when `Content-Length` says so).
//!
//! And one for every answer: an error without a JSON body (axum's 405,
//! rejections of extractors) gets the `{code, message}` body of
//! [`ApiError`].

use super::{ApiError, ErrorCode};
use crate::config::ServiceLimits;
use axum::body::{to_bytes, Body};
use axum::extract::{Request, State};
use axum::http::{header, HeaderMap, Method, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use futures_util::StreamExt;
use std::net::{IpAddr, SocketAddr};
use std::sync::Arc;
use std::time::Duration;

/// What the checks compare against.
#[derive(Clone, Debug)]
pub struct Guard {
    pub bound: SocketAddr,
    pub allowed_hosts: Arc<Vec<String>>,
    pub body_limit: usize,
    pub upload_timeout: Duration,
    /// Whether `Host` and `Origin` are checked (no API token).
    pub cross_site_checks: bool,
}

impl Guard {
    pub fn new(
        bound: SocketAddr,
        limits: &ServiceLimits,
        body_limit: usize,
        cross_site_checks: bool,
    ) -> Guard {
        Guard {
            bound,
            allowed_hosts: Arc::new(
                limits
                    .allowed_hosts
                    .iter()
                    .map(|h| h.to_ascii_lowercase())
                    .collect(),
            ),
            body_limit,
            upload_timeout: limits.upload_timeout,
            cross_site_checks,
        }
    }

    /// Whether `authority` (`host[:port]`, `default_port` if none) names
    /// this server.
    pub fn is_own(&self, authority: &str, default_port: u16) -> bool {
        let authority = authority.to_ascii_lowercase();
        let Some((host, port)) = split_authority(&authority, default_port) else {
            return false;
        };
        let listed = self
            .allowed_hosts
            .iter()
            .any(|a| *a == authority || *a == host);
        if port != self.bound.port() {
            return listed && self.allowed_hosts.contains(&authority);
        }
        let ip = self.bound.ip();
        listed
            || match host.parse::<IpAddr>() {
                Ok(h) => ip.is_unspecified() || h == ip,
                Err(_) => host == "localhost" && (ip.is_loopback() || ip.is_unspecified()),
            }
    }
}

/// `host[:port]` -> (host without IPv6 brackets, port).
fn split_authority(a: &str, default_port: u16) -> Option<(String, u16)> {
    if let Some(rest) = a.strip_prefix('[') {
        let (host, after) = rest.split_once(']')?;
        let port = match after.strip_prefix(':') {
            Some(p) => p.parse().ok()?,
            None if after.is_empty() => default_port,
            None => return None,
        };
        return Some((host.to_string(), port));
    }
    match a.rsplit_once(':') {
        Some((host, p)) if !host.contains(':') => Some((host.to_string(), p.parse().ok()?)),
        Some(_) => None,
        None if a.is_empty() => None,
        None => Some((a.to_string(), default_port)),
    }
}

fn state_changing(m: &Method) -> bool {
    matches!(
        *m,
        Method::POST | Method::PUT | Method::PATCH | Method::DELETE
    )
}

fn check_host(g: &Guard, req: &Request) -> Result<(), ApiError> {
    let host = req
        .uri()
        .authority()
        .map(|a| a.as_str().to_string())
        .or_else(|| {
            req.headers()
                .get(header::HOST)
                .and_then(|h| h.to_str().ok())
                .map(str::to_string)
        });
    let Some(host) = host else {
        return Err(ApiError::new(
            StatusCode::BAD_REQUEST,
            ErrorCode::MissingHost,
            "the request has no Host header",
        ));
    };
    if g.is_own(&host, 80) {
        Ok(())
    } else {
        Err(ApiError::new(
            StatusCode::MISDIRECTED_REQUEST,
            ErrorCode::ForeignHost,
            format!(
                "this server answers to its own address ({}), not to Host {host:?}; \
                 `spp serve --allow-host NAME` adds a name",
                g.bound
            ),
        ))
    }
}

fn check_origin(g: &Guard, headers: &HeaderMap) -> Result<(), ApiError> {
    let Some(origin) = headers.get(header::ORIGIN) else {
        return Ok(());
    };
    let text = origin.to_str().unwrap_or("");
    let own = match text.split_once("://") {
        Some(("http", a)) => g.is_own(a, 80),
        Some(("https", a)) => g.is_own(a, 443),
        _ => false,
    };
    if own {
        Ok(())
    } else {
        Err(ApiError::new(
            StatusCode::FORBIDDEN,
            ErrorCode::ForeignOrigin,
            format!(
                "requests that change state are accepted from this server's own origin \
                 only, not from Origin {text:?}"
            ),
        ))
    }
}

fn check_content_type(headers: &HeaderMap) -> Result<(), ApiError> {
    let value = headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok());
    let essence = value.map(|v| {
        v.split(';')
            .next()
            .unwrap_or("")
            .trim()
            .to_ascii_lowercase()
    });
    if essence.as_deref() == Some("application/json") {
        Ok(())
    } else {
        Err(ApiError::new(
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            ErrorCode::UnsupportedMediaType,
            format!(
                "the body must be JSON with `Content-Type: application/json`, not {}",
                value.map_or("no Content-Type".into(), |v| format!("{v:?}"))
            ),
        ))
    }
}

/// Reads the whole body within the limits, into a new request. A body
/// over the limit is refused, its rest drained ([`super::limits::drain`]).
async fn buffered(g: &Guard, req: Request) -> Result<Request, ApiError> {
    let too_large = || {
        ApiError::new(
            StatusCode::PAYLOAD_TOO_LARGE,
            ErrorCode::BodyTooLarge,
            format!(
                "the request body is larger than the limit of {} bytes",
                g.body_limit
            ),
        )
    };
    let declared = req
        .headers()
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.parse::<u64>().ok());
    let (parts, body) = req.into_parts();
    let mut stream = body.into_data_stream();
    if declared.is_some_and(|n| n > g.body_limit as u64) {
        if declared.is_some_and(|n| n <= super::limits::DRAIN_BYTES) {
            super::limits::drain(stream).await;
        }
        return Err(too_large());
    }
    let read = async {
        let mut bytes = Vec::new();
        while let Some(chunk) = stream.next().await {
            let chunk = chunk.map_err(|e| {
                ApiError::new(
                    StatusCode::BAD_REQUEST,
                    ErrorCode::UnreadableBody,
                    format!("the request body could not be read: {e}"),
                )
            })?;
            if bytes.len() + chunk.len() > g.body_limit {
                return Err(too_large());
            }
            bytes.extend_from_slice(&chunk);
        }
        Ok(bytes)
    };
    let bytes = match tokio::time::timeout(g.upload_timeout, read).await {
        Err(_) => {
            return Err(ApiError::new(
                StatusCode::REQUEST_TIMEOUT,
                ErrorCode::UploadTimeout,
                format!(
                    "the request body did not arrive within {} s",
                    g.upload_timeout.as_secs_f64()
                ),
            ))
        }
        Ok(Err(e)) => {
            if e.status == StatusCode::PAYLOAD_TOO_LARGE {
                super::limits::drain(stream).await;
            }
            return Err(e);
        }
        Ok(Ok(b)) => b,
    };
    Ok(Request::from_parts(parts, Body::from(bytes)))
}

/// The request checks of the module docs, in order: Host, Origin,
/// Content-Type, body.
pub async fn check(State(g): State<Guard>, req: Request, next: Next) -> Response {
    let checked = async {
        if g.cross_site_checks {
            check_host(&g, &req)?;
        }
        if state_changing(req.method()) {
            if g.cross_site_checks {
                check_origin(&g, req.headers())?;
            }
            check_content_type(req.headers())?;
            return buffered(&g, req).await;
        }
        Ok(req)
    };
    match checked.await {
        Ok(req) => next.run(req).await,
        Err(e) => e.into_response(),
    }
}

/// The code of an error answer that came without a JSON body.
fn code_of(status: StatusCode) -> ErrorCode {
    match status {
        StatusCode::BAD_REQUEST => ErrorCode::BadRequest,
        StatusCode::NOT_FOUND => ErrorCode::NotFound,
        StatusCode::METHOD_NOT_ALLOWED => ErrorCode::MethodNotAllowed,
        StatusCode::REQUEST_TIMEOUT => ErrorCode::RequestTimeout,
        StatusCode::PAYLOAD_TOO_LARGE => ErrorCode::BodyTooLarge,
        StatusCode::UNSUPPORTED_MEDIA_TYPE => ErrorCode::UnsupportedMediaType,
        StatusCode::UNPROCESSABLE_ENTITY => ErrorCode::Unprocessable,
        StatusCode::REQUEST_HEADER_FIELDS_TOO_LARGE => ErrorCode::HeadersTooLarge,
        StatusCode::TOO_MANY_REQUESTS => ErrorCode::Busy,
        StatusCode::SERVICE_UNAVAILABLE => ErrorCode::Unavailable,
        s if s.is_server_error() => ErrorCode::Internal,
        _ => ErrorCode::BadRequest,
    }
}

/// Gives every error answer without a JSON body one: `{code, message}`,
/// the message the original plain-text body (if short) or the status's
/// reason. Headers such as `Allow` are kept.
pub async fn json_errors(response: Response) -> Response {
    let status = response.status();
    let is_json = response
        .headers()
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.starts_with("application/json"));
    if !(status.is_client_error() || status.is_server_error()) || is_json {
        return response;
    }
    let (mut parts, body) = response.into_parts();
    let text = to_bytes(body, 4096)
        .await
        .ok()
        .and_then(|b| String::from_utf8(b.to_vec()).ok())
        .map(|t| t.trim().to_string())
        .filter(|t| !t.is_empty());
    let message = text.unwrap_or_else(|| match status {
        StatusCode::METHOD_NOT_ALLOWED => {
            "this route does not take this method; see /v1/openapi.json".to_string()
        }
        s => s.canonical_reason().unwrap_or("error").to_string(),
    });
    let e = ApiError::new(status, code_of(status), message);
    let fresh = e.into_response();
    parts.headers.remove(header::CONTENT_LENGTH);
    parts.headers.insert(
        header::CONTENT_TYPE,
        header::HeaderValue::from_static("application/json"),
    );
    Response::from_parts(parts, fresh.into_body())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn guard(bind: &str, allowed: &[&str]) -> Guard {
        let limits = ServiceLimits {
            allowed_hosts: allowed.iter().map(|s| s.to_string()).collect(),
            ..ServiceLimits::default()
        };
        Guard::new(bind.parse().unwrap(), &limits, 1 << 20, true)
    }

    #[test]
    fn hosts_must_name_this_server() {
        let g = guard("127.0.0.1:8080", &["spp.lan"]);
        for own in [
            "127.0.0.1:8080",
            "localhost:8080",
            "LOCALHOST:8080",
            "spp.lan:8080",
        ] {
            assert!(g.is_own(own, 80), "{own}");
        }
        for foreign in [
            "evil.example:8080",
            "127.0.0.1:8081",
            "127.0.0.1",
            "10.0.0.1:8080",
            "spp.lan:9000",
            "",
            "[::1",
            "a:b:c",
        ] {
            assert!(!g.is_own(foreign, 80), "{foreign}");
        }
        let any = guard("0.0.0.0:8080", &[]);
        assert!(any.is_own("10.0.0.1:8080", 80));
        assert!(any.is_own("localhost:8080", 80));
        assert!(!any.is_own("rebound.example:8080", 80));
        let v6 = guard("[::1]:8080", &[]);
        assert!(v6.is_own("[::1]:8080", 80));
        assert!(v6.is_own("localhost:8080", 80));
        assert!(!v6.is_own("127.0.0.1:8080", 80));
        let port80 = guard("127.0.0.1:80", &[]);
        assert!(port80.is_own("localhost", 80));
    }

    #[test]
    fn content_type_must_be_json() {
        let mut h = HeaderMap::new();
        assert!(check_content_type(&h).is_err());
        h.insert(header::CONTENT_TYPE, "text/plain".parse().unwrap());
        assert_eq!(
            check_content_type(&h).unwrap_err().status,
            StatusCode::UNSUPPORTED_MEDIA_TYPE
        );
        h.insert(
            header::CONTENT_TYPE,
            "Application/JSON; charset=utf-8".parse().unwrap(),
        );
        assert!(check_content_type(&h).is_ok());
    }

    #[test]
    fn origins_must_be_this_server() {
        let g = guard("127.0.0.1:8080", &[]);
        let with = |o: &str| {
            let mut h = HeaderMap::new();
            h.insert(header::ORIGIN, o.parse().unwrap());
            check_origin(&g, &h)
        };
        assert!(check_origin(&g, &HeaderMap::new()).is_ok());
        assert!(with("http://127.0.0.1:8080").is_ok());
        assert!(with("http://localhost:8080").is_ok());
        for foreign in [
            "null",
            "http://evil.example",
            "http://127.0.0.1:9",
            "file://",
        ] {
            assert_eq!(
                with(foreign).unwrap_err().status,
                StatusCode::FORBIDDEN,
                "{foreign}"
            );
        }
    }
}
