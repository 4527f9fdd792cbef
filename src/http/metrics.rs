//! `GET /metrics`: Prometheus text format 0.0.4. Job counts and solve
//! totals come from the database (so they survive restarts); the pool's
//! slots and busy slots from this process.

use super::{ApiError, AppState};
use crate::queue::state::JobState;
use crate::queue::store;
use crate::text;
use axum::extract::State;
use axum::response::IntoResponse;
use std::fmt::Write;

pub async fn metrics(State(state): State<AppState>) -> Result<impl IntoResponse, ApiError> {
    let counts = store::state_counts(&state.db, None).await?;
    let (solves, solve_seconds) = store::solve_totals(&state.db).await?;
    let count = |s: JobState| {
        counts
            .iter()
            .find(|(st, _)| *st == s)
            .map_or(0, |(_, n)| *n)
    };
    let out = text::build(|out| {
        let mut gauge = |name: &str, help: &str, value: String| {
            writeln!(
                out,
                "# HELP {name} {help}\n# TYPE {name} gauge\n{name} {value}"
            )
        };
        gauge(
            "spp_queue_depth",
            "Jobs queued, waiting for a worker.",
            count(JobState::Queued).to_string(),
        )?;
        gauge(
            "spp_jobs_running",
            "Jobs running now.",
            count(JobState::Running).to_string(),
        )?;
        gauge(
            "spp_jobs_succeeded",
            "Jobs that succeeded (reused results included).",
            count(JobState::Succeeded).to_string(),
        )?;
        gauge(
            "spp_jobs_failed",
            "Jobs that failed.",
            count(JobState::Failed).to_string(),
        )?;
        gauge(
            "spp_jobs_cancelled",
            "Jobs that were cancelled.",
            count(JobState::Cancelled).to_string(),
        )?;
        gauge(
            "spp_worker_slots",
            "Jobs the local pool runs at once (--cores).",
            state.settings.cores.to_string(),
        )?;
        gauge(
            "spp_worker_busy",
            "Local pool slots running a job now.",
            state.pool.busy().to_string(),
        )?;
        writeln!(
            out,
            "# HELP spp_solve_seconds Wall time of finished solves (reused results excluded).\n\
             # TYPE spp_solve_seconds summary\n\
             spp_solve_seconds_sum {solve_seconds}\n\
             spp_solve_seconds_count {solves}"
        )?;
        writeln!(out, "# HELP spp_jobs Jobs by state.\n# TYPE spp_jobs gauge")?;
        for (s, n) in &counts {
            writeln!(out, "spp_jobs{{state=\"{}\"}} {n}", s.as_str())?;
        }
        Ok(())
    });
    Ok((
        [("content-type", "text/plain; version=0.0.4; charset=utf-8")],
        out,
    ))
}
