//! The SQL queue against a real database file: one-statement claims, the
//! lease guard, twins, release, and the reaper failing a job on its third
//! orphaned attempt.

use super::store::{self, NewSweep};
use super::{Completion, JobQueue, LeaseStatus, Progress, SqliteQueue};
use crate::config::Settings;
use crate::data_dir::DataDir;
use crate::params::JobParams;
use std::time::Duration;

async fn queue_with(jobs: Vec<JobParams>) -> (tempfile::TempDir, SqliteQueue, Vec<i64>) {
    let dir = tempfile::tempdir().unwrap();
    let settings = Settings {
        data_dir: dir.path().to_path_buf(),
        ..Settings::default()
    };
    let db = DataDir::open(&settings).await.unwrap().db;
    let new = NewSweep {
        name: "t".into(),
        spec_json: "{}".into(),
        idempotency_key: None,
        request_hash: String::new(),
        jobs,
    };
    let ids = store::submit(&db, new).await.unwrap().job_ids;
    (dir, SqliteQueue::new(db), ids)
}

async fn state_of(q: &SqliteQueue, id: i64) -> (String, i64, Option<String>) {
    let j = store::job(q.pool(), id).await.unwrap().unwrap();
    (j.state, j.attempts, j.error)
}

#[tokio::test]
async fn a_job_is_claimed_once_and_only_its_lease_holder_moves_it() {
    let (_dir, q, ids) = queue_with(vec![JobParams::default()]).await;
    let a = q.claim("local:1:a").await.unwrap().expect("a job");
    assert_eq!((a.lease.job_id, a.lease.attempt), (ids[0], 1));
    assert!(q.claim("local:1:b").await.unwrap().is_none());
    let mut stale = a.lease.clone();
    stale.attempt = 7;
    assert_eq!(q.heartbeat(&stale).await.unwrap(), LeaseStatus::Lost);
    assert_eq!(
        q.fail(&stale, "internal", "no").await.unwrap(),
        LeaseStatus::Lost
    );
    let p = Progress {
        increment: 3,
        u: 0.2,
    };
    assert_eq!(
        q.report_progress(&a.lease, p).await.unwrap(),
        LeaseStatus::Held
    );
    assert_eq!(q.release(&a.lease).await.unwrap(), LeaseStatus::Held);
    assert_eq!(state_of(&q, ids[0]).await, ("queued".into(), 0, None));
    let b = q.claim("local:1:b").await.unwrap().unwrap();
    assert_eq!(b.lease.attempt, 1);
    let done = Completion {
        result_file: "1.h5".into(),
        solve_seconds: 1.5,
        progress: p,
    };
    assert_eq!(
        q.complete(&b.lease, done.clone()).await.unwrap(),
        LeaseStatus::Held
    );
    assert_eq!(q.complete(&b.lease, done).await.unwrap(), LeaseStatus::Lost);
    assert_eq!(state_of(&q, ids[0]).await.0, "succeeded");
}

#[tokio::test]
async fn twins_wait_for_each_other_and_reuse_the_result() {
    let p = JobParams::default();
    let other = JobParams {
        hc: 1.8,
        ..p.clone()
    };
    let (_dir, q, ids) = queue_with(vec![p.clone(), p, other]).await;
    let first = q.claim("w").await.unwrap().unwrap();
    assert_eq!(first.lease.job_id, ids[0]);
    // Its twin (ids[1]) waits while it runs; the third job is free.
    let third = q.claim("w").await.unwrap().unwrap();
    assert_eq!(third.lease.job_id, ids[2]);
    assert!(q.claim("w").await.unwrap().is_none());
    let done = Completion {
        result_file: format!("{}.h5", ids[0]),
        solve_seconds: 2.0,
        progress: Progress::default(),
    };
    q.complete(&first.lease, done).await.unwrap();
    // Claiming the twin completes it from the first job's result.
    assert!(q.claim("w").await.unwrap().is_none());
    let twin = store::job(q.pool(), ids[1]).await.unwrap().unwrap();
    assert_eq!(twin.state, "succeeded");
    assert_eq!(twin.reused_from, Some(ids[0]));
    assert_eq!(
        twin.result_file.as_deref(),
        Some(format!("{}.h5", ids[0]).as_str())
    );
}

#[tokio::test]
async fn the_reaper_requeues_orphans_and_fails_them_on_the_third_attempt() {
    let (_dir, q, ids) = queue_with(vec![JobParams::default()]).await;
    let timeout = Duration::from_secs(3600);
    for attempt in 1..=3 {
        let dead = format!("local:{attempt}:0");
        let c = q.claim(&dead).await.unwrap().unwrap();
        assert_eq!(c.lease.attempt, attempt);
        // A live heartbeat within the timeout is not an orphan...
        assert!(q
            .reap(timeout, false, "local:99:0")
            .await
            .unwrap()
            .is_empty());
        // ...but at start every local worker of an earlier process is.
        let reaped = q.reap(timeout, true, "local:99:0").await.unwrap();
        assert_eq!(reaped.len(), 1);
    }
    let (state, attempts, error) = state_of(&q, ids[0]).await;
    assert_eq!((state.as_str(), attempts), ("failed", 3));
    let code = store::job(q.pool(), ids[0])
        .await
        .unwrap()
        .unwrap()
        .error_code;
    assert_eq!(code.as_deref(), Some(super::sqlite::WORKER_LOST));
    let error = error.unwrap();
    assert!(
        error.contains("failed after 3 attempts") && error.contains("local:3:0"),
        "{error}"
    );
    // Stale heartbeats are found without the start flag (timeout 0).
    let (_dir2, q2, _) = queue_with(vec![JobParams::default()]).await;
    q2.claim("remote:slurm-7").await.unwrap().unwrap();
    assert!(
        q2.reap(timeout, true, "local:99:0")
            .await
            .unwrap()
            .is_empty(),
        "remote workers are not reaped at start"
    );
    tokio::time::sleep(Duration::from_millis(20)).await;
    let reaped = q2
        .reap(Duration::from_millis(1), false, "local:99:0")
        .await
        .unwrap();
    assert_eq!(reaped[0].to, super::JobState::Queued);
}
