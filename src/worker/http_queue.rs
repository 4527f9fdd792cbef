//! [`JobQueue`] over the worker API (`protocol.rs`): what `spp worker`
//! gives the pool in place of the server's SQLite queue, so a remote
//! worker runs its jobs through the same `run_pool` and `run_job` as the
//! local pool. Result files go to a local scratch directory; `complete`
//! streams the file to the server with its SHA-256 (heartbeats going on
//! meanwhile), then removes it. 409 from the server means the lease is
//! gone ([`LeaseStatus::Lost`]); the pool then drops the job.
//!
//! Plain HTTP: the worker talks to a server on the cluster's own network
//! (or loopback), where TLS belongs to a reverse proxy or an SSH tunnel if
//! wanted (`deploy/slurm/README.md`); so reqwest is built without TLS.

use super::protocol::{
    hex, ClaimRequest, ClaimResponse, FailBody, LeaseBody, ProgressBody, ResultQuery, WorkerConfig,
};
use crate::params::JobParams;
use crate::queue::{ClaimedJob, Completion, JobQueue, Lease, LeaseStatus, Progress, QueueError};
use crate::sweep::SOLVER_VERSION;
use crate::token::Token;
use serde::Serialize;
use sha2::{Digest, Sha256};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio_util::io::ReaderStream;

/// Where the server is and how to talk to it.
#[derive(Clone, Debug)]
pub struct Remote {
    /// `http://host:port`, no trailing slash.
    pub server: String,
    pub token: Token,
    /// Result files are written here before their upload.
    pub scratch: PathBuf,
    /// `SLURM_JOB_ID` (or `<array job>_<task>`) inside Slurm.
    pub slurm_job_id: Option<String>,
    /// Heartbeats during an upload go this often.
    pub heartbeat: Duration,
    /// Completing, failing and giving back a job are retried this long
    /// when the server does not answer (a restart).
    pub retry_for: Duration,
}

#[derive(Clone, Debug)]
pub struct HttpQueue {
    remote: Arc<Remote>,
    client: reqwest::Client,
}

/// How one attempt at a call ended.
enum Attempt {
    Done(Result<LeaseStatus, QueueError>),
    /// Worth another try: no answer, a server error, a corrupted upload.
    Again(QueueError),
}

fn no_answer(call: &'static str, e: reqwest::Error) -> QueueError {
    QueueError::Remote {
        call,
        status: 0,
        message: e.to_string(),
    }
}

/// The server's `{code, message}` of a failed call, as text.
async fn refusal(call: &'static str, r: reqwest::Response) -> QueueError {
    let status = r.status().as_u16();
    let message = r.text().await.unwrap_or_default();
    QueueError::Remote {
        call,
        status,
        message,
    }
}

fn code_of(e: &QueueError) -> Option<String> {
    match e {
        QueueError::Remote { message, .. } => serde_json::from_str::<serde_json::Value>(message)
            .ok()?
            .get("code")?
            .as_str()
            .map(str::to_string),
        _ => None,
    }
}

/// 204: held, 409 `lease_lost`: lost; else an error, retried when the
/// server may answer differently later.
async fn lease_answer(call: &'static str, r: reqwest::Response) -> Attempt {
    let status = r.status();
    if status.is_success() {
        return Attempt::Done(Ok(LeaseStatus::Held));
    }
    let e = refusal(call, r).await;
    match (status.as_u16(), code_of(&e).as_deref()) {
        (409, Some("upload_in_progress")) => Attempt::Again(e),
        (409, _) => Attempt::Done(Ok(LeaseStatus::Lost)),
        (422, Some("checksum_mismatch")) => Attempt::Again(e),
        (s, _) if s >= 500 => Attempt::Again(e),
        _ => Attempt::Done(Err(e)),
    }
}

fn sha256_file(path: &Path) -> std::io::Result<(String, u64)> {
    let mut file = std::fs::File::open(path)?;
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 1 << 20];
    let mut n = 0;
    loop {
        let k = file.read(&mut buf)?;
        if k == 0 {
            break;
        }
        hasher.update(&buf[..k]);
        n += k as u64;
    }
    Ok((hex(&hasher.finalize()), n))
}

