//! The discrepancy workflow's simulations on the service's machinery
//! ([`ForceModel`] over the queue): a batch of requests becomes one sweep
//! (explicit cases) in the SQLite queue; jobs whose content hash matches a
//! finished job reuse its result; the worker pool runs the rest (`cores` at
//! once, one solver thread each); the histories are read back from the
//! HDF5 result files.
//!
//! [`QueueModel`] only submits and waits, so it works beside a running
//! `spp serve` (the HTTP route) as well as with the in-process pool of
//! [`crate::local_service::LocalService`] (`spp discrepancy`, `spp synth`).
//! Its methods block: call them from a thread of their own, never on the
//! async runtime. Each job runs at the measured run's driving speed (the
//! file's `speed` header); the pillars have the model's radius, which the
//! files must match (see [`crate::discrepancy::request`]).

use crate::discrepancy::model::{ForceModel, Request, SimCurve};
use crate::params::JobParams;
use crate::queue::store::{self, NewSweep};
use crate::queue::JobState;
use crate::results::reader::read_history;
use crate::worker::PoolHandle;
use anyhow::Context;
use sha2::{Digest, Sha256};
use sqlx::SqlitePool;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::runtime::Handle;

/// Progress callback: (fraction of the workflow done, what it is doing).
pub type ProgressFn = Box<dyn FnMut(f64, &str) + Send>;

/// A batch was not submitted or not waited for because the service is
/// stopping (the model's `interrupt` flag).
#[derive(Clone, Copy, Debug, thiserror::Error)]
#[error("stopped: the service is shutting down")]
pub struct Interrupted;

/// The job of one simulation of configuration `config` at model point
/// `point` to driver travel `u_max` (mm), on `mesh` (pillar element size,
/// largest substrate element; mm), finishing at the snap's onset.
pub fn job_params(
    config: &crate::measured::Configuration,
    point: &crate::discrepancy::ModelPoint,
    u_max: f64,
    mesh: (f64, f64),
) -> JobParams {
    JobParams {
        lx: config.lx,
        hc: config.hc,
        pillar_height: config.pillar_height,
        speed: config.speed,
        mu: point.mu,
        shear_modulus: point.shear_modulus,
        mesh_size: mesh.0,
        substrate_element: mesh.1,
        u_max: Some(u_max),
        adhesion_work: (point.adhesion_work > 0.0).then_some(point.adhesion_work),
        adhesion_range: point.adhesion_range,
        shear_strength: point.shear_strength,
        tip_contact: point.tip_contact,
        stop_at_snap: true,
        ..JobParams::default()
    }
    .normalized()
}

/// Runs requests as sweeps through the queue and pool.
pub struct QueueModel {
    pub db: SqlitePool,
    pub results_dir: PathBuf,
    pub runtime: Handle,
    /// Wakes the pool at a submission (None: it polls).
    pub wake: Option<Arc<PoolHandle>>,
    /// Element size in the pillars (mm) and largest substrate element (mm).
    pub mesh_size: f64,
    pub substrate_element: f64,
    /// Sweep names: `<name>-<batch number>`.
    pub name: String,
    pub progress: Option<ProgressFn>,
    /// Jobs submitted and jobs that reused an earlier result.
    pub jobs: usize,
    pub reused: usize,
    /// Wall time spent waiting for batches (s).
    pub wait_seconds: f64,
    /// Print the batch's counts on stderr every 10 s.
    pub verbose: bool,
    /// Set when the service stops: submitting and waiting then fail with
    /// [`Interrupted`].
    pub interrupt: Option<Arc<AtomicBool>>,
    batches: usize,
}

impl QueueModel {
    pub fn new(
        db: SqlitePool,
        results_dir: PathBuf,
        runtime: Handle,
        mesh: (f64, f64),
        name: &str,
    ) -> QueueModel {
        QueueModel {
            db,
            results_dir,
            runtime,
            wake: None,
            mesh_size: mesh.0,
            substrate_element: mesh.1,
            name: name.to_string(),
            progress: None,
            jobs: 0,
            reused: 0,
            wait_seconds: 0.0,
            verbose: false,
            interrupt: None,
            batches: 0,
        }
    }

    fn check_interrupt(&self) -> anyhow::Result<()> {
        match &self.interrupt {
            Some(flag) if flag.load(Ordering::Relaxed) => Err(Interrupted.into()),
            _ => Ok(()),
        }
    }

    /// The job of one request: its configuration and model point on this
    /// model's mesh, to its travel, finishing at the snap's onset.
    pub fn job(&self, r: &Request) -> JobParams {
        job_params(
            &r.config,
            &r.point,
            r.u_max,
            (self.mesh_size, self.substrate_element),
        )
    }
}

