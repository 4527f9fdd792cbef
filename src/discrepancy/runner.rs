//! The service's runner of discrepancy workflows: claims queued workflows
//! ([`super::queue`]) and runs at most `slots` at once, each on a thread of
//! its own (never one of tokio's blocking threads: a workflow waits for its
//! sweeps for minutes to hours, and a parked blocking thread is one fewer
//! for downloads and solves). A workflow's simulations are sweeps in the
//! job queue, which the worker pool runs within `--cores`; the workflow's
//! thread itself only submits, waits and fits (milliseconds of CPU per
//! batch), so queued workflows cost a database row each and nothing else.
//!
//! At shutdown the runner raises the interrupt flag every running
//! workflow's model checks (at each submission and every 250 ms while it
//! waits), waits for the threads, and releases their workflows to the
//! queue: they start again at the next start and reuse every finished
//! simulation by content hash.

use super::queue::{self, ClaimedWorkflow, Finished, WorkflowLease};
use super::request::{Plan, RequestLimits, WorkflowRequest};
use super::{report, run as run_workflow, Settings};
use crate::queue_model::QueueModel;
use crate::worker::{self, PoolHandle};
use anyhow::Context;
use sqlx::SqlitePool;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;
use tokio::runtime::Handle;
use tokio::sync::{oneshot, watch, Notify, Semaphore};
use tokio::task::JoinSet;

/// How the runner works.
#[derive(Clone, Debug)]
pub struct RunnerSettings {
    /// Workflows at once.
    pub slots: usize,
    /// This process's worker name.
    pub worker: String,
    /// Result files of the jobs (read back for the fits).
    pub results_dir: PathBuf,
    /// Reports go to `<reports_dir>/<workflow id>/`.
    pub reports_dir: PathBuf,
    /// Idle slots look for queued workflows this often (and at once on a
    /// submission).
    pub poll_interval: Duration,
    pub limits: RequestLimits,
}

/// Shared with the HTTP handlers: wakes the runner on a submission.
#[derive(Debug, Default)]
pub struct WorkflowHandle {
    pub wake: Notify,
    /// Workflows running now.
    pub running: AtomicUsize,
}

/// Runs workflows until `stop`; then interrupts the running ones and
/// releases them.
pub async fn run_workflows(
    db: SqlitePool,
    settings: RunnerSettings,
    handle: Arc<WorkflowHandle>,
    pool: Arc<PoolHandle>,
    mut stop: watch::Receiver<bool>,
) {
    let slots = Arc::new(Semaphore::new(settings.slots));
    let interrupt = Arc::new(AtomicBool::new(false));
    let mut running = JoinSet::new();
    loop {
        while running.try_join_next().is_some() {}
        let permit = tokio::select! {
            p = slots.clone().acquire_owned() => p.expect("the semaphore is never closed"),
            () = worker::stopped(&mut stop) => break,
        };
        match queue::claim(&db, &settings.worker).await {
            Ok(Some(claimed)) => {
                tracing::info!(
                    workflow = claimed.lease.id,
                    attempt = claimed.lease.attempt,
                    "workflow started"
                );
                let context = Running {
                    db: db.clone(),
                    settings: settings.clone(),
                    interrupt: interrupt.clone(),
                    pool: pool.clone(),
                };
                let handle = handle.clone();
                running.spawn(async move {
                    handle.running.fetch_add(1, Ordering::Relaxed);
                    context.run(claimed).await;
                    handle.running.fetch_sub(1, Ordering::Relaxed);
                    drop(permit);
                });
            }
            Ok(None) => {
                drop(permit);
                tokio::select! {
                    () = handle.wake.notified() => {}
                    () = tokio::time::sleep(settings.poll_interval) => {}
                    () = worker::stopped(&mut stop) => break,
                }
            }
            Err(e) => {
                drop(permit);
                tracing::error!("claiming a workflow: {e}");
                tokio::time::sleep(settings.poll_interval).await;
            }
        }
    }
    interrupt.store(true, Ordering::Relaxed);
    tracing::info!(running = running.len(), "workflows: interrupting");
    while running.join_next().await.is_some() {}
}

/// What one workflow's run needs.
struct Running {
    db: SqlitePool,
    settings: RunnerSettings,
    interrupt: Arc<AtomicBool>,
    pool: Arc<PoolHandle>,
}

/// The message of a panic payload.
fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

