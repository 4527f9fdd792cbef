//! The queue operations of remote workers beyond [`JobQueue`]: completing
//! a job with a file received over the network, and recording which Slurm
//! task holds a job.
//!
//! [`JobQueue`]: super::JobQueue

use super::sqlite::{complete_query, held};
use super::{Completion, Lease, LeaseStatus, QueueError, SqliteQueue};
use std::path::Path;

impl SqliteQueue {
    /// Completes the job of `lease` with its uploaded result: under the
    /// database's write lock (so no cancellation or reaping can come
    /// between the check and the update), checks that the lease still
    /// holds, renames `partial` to `final_path` and marks the job
    /// succeeded. A lost lease renames nothing: the caller removes
    /// `partial`. As with the local pool, the job succeeds only after the
    /// rename, so a download never finds a job succeeded without its file.
    pub async fn complete_with_file(
        &self,
        lease: &Lease,
        completion: Completion,
        partial: &Path,
        final_path: &Path,
    ) -> Result<LeaseStatus, QueueError> {
        let mut tx = self.pool().begin_with("BEGIN IMMEDIATE").await?;
        let holder: Option<i64> = sqlx::query_scalar(include_str!("sql/lease_held.sql"))
            .bind(lease.job_id)
            .bind(lease.worker.clone())
            .bind(lease.attempt)
            .fetch_optional(&mut *tx)
            .await?;
        if holder.is_none() {
            return Ok(LeaseStatus::Lost);
        }
        std::fs::rename(partial, final_path).map_err(|source| QueueError::File {
            path: final_path.to_path_buf(),
            source,
        })?;
        let r = complete_query(lease, completion).execute(&mut *tx).await?;
        tx.commit().await?;
        Ok(held(r))
    }

    /// Records the Slurm job id of the task that holds `lease` (`None`:
    /// the worker runs outside Slurm) and returns the job's parameters as
    /// stored (`None`: the lease is gone).
    pub async fn record_claim(
        &self,
        lease: &Lease,
        slurm_job_id: Option<&str>,
    ) -> Result<Option<String>, QueueError> {
        Ok(sqlx::query_scalar(include_str!("sql/record_slurm_job.sql"))
            .bind(lease.job_id)
            .bind(lease.worker.clone())
            .bind(lease.attempt)
            .bind(slurm_job_id.map(str::to_string))
            .fetch_optional(self.pool())
            .await?)
    }
}
