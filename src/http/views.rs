//! The JSON shapes of jobs and sweeps, and the sweep's progress and
//! estimate of the time left (pure functions of the job rows).

use crate::params::JobParams;
use crate::queue::state::JobState;
use crate::queue::store::{JobRow, SweepRow};
use crate::results::timestamp::rfc3339_utc;
use serde::Serialize;
use serde_json::Value;
use std::collections::BTreeMap;
use std::time::{Duration, SystemTime, UNIX_EPOCH};
use utoipa::ToSchema;

pub fn now_secs() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

pub fn time(t: Option<f64>) -> Option<String> {
    t.map(|t| rfc3339_utc(UNIX_EPOCH + Duration::from_secs_f64(t.max(0.0))))
}

/// Fraction of its driver travel a job has done (1 when succeeded).
pub fn fraction(j: &JobRow) -> f64 {
    match j.state() {
        JobState::Succeeded => 1.0,
        _ if j.u_max > 0.0 => (j.u / j.u_max).clamp(0.0, 1.0),
        _ => 0.0,
    }
}

/// `x` to 4 decimals, for fractions shown to people: the sum of a sweep's
/// fractions over its job count prints as 0.48, not 0.4800000000000001.
fn shown(x: f64) -> f64 {
    (x * 1e4).round() / 1e4
}

/// How far a job has come.
#[derive(Serialize, ToSchema)]
pub struct ProgressView {
    /// Converged increments.
    pub increment: i64,
    /// Driver displacement reached (mm).
    pub u: f64,
    /// Driver travel of the job (mm).
    pub u_max: f64,
    /// u / u_max (1 once succeeded), to 4 decimals.
    pub fraction: f64,
}

/// When the job was submitted, started and finished (RFC 3339, UTC), and
/// its durations.
#[derive(Serialize, ToSchema)]
pub struct Timings {
    pub created_at: Option<String>,
    pub started_at: Option<String>,
    pub finished_at: Option<String>,
    pub last_heartbeat_at: Option<String>,
    /// Seconds between submission and start (or now, while queued).
    pub queued_seconds: Option<f64>,
    /// Seconds of the solve so far (running) or in total (finished).
    pub elapsed_seconds: Option<f64>,
    pub solve_seconds: Option<f64>,
}

/// A job: state, parameters, progress, timings, attempts, error.
#[derive(Serialize, ToSchema)]
#[schema(as = Job)]
pub struct JobView {
    pub id: i64,
    pub sweep_id: i64,
    /// Index of the job in its sweep (0-based).
    pub position: i64,
    pub state: JobState,
    /// Every parameter of the job, defaults filled in.
    #[schema(value_type = JobParams)]
    pub params: Value,
    /// Hash of the parameters and the solver version: jobs with equal
    /// hashes share one result.
    pub content_hash: String,
    pub progress: ProgressView,
    /// Starts so far (a job is tried at most 3 times).
    pub attempts: i64,
    /// Why the job failed.
    pub error: Option<String>,
    /// The kind of `error`, machine-readable: the solver's kind of failure
    /// (`diverged`, `stagnated`, ...) or what else ended the job.
    pub error_code: Option<String>,
    pub timings: Timings,
    /// The job whose solve this one reuses (same content hash).
    pub reused_from: Option<i64>,
    /// Who holds (or last held) the job: `local:...` for the server's own
    /// pool, else the remote worker's name.
    pub worker: Option<String>,
    /// The Slurm job id of the task that holds (or last held) the job.
    pub slurm_job_id: Option<String>,
    /// `self`, `sweep` and, once succeeded, `result`, `vtkhdf`, `history`,
    /// `plot`: paths of this API.
    #[schema(value_type = BTreeMap<String, String>)]
    pub links: BTreeMap<&'static str, String>,
}

