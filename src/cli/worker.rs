//! `spp worker`: runs jobs of a `spp serve` elsewhere, over HTTP (see
//! `worker::remote`). Inside Slurm it reports its task's job id, so the
//! service shows which task runs which job.

use crate::token::Token;
use crate::worker::remote::{run_worker, slurm_job_id_from_env, WorkerSettings};
use anyhow::Context;
use clap::Args;
use std::path::PathBuf;
use std::time::Duration;

/// The worker token's environment variable (the Slurm executor passes the
/// token this way, off the command line).
pub const TOKEN_ENV: &str = "SPP_WORKER_TOKEN";

#[derive(Args, Clone, Debug)]
pub struct WorkerArgs {
    /// The server, `http://host:port` (as `spp serve` prints it).
    #[arg(long)]
    pub server: String,
    /// File holding the worker token (`<data-dir>/worker.token` of the
    /// server, mode 0600); without it, $SPP_WORKER_TOKEN.
    #[arg(long)]
    pub token_file: Option<PathBuf>,
    /// Jobs at once, one solver thread each (the CPU cores to keep busy).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Exit after this many seconds without a job to run (also while the
    /// server does not answer).
    #[arg(long)]
    pub exit_when_idle: Option<f64>,
    /// Where result files are written before their upload (default:
    /// $TMPDIR/spp-worker-<pid>; removed at exit).
    #[arg(long)]
    pub scratch_dir: Option<PathBuf>,
}

impl WorkerArgs {
    pub fn settings(&self) -> anyhow::Result<WorkerSettings> {
        anyhow::ensure!(
            self.server.starts_with("http://"),
            "--server {}: give the server as http://host:port (this build speaks plain \
             HTTP; put TLS in a proxy in front of the server if the network needs it)",
            self.server
        );
        anyhow::ensure!(self.threads >= 1, "--threads must be at least 1");
        let token = match &self.token_file {
            Some(path) => Token::read(path)?,
            None => {
                let text = std::env::var(TOKEN_ENV).map_err(|_| {
                    anyhow::anyhow!(
                        "no worker token: pass --token-file (the server's \
                         <data-dir>/worker.token) or set {TOKEN_ENV}"
                    )
                })?;
                Token::from_text(&text).with_context(|| {
                    format!("{TOKEN_ENV} is not a token (16 or more visible characters)")
                })?
            }
        };
        let exit_when_idle = match self.exit_when_idle {
            Some(s) if s.is_finite() && s >= 0.0 => Some(Duration::from_secs_f64(s)),
            Some(s) => anyhow::bail!("--exit-when-idle {s}: seconds >= 0 expected"),
            None => None,
        };
        Ok(WorkerSettings {
            server: self.server.clone(),
            token,
            threads: self.threads,
            exit_when_idle,
            scratch: self.scratch_dir.clone().unwrap_or_else(|| {
                std::env::temp_dir().join(format!("spp-worker-{}", std::process::id()))
            }),
            slurm_job_id: slurm_job_id_from_env(),
            poll_interval: Duration::from_secs(1),
        })
    }
}

pub fn run(args: WorkerArgs) -> anyhow::Result<()> {
    super::serve::init_logging();
    let settings = args.settings()?;
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    runtime.block_on(run_worker(settings, super::serve::signal()))
}
