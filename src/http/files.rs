//! Result downloads: a job's HDF5 file (streamed from the finished file,
//! never the `.partial` one; `ETag`, and 304 for a matching
//! `If-None-Match`, weak or in a list), its history as CSV (streamed),
//! SVG plots, and the sweep's HDF5 file (`spp-sweep/1`, built on request
//! from the jobs' histories one at a time into a scratch file, then
//! streamed). A job without a result yet answers 409 with its state. The
//! sweep file and the sweep plot are heavy downloads (`super::limits`).

use super::jobs::find;
use super::{parse_id, ApiError, AppState, ErrorCode};
use crate::plot::{line_plot, Series, PALETTE};
use crate::queue::state::JobState;
use crate::queue::store::{self, JobRow};
use crate::results::bundle::{BundleJob, BundleSweep, SweepBundle};
use crate::results::reader::{read_history, History};
use crate::text;
use axum::body::{Body, Bytes};
use axum::extract::{Path, State};
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::{IntoResponse, Response};
use futures_util::StreamExt;
use serde_json::Value;
use std::fmt::{self, Write};
use std::path::PathBuf;
use tokio_util::io::ReaderStream;

/// History rows per streamed CSV chunk.
const CSV_ROWS_PER_CHUNK: usize = 512;

/// Whether `If-None-Match` (entity tags, comma-separated, or `*`) matches
/// `etag` by the weak comparison GET uses (RFC 9110 13.1.2: `W/"x"`
/// matches `"x"`).
pub fn none_match(headers: &HeaderMap, etag: &str) -> bool {
    headers
        .get_all(header::IF_NONE_MATCH)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .map(str::trim)
        .any(|t| t == "*" || t.strip_prefix("W/").unwrap_or(t) == etag)
}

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
        return Err(ApiError::conflict(ErrorCode::ResultNotReady, message));
    }
    let file = job.result_file.as_deref().ok_or_else(|| {
        ApiError::internal(format!("job {} succeeded without a result file", job.id))
    })?;
    let path = state.settings.results_dir().join(file);
    if !path.is_file() {
        return Err(ApiError::not_found(
            ErrorCode::ResultMissing,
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

#[utoipa::path(
    get,
    path = "/v1/jobs/{id}/result.h5",
    operation_id = "get_job_result",
    tag = "jobs",
    description = "The job's result file (schema spp-result/2, docs/results.md), named `spp-job-<id>.h5`; only a complete file is ever served.",
    params(("id" = u64, Path, description = "Job id"), ("If-None-Match" = Option<String>, Header, description = "An ETag of an earlier download: 304 when it matches")),
    responses(
        (status = 200, description = "The result file (headers Content-Disposition, ETag, Content-Length)", body = [u8], content_type = "application/x-hdf5"),
        (status = 304, description = "Not modified"),
        (status = 404, description = "`not_found`, `result_missing`", body = ApiError),
        (status = 409, description = "`result_not_ready`: the job has no result yet (queued, running) or ever (failed, cancelled)", body = ApiError),
    )
)]
pub async fn job_result(
    State(state): State<AppState>,
    Path(id): Path<String>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    result_file(&state, &id, &headers, "h5").await
}

/// The same file under a `.vtkhdf` name: the extension by which ParaView
/// and PyVista (`pv.read`) pick the VTKHDF reader.
#[utoipa::path(
    get,
    path = "/v1/jobs/{id}/result.vtkhdf",
    operation_id = "get_job_result_vtkhdf",
    tag = "jobs",
    description = "The same result file named `spp-job-<id>.vtkhdf`, the extension by which ParaView and PyVista pick their VTKHDF reader.",
    params(("id" = u64, Path, description = "Job id"), ("If-None-Match" = Option<String>, Header, description = "An ETag of an earlier download: 304 when it matches")),
    responses(
        (status = 200, description = "The result file (headers Content-Disposition, ETag, Content-Length)", body = [u8], content_type = "application/x-hdf5"),
        (status = 304, description = "Not modified"),
        (status = 404, description = "`not_found`, `result_missing`", body = ApiError),
        (status = 409, description = "`result_not_ready`: the job has no result yet (queued, running) or ever (failed, cancelled)", body = ApiError),
    )
)]
pub async fn job_result_vtkhdf(
    State(state): State<AppState>,
    Path(id): Path<String>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    result_file(&state, &id, &headers, "vtkhdf").await
}