pub fn job_view(j: &JobRow, now: f64) -> JobView {
    let state = j.state();
    let end = j.finished_at.unwrap_or(now);
    let mut links = BTreeMap::new();
    links.insert("self", format!("/v1/jobs/{}", j.id));
    links.insert("sweep", format!("/v1/sweeps/{}", j.sweep_id));
    if state == JobState::Succeeded {
        links.insert("result", format!("/v1/jobs/{}/result.h5", j.id));
        links.insert("vtkhdf", format!("/v1/jobs/{}/result.vtkhdf", j.id));
        links.insert("history", format!("/v1/jobs/{}/history.csv", j.id));
        links.insert("plot", format!("/v1/jobs/{}/plot.svg", j.id));
    }
    JobView {
        id: j.id,
        sweep_id: j.sweep_id,
        position: j.position,
        state,
        params: serde_json::from_str(&j.params).unwrap_or(Value::Null),
        content_hash: j.content_hash.clone(),
        progress: ProgressView {
            increment: j.increment,
            u: j.u,
            u_max: j.u_max,
            fraction: shown(fraction(j)),
        },
        attempts: j.attempts,
        error: j.error.clone(),
        error_code: j.error_code.clone(),
        timings: Timings {
            created_at: time(Some(j.created_at)),
            started_at: time(j.started_at),
            finished_at: time(j.finished_at),
            last_heartbeat_at: time(j.heartbeat_at),
            queued_seconds: match (state, j.started_at) {
                (JobState::Queued, _) => Some(now - j.created_at),
                (_, Some(s)) => Some(s - j.created_at),
                _ => None,
            },
            elapsed_seconds: j.started_at.map(|s| end - s),
            solve_seconds: j.solve_seconds,
        },
        reused_from: j.reused_from,
        worker: j.worker.clone(),
        slurm_job_id: j.slurm_job_id.clone(),
        links,
    }
}

/// Seconds left for the sweep's unfinished jobs on `cores` slots: running
/// jobs extrapolated from their progress (time so far over fraction
/// done), queued jobs at the mean solve time of the sweep's finished (or
/// projected running) jobs. `None` when there is no basis yet, or when
/// jobs wait and no core works.
pub fn eta_seconds(jobs: &[JobRow], now: f64, cores: usize) -> Option<f64> {
    let mut remaining = 0.0;
    let mut durations = Vec::new();
    let mut queued = 0usize;
    for j in jobs {
        match j.state() {
            JobState::Queued => queued += 1,
            JobState::Running => {
                let f = fraction(j);
                let elapsed = now - j.started_at.unwrap_or(now);
                if f > 0.01 {
                    remaining += elapsed * (1.0 - f) / f;
                    durations.push(elapsed / f);
                } else {
                    return None;
                }
            }
            JobState::Succeeded if j.reused_from.is_none() => {
                durations.extend(j.solve_seconds);
            }
            _ => {}
        }
    }
    if queued == 0 {
        return Some(remaining / cores.max(1) as f64);
    }
    if cores == 0 || durations.is_empty() {
        return None;
    }
    let mean = durations.iter().sum::<f64>() / durations.len() as f64;
    Some((remaining + queued as f64 * mean) / cores as f64)
}

/// A job as its sweep lists it.
#[derive(Serialize, ToSchema)]
pub struct JobBrief {
    pub id: i64,
    pub state: JobState,
    pub fraction: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub slurm_job_id: Option<String>,
}

/// A sweep: counts per state, progress, estimated seconds left, its jobs.
#[derive(Serialize, ToSchema)]
#[schema(as = Sweep)]
pub struct SweepView {
    pub id: i64,
    pub name: String,
    pub created_at: Option<String>,
    pub cancelled_at: Option<String>,
    /// Number of jobs.
    pub count: usize,
    /// Jobs per state, every state listed.
    #[schema(value_type = BTreeMap<String, usize>)]
    pub counts: BTreeMap<&'static str, usize>,
    /// Mean fraction done over the sweep's jobs (finished ones count 1).
    pub progress: f64,
    /// Seconds until every job has finished, estimated from the running
    /// jobs' progress and the finished jobs' solve times; null without a
    /// basis yet.
    pub eta_seconds: Option<f64>,
    /// Every job has finished (succeeded, failed or cancelled).
    pub done: bool,
    /// Slurm job ids of the tasks running the sweep's jobs now.
    pub slurm_job_ids: Vec<String>,
    /// The jobs in sweep order; left out of the sweep listing, whose
    /// entries give the counts only (`GET /v1/sweeps/{id}` has them).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub jobs: Option<Vec<JobBrief>>,
}

