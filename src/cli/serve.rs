//! `spp serve`: the sweep service (HTTP API, SQLite queue, local worker
//! pool) on its embedded defaults; SIGTERM or ctrl-c stops it cleanly.

use crate::config::Settings;
use crate::startup::Application;
use clap::Args;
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
    /// Seconds without a heartbeat after which a running job is orphaned.
    #[arg(long, default_value_t = 30.0)]
    pub lease_timeout: f64,
    /// Most jobs in one sweep.
    #[arg(long, default_value_t = 1000)]
    pub max_jobs: usize,
}

impl ServeArgs {
    pub fn settings(&self) -> Settings {
        Settings {
            data_dir: self.data_dir.clone(),
            bind: self.bind,
            cores: self.cores,
            shutdown_grace: Duration::from_secs_f64(self.shutdown_grace.max(0.0)),
            lease_timeout: Duration::from_secs_f64(self.lease_timeout.max(1.0)),
            max_jobs_per_sweep: self.max_jobs,
            ..Settings::default()
        }
    }
}

async fn signal() {
    let ctrl_c = tokio::signal::ctrl_c();
    let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
        .expect("installing the SIGTERM handler");
    tokio::select! {
        _ = ctrl_c => {}
        _ = term.recv() => {}
    }
}

pub fn run(args: ServeArgs) -> anyhow::Result<()> {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| "info,sqlx=warn".into()),
        )
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .init();
    let settings = args.settings();
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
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
