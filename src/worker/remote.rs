//! `spp worker`: the local pool's code ([`run_pool`], `job.rs`) against a
//! server's queue over HTTP ([`HttpQueue`]). It checks the token and the
//! solver version first (`GET /v1/worker/config`), takes the server's
//! frame stride and progress interval, runs `threads` jobs at once with
//! one solver thread each, and ends when told to stop (SIGTERM: the
//! running jobs are stopped at their next increment and given back) or,
//! with `exit_when_idle`, once it has had nothing to do for that long.

use super::http_queue::{HttpQueue, Remote};
use super::{run_pool, PoolHandle, PoolSettings, Shutdown};
use crate::queue::QueueError;
use crate::sweep::SOLVER_VERSION;
use crate::token::Token;
use anyhow::Context;
use std::future::Future;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};
use tokio::sync::watch;

/// How a remote worker runs.
#[derive(Clone, Debug)]
pub struct WorkerSettings {
    /// `http://host:port` of `spp serve`.
    pub server: String,
    pub token: Token,
    /// Jobs at once, one solver thread each.
    pub threads: usize,
    pub exit_when_idle: Option<Duration>,
    /// Result files are written here before their upload (removed at exit).
    pub scratch: PathBuf,
    /// `SLURM_JOB_ID` (or `<array job>_<task>`) inside Slurm.
    pub slurm_job_id: Option<String>,
    /// Idle slots ask the server for work this often.
    pub poll_interval: Duration,
}

/// The Slurm job id of this process's task, from Slurm's environment.
pub fn slurm_job_id_from_env() -> Option<String> {
    let var = |k| std::env::var(k).ok().filter(|v: &String| !v.is_empty());
    match (var("SLURM_ARRAY_JOB_ID"), var("SLURM_ARRAY_TASK_ID")) {
        (Some(array), Some(task)) => Some(format!("{array}_{task}")),
        _ => var("SLURM_JOB_ID"),
    }
}

/// `slurm:<job id>:<host>:<pid>:<ms>` or `remote:<host>:<pid>:<ms>`:
/// unique per process, and never `local:` (the server's own pool, whose
/// jobs a restarted server takes back).
pub fn worker_name(slurm_job_id: Option<&str>) -> String {
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| h.trim().to_string())
        .unwrap_or_else(|_| "unknown-host".into());
    let ms = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_millis());
    let pid = std::process::id();
    match slurm_job_id {
        Some(id) => format!("slurm:{id}:{host}:{pid}:{ms}"),
        None => format!("remote:{host}:{pid}:{ms}"),
    }
}

/// Waits for the server's configuration; a server that does not answer
/// yet (starting, restarting) is asked again until `patience` runs out.
async fn server_config(
    queue: &HttpQueue,
    patience: Duration,
) -> anyhow::Result<crate::worker::protocol::WorkerConfig> {
    let start = Instant::now();
    loop {
        match queue.config().await {
            Ok(c) => return Ok(c),
            Err(QueueError::Remote { status: 0, .. }) if start.elapsed() < patience => {
                tokio::time::sleep(Duration::from_secs(1)).await;
            }
            Err(e) => return Err(e).context("asking the server for the worker settings"),
        }
    }
}

/// Runs the worker until `shutdown` resolves or it has been idle for
/// `exit_when_idle`.
pub async fn run_worker(
    settings: WorkerSettings,
    shutdown: impl Future<Output = ()>,
) -> anyhow::Result<()> {
    let name = worker_name(settings.slurm_job_id.as_deref());
    let mut remote = Remote {
        server: settings.server.trim_end_matches('/').to_string(),
        token: settings.token.clone(),
        scratch: settings.scratch.clone(),
        slurm_job_id: settings.slurm_job_id.clone(),
        heartbeat: Duration::from_secs(1),
        retry_for: Duration::from_secs(30),
    };
    let probe = HttpQueue::new(remote.clone());
    let patience = settings.exit_when_idle.unwrap_or(Duration::from_secs(60));
    let config = server_config(&probe, patience).await?;
    anyhow::ensure!(
        config.solver_version == SOLVER_VERSION,
        "the server runs solver {} and this worker {}: install the server's build here",
        config.solver_version,
        SOLVER_VERSION
    );
    let progress_interval = Duration::from_secs_f64(config.progress_interval_seconds.max(0.1));
    let lease_timeout = Duration::from_secs_f64(config.lease_timeout_seconds.max(1.0));
    remote.heartbeat = progress_interval;
    // Past the lease timeout the job is queued again anyway.
    remote.retry_for = lease_timeout;
    std::fs::create_dir_all(&settings.scratch)
        .with_context(|| format!("creating {}", settings.scratch.display()))?;
    let queue = HttpQueue::new(remote);
    tracing::info!(
        worker = name,
        server = settings.server,
        threads = settings.threads,
        "worker started"
    );
    let pool_settings = PoolSettings {
        cores: settings.threads,
        results_dir: settings.scratch.clone(),
        progress_interval,
        poll_interval: settings.poll_interval,
        frame_stride: config.frame_stride,
        worker: name,
        exit_when_idle: settings.exit_when_idle,
    };
    let (stop_tx, stop_rx) = watch::channel(false);
    let (abort_tx, abort_rx) = watch::channel(false);
    let mut pool = tokio::spawn(run_pool(
        queue,
        pool_settings,
        Arc::new(PoolHandle::default()),
        Shutdown {
            stop_claiming: stop_rx,
            abort_running: abort_rx,
        },
    ));
    tokio::select! {
        r = &mut pool => r.context("the worker pool")?,
        () = shutdown => {
            tracing::info!("stopping: running jobs are given back");
            let _ = stop_tx.send(true);
            let _ = abort_tx.send(true);
            pool.await.context("the worker pool")?;
        }
    }
    let _ = std::fs::remove_dir_all(&settings.scratch);
    tracing::info!("worker stopped");
    Ok(())
}
