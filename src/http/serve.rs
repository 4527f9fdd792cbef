//! The HTTP/1.1 server around the router (hyper with hyper-util, as
//! `axum::serve` is, but with the limits `axum::serve` does not expose):
//!
//! - at most `max_connections` connections at once (capped by the
//!   open-file limit, which is raised to its hard limit first); while the
//!   cap is reached, new connections wait in the kernel's listen backlog;
//! - a request's head must arrive within `header_read_timeout`, counted
//!   from the connection's start or the end of the previous answer, so an
//!   idle keep-alive connection or a half-sent head is closed after it;
//! - bodies have their own deadline (`upload_timeout`, in
//!   [`super::guard`]);
//! - at shutdown the listener closes, idle connections close at once and
//!   answers in progress get [`DRAIN`] to finish.

use super::limits::{connection_cap, raise_open_file_limit};
use crate::config::ServiceLimits;
use axum::Router;
use hyper::server::conn::http1;
use hyper_util::rt::{TokioIo, TokioTimer};
use hyper_util::server::graceful::GracefulShutdown;
use hyper_util::service::TowerToHyperService;
use std::future::Future;
use std::sync::Arc;
use std::time::Duration;
use tokio::net::TcpListener;
use tokio::sync::Semaphore;

/// Answers in progress at shutdown get this long.
pub const DRAIN: Duration = Duration::from_secs(5);

/// Serves `app` on `listener` until `shutdown` resolves.
pub async fn serve(
    listener: TcpListener,
    app: Router,
    limits: &ServiceLimits,
    shutdown: impl Future<Output = ()>,
) {
    let cap = connection_cap(limits.max_connections, raise_open_file_limit());
    tracing::info!(
        connections = cap,
        header_read_timeout = ?limits.header_read_timeout,
        upload_timeout = ?limits.upload_timeout,
        "HTTP limits"
    );
    let slots = Arc::new(Semaphore::new(cap));
    let graceful = GracefulShutdown::new();
    let mut builder = http1::Builder::new();
    builder
        .timer(TokioTimer::new())
        .header_read_timeout(limits.header_read_timeout)
        .keep_alive(true);
    tokio::pin!(shutdown);
    loop {
        let slot = tokio::select! {
            s = slots.clone().acquire_owned() => s.expect("the semaphore is never closed"),
            () = &mut shutdown => break,
        };
        let stream = tokio::select! {
            r = listener.accept() => match r {
                Ok((stream, _)) => stream,
                Err(e) => {
                    // Out of descriptors (EMFILE) or a connection reset
                    // before it was accepted: wait a little, go on.
                    tracing::warn!("accepting a connection: {e}");
                    tokio::time::sleep(Duration::from_millis(50)).await;
                    continue;
                }
            },
            () = &mut shutdown => break,
        };
        let _ = stream.set_nodelay(true);
        let service = TowerToHyperService::new(app.clone());
        let connection = graceful.watch(builder.serve_connection(TokioIo::new(stream), service));
        tokio::spawn(async move {
            if let Err(e) = connection.await {
                tracing::debug!("connection: {e}");
            }
            drop(slot);
        });
    }
    drop(listener);
    if tokio::time::timeout(DRAIN, graceful.shutdown())
        .await
        .is_err()
    {
        tracing::info!("closing the connections still answering after {DRAIN:?}");
    }
}
