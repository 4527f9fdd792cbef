//! Building and running the service from one [`Settings`]: the data
//! directory ([`DataDir::open`]: lock, database, start-up reap), the
//! periodic reaper, the worker pool and the HTTP server, and the shutdown
//! sequence.

use crate::config::Settings;
use crate::data_dir::DataDir;
use crate::http::{self, AppState};
use crate::queue::SqliteQueue;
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
}

impl Application {
    pub async fn build(settings: Settings) -> anyhow::Result<Application> {
        let data = DataDir::open(&settings).await?;
        let listener = TcpListener::bind(settings.bind)
            .await
            .with_context(|| format!("binding {}", settings.bind))?;
        Ok(Application {
            settings,
            listener,
            data,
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
        } = self;
        let (db, worker) = (data.db.clone(), data.worker.clone());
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
        let reaper = tokio::spawn(reap_periodically(
            queue.clone(),
            settings.clone(),
            worker,
            stop_rx,
        ));
        let state = AppState::new(db.clone(), settings.clone(), handle);
        let app = http::router(state);
        let server = tokio::spawn(async move {
            axum::serve(listener, app)
                .with_graceful_shutdown(async move { worker::stopped(&mut http_rx).await })
                .await
        });
        shutdown.await;
        tracing::info!(
            "shutting down: no new claims; running jobs get {:?}",
            settings.shutdown_grace
        );
        let _ = stop_tx.send(true);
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
        server.await?.context("HTTP server")?;
        db.close().await;
        tracing::info!("stopped");
        Ok(())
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
