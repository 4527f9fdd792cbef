//! Result downloads: a job's HDF5 file (streamed from the finished file,
//! never the `.partial` one), its history as CSV, SVG plots, and the
//! sweep's HDF5 file (`spp-sweep/1`, built on request from the jobs'
//! histories). A job without a result yet answers 409 with its state.

use super::jobs::find;
use super::{parse_id, ApiError, AppState};
use crate::plot::{line_plot, Series, PALETTE};
use crate::queue::state::JobState;
use crate::queue::store::{self, JobRow};
use crate::results::bundle::{write_sweep_bundle, BundleJob};
use crate::results::reader::{read_history, History};
use crate::text;
use axum::body::Body;
use axum::extract::{Path, State};
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::{IntoResponse, Response};
use serde_json::Value;
use std::fmt::{self, Write};
use std::path::PathBuf;
use tokio_util::io::ReaderStream;

/// The finished result file of `job`, or why there is none.
fn result_path(state: &AppState, job: &JobRow) -> Result<PathBuf, ApiError> {
    let why = match job.state() {
        JobState::Succeeded => None,
        JobState::Queued => Some(format!(
            "job {} is queued; its result exists once it has succeeded",
            job.id
        )),
        JobState::Running => Some(format!(
            "job {} is running (u = {:.3} of {:.3} mm); its result exists once it has succeeded",
            job.id, job.u, job.u_max
        )),
        JobState::Failed => Some(format!(
            "job {} failed and has no result: {}",
            job.id,
            job.error.as_deref().unwrap_or("no reason recorded")
        )),
        JobState::Cancelled => Some(format!("job {} was cancelled and has no result", job.id)),
    };
    if let Some(message) = why {
        return Err(ApiError::conflict("result_not_ready", message));
    }
    let file = job.result_file.as_deref().ok_or_else(|| {
        ApiError::internal(format!("job {} succeeded without a result file", job.id))
    })?;
    let path = state.settings.results_dir().join(file);
    if !path.is_file() {
        return Err(ApiError::not_found(
            "result_missing",
            format!(
                "the result file of job {} is missing from the data directory",
                job.id
            ),
        ));
    }
    Ok(path)
}

async fn history(path: PathBuf) -> Result<History, ApiError> {
    tokio::task::spawn_blocking(move || read_history(&path))
        .await
        .map_err(ApiError::internal)?
        .map_err(ApiError::internal)
}

pub async fn job_result(
    State(state): State<AppState>,
    Path(id): Path<String>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let job = find(&state, &id).await?;
    let path = result_path(&state, &job)?;
    let source = job.reused_from.unwrap_or(job.id);
    let etag = format!(
        "\"{}-{source}\"",
        &job.content_hash[..16.min(job.content_hash.len())]
    );
    if headers
        .get(header::IF_NONE_MATCH)
        .is_some_and(|v| v.as_bytes() == etag.as_bytes())
    {
        return Ok((StatusCode::NOT_MODIFIED, [(header::ETAG, etag)]).into_response());
    }
    // An open file keeps its content even if a rerun replaces the name.
    let file = tokio::fs::File::open(&path)
        .await
        .map_err(ApiError::internal)?;
    let len = file.metadata().await.map_err(ApiError::internal)?.len();
    let headers = [
        (header::CONTENT_TYPE, "application/x-hdf5".to_string()),
        (
            header::CONTENT_DISPOSITION,
            format!("attachment; filename=\"spp-job-{}.h5\"", job.id),
        ),
        (header::CONTENT_LENGTH, len.to_string()),
        (header::ETAG, etag),
    ];
    Ok((headers, Body::from_stream(ReaderStream::new(file))).into_response())
}

fn csv_value(v: f64) -> String {
    if v.is_finite() {
        format!("{v:e}")
    } else {
        "NaN".into()
    }
}

/// The history as CSV: a header of `name (units)`, then one line per
/// increment.
fn history_csv(out: &mut String, h: &History) -> fmt::Result {
    let names: Vec<String> = h
        .columns
        .iter()
        .map(|c| format!("{} ({})", c.name, c.units))
        .collect();
    writeln!(out, "{}", names.join(","))?;
    for i in 0..h.n_increments() {
        let row: Vec<String> = h.columns.iter().map(|c| csv_value(c.values[i])).collect();
        writeln!(out, "{}", row.join(","))?;
    }
    Ok(())
}

pub async fn job_history(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let job = find(&state, &id).await?;
    let h = history(result_path(&state, &job)?).await?;
    let out = text::build(|out| history_csv(out, &h));
    let headers = [
        (header::CONTENT_TYPE, "text/csv; charset=utf-8".to_string()),
        (
            header::CONTENT_DISPOSITION,
            format!("attachment; filename=\"spp-job-{}-history.csv\"", job.id),
        ),
    ];
    Ok((headers, out).into_response())
}

fn svg(body: String) -> Response {
    ([(header::CONTENT_TYPE, "image/svg+xml")], body).into_response()
}

fn column<'a>(h: &'a History, name: &str) -> &'a [f64] {
    h.column(name).unwrap_or(&[])
}

