//! A data directory with the queue and an in-process worker pool, like
//! `spp serve` without HTTP: what `spp discrepancy` and `spp synth` run
//! their simulations on.

use crate::config::Settings;
use crate::data_dir::DataDir;
use crate::queue::SqliteQueue;
use crate::queue_model::QueueModel;
use crate::worker::{self, PoolHandle, PoolSettings, Shutdown};
use std::sync::Arc;
use std::time::Duration;
use tokio::runtime::Handle;
use tokio::sync::watch;

/// Idle slots look for work this often; a submission wakes them at once.
const POLL_INTERVAL: Duration = Duration::from_millis(250);

/// An open data directory and its running pool.
pub struct LocalService {
    pub settings: Settings,
    pub handle: Arc<PoolHandle>,
    data: DataDir,
    stop: watch::Sender<bool>,
    abort: watch::Sender<bool>,
    pool: tokio::task::JoinHandle<()>,
}

impl LocalService {
    /// Opens (creating) `settings.data_dir` and starts `settings.cores`
    /// pool slots on the current runtime.
    pub async fn start(settings: Settings) -> anyhow::Result<LocalService> {
        let data = DataDir::open(&settings).await?;
        let handle = Arc::new(PoolHandle::default());
        let (stop, stop_rx) = watch::channel(false);
        let (abort, abort_rx) = watch::channel(false);
        let pool = tokio::spawn(worker::run_pool(
            SqliteQueue::new(data.db.clone()),
            PoolSettings {
                cores: settings.cores,
                results_dir: settings.results_dir(),
                progress_interval: settings.progress_interval,
                poll_interval: POLL_INTERVAL,
                frame_stride: settings.frame_stride,
                worker: data.worker.clone(),
                exit_when_idle: None,
            },
            handle.clone(),
            Shutdown {
                stop_claiming: stop_rx,
                abort_running: abort_rx,
            },
        ));
        Ok(LocalService {
            settings,
            handle,
            data,
            stop,
            abort,
            pool,
        })
    }

    /// A model on this service with the given mesh.
    pub fn model(&self, mesh: (f64, f64), name: &str) -> QueueModel {
        let mut m = QueueModel::new(
            self.data.db.clone(),
            self.settings.results_dir(),
            Handle::current(),
            mesh,
            name,
        );
        m.wake = Some(self.handle.clone());
        m
    }

    /// Stops claiming and waits for running jobs; with `abort`, stops them
    /// too (they go back to the queue).
    pub async fn stop(self, abort: bool) {
        let _ = self.stop.send(true);
        if abort {
            let _ = self.abort.send(true);
        }
        let _ = self.pool.await;
        self.data.db.close().await;
    }
}
