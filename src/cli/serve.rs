//! `spp serve`: the sweep service (HTTP API, SQLite queue, local worker
//! pool or Slurm executor) on its embedded defaults; SIGTERM or ctrl-c
//! stops it cleanly.

use crate::config::{Executor, ServiceLimits, Settings};
use crate::slurm::SlurmSettings;
use crate::startup::Application;
use clap::{Args, ValueEnum};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

#[derive(Args, Clone, Debug)]
pub struct ServeArgs {
    /// Directory of the database (spp.sqlite) and the result files.
    #[arg(long, default_value = "./spp-data")]
    pub data_dir: PathBuf,
    /// Address to listen on (port 0: any free port, printed at start).
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub bind: SocketAddr,
    /// CPU cores the solves may keep busy: jobs at once, one solver thread
    /// each (0: queue jobs, run none).
    #[arg(long, default_value_t = 2)]
    pub cores: usize,
    /// On SIGTERM, seconds running jobs get to finish before they are
    /// stopped and queued again.
    #[arg(long, default_value_t = 20.0)]
    pub shutdown_grace: f64,
    /// Seconds without a heartbeat after which a running job is orphaned
    /// (the reaper looks every third of it, at most every 10 s).
    #[arg(long, default_value_t = 30.0)]
    pub lease_timeout: f64,
    /// Most jobs in one sweep.
    #[arg(long, default_value_t = 1000)]
    pub max_jobs: usize,
    /// A host name the server answers to besides its bound address and
    /// localhost (repeatable; `name` or `name:port`), e.g. behind a proxy.
    #[arg(long = "allow-host", value_name = "NAME")]
    pub allow_hosts: Vec<String>,
    /// Connections served at once (capped by the open-file limit).
    #[arg(long, default_value_t = 512)]
    pub max_connections: usize,
    /// Seconds a request's head may take, and an idle connection may wait
    /// for its next request.
    #[arg(long, default_value_t = 10.0)]
    pub header_timeout: f64,
    /// Seconds a request body may take to arrive.
    #[arg(long, default_value_t = 30.0)]
    pub upload_timeout: f64,
    /// Input decks, sweep files and sweep plots built at once (more: 429).
    #[arg(long, default_value_t = 2)]
    pub heavy_downloads: usize,
    /// Discrepancy workflows run at once (more wait in their queue).
    #[arg(long, default_value_t = 2)]
    pub workflows: usize,
    /// Who runs the jobs: this process (`local`, --cores at once) or
    /// `spp worker` tasks submitted to Slurm (`slurm`).
    #[arg(long, value_enum, default_value_t = ExecutorKind::Local)]
    pub executor: ExecutorKind,
    /// --executor slurm: most worker tasks (one CPU each) at once.
    #[arg(long)]
    pub slurm_max_workers: Option<usize>,
    /// --executor slurm: the partition of the tasks.
    #[arg(long)]
    pub slurm_partition: Option<String>,
    /// --executor slurm: one more sbatch option (repeatable), e.g.
    /// --slurm-sbatch-arg=--time=04:00:00.
    #[arg(long = "slurm-sbatch-arg", allow_hyphen_values = true)]
    pub slurm_sbatch_args: Vec<String>,
    /// --executor slurm: the URL the tasks reach this server at (default:
    /// http://<bind address>, the host name when bound to all interfaces).
    #[arg(long)]
    pub slurm_server_url: Option<String>,
    /// --executor slurm: seconds a task waits for a job before it ends.
    #[arg(long, default_value_t = 30.0)]
    pub slurm_worker_idle: f64,
    /// --executor slurm: the spp binary the tasks run (default: this one;
    /// it must be the same build on the compute nodes).
    #[arg(long)]
    pub slurm_worker_program: Option<PathBuf>,
    /// File of the worker token (mode 0600); default
    /// <data-dir>/worker.token, created on first start.
    #[arg(long)]
    pub worker_token_file: Option<PathBuf>,
    /// File of a token (mode 0600) every route outside /v1/worker then
    /// needs as `Authorization: Bearer`; required to bind a non-loopback
    /// address.
    #[arg(long)]
    pub api_token_file: Option<PathBuf>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ExecutorKind {
    Local,
    Slurm,
}

impl ServeArgs {
    pub fn settings(&self) -> anyhow::Result<Settings> {
        let executor = match (self.executor, self.slurm_max_workers) {
            (ExecutorKind::Local, None) => Executor::Local,
            (ExecutorKind::Local, Some(_)) => {
                anyhow::bail!("--slurm-max-workers needs --executor slurm")
            }
            (ExecutorKind::Slurm, None | Some(0)) => {
                anyhow::bail!("--executor slurm needs --slurm-max-workers N (N >= 1)")
            }
            (ExecutorKind::Slurm, Some(n)) => {
                anyhow::ensure!(
                    self.slurm_worker_idle.is_finite() && self.slurm_worker_idle >= 0.0,
                    "--slurm-worker-idle {}: seconds >= 0 expected",
                    self.slurm_worker_idle
                );
                let mut s = SlurmSettings::new(n);
                s.partition = self.slurm_partition.clone();
                s.sbatch_args = self.slurm_sbatch_args.clone();
                s.server_url = self.slurm_server_url.clone();
                s.worker_idle_exit = Duration::from_secs_f64(self.slurm_worker_idle);
                if let Some(p) = &self.slurm_worker_program {
                    s.worker_program = p.clone();
                }
                Executor::Slurm(s)
            }
        };
        let lease_timeout = seconds(self.lease_timeout, 1.0);
        // Under Slurm the service solves nothing itself.
        let cores = match executor {
            Executor::Local => self.cores,
            Executor::Slurm(_) => 0,
        };
        Ok(Settings {
            data_dir: self.data_dir.clone(),
            bind: self.bind,
            cores,
            shutdown_grace: seconds(self.shutdown_grace, 0.0),
            lease_timeout,
            reap_interval: (lease_timeout / 3).min(Duration::from_secs(10)),
            max_jobs_per_sweep: self.max_jobs,
            executor,
            worker_token_file: self.worker_token_file.clone(),
            api_token_file: self.api_token_file.clone(),
            limits: ServiceLimits {
                allowed_hosts: self.allow_hosts.clone(),
                max_connections: self.max_connections.max(1),
                header_read_timeout: seconds(self.header_timeout, 0.1),
                upload_timeout: seconds(self.upload_timeout, 0.1),
                heavy_downloads: self.heavy_downloads,
                workflow_slots: self.workflows,
                ..ServiceLimits::default()
            },
            ..Settings::default()
        })
    }
}

fn seconds(s: f64, min: f64) -> Duration {
    Duration::from_secs_f64(if s.is_finite() { s.max(min) } else { min })
}

/// Threads of tokio's blocking pool: the solves (`cores`), the heavy
/// downloads, and a reserve for the short blocking calls (file reads,
/// HDF5 reads) so that neither can take the other's threads. Long waits
/// (discrepancy workflows) have threads of their own.
fn blocking_threads(s: &Settings) -> usize {
    s.cores + s.limits.heavy_downloads + 16
}

/// Resolves at SIGTERM or ctrl-c.
pub(crate) async fn signal() {
    let ctrl_c = tokio::signal::ctrl_c();
    let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
        .expect("installing the SIGTERM handler");
    tokio::select! {
        _ = ctrl_c => {}
        _ = term.recv() => {}
    }
}

/// Log lines on stderr; RUST_LOG overrides the level.
pub(crate) fn init_logging() {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| "info,sqlx=warn".into()),
        )
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .init();
}

pub fn run(args: ServeArgs) -> anyhow::Result<()> {
    init_logging();
    let settings = args.settings()?;
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .max_blocking_threads(blocking_threads(&settings))
        .enable_all()
        .build()?;
    runtime.block_on(async move {
        let app = Application::build(settings.clone()).await?;
        // The first line on stdout; tests read the port from it.
        println!("spp serve: listening on http://{}", app.local_addr());
        tracing::info!(
            data_dir = %settings.data_dir.display(),
            cores = settings.cores,
            "serving"
        );
        app.run_until_stopped(signal()).await
    })
}
