//! Worker tasks that Slurm stops, and a server that restarts under its
//! tasks: scancel gives the job back (SIGTERM) or lets its lease lapse
//! (SIGKILL), and the job succeeds once; a restarted server adopts the
//! tasks it had submitted.

use crate::helpers::{files_in, temp_dir, TestApp};
use crate::{integrity_check, slurm_tasks, Cluster, ONE_AT_A_TIME};
use serde_json::{json, Value};
use spp::results::reader::read_history;
use std::time::{Duration, Instant};

async fn wait_job(app: &TestApp, id: i64, what: &str, pred: impl Fn(&Value) -> bool) -> Value {
    let start = Instant::now();
    loop {
        let job = app.get_json(&format!("/v1/jobs/{id}")).await;
        if pred(&job) {
            return job;
        }
        assert!(start.elapsed() < Duration::from_secs(120), "{what}: {job}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

/// Downloads the result while the job is not done: 409, or a whole file.
async fn no_partial_file_is_served(app: &TestApp, id: i64, u_max: f64, dir: &std::path::Path) {
    let r = app.get(&format!("/v1/jobs/{id}/result.h5")).await;
    match r.status().as_u16() {
        409 => {}
        200 => {
            let path = dir.join("download.h5");
            std::fs::write(&path, r.bytes().await.unwrap()).unwrap();
            let h = read_history(&path).expect("a served file is whole");
            assert_eq!(*h.column("u").unwrap().last().unwrap(), u_max);
        }
        s => panic!("result of job {id}: status {s}"),
    }
}

fn running_on(job: &Value) -> Option<String> {
    (job["state"] == "running" && job["progress"]["increment"].as_i64() > Some(0))
        .then(|| job["slurm_job_id"].as_str().map(str::to_string))
        .flatten()
}

#[tokio::test]
async fn a_scancelled_worker_task_loses_its_job_which_then_succeeds_once() {
    let _one = ONE_AT_A_TIME.lock().await;
    let root = temp_dir();
    let Some(cluster) = Cluster::start(root.path(), 2) else {
        return;
    };
    let data = root.path().join("data");
    let app = cluster
        .serve(
            &data,
            &[
                "--slurm-max-workers",
                "1",
                "--slurm-worker-idle",
                "2",
                "--lease-timeout",
                "3",
            ],
        )
        .await;
    let u_max = 0.6;
    let (_, jobs) = app
        .submit(&json!({"name": "x", "base": {"mesh_size": 1.0, "u_max": u_max}}))
        .await;
    let id = jobs[0];

    // scancel: SIGTERM, and the worker gives the job back at once (the
    // attempt does not count), so the next task's claim is attempt 1.
    let job = wait_job(&app, id, "running", |j| running_on(j).is_some()).await;
    let first = running_on(&job).unwrap();
    let out = cluster.command("scancel").arg(&first).output().unwrap();
    assert!(out.status.success());
    let job = wait_job(&app, id, "claimed by the next task", |j| {
        running_on(j).is_some_and(|t| t != first)
    })
    .await;
    assert_eq!(job["attempts"], 1, "given back, not lost: {job}");
    let second = running_on(&job).unwrap();

    // SIGKILL of the batch step (the worker itself, as the OOM killer or a
    // lost node would end it): nothing is given back; the lease lapses
    // (3 s), the job is queued again with the attempt counted, and a new
    // task takes it. (`--full` would send SIGTERM first.)
    let out = cluster
        .command("scancel")
        .args(["--signal=KILL", "--batch", &second])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let t = Instant::now();
    let job = wait_job(&app, id, "queued again after the lapse", |j| {
        j["state"] == "queued" || running_on(j).is_some_and(|t| t != second)
    })
    .await;
    println!(
        "job {id} queued again {:.1} s after SIGKILL of its task: {}",
        t.elapsed().as_secs_f64(),
        job["error"]
    );
    loop {
        no_partial_file_is_served(&app, id, u_max, root.path()).await;
        let job = app.get_json(&format!("/v1/jobs/{id}")).await;
        if job["state"] == "succeeded" {
            assert_eq!(job["attempts"], 2, "{job}");
            let last = job["slurm_job_id"].as_str().unwrap();
            assert!(last != first && last != second, "{job}");
            break;
        }
        assert!(
            job["state"] == "queued" || job["state"] == "running",
            "{job}"
        );
        assert!(t.elapsed() < Duration::from_secs(120), "{job}");
        tokio::time::sleep(Duration::from_millis(150)).await;
    }
    no_partial_file_is_served(&app, id, u_max, root.path()).await;
    assert_eq!(files_in(&data.join("results")), vec![format!("{id}.h5")]);
    cluster
        .wait_squeue(Duration::from_secs(60), |q| q.is_empty())
        .await;
    drop(app);
    let log = std::fs::read_to_string(data.with_extension("log")).unwrap();
    let stored = log
        .lines()
        .filter(|l| l.contains("result stored") && l.contains(&format!("job={id} ")))
        .count();
    assert_eq!(stored, 1, "the job succeeded exactly once");
    assert_eq!(integrity_check(&data).await, "ok");
}

#[tokio::test]
async fn a_restarted_server_adopts_the_tasks_it_had_submitted() {
    let _one = ONE_AT_A_TIME.lock().await;
    let root = temp_dir();
    let Some(cluster) = Cluster::start(root.path(), 2) else {
        return;
    };
    let data = root.path().join("data");
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let bind = format!("127.0.0.1:{port}");
    let flags = [
        "--slurm-max-workers",
        "2",
        "--slurm-worker-idle",
        "20",
        "--bind",
        &bind,
    ];
    let mut app = cluster.serve(&data, &flags).await;
    let (sweep, jobs) = app
        .submit(
            &json!({"name": "r", "base": {"mesh_size": 1.0, "u_max": 0.5},
                        "grid": {"hc": [2.8, 1.8, 0.8, 3.8]}}),
        )
        .await;
    app.wait_for(sweep, Duration::from_secs(120), |v| {
        v["slurm_job_ids"].as_array().unwrap().len() == 2
    })
    .await;
    let before = slurm_tasks(&data).await;
    assert_eq!(before.len(), 2, "{before:?}");
    app.child.kill().unwrap(); // SIGKILL: no goodbye to anyone
    app.child.wait().unwrap();
    drop(app);
    assert_eq!(cluster.squeue().len(), 2, "the tasks run on");

    let app = cluster.serve(&data, &flags).await;
    let done = app.wait_done(sweep, Duration::from_secs(300)).await;
    assert_eq!(done["counts"]["succeeded"], 4, "{done}");
    let after = slurm_tasks(&data).await;
    let ids = |rows: &[(String, bool, bool)]| rows.iter().map(|r| r.0.clone()).collect::<Vec<_>>();
    assert_eq!(
        ids(&after),
        ids(&before),
        "no task was submitted after the restart"
    );
    for id in &jobs {
        let job = app.get_json(&format!("/v1/jobs/{id}")).await;
        assert_eq!(job["attempts"], 1, "the leases outlived the restart: {job}");
        assert!(ids(&before).contains(&job["slurm_job_id"].as_str().unwrap().to_string()));
    }
    drop(app);
    let log = std::fs::read_to_string(data.with_extension("log")).unwrap();
    assert!(log.contains("adopted the Slurm tasks"), "{log}");
    assert_eq!(integrity_check(&data).await, "ok");
}