/// Job `id`'s result file, named `spp-job-<id>.<extension>`.
async fn result_file(
    state: &AppState,
    id: &str,
    headers: &HeaderMap,
    extension: &str,
) -> Result<Response, ApiError> {
    let job = find(state, id).await?;
    let path = result_path(state, &job)?;
    let source = job.reused_from.unwrap_or(job.id);
    let etag = format!(
        "\"{}-{source}\"",
        &job.content_hash[..16.min(job.content_hash.len())]
    );
    if none_match(headers, &etag) {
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
            format!("attachment; filename=\"spp-job-{}.{extension}\"", job.id),
        ),
        (header::CONTENT_LENGTH, len.to_string()),
        (header::ETAG, etag),
    ];
    Ok((headers, Body::from_stream(ReaderStream::new(file))).into_response())
}

/// `v` in the shortest text that reads back as exactly `v`: Rust's shortest
/// round-trip digits, positional (`0.5`, `1234.5`) or with an exponent
/// (`1e-7`), whichever is shorter; `NaN`, `inf`, `-inf` as Python, NumPy
/// and pandas read them.
fn csv_value(v: f64) -> String {
    if v.is_nan() {
        return "NaN".into();
    }
    let (plain, exp) = (format!("{v}"), format!("{v:e}"));
    if exp.len() < plain.len() {
        exp
    } else {
        plain
    }
}

/// The CSV columns after the f64 ones: the counts and the reaction's
/// components, with their units.
const CSV_COUNT_AND_REACTION: [&str; 5] = [
    "n_contact (-)",
    "newton_iterations (-)",
    "reaction_x (N)",
    "reaction_y (N)",
    "reaction_z (N)",
];

/// The header line (if `header`) and the rows `rows` of the history as
/// CSV: a header of `name (units)`, then one line per increment with every
/// `/history` dataset (the reaction as three columns).
fn csv_rows(
    out: &mut String,
    h: &History,
    rows: std::ops::Range<usize>,
    header: bool,
) -> fmt::Result {
    if header {
        let names: Vec<String> = h
            .columns
            .iter()
            .map(|c| format!("{} ({})", c.name, c.units))
            .chain(CSV_COUNT_AND_REACTION.iter().map(|s| s.to_string()))
            .collect();
        writeln!(out, "{}", names.join(","))?;
    }
    for i in rows {
        let row: Vec<String> = h
            .columns
            .iter()
            .map(|c| csv_value(c.values[i]))
            .chain([
                h.n_contact[i].to_string(),
                h.newton_iterations[i].to_string(),
            ])
            .chain(h.reaction[i].iter().map(|&v| csv_value(v)))
            .collect();
        writeln!(out, "{}", row.join(","))?;
    }
    Ok(())
}

/// The /history columns as CSV, header `name (units)`.
#[utoipa::path(
    get,
    path = "/v1/jobs/{id}/history.csv",
    operation_id = "get_job_history",
    tag = "jobs",
    params(("id" = u64, Path, description = "Job id")),
    responses(
        (status = 200, description = "CSV, every /history column", body = String, content_type = "text/csv"),
        (status = 404, description = "`not_found`, `result_missing`", body = ApiError),
        (status = 409, description = "`result_not_ready`: the job has no result yet (queued, running) or ever (failed, cancelled)", body = ApiError),
    )
)]
pub async fn job_history(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let job = find(&state, &id).await?;
    let h = history(result_path(&state, &job)?).await?;
    let n = h.n_increments();
    // Streamed a chunk of rows at a time: the text is several times the
    // size of the history.
    let chunks = futures_util::stream::unfold(0, move |start| {
        let out = (start == 0 || start < n).then(|| {
            let end = (start + CSV_ROWS_PER_CHUNK).min(n);
            let text = text::build(|out| csv_rows(out, &h, start..end, start == 0));
            (
                Ok::<_, std::convert::Infallible>(Bytes::from(text)),
                end.max(1),
            )
        });
        std::future::ready(out)
    });
    let headers = [
        (header::CONTENT_TYPE, "text/csv; charset=utf-8".to_string()),
        (
            header::CONTENT_DISPOSITION,
            format!("attachment; filename=\"spp-job-{}-history.csv\"", job.id),
        ),
    ];
    Ok((headers, Body::from_stream(chunks)).into_response())
}

