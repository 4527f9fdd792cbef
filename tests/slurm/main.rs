//! The Slurm executor against a real single-node Slurm cluster that each
//! test starts and stops itself (`scripts/slurm-cluster.sh`: munged,
//! slurmctld and slurmd as plain processes in a temporary directory). The
//! tests run one at a time: the node has the machine's 2 CPUs. Where the
//! Slurm packages are not installed (scripts/setup.sh installs them) each
//! test says so and passes without running.

#[allow(dead_code)]
#[path = "../api/helpers.rs"]
mod helpers;
mod sweeps;
mod tasks;

use helpers::{spawn_app_env, TestApp};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// One test at a time on the cluster's CPUs.
pub static ONE_AT_A_TIME: tokio::sync::Mutex<()> = tokio::sync::Mutex::const_new(());

fn script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/slurm-cluster.sh")
}

/// A running single-node cluster; stopped (jobs cancelled, daemons
/// ended) when dropped.
pub struct Cluster {
    pub dir: PathBuf,
    pub conf: PathBuf,
}

impl Cluster {
    /// Starts a cluster with `cpus` slots under `root`, or `None` (with a
    /// message) where the Slurm packages are missing.
    pub fn start(root: &Path, cpus: usize) -> Option<Cluster> {
        let available = Command::new(script()).arg("available").status().unwrap();
        if !available.success() {
            println!(
                "SKIPPED: the Slurm packages (slurmctld slurmd slurm-client munge) are not \
                 installed; scripts/setup.sh installs them"
            );
            return None;
        }
        let dir = root.join("slurm");
        let out = Command::new(script())
            .arg("start")
            .arg(&dir)
            .arg(cpus.to_string())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "starting Slurm: {}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        let conf = dir.join("slurm.conf");
        Some(Cluster { dir, conf })
    }

    /// A Slurm client command for this cluster.
    pub fn command(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", &self.conf);
        c
    }

    /// Live jobs: (id, state) from squeue.
    pub fn squeue(&self) -> Vec<(String, String)> {
        let out = self
            .command("squeue")
            .args(["--noheader", "--format=%i %T"])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .filter_map(|l| {
                let mut f = l.split_whitespace();
                Some((f.next()?.to_string(), f.next()?.to_string()))
            })
            .collect()
    }

    /// `spp serve --executor slurm` on this cluster, with `extra` flags.
    pub async fn serve(&self, data: &Path, extra: &[&str]) -> TestApp {
        // The tasks' logs beside the cluster's, for a failing test to show.
        let output = format!(
            "--slurm-sbatch-arg=--output={}/log/task-%j.out",
            self.dir.display()
        );
        let mut args = vec!["--executor", "slurm", output.as_str()];
        args.extend_from_slice(extra);
        // The server and, through sbatch, its tasks find the cluster here.
        spawn_app_env(data, 0, &args, &[("SLURM_CONF", &self.conf)]).await
    }

    /// Polls `pred` on squeue until it holds, or panics at `timeout`.
    pub async fn wait_squeue(
        &self,
        timeout: Duration,
        pred: impl Fn(&[(String, String)]) -> bool,
    ) -> Vec<(String, String)> {
        let start = Instant::now();
        loop {
            let q = self.squeue();
            if pred(&q) {
                return q;
            }
            assert!(start.elapsed() < timeout, "squeue after {timeout:?}: {q:?}");
            tokio::time::sleep(Duration::from_millis(200)).await;
        }
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new(script()).arg("stop").arg(&self.dir).status();
    }
}

/// `PRAGMA integrity_check` of a stopped server's database.
pub async fn integrity_check(data: &Path) -> String {
    use sqlx::ConnectOptions;
    let mut conn = sqlx::sqlite::SqliteConnectOptions::new()
        .filename(data.join("spp.sqlite"))
        .read_only(true)
        .connect()
        .await
        .unwrap();
    sqlx::query_scalar("PRAGMA integrity_check")
        .fetch_one(&mut conn)
        .await
        .unwrap()
}

/// Rows of `slurm_tasks`: (Slurm job id, ended, cancelled).
pub async fn slurm_tasks(data: &Path) -> Vec<(String, bool, bool)> {
    use sqlx::ConnectOptions;
    let mut conn = sqlx::sqlite::SqliteConnectOptions::new()
        .filename(data.join("spp.sqlite"))
        .read_only(true)
        .connect()
        .await
        .unwrap();
    sqlx::query_as(
        "SELECT slurm_job_id, ended_at IS NOT NULL, cancelled_at IS NOT NULL \
         FROM slurm_tasks ORDER BY submitted_at",
    )
    .fetch_all(&mut conn)
    .await
    .unwrap()
}