impl QueueModel {
    /// Submits one batch as a sweep; returns its id (None: empty batch).
    fn submit(&mut self, requests: &[Request]) -> anyhow::Result<Option<i64>> {
        if requests.is_empty() {
            return Ok(None);
        }
        self.check_interrupt()?;
        let jobs: Vec<JobParams> = requests.iter().map(|r| self.job(r)).collect();
        for j in &jobs {
            if let Err(errors) = j.validate() {
                let text: Vec<String> = errors.iter().map(ToString::to_string).collect();
                anyhow::bail!("a workflow job is invalid: {}", text.join("; "));
            }
        }
        self.batches += 1;
        let name = format!("{}-{}", self.name, self.batches);
        let spec = serde_json::json!({ "name": name, "cases": jobs }).to_string();
        let new = NewSweep {
            name,
            request_hash: format!("{:x}", Sha256::digest(spec.as_bytes())),
            spec_json: spec,
            idempotency_key: None,
            jobs,
        };
        let submitted = self
            .runtime
            .block_on(store::submit(&self.db, new))
            .context("submitting the workflow's sweep")?;
        if let Some(w) = &self.wake {
            w.wake.notify_waiters();
        }
        Ok(Some(submitted.sweep_id))
    }

    /// Waits for sweep `sweep_id` and reads its histories in job order.
    fn wait(&mut self, sweep_id: Option<i64>) -> anyhow::Result<Vec<SimCurve>> {
        let Some(sweep_id) = sweep_id else {
            return Ok(Vec::new());
        };
        let t = Instant::now();
        let mut last_print = Instant::now();
        let rows = loop {
            self.check_interrupt()?;
            let rows = self
                .runtime
                .block_on(store::sweep_jobs(&self.db, sweep_id))?;
            if let Some(bad) = rows
                .iter()
                .find(|r| matches!(r.state(), JobState::Failed | JobState::Cancelled))
            {
                // The batch is lost: do not let its other jobs run on.
                let _ = self
                    .runtime
                    .block_on(store::cancel_sweep(&self.db, sweep_id));
                anyhow::bail!(
                    "workflow job {} ({}) {}: {}",
                    bad.id,
                    bad.params,
                    bad.state,
                    bad.error.as_deref().unwrap_or("no error recorded")
                );
            }
            if rows.iter().all(|r| r.state() == JobState::Succeeded) {
                break rows;
            }
            if self.verbose && last_print.elapsed() >= Duration::from_secs(10) {
                last_print = Instant::now();
                let done = rows
                    .iter()
                    .filter(|r| r.state() == JobState::Succeeded)
                    .count();
                let running = rows
                    .iter()
                    .filter(|r| r.state() == JobState::Running)
                    .count();
                eprintln!(
                    "  sweep {}: {done} of {} jobs done, {running} running, {:.0} s",
                    sweep_id,
                    rows.len(),
                    t.elapsed().as_secs_f64()
                );
            }
            std::thread::sleep(Duration::from_millis(250));
        };
        self.wait_seconds += t.elapsed().as_secs_f64();
        self.jobs += rows.len();
        self.reused += rows.iter().filter(|r| r.reused_from.is_some()).count();
        rows.iter()
            .map(|row| {
                let file = row
                    .result_file
                    .as_deref()
                    .with_context(|| format!("job {} succeeded without a result file", row.id))?;
                let h = read_history(&self.results_dir.join(file))?;
                let col = |name: &str| {
                    h.column(name)
                        .map(<[f64]>::to_vec)
                        .with_context(|| format!("job {}: no history column {name}", row.id))
                };
                Ok(SimCurve {
                    u: col("u")?,
                    shear: col("shear_force")?,
                    normal: col("normal_force")?,
                })
            })
            .collect()
    }
}

impl ForceModel for QueueModel {
    fn evaluate(&mut self, requests: &[Request]) -> anyhow::Result<Vec<SimCurve>> {
        let id = self.submit(requests)?;
        self.wait(id)
    }

    /// All batches are submitted before any is waited for, so the pool
    /// works on all of them at once.
    fn evaluate_many(&mut self, batches: &[Vec<Request>]) -> Vec<anyhow::Result<Vec<SimCurve>>> {
        let ids: Vec<anyhow::Result<Option<i64>>> =
            batches.iter().map(|b| self.submit(b)).collect();
        ids.into_iter()
            .map(|id| id.and_then(|id| self.wait(id)))
            .collect()
    }

    fn progress(&mut self, fraction: f64, stage: &str) {
        if let Some(p) = self.progress.as_mut() {
            p(fraction, stage);
        }
    }
}