pub async fn job_plot(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let job = find(&state, &id).await?;
    let h = history(result_path(&state, &job)?).await?;
    let u = column(&h, "u");
    let series = [
        Series {
            label: "shear force F_s".into(),
            x: u,
            y: column(&h, "shear_force"),
            color: PALETTE[0],
            dashed: false,
        },
        Series {
            label: "normal force F_n".into(),
            x: u,
            y: column(&h, "normal_force"),
            color: PALETTE[1],
            dashed: true,
        },
    ];
    let title = format!("job {}: {}", job.id, label(&job.params, &[]));
    Ok(svg(line_plot(
        &title,
        "driver displacement u (mm)",
        "force (N)",
        &series,
    )))
}

/// `l_x = 1, H_c = 2.8, mu = 0.4` style label, of `only` fields if given.
fn label(params_json: &str, only: &[String]) -> String {
    let v: Value = serde_json::from_str(params_json).unwrap_or(Value::Null);
    let names = [("lx", "l_x"), ("hc", "H_c"), ("mu", "mu")];
    let fields: Vec<String> = if only.is_empty() {
        names.iter().map(|(k, _)| k.to_string()).collect()
    } else {
        only.to_vec()
    };
    fields
        .iter()
        .map(|k| {
            let shown = names
                .iter()
                .find(|(n, _)| n == k)
                .map_or(k.as_str(), |(_, s)| s);
            format!("{shown} = {}", v.get(k).unwrap_or(&Value::Null))
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The fields that differ between the jobs (for legends).
fn varying(jobs: &[JobRow]) -> Vec<String> {
    let parsed: Vec<serde_json::Map<String, Value>> = jobs
        .iter()
        .filter_map(|j| serde_json::from_str(&j.params).ok())
        .collect();
    let Some(first) = parsed.first() else {
        return Vec::new();
    };
    first
        .keys()
        .filter(|k| parsed.iter().any(|p| p.get(*k) != first.get(*k)))
        .cloned()
        .collect()
}

async fn finished_jobs(
    state: &AppState,
    raw: &str,
) -> Result<(store::SweepRow, Vec<(JobRow, PathBuf)>), ApiError> {
    let id = parse_id("sweep", raw)?;
    let sweep = store::sweep(&state.db, id)
        .await?
        .ok_or_else(|| ApiError::not_found("not_found", format!("there is no sweep {id}")))?;
    let mut done = Vec::new();
    for j in store::sweep_jobs(&state.db, id).await? {
        if j.state() == JobState::Succeeded {
            let path = result_path(state, &j)?;
            done.push((j, path));
        }
    }
    if done.is_empty() {
        return Err(ApiError::conflict(
            "result_not_ready",
            format!("sweep {id} has no succeeded job yet"),
        ));
    }
    Ok((sweep, done))
}

pub async fn sweep_plot(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let (sweep, done) = finished_jobs(&state, &id).await?;
    let mut histories = Vec::with_capacity(done.len());
    for (_, path) in &done {
        histories.push(history(path.clone()).await?);
    }
    let rows: Vec<JobRow> = done.iter().map(|(j, _)| j.clone()).collect();
    let vary = varying(&rows);
    let series: Vec<Series<'_>> = rows
        .iter()
        .zip(&histories)
        .enumerate()
        .map(|(i, (j, h))| Series {
            label: format!("job {}: {}", j.id, label(&j.params, &vary)),
            x: column(h, "u"),
            y: column(h, "shear_force"),
            color: PALETTE[i % PALETTE.len()],
            dashed: i >= PALETTE.len(),
        })
        .collect();
    let title = format!("sweep {} ({}): shear force", sweep.id, sweep.name);
    Ok(svg(line_plot(
        &title,
        "driver displacement u (mm)",
        "shear force F_s (N)",
        &series,
    )))
}

pub async fn sweep_results(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let (sweep, done) = finished_jobs(&state, &id).await?;
    let tmp = state.settings.tmp_dir().join(format!(
        "sweep-{}-{}.h5",
        sweep.id,
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos())
    ));
    let name = sweep.name.clone();
    let bytes = tokio::task::spawn_blocking(move || -> anyhow::Result<Vec<u8>> {
        let histories = done
            .iter()
            .map(|(_, p)| read_history(p))
            .collect::<Result<Vec<_>, _>>()?;
        let jobs: Vec<BundleJob<'_>> = done
            .iter()
            .zip(&histories)
            .map(|((j, _), h)| BundleJob {
                job_id: j.id,
                params_json: &j.params,
                history: h,
            })
            .collect();
        let written = write_sweep_bundle(&tmp, sweep.id, &name, &jobs);
        let bytes = written
            .map_err(anyhow::Error::from)
            .and_then(|()| Ok(std::fs::read(&tmp)?));
        let _ = std::fs::remove_file(&tmp);
        bytes
    })
    .await
    .map_err(ApiError::internal)?
    .map_err(|e| ApiError::internal(format!("{e:#}")))?;
    let headers = [
        (header::CONTENT_TYPE, "application/x-hdf5".to_string()),
        (
            header::CONTENT_DISPOSITION,
            format!("attachment; filename=\"spp-sweep-{}.h5\"", sweep.id),
        ),
    ];
    Ok((headers, bytes).into_response())
}
