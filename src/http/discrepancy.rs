//! `POST /v1/discrepancy`: the discrepancy workflow as a job. The body
//! carries the measured files (the server cannot read the client's
//! folder): `{"files": [{"name", "text"}], "mesh_size"?, "substrate_element"?,
//! "final_mesh_size"?, "final_substrate_element"?}`. Every file is parsed
//! before anything runs (422 `invalid_measured_file` names the file and
//! line). The workflow runs on a blocking thread and submits its
//! simulations as sweeps to this server's own queue, which its pool runs.
//!
//! `GET /v1/discrepancy/{id}`: state (`running`, `succeeded`, `failed`),
//! progress (fraction and stage), the verdict and gaps when done, the error
//! when failed; `GET /v1/discrepancy/{id}/report.json` and `/report.md`:
//! 409 until done. Workflow jobs live in memory (their simulations are
//! durable sweeps): a restarted server forgets them, and a workflow posted
//! again reuses every finished simulation by content hash.

use super::{parse_id, ApiError, AppState};
use crate::discrepancy::{observe, report, run as run_workflow, Settings};
use crate::measured::MeasuredRun;
use crate::queue_model::QueueModel;
use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::{Path, State};
use axum::http::StatusCode;
use axum::response::IntoResponse;
use axum::Json;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};

/// A posted measured file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileBody {
    pub name: String,
    pub text: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscrepancyBody {
    pub files: Vec<FileBody>,
    pub mesh_size: Option<f64>,
    pub substrate_element: Option<f64>,
    pub final_mesh_size: Option<f64>,
    pub final_substrate_element: Option<f64>,
}

/// One workflow job's state.
#[derive(Clone, Debug, Default, Serialize)]
pub struct WorkflowView {
    pub id: i64,
    pub state: &'static str,
    pub progress: f64,
    pub stage: String,
    pub verdict: Option<String>,
    pub gap_before: Option<f64>,
    pub gap_after: Option<f64>,
    pub error: Option<String>,
    #[serde(skip)]
    pub report_json: Option<String>,
    #[serde(skip)]
    pub report_md: Option<String>,
}

/// The server's workflow jobs (in memory).
#[derive(Debug, Default)]
pub struct Workflows {
    jobs: Mutex<BTreeMap<i64, WorkflowView>>,
}

impl Workflows {
    fn update(&self, id: i64, f: impl FnOnce(&mut WorkflowView)) {
        if let Some(v) = self.jobs.lock().expect("workflow registry").get_mut(&id) {
            f(v);
        }
    }

    fn get(&self, id: i64) -> Option<WorkflowView> {
        self.jobs
            .lock()
            .expect("workflow registry")
            .get(&id)
            .cloned()
    }
}

fn mesh(value: Option<f64>, default: f64, field: &str, lo: f64, hi: f64) -> Result<f64, ApiError> {
    let v = value.unwrap_or(default);
    if v.is_finite() && v >= lo && v <= hi {
        Ok(v)
    } else {
        Err(ApiError::unprocessable(
            "invalid_params",
            format!("{field} = {v} is outside the allowed range [{lo}, {hi}] mm"),
        )
        .with_field(field))
    }
}