pub fn sweep_view(s: &SweepRow, jobs: &[JobRow], now: f64, cores: usize) -> SweepView {
    let mut counts: BTreeMap<&'static str, usize> =
        JobState::ALL.iter().map(|st| (st.as_str(), 0)).collect();
    let mut done = 0.0;
    for j in jobs {
        *counts.entry(j.state().as_str()).or_default() += 1;
        done += if j.state().is_terminal() {
            1.0
        } else {
            fraction(j)
        };
    }
    SweepView {
        id: s.id,
        name: s.name.clone(),
        created_at: time(Some(s.created_at)),
        cancelled_at: time(s.cancelled_at),
        count: jobs.len(),
        counts,
        progress: if jobs.is_empty() {
            1.0
        } else {
            shown(done / jobs.len() as f64)
        },
        eta_seconds: eta_seconds(jobs, now, cores),
        done: jobs.iter().all(|j| j.state().is_terminal()),
        slurm_job_ids: jobs
            .iter()
            .filter(|j| j.state() == JobState::Running)
            .filter_map(|j| j.slurm_job_id.clone())
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect(),
        jobs: Some(
            jobs.iter()
                .map(|j| JobBrief {
                    id: j.id,
                    state: j.state(),
                    fraction: shown(fraction(j)),
                    slurm_job_id: j.slurm_job_id.clone(),
                })
                .collect(),
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(state: &str, u: f64, started: Option<f64>, solve: Option<f64>) -> JobRow {
        JobRow {
            id: 1,
            sweep_id: 1,
            position: 0,
            params: "{}".into(),
            content_hash: String::new(),
            state: state.into(),
            attempts: 1,
            worker: None,
            heartbeat_at: None,
            increment: 0,
            u,
            u_max: 1.0,
            created_at: 0.0,
            started_at: started,
            finished_at: None,
            solve_seconds: solve,
            error: None,
            error_code: None,
            result_file: None,
            reused_from: None,
            slurm_job_id: None,
        }
    }

    #[test]
    fn progress_is_shown_to_four_decimals() {
        // 2 + 0.1 + 0.2 + 0.1 = 2.4000000000000004 in binary.
        let jobs = [
            row("succeeded", 1.0, Some(0.0), Some(20.0)),
            row("succeeded", 1.0, Some(0.0), Some(20.0)),
            row("running", 0.1, Some(90.0), None),
            row("running", 0.2, Some(90.0), None),
            row("running", 0.123456, Some(90.0), None),
        ];
        let sweep = SweepRow {
            id: 1,
            name: "t".into(),
            created_at: 0.0,
            cancelled_at: None,
        };
        let v = serde_json::to_value(sweep_view(&sweep, &jobs[..4], 100.0, 2)).unwrap();
        assert_eq!(v["progress"].to_string(), "0.575", "{v}");
        let v = serde_json::to_value(sweep_view(&sweep, &jobs[..3], 100.0, 2)).unwrap();
        assert_eq!(v["progress"].to_string(), "0.7", "{v}");
        assert_eq!(v["jobs"][2]["fraction"].to_string(), "0.1", "{v}");
        let v = serde_json::to_value(job_view(&jobs[4], 100.0)).unwrap();
        assert_eq!(v["progress"]["fraction"].to_string(), "0.1235", "{v}");
    }

    #[test]
    fn a_failed_job_shows_its_error_and_code() {
        let mut failed = row("failed", 0.4, Some(0.0), None);
        failed.error = Some("no convergence ...: stagnated after 5 iterations".into());
        failed.error_code = Some("stagnated".into());
        let v = serde_json::to_value(job_view(&failed, 100.0)).unwrap();
        assert_eq!(v["error_code"], "stagnated", "{v}");
        let v = serde_json::to_value(job_view(&row("queued", 0.0, None, None), 100.0)).unwrap();
        assert!(v["error_code"].is_null(), "{v}");
    }

    #[test]
    fn eta_extrapolates_running_jobs_and_prices_queued_ones() {
        // Running: 10 s for a quarter, 30 s left, 40 s projected in total.
        // Finished: 20 s. Mean 30 s; two queued: (30 + 60) / 2 cores = 45.
        let jobs = [
            row("running", 0.25, Some(90.0), None),
            row("succeeded", 1.0, Some(0.0), Some(20.0)),
            row("queued", 0.0, None, None),
            row("queued", 0.0, None, None),
        ];
        let eta = eta_seconds(&jobs, 100.0, 2).unwrap();
        assert!((eta - 45.0).abs() < 1e-9, "{eta}");
        assert_eq!(eta_seconds(&jobs, 100.0, 0), None);
        assert_eq!(eta_seconds(&jobs[2..], 100.0, 2), None);
        assert_eq!(eta_seconds(&jobs[1..2], 100.0, 2), Some(0.0));
    }
}
