//! The pool against a real data directory: a job that fails is stored
//! with its sentence and its machine-readable code.

use super::{run_pool, PoolHandle, PoolSettings, Shutdown};
use crate::config::Settings;
use crate::data_dir::DataDir;
use crate::params::JobParams;
use crate::queue::store::{self, NewSweep};
use crate::queue::{JobState, SqliteQueue};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::sync::watch;

// The API refuses such a job at submission; stored directly, it reaches
// the worker, whose run fails before any solve: `invalid_parameters`.
#[tokio::test]
async fn a_failed_job_is_stored_with_its_error_code() {
    let dir = tempfile::tempdir().unwrap();
    let settings = Settings {
        data_dir: dir.path().to_path_buf(),
        ..Settings::default()
    };
    let data = DataDir::open(&settings).await.unwrap();
    let bad = JobParams {
        lx: 5.0,
        ..JobParams::default()
    };
    let new = NewSweep {
        name: "bad".into(),
        spec_json: "{}".into(),
        idempotency_key: None,
        request_hash: String::new(),
        jobs: vec![bad],
    };
    let id = store::submit(&data.db, new).await.unwrap().job_ids[0];
    let (stop, stop_rx) = watch::channel(false);
    let (_abort, abort_rx) = watch::channel(false);
    let pool = tokio::spawn(run_pool(
        SqliteQueue::new(data.db.clone()),
        PoolSettings {
            cores: 1,
            results_dir: settings.results_dir(),
            progress_interval: Duration::from_millis(100),
            poll_interval: Duration::from_millis(20),
            frame_stride: 10,
            worker: data.worker.clone(),
            exit_when_idle: None,
        },
        Arc::new(PoolHandle::default()),
        Shutdown {
            stop_claiming: stop_rx,
            abort_running: abort_rx,
        },
    ));
    let t = Instant::now();
    let row = loop {
        let row = store::job(&data.db, id).await.unwrap().unwrap();
        if row.state() != JobState::Queued && row.state() != JobState::Running {
            break row;
        }
        assert!(t.elapsed() < Duration::from_secs(30), "{row:?}");
        tokio::time::sleep(Duration::from_millis(20)).await;
    };
    let _ = stop.send(true);
    pool.await.unwrap();
    assert_eq!(row.state(), JobState::Failed, "{row:?}");
    assert_eq!(
        row.error_code.as_deref(),
        Some("invalid_parameters"),
        "{row:?}"
    );
    assert!(row.error.as_deref().unwrap().contains("lx = 5"), "{row:?}");
}