pub async fn create(
    State(state): State<AppState>,
    body: Result<Bytes, BytesRejection>,
) -> Result<impl IntoResponse, ApiError> {
    let limit = state.settings.max_body_bytes;
    let body = body.map_err(|r| ApiError::body_rejection(r, limit))?;
    let body: DiscrepancyBody = serde_json::from_slice(&body).map_err(|e| {
        ApiError::unprocessable(
            "invalid_body",
            format!("the discrepancy request is not valid: {e}"),
        )
    })?;
    if body.files.is_empty() {
        return Err(ApiError::unprocessable(
            "no_measured_files",
            "`files` is empty: post at least one measured file",
        )
        .with_field("files"));
    }
    let mut obs = Vec::new();
    for f in &body.files {
        let bad = |e: String| {
            ApiError::unprocessable("invalid_measured_file", e)
                .with_field(format!("files[{}]", f.name))
        };
        let run = MeasuredRun::parse(&f.name, &f.text).map_err(|e| bad(e.to_string()))?;
        obs.push(observe(&run, 0.2, 0.6).map_err(|e| bad(e.to_string()))?);
    }
    let cal = (
        mesh(body.mesh_size, 0.75, "mesh_size", 0.1, 1.0)?,
        mesh(body.substrate_element, 2.0, "substrate_element", 0.1, 3.0)?,
    );
    let fin = (
        mesh(body.final_mesh_size, cal.0, "final_mesh_size", 0.1, 1.0)?,
        mesh(
            body.final_substrate_element,
            cal.1,
            "final_substrate_element",
            0.1,
            3.0,
        )?,
    );
    let registry = state.workflows.clone();
    let id = {
        let mut jobs = registry.jobs.lock().expect("workflow registry");
        let id = jobs.keys().next_back().map_or(1, |k| k + 1);
        jobs.insert(
            id,
            WorkflowView {
                id,
                state: "running",
                stage: "queued".into(),
                ..WorkflowView::default()
            },
        );
        id
    };
    let dir = state
        .settings
        .data_dir
        .join("discrepancy")
        .join(id.to_string());
    let runtime = tokio::runtime::Handle::current();
    let (db, results) = (state.db.clone(), state.settings.results_dir());
    let wake = state.pool.clone();
    let view = registry.get(id).expect("just inserted");
    tokio::task::spawn_blocking(move || {
        let make = |m: (f64, f64), name: &str| {
            let mut q = QueueModel::new(db.clone(), results.clone(), runtime.clone(), m, name);
            q.wake = Some(wake.clone());
            q
        };
        let mut calibration = make(cal, &format!("discrepancy-{id}"));
        let mut confirmation = make(fin, &format!("discrepancy-{id}-confirm"));
        let progress = registry.clone();
        calibration.progress = Some(Box::new(move |f, stage| {
            progress.update(id, |v| {
                v.progress = f;
                v.stage = stage.to_string();
            });
        }));
        let outcome = run_workflow(
            &obs,
            &Settings::default(),
            &mut calibration,
            &mut confirmation,
        )
        .and_then(|r| {
            report::write(&dir, &r)?;
            Ok(r)
        });
        registry.update(id, |v| match outcome {
            Ok(r) => {
                v.state = "succeeded";
                v.progress = 1.0;
                v.verdict = Some(r.verdict.clone());
                v.gap_before = Some(r.gap_before);
                v.gap_after = Some(r.gap_after);
                v.report_json = serde_json::to_string_pretty(&r).ok();
                v.report_md = Some(report::markdown(&r));
            }
            Err(e) => {
                v.state = "failed";
                v.error = Some(format!("{e:#}"));
            }
        });
    });
    Ok((StatusCode::ACCEPTED, Json(view)))
}

fn find(state: &AppState, raw: &str) -> Result<WorkflowView, ApiError> {
    let id = parse_id("discrepancy job", raw)?;
    state.workflows.get(id).ok_or_else(|| {
        ApiError::not_found("not_found", format!("there is no discrepancy job {id}"))
    })
}

pub async fn show(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<WorkflowView>, ApiError> {
    Ok(Json(find(&state, &id)?))
}

fn report_of(v: &WorkflowView, text: &Option<String>) -> Result<String, ApiError> {
    match (v.state, text) {
        ("succeeded", Some(t)) => Ok(t.clone()),
        ("failed", _) => Err(ApiError::conflict(
            "workflow_failed",
            format!(
                "discrepancy job {} failed: {}",
                v.id,
                v.error.as_deref().unwrap_or("")
            ),
        )),
        _ => Err(ApiError::conflict(
            "not_finished",
            format!("discrepancy job {} is still running ({})", v.id, v.stage),
        )),
    }
}

pub async fn report_json(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<impl IntoResponse, ApiError> {
    let v = find(&state, &id)?;
    let text = report_of(&v, &v.report_json)?;
    Ok(([("content-type", "application/json")], text))
}

pub async fn report_md(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<impl IntoResponse, ApiError> {
    let v = find(&state, &id)?;
    let text = report_of(&v, &v.report_md)?;
    Ok(([("content-type", "text/markdown; charset=utf-8")], text))
}

/// Shared registry handle for [`AppState`].
pub type WorkflowRegistry = Arc<Workflows>;
