//! The service's settings, in one place: `spp serve` fills them from its
//! flags (whose defaults are the embedded defaults), tests build them
//! directly.

use crate::slurm::SlurmSettings;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

#[derive(Clone, Debug)]
pub struct Settings {
    /// Holds `spp.sqlite` (WAL), `results/` and `spp.lock`.
    pub data_dir: PathBuf,
    /// Address to listen on; port 0 picks a free port.
    pub bind: SocketAddr,
    /// CPU cores the worker pool may keep busy: jobs at once, one solver
    /// thread each. 0 = accept and queue jobs, run none.
    pub cores: usize,
    /// Largest request body (bytes).
    pub max_body_bytes: usize,
    /// Most jobs in one sweep.
    pub max_jobs_per_sweep: usize,
    /// Progress and heartbeats go to the database this often.
    pub progress_interval: Duration,
    /// A running job without a heartbeat for this long is orphaned.
    pub lease_timeout: Duration,
    /// The reaper looks for orphans this often.
    pub reap_interval: Duration,
    /// On SIGTERM, running jobs get this long to finish before they are
    /// stopped and queued again.
    pub shutdown_grace: Duration,
    /// Displacement field stored every this many increments.
    pub frame_stride: usize,
    /// Connection, upload, download and cross-site limits of the HTTP
    /// service, and the workflow runner's size.
    pub limits: ServiceLimits,
    /// Who runs the jobs: the local pool, or Slurm tasks of `spp worker`.
    pub executor: Executor,
    /// The worker token; `None`: `<data_dir>/worker.token`, created on
    /// first start.
    pub worker_token_file: Option<PathBuf>,
    /// A token every route outside `/v1/worker` then needs; required to
    /// listen on a non-loopback address.
    pub api_token_file: Option<PathBuf>,
    /// Largest result file a remote worker may upload (bytes).
    pub max_upload_bytes: u64,
}

/// Where the service's jobs run.
#[derive(Clone, Debug, Default)]
pub enum Executor {
    /// In this process, `cores` at a time.
    #[default]
    Local,
    /// In `spp worker` tasks that the service submits to Slurm.
    Slurm(SlurmSettings),
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            data_dir: PathBuf::from("spp-data"),
            bind: SocketAddr::from(([127, 0, 0, 1], 8080)),
            cores: 2,
            max_body_bytes: 1 << 20,
            max_jobs_per_sweep: 1000,
            progress_interval: Duration::from_secs(1),
            lease_timeout: Duration::from_secs(30),
            reap_interval: Duration::from_secs(10),
            shutdown_grace: Duration::from_secs(20),
            frame_stride: 10,
            limits: ServiceLimits::default(),
            executor: Executor::Local,
            worker_token_file: None,
            api_token_file: None,
            max_upload_bytes: 16 << 30,
        }
    }
}

impl Settings {
    pub fn results_dir(&self) -> PathBuf {
        self.data_dir.join("results")
    }

    pub fn database_path(&self) -> PathBuf {
        self.data_dir.join("spp.sqlite")
    }

    /// The worker token's file.
    pub fn worker_token_path(&self) -> PathBuf {
        self.worker_token_file
            .clone()
            .unwrap_or_else(|| self.data_dir.join("worker.token"))
    }

    /// Jobs that run at once: the local pool's cores, or the Slurm tasks.
    pub fn job_slots(&self) -> usize {
        match &self.executor {
            Executor::Local => self.cores,
            Executor::Slurm(s) => s.max_workers,
        }
    }

    /// Scratch space (sweep files being built).
    pub fn tmp_dir(&self) -> PathBuf {
        self.data_dir.join("tmp")
    }
}

/// What one client can hold of the service, and whom it answers
/// (docs/service-limits.md).
#[derive(Clone, Debug)]
pub struct ServiceLimits {
    /// A request's head must arrive within this long, counted from the
    /// connection's start or the end of the previous answer: it is also
    /// the idle keep-alive timeout.
    pub header_read_timeout: Duration,
    /// A request body must arrive in full within this long.
    pub upload_timeout: Duration,
    /// Connections served at once; more wait in the listen backlog. Capped
    /// at start by the open-file limit (less a reserve for the database,
    /// result files and HDF5).
    pub max_connections: usize,
    /// Downloads built on request (input decks, sweep files, sweep plots)
    /// at once; more get 429 with `Retry-After`.
    pub heavy_downloads: usize,
    /// A streamed download whose reader takes nothing for this long is
    /// abandoned.
    pub download_stall: Duration,
    /// Host names (`name` or `name:port`) this server answers to besides
    /// its bound address and, on a loopback or wildcard address,
    /// `localhost`.
    pub allowed_hosts: Vec<String>,
    /// Discrepancy workflows at once (each waits on its sweeps).
    pub workflow_slots: usize,
    /// Most measured files in one discrepancy workflow.
    pub max_workflow_files: usize,
}

impl Default for ServiceLimits {
    fn default() -> Self {
        ServiceLimits {
            header_read_timeout: Duration::from_secs(10),
            upload_timeout: Duration::from_secs(30),
            max_connections: 512,
            heavy_downloads: 2,
            download_stall: Duration::from_secs(30),
            allowed_hosts: Vec::new(),
            workflow_slots: 2,
            max_workflow_files: 20,
        }
    }
}
