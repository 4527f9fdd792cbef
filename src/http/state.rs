//! What every handler gets: the database, the settings, the pool's and
//! the workflow runner's handles, the heavy-download permits.

use super::limits;
use crate::config::Settings;
use crate::discrepancy::runner::WorkflowHandle;
use crate::worker::PoolHandle;
use sqlx::SqlitePool;
use std::sync::Arc;

/// What every handler gets.
#[derive(Clone)]
pub struct AppState {
    pub db: SqlitePool,
    pub settings: Arc<Settings>,
    pub pool: Arc<PoolHandle>,
    /// Wakes the discrepancy workflow runner.
    pub workflows: Arc<WorkflowHandle>,
    /// Permits of downloads built on request.
    pub heavy: limits::HeavyDownloads,
    /// Requests answered, for `/metrics`.
    pub http_metrics: super::telemetry::HttpMetrics,
}

impl AppState {
    pub fn new(db: SqlitePool, settings: Settings, pool: Arc<PoolHandle>) -> Self {
        AppState {
            db,
            heavy: limits::HeavyDownloads::new(settings.limits.heavy_downloads),
            settings: Arc::new(settings),
            pool,
            workflows: Default::default(),
            http_metrics: Default::default(),
        }
    }
}
