//! Building and running the service from one [`Settings`]: the data
//! directory (locked: one server per directory), the database (WAL,
//! migrations), the reaper (at start and periodically), the worker pool,
//! the discrepancy workflow runner and the HTTP server, and the shutdown
//! sequence.

use crate::config::Settings;
use crate::discrepancy::{queue as workflows, runner};
use crate::http::{self, AppState};
use crate::queue::SqliteQueue;
use crate::worker::{self, PoolHandle, PoolSettings, Shutdown};
use anyhow::Context;
use sqlx::sqlite::{SqliteConnectOptions, SqliteJournalMode, SqlitePoolOptions, SqliteSynchronous};
use sqlx::SqlitePool;
use std::fs::File;
use std::future::Future;
use std::sync::Arc;
use std::time::{Duration, SystemTime, UNIX_EPOCH};
use tokio::net::TcpListener;
use tokio::sync::watch;

/// A built, not yet running, service.
pub struct Application {
    settings: Settings,
    listener: TcpListener,
    db: SqlitePool,
    worker: String,
    _lock: File,
}

/// Opens (creating) the database in WAL mode and applies `migrations/`.
pub async fn open_database(settings: &Settings) -> anyhow::Result<SqlitePool> {
    let options = SqliteConnectOptions::new()
        .filename(settings.database_path())
        .create_if_missing(true)
        .journal_mode(SqliteJournalMode::Wal)
        .synchronous(SqliteSynchronous::Normal)
        .foreign_keys(true)
        .busy_timeout(Duration::from_secs(10));
    let db = SqlitePoolOptions::new()
        .max_connections(8)
        .connect_with(options)
        .await
        .with_context(|| format!("opening {}", settings.database_path().display()))?;
    sqlx::migrate!()
        .run(&db)
        .await
        .context("applying migrations")?;
    Ok(db)
}

/// Removes result files a killed process left half-written (never served);
/// one that cannot be removed (a read-only directory) is left, with a
/// warning naming it.
fn remove_partials(dir: &std::path::Path) -> anyhow::Result<usize> {
    let mut n = 0;
    let entries = std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))?;
    for entry in entries {
        let path = entry
            .with_context(|| format!("reading {}", dir.display()))?
            .path();
        if path.extension().is_some_and(|e| e == "partial") {
            match std::fs::remove_file(&path) {
                Ok(()) => n += 1,
                Err(e) => tracing::warn!(
                    path = %path.display(),
                    "cannot remove a partial result file of an earlier process: {e}"
                ),
            }
        }
    }
    Ok(n)
}

