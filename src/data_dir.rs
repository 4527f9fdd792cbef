//! Opening a data directory: the one start-up sequence of every process
//! that runs jobs on it (`spp serve`, `spp discrepancy`, `spp synth`, the
//! tests). In order: `results/` and `tmp/` created; `spp.lock` taken (one
//! process per directory, since the start-up reap below takes every
//! running job of another local process for an orphan); result files a
//! killed process left half-written (`*.partial`) removed; the database
//! opened in WAL mode with `migrations/` applied; the running jobs of
//! earlier processes reaped (requeued, or failed after their third
//! attempt).

use crate::config::Settings;
use crate::queue::SqliteQueue;
use anyhow::Context;
use sqlx::sqlite::{SqliteConnectOptions, SqliteJournalMode, SqlitePoolOptions, SqliteSynchronous};
use sqlx::SqlitePool;
use std::fs::File;
use std::path::Path;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

/// Connections to the database: the API's reads and the pool's writes
/// share them; SQLite serializes the writes anyway.
const MAX_CONNECTIONS: u32 = 8;
/// How long a statement waits for another connection's write lock before
/// it fails: far above any single write, so only a stuck process trips it.
const BUSY_TIMEOUT: Duration = Duration::from_secs(10);

/// An open, locked data directory.
pub struct DataDir {
    /// The database (WAL, migrated).
    pub db: SqlitePool,
    /// This process's worker name, `local:<pid>:<start ms>`: the lease
    /// holder of the jobs its pool runs, and what the next process's
    /// start-up reap recognizes as another process's.
    pub worker: String,
    _lock: File,
}

impl DataDir {
    /// Opens (creating) `settings.data_dir`; fails if another process holds
    /// it.
    pub async fn open(settings: &Settings) -> anyhow::Result<DataDir> {
        for dir in [settings.results_dir(), settings.tmp_dir()] {
            std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        }
        let lock = lock(&settings.data_dir)?;
        let removed = remove_partials(&settings.results_dir())?;
        if removed > 0 {
            tracing::info!(
                removed,
                "removed partial result files of an earlier process"
            );
        }
        let db = open_database(&settings.database_path()).await?;
        let start_ms = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| d.as_millis());
        let worker = format!("local:{}:{start_ms}", std::process::id());
        let queue = SqliteQueue::new(db.clone());
        for r in queue.reap(settings.lease_timeout, true, &worker).await? {
            tracing::warn!(
                job = r.job_id,
                attempts = r.attempts,
                to = r.to.as_str(),
                "orphaned job of an earlier process"
            );
        }
        Ok(DataDir {
            db,
            worker,
            _lock: lock,
        })
    }
}

/// Takes `spp.lock` in `dir` (released when the file is closed, also by a
/// killed process).
fn lock(dir: &Path) -> anyhow::Result<File> {
    let path = dir.join("spp.lock");
    let lock = File::create(&path).with_context(|| format!("creating {}", path.display()))?;
    lock.try_lock().map_err(|_| {
        anyhow::anyhow!(
            "another spp process (`spp serve`, `spp discrepancy` or `spp synth`) is using {} \
             (it holds {}); stop it or pass another --data-dir",
            dir.display(),
            path.display()
        )
    })?;
    Ok(lock)
}

/// Removes result files a killed process left half-written (never served);
/// one that cannot be removed (a read-only directory) is left, with a
/// warning naming it.
fn remove_partials(dir: &Path) -> anyhow::Result<usize> {
    let mut n = 0;
    let entries = std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))?;
    for entry in entries {
        let path = entry
            .with_context(|| format!("reading {}", dir.display()))?
            .path();
        if path.extension().is_some_and(|e| e == "partial") {
            match std::fs::remove_file(&path) {
                Ok(()) => n += 1,
                Err(e) => tracing::warn!(
                    path = %path.display(),
                    "cannot remove a partial result file of an earlier process: {e}"
                ),
            }
        }
    }
    Ok(n)
}

/// Opens (creating) the database in WAL mode and applies `migrations/`.
async fn open_database(path: &Path) -> anyhow::Result<SqlitePool> {
    let options = SqliteConnectOptions::new()
        .filename(path)
        .create_if_missing(true)
        .journal_mode(SqliteJournalMode::Wal)
        .synchronous(SqliteSynchronous::Normal)
        .foreign_keys(true)
        .busy_timeout(BUSY_TIMEOUT);
    let db = SqlitePoolOptions::new()
        .max_connections(MAX_CONNECTIONS)
        .connect_with(options)
        .await
        .with_context(|| format!("opening {}", path.display()))?;
    sqlx::migrate!()
        .run(&db)
        .await
        .context("applying migrations")?;
    Ok(db)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(dir: &Path) -> Settings {
        Settings {
            data_dir: dir.to_path_buf(),
            ..Settings::default()
        }
    }

    #[tokio::test]
    async fn a_second_opener_is_refused_and_partials_are_removed() {
        let dir = tempfile::tempdir().unwrap();
        let s = settings(dir.path());
        let first = DataDir::open(&s).await.unwrap();
        let err = DataDir::open(&s)
            .await
            .err()
            .expect("the directory is locked");
        assert!(err.to_string().contains("another spp process"), "{err}");
        first.db.close().await;
        drop(first);
        let partial = s.results_dir().join("7.h5.partial");
        let finished = s.results_dir().join("8.h5");
        std::fs::write(&partial, b"half").unwrap();
        std::fs::write(&finished, b"whole").unwrap();
        let again = DataDir::open(&s).await.unwrap();
        assert!(
            !partial.exists(),
            "a partial result file survived the start"
        );
        assert!(finished.exists());
        assert!(again
            .worker
            .starts_with(&format!("local:{}:", std::process::id())));
    }
}
