//! The local worker pool: `cores` slots, each running one job at a time
//! with one solver thread, so the solves never keep more than `cores` CPU
//! cores busy (the async runtime's own threads only wait on I/O). Solves
//! run on tokio's blocking pool (`spawn_blocking`), never on the async
//! worker threads. The pool talks to the queue only through
//! [`JobQueue`](crate::queue::JobQueue).
//!
//! Why one solver thread per job and `cores` jobs at once, rather than one
//! job on `cores` threads: a sweep has many independent jobs, and the
//! solver's parallel assembly and factorization scale well below linearly
//! on coarse meshes, so jobs in parallel give the most jobs per hour.
//!
//! A remote worker (`spp worker`, [`remote`]) runs this same pool and the
//! same [`job`] code against the server's queue over HTTP
//! ([`http_queue::HttpQueue`]), so its result files are the local pool's.

pub mod http_queue;
mod job;
mod pool;
pub mod protocol;
pub mod remote;
#[cfg(test)]
mod tests;

pub use pool::run_pool;

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;
use tokio::sync::{watch, Notify};

/// How the pool works.
#[derive(Clone, Debug)]
pub struct PoolSettings {
    /// Jobs at once (each on one solver thread); 0 = claim nothing.
    pub cores: usize,
    /// Where result files go (`<job id>.h5`).
    pub results_dir: PathBuf,
    /// Progress (or a heartbeat) goes to the queue this often.
    pub progress_interval: Duration,
    /// Idle slots look for work this often (and at once on a submission).
    pub poll_interval: Duration,
    /// Displacement field stored every this many increments.
    pub frame_stride: usize,
    /// This process's worker name, `local:<pid>:<start ms>` in the
    /// server's own pool.
    pub worker: String,
    /// Stop once no job has run, and none could be claimed, for this long
    /// (`spp worker --exit-when-idle`); `None`: run until stopped.
    pub exit_when_idle: Option<Duration>,
}

/// Signals from the server: stop claiming (SIGTERM), and stop running
/// solves and give their jobs back (the grace period ran out).
#[derive(Clone, Debug)]
pub struct Shutdown {
    pub stop_claiming: watch::Receiver<bool>,
    pub abort_running: watch::Receiver<bool>,
}

/// Shared state of the pool, for metrics and for waking it.
#[derive(Debug, Default)]
pub struct PoolHandle {
    pub busy: AtomicUsize,
    pub wake: Notify,
}

impl PoolHandle {
    pub fn busy(&self) -> usize {
        self.busy.load(Ordering::Relaxed)
    }
}

/// Resolves once `rx` holds true (or its sender is gone).
pub(crate) async fn stopped(rx: &mut watch::Receiver<bool>) {
    // A dropped sender means the server is gone: treat as stop.
    let _ = rx.wait_for(|&v| v).await;
}
