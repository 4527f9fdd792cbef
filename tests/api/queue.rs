//! The queue under load: 200 jobs submitted at once all accounted for, and
//! the CPU budget of the worker pool.

use crate::helpers::{cpu_seconds, spawn_app, temp_dir, tiny, DemandMeter};
use serde_json::{json, Value};
use std::collections::BTreeSet;
use std::time::{Duration, Instant};

#[tokio::test]
async fn two_hundred_jobs_submitted_at_once_are_all_accounted_for() {
    let root = temp_dir();
    // No cores: jobs are queued and stay queued.
    let app = spawn_app(root.path(), 0).await;
    let start = Instant::now();
    // 20 concurrent submissions of 10 jobs each.
    let posts = (0..20).map(|i| {
        let body = json!({"name": format!("s{i}"), "base": tiny(), "grid": {"hc": (1..=10).map(|k| 0.4 * k as f64).collect::<Vec<_>>()}, "cases": [{"mu": 0.01 * i as f64}]});
        let req = app.client.post(app.url("/v1/sweeps")).json(&body);
        async move { req.send().await.unwrap() }
    });
    let responses = futures_join(posts.collect()).await;
    let mut ids = BTreeSet::new();
    let mut sweeps = BTreeSet::new();
    for r in responses {
        assert_eq!(r.status(), 201);
        let v: Value = r.json().await.unwrap();
        assert_eq!(v["count"], 10);
        sweeps.insert(v["id"].as_i64().unwrap());
        ids.extend(
            v["jobs"]
                .as_array()
                .unwrap()
                .iter()
                .map(|j| j.as_i64().unwrap()),
        );
    }
    println!(
        "20 concurrent sweeps of 10 jobs stored in {:.2} s",
        start.elapsed().as_secs_f64()
    );
    assert_eq!((sweeps.len(), ids.len()), (20, 200));
    let mut seen = 0;
    let mut before: Option<i64> = None;
    loop {
        let q = before.map_or(String::new(), |b| format!("&before={b}"));
        let page = app.get_json(&format!("/v1/sweeps?limit=7{q}")).await;
        for s in page["sweeps"].as_array().unwrap() {
            assert_eq!(s["counts"]["queued"], 10, "{s}");
            seen += s["count"].as_i64().unwrap();
        }
        match page["next_before"].as_i64() {
            Some(b) => before = Some(b),
            None => break,
        }
    }
    assert_eq!(seen, 200);
    let mut listed = BTreeSet::new();
    for s in &sweeps {
        let jobs = app.get_json(&format!("/v1/sweeps/{s}/jobs")).await;
        for j in jobs.as_array().unwrap() {
            assert_eq!(j["state"], "queued");
            listed.insert(j["id"].as_i64().unwrap());
        }
    }
    assert_eq!(listed, ids);
    let metrics = app.get("/metrics").await.text().await.unwrap();
    assert!(metrics.contains("spp_queue_depth 200\n"), "{metrics}");
    assert!(
        metrics.contains("spp_jobs{state=\"running\"} 0\n"),
        "{metrics}"
    );
    // And one sweep of 200 jobs in one request.
    let grid = json!({"hc": (1..=20).map(|k| 0.2 * k as f64).collect::<Vec<_>>(), "lx": (1..=10).map(|k| 0.1 * k as f64).collect::<Vec<_>>()});
    let (_, jobs) = app
        .submit(&json!({"name": "big", "base": tiny(), "grid": grid}))
        .await;
    assert_eq!(jobs.len(), 200);
    let metrics = app.get("/metrics").await.text().await.unwrap();
    assert!(metrics.contains("spp_queue_depth 400\n"), "{metrics}");
}

async fn futures_join(
    reqs: Vec<impl std::future::Future<Output = reqwest::Response> + Send + 'static>,
) -> Vec<reqwest::Response> {
    let handles: Vec<_> = reqs.into_iter().map(tokio::spawn).collect();
    let mut out = Vec::new();
    for h in handles {
        out.push(h.await.unwrap());
    }
    out
}

#[tokio::test]
async fn six_jobs_on_two_cores_use_at_most_two_cores() {
    let root = temp_dir();
    let app = spawn_app(root.path(), 2).await;
    let pid = app.pid();
    let cpu0 = cpu_seconds(pid);
    let mut demand = DemandMeter::start(pid);
    let t0 = Instant::now();
    let (sweep, _) = app
        .submit(&json!({"name": "budget", "base": {"mesh_size": 1.0, "u_max": 0.05}, "grid": {"hc": [1.8, 2.8, 3.8], "lx": [1.0, 0.5]}}))
        .await;
    let mut most_running = 0;
    loop {
        let v = app.get_json(&format!("/v1/sweeps/{sweep}")).await;
        most_running = most_running.max(v["counts"]["running"].as_i64().unwrap());
        if v["done"] == true {
            assert_eq!(v["counts"]["succeeded"], 6, "{v}");
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(200), "{v}");
        tokio::time::sleep(Duration::from_millis(200)).await;
        demand.sample();
    }
    let wall = t0.elapsed().as_secs_f64();
    let cpu = cpu_seconds(pid) - cpu0;
    let ratio = cpu / wall;
    let asked = demand.cores();
    println!("6 jobs, --cores 2: cpu {cpu:.1} s over wall {wall:.1} s = {ratio:.2} cores; threads running or runnable {asked:.2} on average; at most {most_running} running");
    assert!(most_running <= 2, "{most_running} jobs ran at once");
    assert!(ratio <= 2.1, "the server kept {ratio:.2} cores busy");
    // On a 2-core machine CPU time over wall time cannot exceed 2 whatever
    // the server does; the threads' demand (on a core or waiting for one)
    // can, so this is the bound that fails if the solves use more threads.
    assert!(
        asked <= 2.1,
        "the server's threads asked for {asked:.2} cores on average"
    );
    assert!(
        cpu > 1.0,
        "the solves ran in the server process (cpu {cpu:.2} s)"
    );
}
