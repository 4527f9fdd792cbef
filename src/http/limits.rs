//! Bounded work per request. Downloads built on request (an input deck,
//! the sweep file, a sweep's plot) take a permit of [`HeavyDownloads`]
//! (429 with `Retry-After` when none is free) and keep it until their body
//! is sent; the large ones are produced on a blocking thread into a
//! [`ChunkSender`] and streamed, so a request holds a few chunks of its
//! answer in memory, never the whole. The open-file limit, which caps the
//! connections, is raised at start ([`raise_open_file_limit`]).

use super::{ApiError, ErrorCode};
use axum::body::{Body, Bytes};
use std::sync::Arc;
use std::time::Duration;
use tokio::runtime::Handle;
use tokio::sync::{mpsc, OwnedSemaphorePermit, Semaphore};

/// Size of one streamed chunk (bytes).
const CHUNK: usize = 64 * 1024;
/// Chunks in flight between the producer and the connection.
const CHUNKS_IN_FLIGHT: usize = 4;
/// `Retry-After` of a busy answer (s): about the time a coarse deck or a
/// sweep file takes.
const RETRY_AFTER: u32 = 5;

/// A request refused before its body was read whole has the rest read
/// and dropped, up to [`DRAIN_BYTES`] within [`DRAIN_TIME`], so that a
/// client still sending receives the answer (413, 409, 422) rather than a
/// connection closed under it; a larger remainder closes the connection.
pub const DRAIN_BYTES: u64 = 64 << 20;
pub const DRAIN_TIME: Duration = Duration::from_secs(10);

/// Reads and drops what is left of `stream` (see [`DRAIN_BYTES`]).
pub async fn drain(mut stream: axum::body::BodyDataStream) {
    use futures_util::StreamExt;
    let mut n: u64 = 0;
    let _ = tokio::time::timeout(DRAIN_TIME, async {
        while let Some(Ok(chunk)) = stream.next().await {
            n += chunk.len() as u64;
            if n > DRAIN_BYTES {
                break;
            }
        }
    })
    .await;
}

/// The permits of heavy downloads.
#[derive(Clone, Debug)]
pub struct HeavyDownloads {
    permits: Arc<Semaphore>,
    limit: usize,
}

impl HeavyDownloads {
    pub fn new(limit: usize) -> HeavyDownloads {
        HeavyDownloads {
            permits: Arc::new(Semaphore::new(limit)),
            limit,
        }
    }

    /// A permit now, or 429 `busy` with `Retry-After`.
    pub fn acquire(&self, what: &str) -> Result<OwnedSemaphorePermit, ApiError> {
        self.permits.clone().try_acquire_owned().map_err(|_| {
            ApiError::busy(
                ErrorCode::Busy,
                format!(
                    "the server is building {} downloads already (its limit); retry {what} \
                     in {RETRY_AFTER} s",
                    self.limit
                ),
                RETRY_AFTER,
            )
        })
    }
}

/// The writing end of a streamed body, for a blocking thread: a
/// `fmt::Write` that sends chunks of [`CHUNK`] bytes. A write fails (and
/// the producer should stop) once the reader has gone or has taken nothing
/// for `stall`.
pub struct ChunkSender {
    tx: mpsc::Sender<Result<Bytes, std::io::Error>>,
    buf: Vec<u8>,
    stall: Duration,
    runtime: Handle,
    /// Set once a send failed: every later write fails at once.
    gone: bool,
}

impl ChunkSender {
    fn send(&mut self) -> std::fmt::Result {
        if self.gone {
            return Err(std::fmt::Error);
        }
        let chunk = Bytes::from(std::mem::replace(&mut self.buf, Vec::with_capacity(CHUNK)));
        let sent = self
            .runtime
            .block_on(tokio::time::timeout(self.stall, self.tx.send(Ok(chunk))));
        if matches!(sent, Ok(Ok(()))) {
            Ok(())
        } else {
            self.gone = true;
            Err(std::fmt::Error)
        }
    }

    /// Sends what is buffered; false if the reader is gone.
    pub fn finish(mut self) -> bool {
        self.buf.is_empty() || self.send().is_ok()
    }

    /// Ends the body with an error (the client sees a cut connection, not a
    /// complete answer).
    pub fn abort(self, why: &str) {
        let e = std::io::Error::other(why.to_string());
        let _ = self.runtime.block_on(self.tx.send(Err(e)));
    }
}