fn svg(body: String) -> Response {
    ([(header::CONTENT_TYPE, "image/svg+xml")], body).into_response()
}

fn column<'a>(h: &'a History, name: &str) -> &'a [f64] {
    h.column(name).unwrap_or(&[])
}

/// Shear and normal force against u.
#[utoipa::path(
    get,
    path = "/v1/jobs/{id}/plot.svg",
    operation_id = "get_job_plot",
    tag = "jobs",
    params(("id" = u64, Path, description = "Job id")),
    responses(
        (status = 200, description = "SVG", body = String, content_type = "image/svg+xml"),
        (status = 404, description = "`not_found`, `result_missing`", body = ApiError),
        (status = 409, description = "`result_not_ready`: the job has no result yet (queued, running) or ever (failed, cancelled)", body = ApiError),
    )
)]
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
    let sweep = store::sweep(&state.db, id).await?.ok_or_else(|| {
        ApiError::not_found(ErrorCode::NotFound, format!("there is no sweep {id}"))
    })?;
    let mut done = Vec::new();
    for j in store::sweep_jobs(&state.db, id).await? {
        if j.state() == JobState::Succeeded {
            let path = result_path(state, &j)?;
            done.push((j, path));
        }
    }
    if done.is_empty() {
        return Err(ApiError::conflict(
            ErrorCode::ResultNotReady,
            format!("sweep {id} has no succeeded job yet"),
        ));
    }
    Ok((sweep, done))
}

