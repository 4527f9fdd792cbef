//! The three Slurm commands the executor uses, run as child processes
//! (the way users drive Slurm, and the only interface every site has):
//! `sbatch` to submit a worker task, `squeue` to see which are live,
//! `scancel` to stop some. Each has a time limit, so a slurmctld that does
//! not answer stalls the executor's round, never the service.

use std::collections::BTreeMap;
use std::process::Stdio;
use std::time::Duration;
use tokio::process::Command;

/// A Slurm command that failed.
#[derive(Debug, thiserror::Error)]
pub enum SlurmError {
    #[error("running {command}: {source}")]
    Spawn {
        command: &'static str,
        source: std::io::Error,
    },
    #[error("{command} did not answer within {seconds} s")]
    Timeout { command: &'static str, seconds: u64 },
    #[error("{command} failed ({status}): {stderr}")]
    Failed {
        command: &'static str,
        status: std::process::ExitStatus,
        stderr: String,
    },
    #[error("{command} printed {stdout:?}, not a job id")]
    Unparsed {
        command: &'static str,
        stdout: String,
    },
}

/// Longest wait for one command.
const TIME_LIMIT: Duration = Duration::from_secs(30);

/// Runs `cmd` (named `command` in errors); returns its stdout.
async fn run(command: &'static str, mut cmd: Command) -> Result<String, SlurmError> {
    cmd.stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .kill_on_drop(true);
    let child = cmd
        .spawn()
        .map_err(|source| SlurmError::Spawn { command, source })?;
    let out = tokio::time::timeout(TIME_LIMIT, child.wait_with_output())
        .await
        .map_err(|_| SlurmError::Timeout {
            command,
            seconds: TIME_LIMIT.as_secs(),
        })?
        .map_err(|source| SlurmError::Spawn { command, source })?;
    if !out.status.success() {
        return Err(SlurmError::Failed {
            command,
            status: out.status,
            stderr: String::from_utf8_lossy(&out.stderr).trim().to_string(),
        });
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// `'text'` for /bin/sh, whatever `text` holds.
pub fn shell_quote(text: &str) -> String {
    format!("'{}'", text.replace('\'', r"'\''"))
}

/// One worker task to submit.
#[derive(Clone, Debug)]
pub struct Submission<'a> {
    pub job_name: &'a str,
    pub partition: Option<&'a str>,
    /// `--output` pattern of the task's log.
    pub output: &'a str,
    /// Passed through after the executor's own options (so they win).
    pub extra_args: &'a [String],
    /// The task's shell command.
    pub command: String,
    /// Environment variables the task inherits through sbatch (its
    /// default `--export=ALL`), kept off the command line.
    pub env: Vec<(&'static str, String)>,
}

/// Submits a one-CPU batch job; returns its Slurm job id.
pub async fn sbatch(s: &Submission<'_>) -> Result<String, SlurmError> {
    let mut cmd = Command::new("sbatch");
    cmd.arg("--parsable")
        .arg(format!("--job-name={}", s.job_name))
        .arg("--ntasks=1")
        .arg("--cpus-per-task=1")
        .arg(format!("--output={}", s.output))
        // The server's working directory need not exist on the node.
        .arg("--chdir=/tmp");
    if let Some(p) = s.partition {
        cmd.arg(format!("--partition={p}"));
    }
    cmd.args(s.extra_args).arg(format!("--wrap={}", s.command));
    for (k, v) in &s.env {
        cmd.env(k, v);
    }
    let stdout = run("sbatch", cmd).await?;
    // --parsable: "<job id>" or "<job id>;<cluster>".
    let id = stdout.trim().split(';').next().unwrap_or("").to_string();
    if id.is_empty() || !id.bytes().all(|b| b.is_ascii_digit()) {
        return Err(SlurmError::Unparsed {
            command: "sbatch",
            stdout,
        });
    }
    Ok(id)
}

/// The user's jobs Slurm lists as not yet ended (pending, running,
/// completing, ...): job id -> state name.
pub async fn squeue() -> Result<BTreeMap<String, String>, SlurmError> {
    let mut cmd = Command::new("squeue");
    cmd.args(["--me", "--noheader", "--format=%i %T"]);
    Ok(parse_squeue(&run("squeue", cmd).await?))
}

fn parse_squeue(stdout: &str) -> BTreeMap<String, String> {
    stdout
        .lines()
        .filter_map(|line| {
            let mut f = line.split_whitespace();
            Some((f.next()?.to_string(), f.next()?.to_string()))
        })
        .collect()
}

/// Cancels `ids` (Slurm sends SIGTERM, and SIGKILL after its KillWait).
pub async fn scancel(ids: &[String]) -> Result<(), SlurmError> {
    if ids.is_empty() {
        return Ok(());
    }
    let mut cmd = Command::new("scancel");
    cmd.args(ids);
    run("scancel", cmd).await.map(drop)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn squeue_lines_give_ids_and_states() {
        let m = parse_squeue("12 RUNNING\n13 PENDING\n\n7_[1-3] PENDING\n");
        assert_eq!(m.len(), 3);
        assert_eq!(m["12"], "RUNNING");
        assert_eq!(m["13"], "PENDING");
        assert_eq!(m["7_[1-3]"], "PENDING");
    }

    #[test]
    fn shell_quoting_survives_quotes_and_spaces() {
        assert_eq!(shell_quote("/opt/my spp"), "'/opt/my spp'");
        assert_eq!(shell_quote("it's"), r"'it'\''s'");
    }
}