impl std::fmt::Write for ChunkSender {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        self.buf.extend_from_slice(s.as_bytes());
        if self.buf.len() >= CHUNK {
            self.send()
        } else {
            Ok(())
        }
    }
}

/// A streamed body and its writer; the body keeps `permit` until it ends.
/// Call from the async runtime; hand the sender to a blocking thread.
pub fn streamed(stall: Duration, permit: OwnedSemaphorePermit) -> (Body, ChunkSender) {
    let (tx, rx) = mpsc::channel(CHUNKS_IN_FLIGHT);
    let chunks = futures_util::stream::unfold((rx, permit), |(mut rx, permit)| async move {
        rx.recv().await.map(|chunk| (chunk, (rx, permit)))
    });
    let sender = ChunkSender {
        tx,
        buf: Vec::with_capacity(CHUNK),
        stall,
        runtime: Handle::current(),
        gone: false,
    };
    (Body::from_stream(chunks), sender)
}

/// Raises the soft open-file limit to the hard one (each connection holds
/// a descriptor) and returns the soft limit in force, or `None` if it
/// cannot be read.
pub fn raise_open_file_limit() -> Option<u64> {
    let mut lim = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit and setrlimit only read or write the struct passed.
    unsafe {
        if libc::getrlimit(libc::RLIMIT_NOFILE, &mut lim) != 0 {
            return None;
        }
        if lim.rlim_cur < lim.rlim_max {
            let raised = libc::rlimit {
                rlim_cur: lim.rlim_max,
                rlim_max: lim.rlim_max,
            };
            if libc::setrlimit(libc::RLIMIT_NOFILE, &raised) == 0 {
                tracing::info!(
                    from = lim.rlim_cur,
                    to = lim.rlim_max,
                    "raised the open-file limit to its hard limit"
                );
                lim = raised;
            }
        }
    }
    Some(lim.rlim_cur)
}

/// Descriptors kept for the database, result files, HDF5 and logs.
const RESERVED_FILES: u64 = 64;

/// The connection cap: `wanted`, at most the open-file limit less the
/// reserve (at least 16).
pub fn connection_cap(wanted: usize, open_files: Option<u64>) -> usize {
    match open_files {
        Some(n) => wanted.min(n.saturating_sub(RESERVED_FILES).max(16) as usize),
        None => wanted,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn connections_stay_below_the_open_file_limit() {
        assert_eq!(connection_cap(512, Some(256)), 192);
        assert_eq!(connection_cap(512, Some(1 << 20)), 512);
        assert_eq!(connection_cap(512, Some(20)), 16);
        assert_eq!(connection_cap(512, None), 512);
    }

    #[tokio::test]
    async fn permits_run_out_and_come_back_when_the_body_ends() {
        let heavy = HeavyDownloads::new(1);
        let permit = heavy.acquire("x").unwrap();
        let e = heavy.acquire("x").unwrap_err();
        assert_eq!(e.status, axum::http::StatusCode::TOO_MANY_REQUESTS);
        assert_eq!(e.retry_after, Some(RETRY_AFTER));
        let (body, mut tx) = streamed(Duration::from_secs(5), permit);
        let writer = tokio::task::spawn_blocking(move || {
            use std::fmt::Write;
            for i in 0..50_000 {
                writeln!(tx, "line {i}").unwrap();
            }
            tx.finish()
        });
        let bytes = axum::body::to_bytes(body, usize::MAX).await.unwrap();
        assert!(writer.await.unwrap());
        assert_eq!(bytes.iter().filter(|&&b| b == b'\n').count(), 50_000);
        assert!(
            heavy.acquire("x").is_ok(),
            "the ended body gave its permit back"
        );
    }

    #[tokio::test]
    async fn a_writer_stops_when_its_reader_has_gone() {
        let heavy = HeavyDownloads::new(1);
        let (body, mut tx) = streamed(Duration::from_secs(5), heavy.acquire("x").unwrap());
        drop(body);
        let wrote = tokio::task::spawn_blocking(move || {
            use std::fmt::Write;
            (0..1_000_000).all(|i| writeln!(tx, "line {i}").is_ok())
        });
        assert!(!wrote.await.unwrap());
        assert!(heavy.acquire("x").is_ok());
    }
}