/// Shear force against u of the sweep's succeeded jobs, overlaid.
#[utoipa::path(
    get,
    path = "/v1/sweeps/{id}/plot.svg",
    operation_id = "get_sweep_plot",
    tag = "sweeps",
    params(("id" = u64, Path, description = "Sweep id")),
    responses(
        (status = 200, description = "SVG", body = String, content_type = "image/svg+xml"),
        (status = 404, description = "`not_found`", body = ApiError),
        (status = 409, description = "`result_not_ready`: no succeeded job yet", body = ApiError),
        (status = 429, description = "`busy`: too many heavy downloads at once (Retry-After)", body = ApiError),
    )
)]
pub async fn sweep_plot(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let _permit = state.heavy.acquire("the sweep plot")?;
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

/// Writes the sweep file of `done` to `path`, one job's history at a time.
fn build_bundle(
    path: &std::path::Path,
    sweep: &BundleSweep<'_>,
    done: &[(JobRow, PathBuf)],
) -> anyhow::Result<()> {
    let mut bundle = SweepBundle::create(path, sweep)?;
    for (job, file) in done {
        let history = read_history(file)?;
        bundle.add(&BundleJob {
            job_id: job.id,
            params_json: &job.params,
            history: &history,
        })?;
    }
    Ok(bundle.finish()?)
}

/// One HDF5 file (schema spp-sweep/1, docs/results.md) with a group
/// `/jobs/<job id>` per succeeded job, in job order: its parameters and
/// /history columns, with the sweep's spec and the solver version.
#[utoipa::path(
    get,
    path = "/v1/sweeps/{id}/results.h5",
    operation_id = "get_sweep_results",
    tag = "sweeps",
    params(("id" = u64, Path, description = "Sweep id")),
    responses(
        (status = 200, description = "The sweep file", body = [u8], content_type = "application/x-hdf5"),
        (status = 404, description = "`not_found`", body = ApiError),
        (status = 409, description = "`result_not_ready`: no succeeded job yet", body = ApiError),
        (status = 429, description = "`busy`: too many heavy downloads at once (Retry-After)", body = ApiError),
    )
)]
pub async fn sweep_results(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let permit = state.heavy.acquire("the sweep file")?;
    let (sweep, done) = finished_jobs(&state, &id).await?;
    let tmp = state.settings.tmp_dir().join(format!(
        "sweep-{}-{}.h5",
        sweep.id,
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos())
    ));
    let spec = store::sweep_spec(&state.db, sweep.id)
        .await?
        .unwrap_or_default();
    let (id, name) = (sweep.id, sweep.name.clone());
    let file = tokio::task::spawn_blocking(move || -> anyhow::Result<std::fs::File> {
        let sweep = BundleSweep {
            id,
            name: &name,
            spec: &spec,
            last_job_id: done.iter().map(|(j, _)| j.id).max().unwrap_or(1),
        };
        let built = build_bundle(&tmp, &sweep, &done).and_then(|()| Ok(std::fs::File::open(&tmp)?));
        // Open, the file keeps its content after its name is gone.
        let _ = std::fs::remove_file(&tmp);
        built
    })
    .await
    .map_err(ApiError::internal)?
    .map_err(|e| ApiError::internal(format!("{e:#}")))?;
    let file = tokio::fs::File::from_std(file);
    let len = file.metadata().await.map_err(ApiError::internal)?.len();
    let chunks = ReaderStream::new(file).map(move |chunk| {
        let _held = &permit;
        chunk
    });
    let headers = [
        (header::CONTENT_TYPE, "application/x-hdf5".to_string()),
        (
            header::CONTENT_DISPOSITION,
            format!("attachment; filename=\"spp-sweep-{}.h5\"", sweep.id),
        ),
        (header::CONTENT_LENGTH, len.to_string()),
    ];
    Ok((headers, Body::from_stream(chunks)).into_response())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn if_none_match_takes_weak_tags_lists_and_star() {
        let etag = "\"abc-1\"";
        let with = |v: &str| {
            let mut h = HeaderMap::new();
            h.insert(header::IF_NONE_MATCH, v.parse().unwrap());
            none_match(&h, etag)
        };
        assert!(with("\"abc-1\""));
        assert!(with("W/\"abc-1\""));
        assert!(with("\"x\", W/\"abc-1\""));
        assert!(with("*"));
        assert!(!with("\"abc-2\""));
        assert!(!with("abc-1"));
        assert!(!none_match(&HeaderMap::new(), etag));
    }

    #[test]
    fn csv_chunks_are_rows_of_the_history() {
        use crate::results::reader::HistoryColumn;
        let col = |name: &str, v: Vec<f64>| HistoryColumn {
            name: name.into(),
            units: "mm".into(),
            values: v,
        };
        let h = History {
            columns: vec![col("u", vec![0.0, 0.5]), col("f", vec![1.0, f64::NAN])],
            n_contact: vec![0, 12],
            newton_iterations: vec![3, 4],
            reaction: vec![[0.0, 1e-7, -2.5], [f64::INFINITY, 1234.5, 0.1]],
        };
        assert_eq!(
            text::build(|o| csv_rows(o, &h, 0..1, true)),
            "u (mm),f (mm),n_contact (-),newton_iterations (-),reaction_x (N),reaction_y (N),reaction_z (N)\n\
             0,1,0,3,0,1e-7,-2.5\n"
        );
        assert_eq!(
            text::build(|o| csv_rows(o, &h, 1..2, false)),
            "0.5,NaN,12,4,inf,1234.5,0.1\n"
        );
    }

    #[test]
    fn csv_values_are_the_shortest_text_that_reads_back_exactly() {
        for v in [
            0.5,
            -0.1,
            1.0 / 3.0,
            1e-7,
            2.5e-300,
            123456789.0,
            1.7976931348623157e308,
            f64::MIN_POSITIVE,
            5e-324,
            -0.0,
            0.1 + 0.2,
        ] {
            let t = csv_value(v);
            assert_eq!(t.parse::<f64>().unwrap().to_bits(), v.to_bits(), "{v}: {t}");
            assert!(t.len() <= format!("{v:e}").len(), "{t}");
        }
        assert_eq!(csv_value(0.5), "0.5");
        assert_eq!(csv_value(1e-7), "1e-7");
        assert_eq!(csv_value(f64::NEG_INFINITY), "-inf");
        assert_eq!(csv_value(f64::NAN), "NaN");
    }
}
