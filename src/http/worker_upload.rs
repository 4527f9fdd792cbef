//! `PUT /v1/worker/jobs/{id}/result`: a remote worker's finished result
//! file, stored as the local pool stores its own: streamed into
//! `<data-dir>/results/<job>.h5.partial` while its SHA-256 is computed,
//! synced, checked against the digest the worker sent and opened as a
//! result file, then renamed to `<job>.h5` and the job marked succeeded,
//! both under the database's write lock and only while the lease holds.
//! Anything else (a lost lease, a wrong digest, a broken connection, a
//! killed worker) leaves no file behind and the job as it was.

use super::worker_lease::{answer, lease, WorkerApi};
use super::{ApiError, ErrorCode};
use crate::queue::{Completion, JobQueue, LeaseStatus, Progress};
use crate::results::reader::read_history;
use crate::worker::protocol::{hex, ResultQuery};
use axum::body::Body;
use axum::extract::rejection::QueryRejection;
use axum::extract::{Path, Query, State};
use axum::http::{header, HeaderMap, StatusCode};
use futures_util::StreamExt;
use sha2::{Digest, Sha256};
use std::collections::HashSet;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use tokio::io::AsyncWriteExt;

/// One upload per job at a time; the slot frees itself when dropped.
struct UploadSlot {
    uploads: Arc<Mutex<HashSet<i64>>>,
    job_id: i64,
}

impl UploadSlot {
    fn take(uploads: &Arc<Mutex<HashSet<i64>>>, job_id: i64) -> Option<UploadSlot> {
        let mut set = uploads.lock().unwrap_or_else(|e| e.into_inner());
        set.insert(job_id).then(|| UploadSlot {
            uploads: uploads.clone(),
            job_id,
        })
    }
}

impl Drop for UploadSlot {
    fn drop(&mut self) {
        let mut set = self.uploads.lock().unwrap_or_else(|e| e.into_inner());
        set.remove(&self.job_id);
    }
}

/// Removes the `.partial` file on every way out (an error, or the request
/// dropped with its connection) except a completed rename.
struct PartialFile {
    path: PathBuf,
    keep: bool,
}

impl Drop for PartialFile {
    fn drop(&mut self) {
        if !self.keep {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

fn bad(code: ErrorCode, message: String) -> ApiError {
    ApiError::unprocessable(code, message)
}

fn check(q: &ResultQuery) -> Result<(), ApiError> {
    let hex_ok = q.sha256.len() == 64
        && q.sha256
            .bytes()
            .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b));
    if !hex_ok {
        return Err(bad(
            ErrorCode::BadChecksum,
            format!("sha256 = {:?} is not 64 lowercase hex digits", q.sha256),
        )
        .with_field("sha256"));
    }
    if !(q.solve_seconds.is_finite() && q.solve_seconds >= 0.0)
        || q.increment < 0
        || !q.u.is_finite()
    {
        return Err(bad(
            ErrorCode::BadCompletion,
            format!(
                "solve_seconds = {}, increment = {}, u = {}: a time >= 0, a count and a \
                 finite displacement are expected",
                q.solve_seconds, q.increment, q.u
            ),
        ));
    }
    Ok(())
}

/// Streams `body` into `path`; returns the SHA-256 and the byte count.
async fn receive(
    body: Body,
    path: &std::path::Path,
    limit: u64,
) -> Result<(String, u64), ApiError> {
    let file = tokio::fs::File::create(path)
        .await
        .map_err(ApiError::internal)?;
    let mut out = tokio::io::BufWriter::with_capacity(1 << 20, file);
    let mut hasher = Sha256::new();
    let mut n: u64 = 0;
    let mut stream = body.into_data_stream();
    while let Some(chunk) = stream.next().await {
        let chunk = chunk.map_err(|e| {
            ApiError::new(
                StatusCode::BAD_REQUEST,
                ErrorCode::UploadInterrupted,
                format!("the upload broke off after {n} bytes: {e}"),
            )
        })?;
        n += chunk.len() as u64;
        if n > limit {
            return Err(too_large(limit));
        }
        hasher.update(&chunk);
        out.write_all(&chunk).await.map_err(ApiError::internal)?;
    }
    out.flush().await.map_err(ApiError::internal)?;
    out.into_inner()
        .sync_all()
        .await
        .map_err(ApiError::internal)?;
    Ok((hex(&hasher.finalize()), n))
}

fn too_large(limit: u64) -> ApiError {
    ApiError::new(
        StatusCode::PAYLOAD_TOO_LARGE,
        ErrorCode::ResultTooLarge,
        format!("a result file may have at most {limit} bytes"),
    )
}

/// Upload the finished result file and complete the job: stored as
/// `<job>.h5.partial`, checked against `sha256` and opened, then renamed
/// and the job marked succeeded while the lease holds.
#[utoipa::path(
    put,
    path = "/jobs/{id}/result",
    operation_id = "upload_job_result",
    tag = "worker",
    params(("id" = u64, Path, description = "Job id"), ResultQuery),
    request_body(content = [u8], content_type = "application/x-hdf5", description = "The result file"),
    responses(
        (status = 204, description = "Stored; the job succeeded"),
        (status = 400, description = "`upload_interrupted`", body = ApiError),
        (status = 404, description = "`not_found`: no such job id", body = ApiError),
        (status = 409, description = "`lease_lost`, `upload_in_progress`", body = ApiError),
        (status = 413, description = "`result_too_large`", body = ApiError),
        (status = 422, description = "`bad_query`, `bad_checksum`, `bad_completion`, `checksum_mismatch`, `invalid_result`", body = ApiError),
    )
)]
pub async fn put_result(
    State(api): State<WorkerApi>,
    Path(id): Path<String>,
    query: Result<Query<ResultQuery>, QueryRejection>,
    headers: HeaderMap,
    body: Body,
) -> Result<StatusCode, ApiError> {
    let mut body = Some(body);
    let outcome = store_result(&api, &id, query, &headers, &mut body).await;
    if let (Err(_), Some(unread)) = (&outcome, body.take()) {
        super::limits::drain(unread.into_data_stream()).await;
    }
    outcome
}

