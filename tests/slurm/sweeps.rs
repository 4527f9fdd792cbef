//! Sweeps through the Slurm executor: six jobs on two worker tasks give
//! the local pool's result files; cancelling a sweep cancels the tasks
//! working on it.

use crate::helpers::{files_in, spawn_app_in, temp_dir};
use crate::{integrity_check, slurm_tasks, Cluster, ONE_AT_A_TIME};
use serde_json::{json, Value};
use spp::results::reader::read_history;
use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

fn six_jobs() -> Value {
    json!({"name": "six", "base": {"mesh_size": 1.0, "u_max": 0.5},
           "grid": {"hc": [2.8, 1.8, 0.8], "lx": [1.0, 0.5]}})
}

/// `/history` of two result files: h5diff finds no difference, and every
/// column is the same bit for bit.
fn assert_same_history(a: &Path, b: &Path) {
    let out = Command::new("h5diff")
        .arg(a)
        .arg(b)
        .args(["/history", "/history"])
        .output()
        .expect("h5diff (hdf5-tools) is installed");
    assert!(
        out.status.success(),
        "h5diff {} {} /history: {}{}",
        a.display(),
        b.display(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let (ha, hb) = (read_history(a).unwrap(), read_history(b).unwrap());
    assert_eq!(ha.columns.len(), hb.columns.len());
    for (ca, cb) in ha.columns.iter().zip(&hb.columns) {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&ca.values), bits(&cb.values), "column {}", ca.name);
    }
}

#[tokio::test]
async fn six_jobs_on_two_slurm_workers_give_the_local_pools_files() {
    let _one = ONE_AT_A_TIME.lock().await;
    let root = temp_dir();
    let Some(cluster) = Cluster::start(root.path(), 2) else {
        return;
    };
    let data = root.path().join("slurm-data");
    let app = cluster
        .serve(
            &data,
            &["--slurm-max-workers", "2", "--slurm-worker-idle", "2"],
        )
        .await;
    let t0 = Instant::now();
    let (sweep, jobs) = app.submit(&six_jobs()).await;
    let mut most_live = 0;
    let mut shown = BTreeSet::new();
    loop {
        most_live = most_live.max(cluster.squeue().len());
        let v = app.get_json(&format!("/v1/sweeps/{sweep}")).await;
        for id in v["slurm_job_ids"].as_array().unwrap() {
            shown.insert(id.as_str().unwrap().to_string());
        }
        if v["done"] == true {
            assert_eq!(v["counts"]["succeeded"], 6, "{v}");
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(300), "{v}");
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
    println!(
        "6 jobs on 2 Slurm workers: {:.1} s",
        t0.elapsed().as_secs_f64()
    );
    assert!(most_live <= 2, "{most_live} tasks at once");
    let submitted: BTreeSet<String> = slurm_tasks(&data).await.into_iter().map(|t| t.0).collect();
    assert!(
        !shown.is_empty() && shown.is_subset(&submitted),
        "{shown:?} {submitted:?}"
    );
    for id in &jobs {
        let job = app.get_json(&format!("/v1/jobs/{id}")).await;
        let task = job["slurm_job_id"]
            .as_str()
            .expect("the job shows its task");
        assert!(submitted.contains(task), "{job}");
        let worker = job["worker"].as_str().unwrap();
        assert!(worker.starts_with(&format!("slurm:{task}:")), "{job}");
        assert_eq!(job["attempts"], 1, "{job}");
    }
    // The tasks end by themselves once the queue is empty.
    cluster
        .wait_squeue(Duration::from_secs(60), |q| q.is_empty())
        .await;

    let local_data = root.path().join("local-data");
    let local = spawn_app_in(&local_data, 2, &[]).await;
    let (local_sweep, local_jobs) = local.submit(&six_jobs()).await;
    local.wait_done(local_sweep, Duration::from_secs(300)).await;
    for (a, b) in jobs.iter().zip(&local_jobs) {
        assert_same_history(
            &data.join(format!("results/{a}.h5")),
            &local_data.join(format!("results/{b}.h5")),
        );
    }
    let start = Instant::now();
    while slurm_tasks(&data).await.iter().any(|t| !t.1) {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "tasks not seen ended"
        );
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
    drop(app);
    assert_eq!(integrity_check(&data).await, "ok");
}

#[tokio::test]
async fn cancelling_a_sweep_cancels_the_slurm_tasks_working_on_it() {
    let _one = ONE_AT_A_TIME.lock().await;
    let root = temp_dir();
    let Some(cluster) = Cluster::start(root.path(), 2) else {
        return;
    };
    let data = root.path().join("data");
    // Idle tasks would wait two minutes: only scancel ends them sooner.
    let app = cluster
        .serve(
            &data,
            &["--slurm-max-workers", "2", "--slurm-worker-idle", "120"],
        )
        .await;
    let (sweep, jobs) = app
        .submit(
            &json!({"name": "long", "base": {"mesh_size": 1.0, "u_max": 2.0},
                        "grid": {"hc": [2.8, 1.8, 0.8, 3.8]}}),
        )
        .await;
    let v = app
        .wait_for(sweep, Duration::from_secs(120), |v| {
            v["slurm_job_ids"].as_array().unwrap().len() == 2
                && v["jobs"].as_array().unwrap()[..2]
                    .iter()
                    .all(|j| j["fraction"].as_f64().unwrap() > 0.0)
        })
        .await;
    let tasks: Vec<String> = v["slurm_job_ids"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_str().unwrap().to_string())
        .collect();
    let t = Instant::now();
    let r = app
        .client
        .post(app.url(&format!("/v1/sweeps/{sweep}/cancel")))
        .json(&json!({}))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    cluster
        .wait_squeue(Duration::from_secs(30), |q| {
            q.iter().all(|(id, _)| !tasks.contains(id))
        })
        .await;
    println!(
        "tasks {tasks:?} gone {:.1} s after the cancel",
        t.elapsed().as_secs_f64()
    );
    let start = Instant::now();
    loop {
        let rows = slurm_tasks(&data).await;
        let done = rows
            .iter()
            .filter(|r| tasks.contains(&r.0))
            .all(|r| r.1 && r.2);
        if done {
            break;
        }
        assert!(start.elapsed() < Duration::from_secs(20), "{rows:?}");
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
    for id in &jobs {
        let job = app.get_json(&format!("/v1/jobs/{id}")).await;
        assert_eq!(job["state"], "cancelled", "{job}");
    }
    assert!(files_in(&data.join("results")).is_empty());
    assert!(
        cluster.squeue().is_empty(),
        "no task is submitted for a cancelled sweep"
    );
    drop(app);
    assert_eq!(integrity_check(&data).await, "ok");
}