impl HttpQueue {
    pub fn new(remote: Remote) -> HttpQueue {
        let client = reqwest::Client::builder()
            .connect_timeout(Duration::from_secs(10))
            .build()
            .expect("a plain HTTP client builds");
        HttpQueue {
            remote: Arc::new(remote),
            client,
        }
    }

    fn url(&self, path: &str) -> String {
        format!("{}/v1/worker{path}", self.remote.server)
    }

    async fn post<T: Serialize>(
        &self,
        call: &'static str,
        path: &str,
        body: &T,
    ) -> Result<reqwest::Response, QueueError> {
        self.client
            .post(self.url(path))
            .bearer_auth(self.remote.token.as_str())
            .timeout(Duration::from_secs(30))
            .json(body)
            .send()
            .await
            .map_err(|e| no_answer(call, e))
    }

    async fn lease_call<T: Serialize>(
        &self,
        call: &'static str,
        lease: &Lease,
        verb: &str,
        body: &T,
    ) -> Attempt {
        let path = format!("/jobs/{}/{verb}", lease.job_id);
        match self.post(call, &path, body).await {
            Ok(r) => lease_answer(call, r).await,
            Err(e) => Attempt::Again(e),
        }
    }

    /// Runs `attempt` until it is done, or until `retry_for` has passed.
    async fn retried<F, Fut>(&self, mut attempt: F) -> Result<LeaseStatus, QueueError>
    where
        F: FnMut() -> Fut,
        Fut: std::future::Future<Output = Attempt>,
    {
        let start = Instant::now();
        let mut pause = Duration::from_millis(500);
        loop {
            match attempt().await {
                Attempt::Done(r) => return r,
                Attempt::Again(e) if start.elapsed() + pause > self.remote.retry_for => {
                    return Err(e)
                }
                Attempt::Again(e) => {
                    tracing::warn!("{e}; trying again in {pause:?}");
                    tokio::time::sleep(pause).await;
                    pause = (pause * 2).min(Duration::from_secs(5));
                }
            }
        }
    }

    /// The server's settings; also proves the token (401 otherwise).
    pub async fn config(&self) -> Result<WorkerConfig, QueueError> {
        let r = self
            .client
            .get(self.url("/config"))
            .bearer_auth(self.remote.token.as_str())
            .timeout(Duration::from_secs(30))
            .send()
            .await
            .map_err(|e| no_answer("config", e))?;
        if !r.status().is_success() {
            return Err(refusal("config", r).await);
        }
        r.json().await.map_err(|e| no_answer("config", e))
    }

    async fn upload_once(&self, lease: &Lease, c: &Completion, path: &Path) -> Attempt {
        let (sha256, len) = match tokio::task::spawn_blocking({
            let path = path.to_path_buf();
            move || sha256_file(&path)
        })
        .await
        {
            Ok(Ok(d)) => d,
            Ok(Err(source)) => {
                return Attempt::Done(Err(QueueError::File {
                    path: path.to_path_buf(),
                    source,
                }))
            }
            Err(e) => {
                return Attempt::Done(Err(QueueError::Remote {
                    call: "upload",
                    status: 0,
                    message: e.to_string(),
                }))
            }
        };
        let file = match tokio::fs::File::open(path).await {
            Ok(f) => f,
            Err(source) => {
                return Attempt::Done(Err(QueueError::File {
                    path: path.to_path_buf(),
                    source,
                }))
            }
        };
        let query = ResultQuery {
            worker: lease.worker.clone(),
            attempt: lease.attempt,
            sha256,
            solve_seconds: c.solve_seconds,
            increment: c.progress.increment,
            u: c.progress.u,
        };
        let sent = self
            .client
            .put(self.url(&format!("/jobs/{}/result", lease.job_id)))
            .bearer_auth(self.remote.token.as_str())
            .query(&query)
            .header(reqwest::header::CONTENT_LENGTH, len)
            .header(reqwest::header::CONTENT_TYPE, "application/x-hdf5")
            .body(reqwest::Body::wrap_stream(ReaderStream::new(file)))
            .send()
            .await;
        match sent {
            Ok(r) => lease_answer("upload", r).await,
            Err(e) => Attempt::Again(no_answer("upload", e)),
        }
    }

