//! Building and running the service from one [`Settings`]: the data
//! directory ([`DataDir::open`]: lock, database, start-up reap), the
//! tokens, the periodic reaper, the executor (the worker pool, or the
//! Slurm executor), the discrepancy workflow runner and the HTTP server,
//! and the shutdown sequence.

use crate::config::{Executor, Settings};
use crate::data_dir::DataDir;
use crate::discrepancy::{queue as workflows, runner};
use crate::http::auth::Access;
use crate::http::{self, AppState};
use crate::queue::SqliteQueue;
use crate::slurm::{self, Keeper};
use crate::token::Token;
use crate::worker::{self, PoolHandle, PoolSettings, Shutdown};
use anyhow::Context;
use std::future::Future;
use std::sync::Arc;
use std::time::Duration;
use tokio::net::TcpListener;
use tokio::sync::watch;

/// A built, not yet running, service.
pub struct Application {
    settings: Settings,
    listener: TcpListener,
    data: DataDir,
    access: Access,
}

/// Refuses a non-loopback address without an API token, before anything
/// is created.
fn check_bind(settings: &Settings) -> anyhow::Result<()> {
    anyhow::ensure!(
        settings.api_token_file.is_some() || settings.bind.ip().is_loopback(),
        "refusing to listen on {}: it is not a loopback address, and without \
         --api-token-file anyone who reaches it could submit and cancel sweeps; pass \
         --api-token-file FILE (one line of 16 or more characters, mode 0600) or bind 127.0.0.1",
        settings.bind
    );
    Ok(())
}

/// The worker token (created on first start unless given) and the API
/// token.
fn load_access(settings: &Settings) -> anyhow::Result<Access> {
    let api = settings
        .api_token_file
        .as_deref()
        .map(Token::read)
        .transpose()?;
    let path = settings.worker_token_path();
    let worker = match &settings.worker_token_file {
        Some(p) => Token::read(p)?,
        None => Token::read_or_create(&path)?,
    };
    tracing::info!(path = %path.display(), "worker token");
    Ok(Access { worker, api })
}

/// `http://<addr>` as tasks on other hosts reach it: a server bound to all
/// interfaces is named by its host name.
fn tasks_url(url: &str) -> String {
    match url
        .strip_prefix("http://0.0.0.0:")
        .or(url.strip_prefix("http://[::]:"))
    {
        Some(port) => {
            let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
                .map(|h| h.trim().to_string())
                .unwrap_or_else(|_| "localhost".into());
            format!("http://{host}:{port}")
        }
        None => url.to_string(),
    }
}

impl Application {
    pub async fn build(settings: Settings) -> anyhow::Result<Application> {
        check_bind(&settings)?;
        let data = DataDir::open(&settings).await?;
        for w in workflows::recover(&data.db, &data.worker).await? {
            tracing::warn!(
                workflow = w.id,
                attempts = w.attempts,
                to = w.state,
                "discrepancy workflow of an earlier process"
            );
        }
        let access = load_access(&settings)?;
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
            data,
            access,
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
            data,
            access,
        } = self;
        let (db, worker) = (data.db.clone(), data.worker.clone());
        let url = format!("http://{}", listener.local_addr()?);
        let queue = SqliteQueue::new(db.clone());
        let handle = Arc::new(PoolHandle::default());
        let (stop_tx, stop_rx) = watch::channel(false);
        let (abort_tx, abort_rx) = watch::channel(false);
        let (http_tx, mut http_rx) = watch::channel(false);
        let pool_settings = PoolSettings {
            // Under Slurm the service solves nothing itself.
            cores: match settings.executor {
                Executor::Local => settings.cores,
                Executor::Slurm(_) => 0,
            },
            results_dir: settings.results_dir(),
            progress_interval: settings.progress_interval,
            poll_interval: Duration::from_millis(500),
            frame_stride: settings.frame_stride,
            worker: worker.clone(),
            exit_when_idle: None,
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
            handle.clone(),
            stop_rx.clone(),
        ));
        let reaper = tokio::spawn(reap_periodically(
            queue.clone(),
            settings.clone(),
            worker,
            stop_rx.clone(),
        ));
        let keeper = spawn_keeper(&settings, &url, &db, &access, &handle, &stop_rx);
        let app = http::router(state, access);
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
        if let Some(keeper) = keeper {
            let _ = keeper.await;
        }
        let _ = http_tx.send(true);
        server.await.context("HTTP server")?;
        db.close().await;
        tracing::info!("stopped");
        Ok(())
    }
}

/// The Slurm executor's keeper, when it is the executor; tasks reach the
/// server at `url` unless the settings name another.
fn spawn_keeper(
    settings: &Settings,
    url: &str,
    db: &sqlx::SqlitePool,
    access: &Access,
    handle: &Arc<PoolHandle>,
    stop: &watch::Receiver<bool>,
) -> Option<tokio::task::JoinHandle<()>> {
    let Executor::Slurm(slurm) = &settings.executor else {
        return None;
    };
    let url = slurm.server_url.clone().unwrap_or_else(|| tasks_url(url));
    tracing::info!(url, max_workers = slurm.max_workers, "Slurm executor");
    let keeper = Keeper::new(db.clone(), slurm.clone(), &url, access.worker.clone());
    Some(tokio::spawn(slurm::run_keeper(
        keeper,
        handle.clone(),
        stop.clone(),
    )))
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
