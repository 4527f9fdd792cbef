//! `GET /metrics`: OpenMetrics text through `prometheus-client`, the
//! Prometheus project's Rust client.
//!
//! Job counters, the solve-time histogram, queue depth and the jobs per
//! state are read from the database at each scrape, so they survive a
//! restart and count the work of every worker, local or on a cluster (a
//! job never leaves a finished state and no job is deleted, so the counts
//! of finished jobs only grow: counters in Prometheus's sense). HTTP
//! requests are counted in this process by route template, method and
//! status (`telemetry`); the pool's slots come from this process too.

use super::{ApiError, AppState};
use crate::queue::state::JobState;
use crate::queue::store;
use axum::extract::State;
use axum::response::IntoResponse;
use prometheus_client::collector::Collector;
use prometheus_client::encoding::{DescriptorEncoder, EncodeMetric};
use prometheus_client::metrics::counter::ConstCounter;
use prometheus_client::metrics::gauge::ConstGauge;
use prometheus_client::metrics::info::Info;
use prometheus_client::metrics::MetricType;
use prometheus_client::registry::Registry;

/// Upper bounds (s) of the solve-time histogram's buckets: from a coarse
/// test job (a few seconds) to the paper's finest mesh (tens of minutes).
pub const SOLVE_SECONDS_BUCKETS: [f64; 10] = [
    1.0, 3.0, 10.0, 30.0, 60.0, 120.0, 300.0, 600.0, 1800.0, 3600.0,
];

/// What one scrape reads from the database and the pool.
#[derive(Debug)]
struct Snapshot {
    counts: Vec<(JobState, i64)>,
    reused: i64,
    /// Solve times (s) of the jobs solved here (reused results excluded).
    solve_seconds: Vec<f64>,
    slots: i64,
    busy: i64,
}

impl Snapshot {
    fn count(&self, s: JobState) -> i64 {
        self.counts
            .iter()
            .find(|(st, _)| *st == s)
            .map_or(0, |(_, n)| *n)
    }

    fn gauge(enc: &mut DescriptorEncoder, name: &str, help: &str, v: i64) -> std::fmt::Result {
        let g = ConstGauge::new(v);
        g.encode(enc.encode_descriptor(name, help, None, g.metric_type())?)
    }

    fn finished(&self, enc: &mut DescriptorEncoder) -> std::fmt::Result {
        let mut e = enc.encode_descriptor(
            "spp_jobs_finished",
            "Jobs finished, by outcome: solved, reused (a twin's result), failed, cancelled.",
            None,
            MetricType::Counter,
        )?;
        let solved = self.count(JobState::Succeeded) - self.reused;
        for (outcome, n) in [
            ("solved", solved),
            ("reused", self.reused),
            ("failed", self.count(JobState::Failed)),
            ("cancelled", self.count(JobState::Cancelled)),
        ] {
            let c = ConstCounter::new(u64::try_from(n).unwrap_or(0));
            c.encode(e.encode_family(&[("outcome", outcome)])?)?;
        }
        Ok(())
    }

    fn solve_histogram(&self, enc: &mut DescriptorEncoder) -> std::fmt::Result {
        let mut per_bucket = vec![0u64; SOLVE_SECONDS_BUCKETS.len() + 1];
        for &s in &self.solve_seconds {
            let b = SOLVE_SECONDS_BUCKETS.partition_point(|&ub| ub < s);
            per_bucket[b] += 1;
        }
        let buckets: Vec<(f64, u64)> = SOLVE_SECONDS_BUCKETS
            .iter()
            .copied()
            .chain([f64::INFINITY])
            .zip(per_bucket)
            .collect();
        let mut e = enc.encode_descriptor(
            "spp_solve_seconds",
            "Wall time of the solves of finished jobs (reused results excluded).",
            None,
            MetricType::Histogram,
        )?;
        e.encode_histogram::<prometheus_client::encoding::NoLabelSet>(
            self.solve_seconds.iter().sum(),
            self.solve_seconds.len() as u64,
            &buckets,
            None,
        )
    }
}

impl Collector for Snapshot {
    fn encode(&self, mut enc: DescriptorEncoder) -> std::fmt::Result {
        Self::gauge(
            &mut enc,
            "spp_queue_depth",
            "Jobs queued, waiting for a worker.",
            self.count(JobState::Queued),
        )?;
        let mut e = enc.encode_descriptor("spp_jobs", "Jobs by state.", None, MetricType::Gauge)?;
        for (s, n) in &self.counts {
            ConstGauge::new(*n).encode(e.encode_family(&[("state", s.as_str())])?)?;
        }
        self.finished(&mut enc)?;
        self.solve_histogram(&mut enc)?;
        Self::gauge(
            &mut enc,
            "spp_worker_slots",
            "Jobs the local pool runs at once (--cores).",
            self.slots,
        )?;
        Self::gauge(
            &mut enc,
            "spp_worker_busy",
            "Local pool slots running a job now.",
            self.busy,
        )
    }
}

/// OpenMetrics text: `spp_jobs_finished_total{outcome}` (solved, reused,
/// failed, cancelled), `spp_solve_seconds` (histogram), `spp_queue_depth`,
/// `spp_jobs{state}`, `spp_worker_slots`, `spp_worker_busy`,
/// `spp_http_requests_total{method,route,status}`,
/// `spp_build_info{version,git_commit}`.
#[utoipa::path(
    get,
    path = "/metrics",
    operation_id = "get_metrics",
    tag = "service",
    responses((status = 200, description = "The metrics", body = String, content_type = "application/openmetrics-text"))
)]
pub async fn metrics(State(state): State<AppState>) -> Result<impl IntoResponse, ApiError> {
    let snapshot = Snapshot {
        counts: store::state_counts(&state.db, None).await?,
        reused: store::reused_count(&state.db).await?,
        solve_seconds: store::solve_seconds(&state.db).await?,
        slots: i64::try_from(state.settings.cores).unwrap_or(i64::MAX),
        busy: i64::try_from(state.pool.busy()).unwrap_or(i64::MAX),
    };
    let mut registry = Registry::default();
    registry.register(
        "spp_build",
        "The running build.",
        Info::new([
            ("version", env!("CARGO_PKG_VERSION")),
            ("git_commit", env!("SPP_GIT_COMMIT")),
        ]),
    );
    registry.register(
        "spp_http_requests",
        "HTTP requests answered, by method, route template and status.",
        state.http_metrics.requests(),
    );
    registry.register_collector(Box::new(snapshot));
    let mut out = String::new();
    prometheus_client::encoding::text::encode(&mut out, &registry).map_err(ApiError::internal)?;
    Ok((
        [(
            "content-type",
            "application/openmetrics-text; version=1.0.0; charset=utf-8",
        )],
        out,
    ))
}
