//! The executor's records in SQLite (`slurm_tasks`, and `jobs` for what
//! waits and who held what), one statement per operation from `sql/`.

use sqlx::SqlitePool;

/// Tasks not yet seen ended: (Slurm job id, last state), oldest first.
pub async fn live(db: &SqlitePool) -> Result<Vec<(String, String)>, sqlx::Error> {
    sqlx::query_as(include_str!("sql/live_tasks.sql"))
        .fetch_all(db)
        .await
}

pub async fn insert(db: &SqlitePool, id: &str) -> Result<(), sqlx::Error> {
    sqlx::query(include_str!("sql/insert_task.sql"))
        .bind(id.to_string())
        .execute(db)
        .await
        .map(drop)
}

pub async fn set_state(db: &SqlitePool, id: &str, state: &str) -> Result<(), sqlx::Error> {
    sqlx::query(include_str!("sql/task_state.sql"))
        .bind(id.to_string())
        .bind(state.to_string())
        .execute(db)
        .await
        .map(drop)
}

pub async fn ended(db: &SqlitePool, id: &str) -> Result<(), sqlx::Error> {
    sqlx::query(include_str!("sql/task_ended.sql"))
        .bind(id.to_string())
        .execute(db)
        .await
        .map(drop)
}

pub async fn cancelled(db: &SqlitePool, id: &str) -> Result<(), sqlx::Error> {
    sqlx::query(include_str!("sql/task_cancelled.sql"))
        .bind(id.to_string())
        .execute(db)
        .await
        .map(drop)
}

/// Live tasks whose latest job was cancelled and that claimed none since.
pub async fn left_by_cancel(db: &SqlitePool) -> Result<Vec<String>, sqlx::Error> {
    sqlx::query_scalar(include_str!("sql/tasks_left_by_cancel.sql"))
        .fetch_all(db)
        .await
}

pub async fn queued_jobs(db: &SqlitePool) -> Result<usize, sqlx::Error> {
    let n: i64 = sqlx::query_scalar(include_str!("sql/queued_jobs.sql"))
        .fetch_one(db)
        .await?;
    Ok(n.max(0) as usize)
}
