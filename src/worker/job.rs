//! One claimed job: the solve on the blocking pool, and beside it a loop
//! that reports progress (throttled to one report per interval, a
//! heartbeat when nothing changed) and turns a lost lease (cancelled) or a
//! shutdown into a cancellation the solver sees at its next increment.

use super::PoolSettings;
use crate::queue::{ClaimedJob, Completion, JobQueue, Lease, LeaseStatus, Progress, QueueError};
use crate::simulation::{error_code, run_simulation, Output};
use spp_solver::nonlinear::Control;
use spp_solver::spp::SppSummary;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;
use tokio::sync::watch;

/// Why a solve was told to stop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stop {
    /// The job is no longer ours (cancelled, or reaped).
    LeaseLost,
    /// The server is shutting down: give the job back.
    Shutdown,
}

fn remove_partial(path: &Path) {
    let mut partial = path.as_os_str().to_owned();
    partial.push(".partial");
    let _ = std::fs::remove_file(PathBuf::from(partial));
}

fn panic_message(e: tokio::task::JoinError) -> String {
    match e.try_into_panic() {
        Ok(p) => p
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| p.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into()),
        Err(e) => e.to_string(),
    }
}

/// What the solve returned (or its panic).
type Outcome = Result<anyhow::Result<SppSummary>, tokio::task::JoinError>;

pub(super) async fn run_job<Q: JobQueue>(
    queue: Q,
    job: ClaimedJob,
    settings: &PoolSettings,
    abort: watch::Receiver<bool>,
) {
    let lease = job.lease.clone();
    let file = format!("{}.h5", lease.job_id);
    let path = settings.results_dir.join(&file);
    let cancel = Arc::new(AtomicBool::new(false));
    let (progress_tx, progress_rx) = watch::channel(Progress::default());
    let started = Instant::now();
    let solve = spawn_solve(&job, &path, settings.frame_stride, &cancel, progress_tx);
    let (outcome, stop) =
        watch_solve(&queue, &lease, settings, solve, &cancel, progress_rx, abort).await;
    let solve_seconds = started.elapsed().as_secs_f64();
    let reported = report_outcome(&queue, &lease, file, &path, solve_seconds, outcome, stop).await;
    match reported {
        Ok(LeaseStatus::Held) => {}
        Ok(LeaseStatus::Lost) => tracing::info!(job = lease.job_id, "job was no longer ours"),
        Err(e) => tracing::error!(job = lease.job_id, "reporting the outcome: {e}"),
    }
}

/// The solve on the blocking pool, one solver thread, its increments sent
/// on `progress`, stopped at the next increment once `cancel` is set.
fn spawn_solve(
    job: &ClaimedJob,
    path: &Path,
    frame_stride: usize,
    cancel: &Arc<AtomicBool>,
    progress: watch::Sender<Progress>,
) -> tokio::task::JoinHandle<anyhow::Result<SppSummary>> {
    let (cancel, path, params) = (cancel.clone(), path.to_path_buf(), job.params.clone());
    tokio::task::spawn_blocking(move || {
        let mut increment = 0;
        let output = Output {
            path: &path,
            frame_stride,
        };
        run_simulation(&params, Some(output), 1, |rec, _| {
            increment += 1;
            progress.send_replace(Progress {
                increment,
                u: rec.u,
            });
            if cancel.load(Ordering::Relaxed) {
                Control::Cancel
            } else {
                Control::Continue
            }
        })
    })
}

/// Beside the solve until it returns: progress (or a heartbeat) every
/// interval; a lost lease or a shutdown sets `cancel`, and says which.
async fn watch_solve<Q: JobQueue>(
    queue: &Q,
    lease: &Lease,
    settings: &PoolSettings,
    mut solve: tokio::task::JoinHandle<anyhow::Result<SppSummary>>,
    cancel: &AtomicBool,
    progress: watch::Receiver<Progress>,
    mut abort: watch::Receiver<bool>,
) -> (Outcome, Option<Stop>) {
    let mut tick = tokio::time::interval(settings.progress_interval);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let mut sent = Progress::default();
    let mut stop: Option<Stop> = None;
    let outcome = loop {
        tokio::select! {
            r = &mut solve => break r,
            _ = tick.tick() => {
                let now = *progress.borrow();
                let status = if now != sent {
                    queue.report_progress(lease, now).await
                } else {
                    queue.heartbeat(lease).await
                };
                match status {
                    Ok(LeaseStatus::Held) => sent = now,
                    Ok(LeaseStatus::Lost) => {
                        tracing::info!(job = lease.job_id, "lease lost (cancelled?): stopping the solve");
                        stop.get_or_insert(Stop::LeaseLost);
                        cancel.store(true, Ordering::Relaxed);
                    }
                    Err(e) => tracing::warn!(job = lease.job_id, "progress report failed: {e}"),
                }
            }
            () = super::stopped(&mut abort), if stop.is_none() => {
                tracing::info!(job = lease.job_id, "shutdown: stopping the solve");
                stop = Some(Stop::Shutdown);
                cancel.store(true, Ordering::Relaxed);
            }
        }
    };
    (outcome, stop)
}

/// Completes, releases or fails the job by what the solve returned and why
/// it was stopped; a failed or stopped solve leaves no partial file.
async fn report_outcome<Q: JobQueue>(
    queue: &Q,
    lease: &Lease,
    file: String,
    path: &Path,
    solve_seconds: f64,
    outcome: Outcome,
    stop: Option<Stop>,
) -> Result<LeaseStatus, QueueError> {
    match outcome {
        Ok(Ok(summary)) => {
            let completion = Completion {
                result_file: file,
                solve_seconds,
                progress: Progress {
                    increment: summary.increments as i64,
                    u: summary.final_u,
                },
            };
            tracing::info!(job = lease.job_id, solve_seconds, "succeeded");
            queue.complete(lease, completion).await
        }
        Ok(Err(e)) => {
            remove_partial(path);
            match stop {
                Some(Stop::Shutdown) => queue.release(lease).await,
                Some(Stop::LeaseLost) => Ok(LeaseStatus::Lost),
                None => {
                    let code = error_code(&e);
                    tracing::warn!(job = lease.job_id, code, "failed: {e:#}");
                    queue.fail(lease, code, &format!("{e:#}")).await
                }
            }
        }
        Err(join) => {
            remove_partial(path);
            let msg = format!("the solver panicked: {}", panic_message(join));
            tracing::error!(job = lease.job_id, "{msg}");
            queue.fail(lease, "panic", &msg).await
        }
    }
}
