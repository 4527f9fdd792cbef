//! Load a hostile client can put on the service: hundreds of discrepancy
//! workflows (durable jobs, run two at a time on threads of their own: no
//! download, solve or shutdown waits for them), idle sockets (the
//! open-file limit raised at start, idle connections closed after the
//! header timeout), and a restart in the middle of a workflow (it is
//! neither lost nor its id reused).

use crate::helpers::{spawn_app_in, spawn_app_nofile, temp_dir, tiny};
use serde_json::{json, Value};
use std::time::{Duration, Instant};

/// A ramp-shaped "measurement" of l_x = 1, H_c = 1.8 (as in
/// `discrepancy.rs`): valid input, about 2.7 KB.
fn ramp() -> String {
    let mut s = String::from("# lx = 1\n# hc = 1.8\n# speed = 0.05\n");
    for i in 0..=200 {
        let d = 0.01 * i as f64;
        let f = (d - 0.5).max(0.0);
        s.push_str(&format!("{d:.3}, {:.5}, {:.5}\n", 0.2 * f, 0.1 * f));
    }
    s
}

fn workflow_body() -> Value {
    json!({"files": [{"name": "ramp.txt", "text": ramp()}], "mesh_size": 1.0,
           "substrate_element": 3.0})
}

async fn post_workflow(client: &reqwest::Client, url: &str) -> (u16, Value) {
    let r = client
        .post(url)
        .json(&workflow_body())
        .send()
        .await
        .unwrap();
    (r.status().as_u16(), r.json().await.unwrap())
}

#[tokio::test]
async fn after_600_workflow_posts_downloads_answer_and_sigterm_stops_in_grace() {
    let root = temp_dir();
    let dir = root.path().join("data");
    let app = spawn_app_in(&dir, 1, &["--shutdown-grace", "3"]).await;
    let (sweep, jobs) = app.submit(&json!({"name": "one", "base": tiny()})).await;
    app.wait_done(sweep, Duration::from_secs(120)).await;
    let t = Instant::now();
    let url = app.url("/v1/discrepancy");
    let mut posts = tokio::task::JoinSet::new();
    for _ in 0..600 {
        let (c, u) = (app.client.clone(), url.clone());
        posts.spawn(async move { post_workflow(&c, &u).await });
    }
    let mut ids = Vec::new();
    while let Some(r) = tokio::time::timeout(Duration::from_secs(120), posts.join_next())
        .await
        .expect("the workflow posts hang")
    {
        let (status, v) = r.unwrap();
        assert_eq!(status, 202, "{v}");
        ids.push(v["id"].as_i64().unwrap());
    }
    ids.sort();
    ids.dedup();
    assert_eq!(ids.len(), 600, "every workflow has its own id");
    println!("600 workflows posted in {:.1} s", t.elapsed().as_secs_f64());
    for path in [
        format!("/v1/jobs/{}/result.h5", jobs[0]),
        format!("/v1/jobs/{}/history.csv", jobs[0]),
        format!("/v1/jobs/{}/model.inp", jobs[0]),
        format!("/v1/sweeps/{sweep}/results.h5"),
        "/v1/health".into(),
    ] {
        let t = Instant::now();
        let r = tokio::time::timeout(Duration::from_secs(10), app.get(&path))
            .await
            .unwrap_or_else(|_| panic!("{path} hangs"));
        let status = r.status();
        r.bytes().await.unwrap();
        let took = t.elapsed();
        println!("{path}: {status} in {:.3} s", took.as_secs_f64());
        assert_eq!(status, 200, "{path}");
        assert!(took < Duration::from_secs(1), "{path} took {took:?}");
    }
    let running = app.get_json(&format!("/v1/discrepancy/{}", ids[0])).await;
    assert_eq!(running["state"], "running", "{running}");
    let queued = app.get_json(&format!("/v1/discrepancy/{}", ids[599])).await;
    assert_eq!(queued["state"], "queued", "{queued}");
    let (clean, took) = app.terminate().await;
    println!("stopped {:.1} s after SIGTERM", took.as_secs_f64());
    assert!(clean);
    // The grace period (3 s) plus the workflows' interruption (a poll of
    // 250 ms) and the HTTP drain.
    assert!(took < Duration::from_secs(8), "{took:?}");
}

