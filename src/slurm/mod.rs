//! The Slurm executor (`spp serve --executor slurm`): the service runs no
//! solve itself; it keeps up to `max_workers` Slurm tasks of
//! `spp worker --exit-when-idle` (one CPU each) alive while jobs are
//! queued, and Slurm decides where they run. Each round (every
//! `poll_interval`, and at once when a sweep is submitted or cancelled):
//!
//! 1. `squeue`: which of the tasks it submitted (table `slurm_tasks`) are
//!    still live; the others are marked ended. After a restart this is how
//!    the tasks submitted before it are adopted rather than submitted anew.
//! 2. `scancel`: live tasks whose last job was cancelled (its sweep was),
//!    when no job waits for them, and pending tasks beyond the queued jobs.
//! 3. `sbatch`: min(max_workers - live, queued - pending) new tasks.
//!
//! A task that finds the queue empty for `worker_idle_exit` ends by
//! itself, so Slurm gets its CPU back when the sweeps are done.

pub mod commands;
mod tasks;

use crate::token::Token;
use crate::worker::PoolHandle;
use commands::{shell_quote, Submission};
use sqlx::SqlitePool;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::watch;

/// How the service uses Slurm.
#[derive(Clone, Debug)]
pub struct SlurmSettings {
    /// Most tasks live (pending or running) at once.
    pub max_workers: usize,
    pub partition: Option<String>,
    /// More `sbatch` options, after the executor's own (so they win).
    pub sbatch_args: Vec<String>,
    /// The URL the tasks reach this service at; `None`: from the bound
    /// address (the host name when bound to all interfaces).
    pub server_url: Option<String>,
    /// The `spp` binary the tasks run (the same build as the server).
    pub worker_program: PathBuf,
    /// A task with nothing to do for this long ends.
    pub worker_idle_exit: Duration,
    /// `squeue` is asked this often.
    pub poll_interval: Duration,
    /// `--output` of the tasks: a path that exists on every compute node
    /// (no shared file system is assumed); `--slurm-sbatch-arg=--output=...`
    /// overrides it.
    pub output: String,
}

impl SlurmSettings {
    /// `max_workers` tasks of this executable, idle exit after 30 s, a
    /// look at the queue every 2 s.
    pub fn new(max_workers: usize) -> SlurmSettings {
        SlurmSettings {
            max_workers,
            partition: None,
            sbatch_args: Vec::new(),
            server_url: None,
            worker_program: std::env::current_exe().unwrap_or_else(|_| PathBuf::from("spp")),
            worker_idle_exit: Duration::from_secs(30),
            poll_interval: Duration::from_secs(2),
            output: "/tmp/spp-worker-%j.out".into(),
        }
    }
}

/// Job name of the tasks in `squeue`.
pub const TASK_NAME: &str = "spp-worker";

/// The executor's round, with what it needs.
pub struct Keeper {
    db: SqlitePool,
    slurm: SlurmSettings,
    command: String,
    token: Token,
    adopted: bool,
}

impl Keeper {
    /// `url`: where the tasks reach this service.
    pub fn new(db: SqlitePool, slurm: SlurmSettings, url: &str, token: Token) -> Keeper {
        let command = format!(
            "exec {} worker --server {} --threads 1 --exit-when-idle {}",
            shell_quote(&slurm.worker_program.display().to_string()),
            shell_quote(url),
            slurm.worker_idle_exit.as_secs_f64()
        );
        Keeper {
            db,
            slurm,
            command,
            token,
            adopted: false,
        }
    }

    /// One round: see what is live, cancel what is not needed, submit
    /// what is missing.
    pub async fn round(&mut self) -> anyhow::Result<()> {
        let listed = commands::squeue().await?;
        let mut live = Vec::new();
        for (id, _) in tasks::live(&self.db).await? {
            match listed.get(&id) {
                Some(state) => {
                    tasks::set_state(&self.db, &id, state).await?;
                    live.push((id, state.clone()));
                }
                None => tasks::ended(&self.db, &id).await?,
            }
        }
        if !self.adopted {
            self.adopted = true;
            if !live.is_empty() {
                let ids: Vec<&str> = live.iter().map(|(id, _)| id.as_str()).collect();
                tracing::info!(?ids, "adopted the Slurm tasks submitted before this start");
            }
        }
        let queued = tasks::queued_jobs(&self.db).await?;
        let cancel = self.unneeded(&live, queued).await?;
        if !cancel.is_empty() {
            tracing::info!(
                ?cancel,
                queued,
                "scancel of worker tasks with nothing to do"
            );
            commands::scancel(&cancel).await?;
            for id in &cancel {
                tasks::cancelled(&self.db, id).await?;
            }
            live.retain(|(id, _)| !cancel.contains(id));
        }
        let pending = live.iter().filter(|(_, s)| s == "PENDING").count();
        let room = self.slurm.max_workers.saturating_sub(live.len());
        let wanted = room.min(queued.saturating_sub(pending));
        for _ in 0..wanted {
            let id = commands::sbatch(&self.submission()).await?;
            tasks::insert(&self.db, &id).await?;
            tracing::info!(slurm_job_id = id, queued, "submitted a worker task");
        }
        Ok(())
    }

    /// Live tasks to cancel: those left idle by a cancelled sweep while no
    /// job waits, and pending ones beyond the queued jobs (newest first).
    async fn unneeded(
        &self,
        live: &[(String, String)],
        queued: usize,
    ) -> anyhow::Result<Vec<String>> {
        let mut cancel = Vec::new();
        if queued == 0 {
            let left = tasks::left_by_cancel(&self.db).await?;
            cancel.extend(
                live.iter()
                    .filter(|(id, s)| s == "RUNNING" && left.contains(id))
                    .map(|(id, _)| id.clone()),
            );
        }
        let pending: Vec<&String> = live
            .iter()
            .filter(|(_, s)| s == "PENDING")
            .map(|(id, _)| id)
            .collect();
        let surplus = pending.len().saturating_sub(queued);
        cancel.extend(pending.iter().rev().take(surplus).map(|id| (*id).clone()));
        Ok(cancel)
    }

    fn submission(&self) -> Submission<'_> {
        Submission {
            job_name: TASK_NAME,
            partition: self.slurm.partition.as_deref(),
            output: &self.slurm.output,
            extra_args: &self.slurm.sbatch_args,
            command: self.command.clone(),
            env: vec![("SPP_WORKER_TOKEN", self.token.as_str().to_string())],
        }
    }
}

/// Runs rounds until `stop`; the tasks go on (a restarted service adopts
/// them).
pub async fn run_keeper(
    mut keeper: Keeper,
    wake: Arc<PoolHandle>,
    mut stop: watch::Receiver<bool>,
) {
    let every = keeper.slurm.poll_interval;
    loop {
        if let Err(e) = keeper.round().await {
            tracing::error!("slurm executor: {e:#}");
        }
        tokio::select! {
            () = wake.wake.notified() => {}
            () = tokio::time::sleep(every) => {}
            () = crate::worker::stopped(&mut stop) => return,
        }
    }
}