/// The upload's steps: the query, the lease, one upload per job at a
/// time, the file streamed to disk with its digest, checked and stored.
/// `body` is taken when its reading starts.
async fn store_result(
    api: &WorkerApi,
    id: &str,
    query: Result<Query<ResultQuery>, QueryRejection>,
    headers: &HeaderMap,
    body: &mut Option<Body>,
) -> Result<StatusCode, ApiError> {
    let Query(q) = query.map_err(|e| bad(ErrorCode::BadQuery, e.body_text()))?;
    check(&q)?;
    let lease = lease(id, q.worker.clone(), q.attempt)?;
    let limit = api.settings.max_upload_bytes;
    let declared = headers
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok()?.parse::<u64>().ok());
    if declared.is_some_and(|n| n > limit) {
        return Err(too_large(limit));
    }
    // The lease first (it counts as a heartbeat): a stale worker's upload
    // is refused before a byte is stored.
    answer(api.queue.heartbeat(&lease).await?, &lease)?;
    let Some(_slot) = UploadSlot::take(&api.uploads, lease.job_id) else {
        return Err(ApiError::conflict(
            ErrorCode::UploadInProgress,
            format!("a result of job {} is being received already", lease.job_id),
        ));
    };
    let file = format!("{}.h5", lease.job_id);
    let final_path = api.settings.results_dir().join(&file);
    let mut partial = PartialFile {
        path: api.settings.results_dir().join(format!("{file}.partial")),
        keep: false,
    };
    let body = body.take().expect("the body is read once");
    let (digest, bytes) = match receive(body, &partial.path, limit).await {
        Ok(r) => r,
        Err(e) => {
            tracing::warn!(
                job = lease.job_id,
                worker = lease.worker,
                "upload refused: {}",
                e.message
            );
            return Err(e);
        }
    };
    if digest != q.sha256 {
        tracing::warn!(
            job = lease.job_id,
            bytes,
            "upload with a wrong checksum refused"
        );
        return Err(bad(
            ErrorCode::ChecksumMismatch,
            format!(
                "the {bytes} bytes received have SHA-256 {digest}, not the {} sent; nothing \
                 was stored",
                q.sha256
            ),
        ));
    }
    let path = partial.path.clone();
    tokio::task::spawn_blocking(move || read_history(&path))
        .await
        .map_err(ApiError::internal)?
        .map_err(|e| {
            bad(
                ErrorCode::InvalidResult,
                format!("the upload is not a result file: {e}"),
            )
        })?;
    let completion = Completion {
        result_file: file,
        solve_seconds: q.solve_seconds,
        progress: Progress {
            increment: q.increment,
            u: q.u,
        },
    };
    let status = api
        .queue
        .complete_with_file(&lease, completion, &partial.path, &final_path)
        .await?;
    if status == LeaseStatus::Held {
        partial.keep = true;
        tracing::info!(
            job = lease.job_id,
            worker = lease.worker,
            bytes,
            "result stored; succeeded"
        );
    }
    answer(status, &lease)
}