#[tokio::test]
async fn idle_sockets_do_not_stop_health_and_are_closed_after_the_header_timeout() {
    use tokio::io::AsyncReadExt;
    let root = temp_dir();
    let dir = root.path().join("data");
    // A soft limit of 256 descriptors, as on the machine where 300 idle
    // sockets stopped the server: it raises the soft limit to the hard one.
    let app = spawn_app_nofile(&dir, 0, 256).await;
    let mut idle = Vec::new();
    for _ in 0..300 {
        idle.push(
            tokio::net::TcpStream::connect(app.authority())
                .await
                .unwrap(),
        );
    }
    let mut worst = Duration::ZERO;
    for _ in 0..5 {
        let t = Instant::now();
        let r = tokio::time::timeout(Duration::from_secs(5), app.get("/v1/health"))
            .await
            .expect("health hangs behind idle sockets");
        assert_eq!(r.status(), 200);
        worst = worst.max(t.elapsed());
    }
    println!("/v1/health beside 300 idle sockets: at most {worst:?}");
    assert!(worst < Duration::from_millis(100), "{worst:?}");
    let log = std::fs::read_to_string(dir.with_extension("log")).unwrap();
    assert!(log.contains("raised the open-file limit"), "{log}");
    drop(app);
    drop(idle);

    // Idle connections are closed after the header timeout.
    let app = spawn_app_in(&root.path().join("data2"), 0, &["--header-timeout", "1"]).await;
    let mut s = tokio::net::TcpStream::connect(app.authority())
        .await
        .unwrap();
    let t = Instant::now();
    let mut buf = [0u8; 64];
    let n = tokio::time::timeout(Duration::from_secs(10), s.read(&mut buf))
        .await
        .expect("an idle connection stays open");
    assert_eq!(n.unwrap_or(0), 0, "closed without an answer");
    assert!(t.elapsed() < Duration::from_secs(5), "{:?}", t.elapsed());
}

#[tokio::test]
async fn a_restart_mid_workflow_neither_loses_it_nor_reuses_its_id() {
    let root = temp_dir();
    let dir = root.path().join("data");
    let mut app = spawn_app_in(&dir, 1, &[]).await;
    let (status, v) = post_workflow(&app.client, &app.url("/v1/discrepancy")).await;
    assert_eq!(status, 202, "{v}");
    let id = v["id"].as_i64().unwrap();
    let t = Instant::now();
    loop {
        let v = app.get_json(&format!("/v1/discrepancy/{id}")).await;
        let sweeps = app.get_json("/v1/sweeps").await;
        if v["state"] == "running" && sweeps.to_string().contains(&format!("discrepancy-{id}-1")) {
            break;
        }
        assert!(t.elapsed() < Duration::from_secs(30), "{v} {sweeps}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    app.child.kill().unwrap(); // SIGKILL, mid-workflow
    app.child.wait().unwrap();
    drop(app);

    let app = spawn_app_in(&dir, 0, &[]).await;
    let t = Instant::now();
    let resumed = loop {
        let v = app.get_json(&format!("/v1/discrepancy/{id}")).await;
        if v["state"] == "running" {
            break v;
        }
        assert!(t.elapsed() < Duration::from_secs(30), "{v}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    };
    assert_eq!(resumed["attempts"], 2, "started again: {resumed}");
    let (status, v) = post_workflow(&app.client, &app.url("/v1/discrepancy")).await;
    assert_eq!(status, 202);
    assert_eq!(v["id"], id + 1, "a new id: {v}");
    let (clean, _) = app.terminate().await;
    assert!(clean);

    let app = spawn_app_in(&dir, 0, &["--workflows", "0"]).await;
    let v = app.get_json(&format!("/v1/discrepancy/{id}")).await;
    assert_eq!(
        (v["state"].as_str(), v["attempts"].as_i64()),
        (Some("queued"), Some(1)),
        "released at SIGTERM, that start not counted: {v}"
    );
    let dirs: Vec<String> = crate::helpers::files_in(&dir.join("discrepancy"));
    assert!(dirs.is_empty(), "no report was written: {dirs:?}");
}
