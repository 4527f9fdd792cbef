//! The pool's loop: claim a job whenever a slot is free, run it beside the
//! others, and on shutdown stop claiming and wait for the running jobs;
//! with `exit_when_idle`, also stop once there has been nothing to do for
//! that long.

use super::{job, stopped, PoolHandle, PoolSettings, Shutdown};
use crate::queue::JobQueue;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Instant;
use tokio::sync::Semaphore;
use tokio::task::JoinSet;

/// Runs the pool until `shutdown.stop_claiming`; then waits for its jobs
/// (which finish, or are given back once `abort_running` is set).
pub async fn run_pool<Q: JobQueue>(
    queue: Q,
    settings: PoolSettings,
    handle: Arc<PoolHandle>,
    shutdown: Shutdown,
) {
    let slots = Arc::new(Semaphore::new(settings.cores));
    let mut stop = shutdown.stop_claiming.clone();
    let mut jobs = JoinSet::new();
    // Since when no job has been running or claimed.
    let mut idle_since = Instant::now();
    loop {
        while jobs.try_join_next().is_some() {
            idle_since = Instant::now();
        }
        if !jobs.is_empty() {
            idle_since = Instant::now();
        } else if settings
            .exit_when_idle
            .is_some_and(|limit| idle_since.elapsed() >= limit)
        {
            tracing::info!(
                idle_seconds = idle_since.elapsed().as_secs_f64(),
                "no job to run: exiting"
            );
            break;
        }
        let permit = tokio::select! {
            p = slots.clone().acquire_owned() => p.expect("the semaphore is never closed"),
            () = stopped(&mut stop) => break,
        };
        match queue.claim(&settings.worker).await {
            Ok(Some(claimed)) => {
                idle_since = Instant::now();
                tracing::info!(
                    job = claimed.lease.job_id,
                    attempt = claimed.lease.attempt,
                    "claimed"
                );
                let (q, s, h, abort) = (
                    queue.clone(),
                    settings.clone(),
                    handle.clone(),
                    shutdown.abort_running.clone(),
                );
                jobs.spawn(async move {
                    h.busy.fetch_add(1, Ordering::Relaxed);
                    job::run_job(q, claimed, &s, abort).await;
                    h.busy.fetch_sub(1, Ordering::Relaxed);
                    drop(permit);
                });
            }
            Ok(None) => {
                drop(permit);
                tokio::select! {
                    () = handle.wake.notified() => {}
                    () = tokio::time::sleep(settings.poll_interval) => {}
                    () = stopped(&mut stop) => break,
                }
            }
            Err(e) => {
                drop(permit);
                tracing::error!("claiming a job: {e}");
                tokio::time::sleep(settings.poll_interval).await;
            }
        }
    }
    tracing::info!(running = jobs.len(), "pool stopped claiming");
    while jobs.join_next().await.is_some() {}
}