impl Application {
    pub async fn build(settings: Settings) -> anyhow::Result<Application> {
        for dir in [settings.results_dir(), settings.tmp_dir()] {
            std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        }
        let lock_path = settings.data_dir.join("spp.lock");
        let lock = File::create(&lock_path)
            .with_context(|| format!("creating {}", lock_path.display()))?;
        lock.try_lock().map_err(|_| {
            anyhow::anyhow!(
                "another `spp serve` is using {} (it holds {})",
                settings.data_dir.display(),
                lock_path.display()
            )
        })?;
        let removed = remove_partials(&settings.results_dir())?;
        if removed > 0 {
            tracing::info!(
                removed,
                "removed partial result files of an earlier process"
            );
        }
        let db = open_database(&settings).await?;
        let start_ms = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| d.as_millis());
        let worker = format!("local:{}:{start_ms}", std::process::id());
        let queue = SqliteQueue::new(db.clone());
        for r in queue.reap(settings.lease_timeout, true, &worker).await? {
            tracing::warn!(
                job = r.job_id,
                attempts = r.attempts,
                to = r.to.as_str(),
                "orphaned job of an earlier process"
            );
        }
        for w in workflows::recover(&db, &worker).await? {
            tracing::warn!(
                workflow = w.id,
                attempts = w.attempts,
                to = w.state,
                "discrepancy workflow of an earlier process"
            );
        }
        let listener = TcpListener::bind(settings.bind)
            .await
            .with_context(|| format!("binding {}", settings.bind))?;
        // The Host and Origin checks compare against the port bound (port 0
        // picks one).
        let settings = Settings {
            bind: listener.local_addr()?,
            ..settings
        };
        Ok(Application {
            settings,
            listener,
            db,
            worker,
            _lock: lock,
        })
    }

    pub fn local_addr(&self) -> std::net::SocketAddr {
        self.listener.local_addr().expect("a bound listener")
    }

    /// Serves until `shutdown` resolves; then stops claiming, gives running
    /// jobs `shutdown_grace` to finish, stops and requeues the rest, and
    /// closes the HTTP server last (so clients can watch the drain).
    pub async fn run_until_stopped(self, shutdown: impl Future<Output = ()>) -> anyhow::Result<()> {
        let Application {
            settings,
            listener,
            db,
            worker,
            _lock,
        } = self;
        let queue = SqliteQueue::new(db.clone());
        let handle = Arc::new(PoolHandle::default());
        let (stop_tx, stop_rx) = watch::channel(false);
        let (abort_tx, abort_rx) = watch::channel(false);
        let (http_tx, mut http_rx) = watch::channel(false);
        let pool_settings = PoolSettings {
            cores: settings.cores,
            results_dir: settings.results_dir(),
            progress_interval: settings.progress_interval,
            poll_interval: Duration::from_millis(500),
            frame_stride: settings.frame_stride,
            worker: worker.clone(),
        };
        let mut pool = tokio::spawn(worker::run_pool(
            queue.clone(),
            pool_settings,
            handle.clone(),
            Shutdown {
                stop_claiming: stop_rx.clone(),
                abort_running: abort_rx,
            },
        ));
        let state = AppState::new(db.clone(), settings.clone(), handle.clone());
        let workflow_runner = tokio::spawn(runner::run_workflows(
            db.clone(),
            runner_settings(&settings, &worker),
            state.workflows.clone(),
            handle,
            stop_rx.clone(),
        ));
        let reaper = tokio::spawn(reap_periodically(
            queue.clone(),
            settings.clone(),
            worker,
            stop_rx,
        ));
        let app = http::router(state);
        let limits = settings.limits.clone();
        let server = tokio::spawn(async move {
            http::serve::serve(listener, app, &limits, async move {
                worker::stopped(&mut http_rx).await
            })
            .await
        });
        shutdown.await;
        tracing::info!(
            "shutting down: no new claims; running jobs get {:?}",
            settings.shutdown_grace
        );
        let _ = stop_tx.send(true);
        let _ = workflow_runner.await;
        if tokio::time::timeout(settings.shutdown_grace, &mut pool)
            .await
            .is_err()
        {
            tracing::info!("grace period over: stopping running jobs and queueing them again");
            let _ = abort_tx.send(true);
            let _ = pool.await;
        }
        let _ = reaper.await;
        let _ = http_tx.send(true);
        server.await.context("HTTP server")?;
        db.close().await;
        tracing::info!("stopped");
        Ok(())
    }
}

fn runner_settings(settings: &Settings, worker: &str) -> runner::RunnerSettings {
    runner::RunnerSettings {
        slots: settings.limits.workflow_slots,
        worker: worker.to_string(),
        results_dir: settings.results_dir(),
        reports_dir: settings.data_dir.join("discrepancy"),
        poll_interval: Duration::from_millis(500),
        limits: crate::discrepancy::request::RequestLimits {
            max_files: settings.limits.max_workflow_files,
            max_jobs: settings.max_jobs_per_sweep,
        },
    }
}

async fn reap_periodically(
    queue: SqliteQueue,
    settings: Settings,
    worker: String,
    mut stop: watch::Receiver<bool>,
) {
    let mut tick = tokio::time::interval(settings.reap_interval);
    loop {
        tokio::select! {
            _ = tick.tick() => {}
            () = worker::stopped(&mut stop) => return,
        }
        match queue.reap(settings.lease_timeout, false, &worker).await {
            Ok(reaped) => {
                for r in reaped {
                    tracing::warn!(
                        job = r.job_id,
                        worker = r.worker,
                        to = r.to.as_str(),
                        "orphaned job"
                    );
                }
            }
            Err(e) => tracing::error!("reaper: {e}"),
        }
    }
}