    /// Uploads the result and completes the job, heartbeating meanwhile.
    async fn upload(
        &self,
        lease: &Lease,
        c: &Completion,
        path: &Path,
    ) -> Result<LeaseStatus, QueueError> {
        let upload = self.retried(|| self.upload_once(lease, c, path));
        tokio::pin!(upload);
        let mut tick = tokio::time::interval(self.remote.heartbeat);
        tick.tick().await;
        loop {
            tokio::select! {
                r = &mut upload => return r,
                _ = tick.tick() => {
                    let _ = self.heartbeat(lease).await;
                }
            }
        }
    }
}

impl JobQueue for HttpQueue {
    async fn claim(&self, worker: &str) -> Result<Option<ClaimedJob>, QueueError> {
        let req = ClaimRequest {
            worker: worker.to_string(),
            solver_version: SOLVER_VERSION.to_string(),
            slurm_job_id: self.remote.slurm_job_id.clone(),
        };
        let r = self.post("claim", "/claim", &req).await?;
        match r.status().as_u16() {
            204 => Ok(None),
            200 => {
                let c: ClaimResponse = r.json().await.map_err(|e| no_answer("claim", e))?;
                let params =
                    serde_json::from_str::<JobParams>(c.params.get()).map_err(|source| {
                        QueueError::Params {
                            job_id: c.job_id,
                            source,
                        }
                    })?;
                Ok(Some(ClaimedJob {
                    lease: Lease {
                        job_id: c.job_id,
                        worker: worker.to_string(),
                        attempt: c.attempt,
                    },
                    sweep_id: c.sweep_id,
                    params,
                    u_max: c.u_max,
                }))
            }
            _ => Err(refusal("claim", r).await),
        }
    }

    async fn heartbeat(&self, lease: &Lease) -> Result<LeaseStatus, QueueError> {
        let body = LeaseBody {
            worker: lease.worker.clone(),
            attempt: lease.attempt,
        };
        match self
            .lease_call("heartbeat", lease, "heartbeat", &body)
            .await
        {
            Attempt::Done(r) => r,
            Attempt::Again(e) => Err(e),
        }
    }

    async fn report_progress(
        &self,
        lease: &Lease,
        progress: Progress,
    ) -> Result<LeaseStatus, QueueError> {
        let body = ProgressBody {
            worker: lease.worker.clone(),
            attempt: lease.attempt,
            increment: progress.increment,
            u: progress.u,
        };
        match self.lease_call("progress", lease, "progress", &body).await {
            Attempt::Done(r) => r,
            Attempt::Again(e) => Err(e),
        }
    }

    async fn complete(&self, lease: &Lease, c: Completion) -> Result<LeaseStatus, QueueError> {
        let path = self.remote.scratch.join(&c.result_file);
        let r = self.upload(lease, &c, &path).await;
        // Stored on the server, refused, or given up: not needed here.
        let _ = std::fs::remove_file(&path);
        r
    }

    async fn fail(
        &self,
        lease: &Lease,
        code: &str,
        reason: &str,
    ) -> Result<LeaseStatus, QueueError> {
        let body = FailBody {
            worker: lease.worker.clone(),
            attempt: lease.attempt,
            reason: reason.to_string(),
            code: code.to_string(),
        };
        self.retried(|| self.lease_call("fail", lease, "fail", &body))
            .await
    }

    async fn release(&self, lease: &Lease) -> Result<LeaseStatus, QueueError> {
        let body = LeaseBody {
            worker: lease.worker.clone(),
            attempt: lease.attempt,
        };
        self.retried(|| self.lease_call("release", lease, "release", &body))
            .await
    }
}