impl Running {
    async fn run(self, claimed: ClaimedWorkflow) {
        let lease = claimed.lease.clone();
        let (tx, rx) = oneshot::channel();
        let thread = {
            let (db, settings, interrupt, pool) = (
                self.db.clone(),
                self.settings.clone(),
                self.interrupt.clone(),
                self.pool.clone(),
            );
            let runtime = Handle::current();
            std::thread::Builder::new()
                .name(format!("spp-workflow-{}", lease.id))
                .spawn(move || {
                    let job = WorkflowJob {
                        db,
                        settings,
                        interrupt,
                        pool,
                        runtime,
                        lease: claimed.lease.clone(),
                    };
                    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                        job.execute(&claimed.request)
                    }))
                    .unwrap_or_else(|p| {
                        Err(anyhow::anyhow!(
                            "the workflow panicked: {}",
                            panic_text(&*p)
                        ))
                    });
                    let _ = tx.send(outcome);
                })
        };
        let outcome = match thread {
            Ok(_) => rx
                .await
                .unwrap_or_else(|_| Err(anyhow::anyhow!("the workflow's thread ended early"))),
            Err(e) => Err(anyhow::anyhow!("starting the workflow's thread: {e}")),
        };
        self.finish(&lease, outcome).await;
    }

    async fn finish(&self, lease: &WorkflowLease, outcome: anyhow::Result<Finished>) {
        let stored = match outcome {
            Ok(done) => {
                tracing::info!(
                    workflow = lease.id,
                    verdict = done.verdict,
                    "workflow succeeded"
                );
                queue::succeed(&self.db, lease, &done).await
            }
            Err(e) if self.interrupt.load(Ordering::Relaxed) => {
                tracing::info!(workflow = lease.id, "workflow stopped: {e:#}; queued again");
                queue::release(&self.db, lease).await
            }
            Err(e) => {
                tracing::warn!(workflow = lease.id, "workflow failed: {e:#}");
                queue::fail(&self.db, lease, &format!("{e:#}")).await
            }
        };
        match stored {
            Ok(true) => {}
            Ok(false) => tracing::warn!(workflow = lease.id, "the workflow was no longer ours"),
            Err(e) => tracing::error!(workflow = lease.id, "storing the outcome: {e}"),
        }
    }
}

/// One workflow on its own thread: blocking calls only.
struct WorkflowJob {
    db: SqlitePool,
    settings: RunnerSettings,
    interrupt: Arc<AtomicBool>,
    pool: Arc<PoolHandle>,
    runtime: Handle,
    lease: WorkflowLease,
}

impl WorkflowJob {
    fn model(&self, mesh: (f64, f64), name: String) -> QueueModel {
        let mut m = QueueModel::new(
            self.db.clone(),
            self.settings.results_dir.clone(),
            self.runtime.clone(),
            mesh,
            &name,
        );
        m.wake = Some(self.pool.clone());
        m.interrupt = Some(self.interrupt.clone());
        m
    }

    fn plan(&self, request: &str) -> anyhow::Result<Plan> {
        let request: WorkflowRequest =
            serde_json::from_str(request).context("reading the stored request")?;
        Ok(request.plan(&Settings::default(), &self.settings.limits)?)
    }

    fn execute(&self, request: &str) -> anyhow::Result<Finished> {
        let plan = self.plan(request)?;
        let id = self.lease.id;
        let mut calibration = self.model(plan.calibration, format!("discrepancy-{id}"));
        let mut confirmation = self.model(plan.confirmation, format!("discrepancy-{id}-confirm"));
        let (db, runtime, lease) = (self.db.clone(), self.runtime.clone(), self.lease.clone());
        calibration.progress = Some(Box::new(move |fraction, stage| {
            if let Err(e) = runtime.block_on(queue::progress(&db, &lease, fraction, stage)) {
                tracing::warn!(workflow = lease.id, "progress: {e}");
            }
        }));
        let r = run_workflow(
            &plan.observed,
            &Settings::default(),
            &mut calibration,
            &mut confirmation,
        )?;
        let dir = self.settings.reports_dir.join(id.to_string());
        report::write(&dir, &r)?;
        Ok(Finished {
            verdict: r.verdict.clone(),
            gap_before: r.gap_before,
            gap_after: r.gap_after,
            report_json: serde_json::to_string_pretty(&r)? + "\n",
            report_md: report::markdown(&r),
        })
    }
}
