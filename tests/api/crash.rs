//! Crash and shutdown safety: SIGKILL of the server while 3 jobs run, then
//! a restart on the same data directory; SIGTERM with no grace period puts
//! the running job back in the queue.

use crate::helpers::{files_in, spawn_app_in, temp_dir};
use serde_json::{json, Value};
use spp::results::reader::read_history;
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

#[tokio::test]
async fn sigkill_mid_job_then_restart_completes_every_job_once() {
    let root = temp_dir();
    let dir = root.path().join("data");
    let mut app = spawn_app_in(&dir, 3, &[]).await;
    let (sweep, jobs) = app
        .submit(&json!({"name": "crash", "base": {"mesh_size": 1.0, "u_max": 0.3}, "grid": {"hc": [1.8, 2.8, 3.8]}}))
        .await;
    // Kill once all three run and have written an increment to their
    // (partial) result files.
    app.wait_for(sweep, Duration::from_secs(120), |v| {
        v["counts"]["running"] == 3
            && v["jobs"]
                .as_array()
                .unwrap()
                .iter()
                .all(|j| j["fraction"].as_f64().unwrap() > 0.0)
    })
    .await;
    app.child.kill().unwrap(); // SIGKILL
    app.child.wait().unwrap();
    let left: Vec<String> = files_in(&dir.join("results"));
    println!("killed while 3 jobs ran; left behind: {left:?}");
    assert!(
        left.iter().all(|f| f.ends_with(".partial")),
        "a final file before completion: {left:?}"
    );
    assert!(!left.is_empty(), "the solves had started writing");
    drop(app);

    let app = spawn_app_in(&dir, 2, &[]).await;
    let start = Instant::now();
    let mut downloads: BTreeMap<i64, usize> = BTreeMap::new();
    loop {
        // While the jobs rerun, a result is either not there (409) or whole.
        for id in &jobs {
            let r = app.get(&format!("/v1/jobs/{id}/result.h5")).await;
            match r.status().as_u16() {
                409 => {}
                200 => {
                    let path = root.path().join(format!("dl-{id}.h5"));
                    std::fs::write(&path, r.bytes().await.unwrap()).unwrap();
                    let h = read_history(&path).expect("a served file is complete");
                    assert_eq!(*h.column("u").unwrap().last().unwrap(), 0.3);
                    *downloads.entry(*id).or_default() += 1;
                }
                s => panic!("job {id}: status {s}"),
            }
        }
        let v = app.get_json(&format!("/v1/sweeps/{sweep}")).await;
        if v["done"] == true {
            assert_eq!(v["counts"]["succeeded"], 3, "{v}");
            assert_eq!(v["count"], 3);
            break;
        }
        assert!(start.elapsed() < Duration::from_secs(200), "{v}");
        tokio::time::sleep(Duration::from_millis(300)).await;
    }
    println!(
        "after restart all 3 succeeded in {:.1} s",
        start.elapsed().as_secs_f64()
    );
    for id in &jobs {
        let job = app.get_json(&format!("/v1/jobs/{id}")).await;
        assert_eq!(job["state"], "succeeded");
        assert_eq!(
            job["attempts"], 2,
            "claimed once before the kill, once after: {job}"
        );
        assert!(job["reused_from"].is_null());
    }
    let expected: Vec<String> = jobs.iter().map(|id| format!("{id}.h5")).collect();
    assert_eq!(
        files_in(&dir.join("results")),
        expected,
        "one file per job, no partial file"
    );
    let list = app.get_json("/v1/sweeps").await;
    assert_eq!(list["sweeps"].as_array().unwrap().len(), 1);
    // A listing entry gives the counts, not an empty job list beside them.
    let entry = &list["sweeps"][0];
    assert_eq!(entry["count"], 3, "{entry}");
    assert!(entry.get("jobs").is_none(), "{entry}");
    let metrics = app.get("/metrics").await.text().await.unwrap();
    assert!(
        metrics.contains("spp_jobs{state=\"succeeded\"} 3\n")
            && metrics.contains("spp_solve_seconds_count 3\n"),
        "{metrics}"
    );
}

#[tokio::test]
async fn sigterm_puts_the_running_job_back_in_the_queue() {
    let root = temp_dir();
    let dir = root.path().join("data");
    let mut app = spawn_app_in(&dir, 1, &["--shutdown-grace", "0"]).await;
    let (sweep, jobs) = app
        .submit(&json!({"name": "term", "base": {"mesh_size": 1.0, "u_max": 0.15}, "cases": [{"hc": 2.8}]}))
        .await;
    app.wait_for(sweep, Duration::from_secs(60), |v| {
        v["counts"]["running"] == 1
    })
    .await;
    let t = Instant::now();
    let status = std::process::Command::new("kill")
        .args(["-TERM", &app.pid().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let exit = tokio::task::spawn_blocking(move || {
        let s = app.child.wait().unwrap();
        (s, app)
    })
    .await
    .unwrap();
    println!("stopped {:.1} s after SIGTERM", t.elapsed().as_secs_f64());
    assert!(exit.0.success(), "exit status {:?}", exit.0);
    drop(exit.1);
    assert!(files_in(&dir.join("results")).is_empty());
    let app = spawn_app_in(&dir, 0, &[]).await;
    let job: Value = app.get_json(&format!("/v1/jobs/{}", jobs[0])).await;
    assert_eq!(job["state"], "queued", "{job}");
    assert_eq!(
        job["attempts"], 0,
        "a released attempt does not count: {job}"
    );
}
