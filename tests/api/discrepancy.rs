//! `POST /v1/discrepancy`: bad measured files get 422 naming the file and
//! line; a small workflow runs through the server's own queue and pool and
//! its report is downloadable.

use super::helpers::{spawn_app, temp_dir};
use serde_json::{json, Value};
use std::time::{Duration, Instant};

/// A ramp-shaped "measurement" of l_x = 1, H_c = 1.8 up to 1.5 mm past its
/// origin (1.5 mm): not physical, enough for the workflow's plumbing.
fn ramp() -> String {
    let mut s = String::from("# lx = 1\n# hc = 1.8\n# speed = 0.05\n");
    for i in 0..=200 {
        let d = 0.01 * i as f64;
        let f = (d - 0.5).max(0.0);
        s.push_str(&format!("{d:.3}, {:.5}, {:.5}\n", 0.2 * f, 0.1 * f));
    }
    s
}

#[tokio::test]
async fn bad_measured_files_get_422_with_file_and_line() {
    let root = temp_dir();
    let app = spawn_app(root.path(), 0).await;
    let post = |body: Value| {
        let (c, url) = (app.client.clone(), app.url("/v1/discrepancy"));
        async move { c.post(url).json(&body).send().await.unwrap() }
    };
    let bad = format!("{}0.2 oops 0.1\n", ramp());
    let r = post(json!({"files": [{"name": "bad.txt", "text": bad}]})).await;
    assert_eq!(r.status(), 422);
    let v: Value = r.json().await.unwrap();
    assert_eq!(v["code"], "invalid_measured_file");
    assert_eq!(v["field"], "files[bad.txt]");
    assert!(
        v["message"].as_str().unwrap().contains("bad.txt, line 205"),
        "{v}"
    );
    let r = post(json!({"files": []})).await;
    assert_eq!(r.status(), 422);
    let v: Value = r.json().await.unwrap();
    assert_eq!(v["code"], "no_measured_files");
    let r = post(json!({"files": [{"name": "a.txt", "text": ramp()}], "mesh_size": 7})).await;
    let v: Value = r.json().await.unwrap();
    assert_eq!(
        (v["code"].as_str(), v["field"].as_str()),
        (Some("invalid_params"), Some("mesh_size"))
    );
    let r = post(json!({"files": [], "colour": 1})).await;
    assert_eq!(r.json::<Value>().await.unwrap()["code"], "invalid_body");
    assert_eq!(app.get("/v1/discrepancy/9").await.status(), 404);
}

#[tokio::test]
async fn a_workflow_runs_through_the_queue_and_its_report_downloads() {
    let root = temp_dir();
    let app = spawn_app(root.path(), 2).await;
    let r = app
        .client
        .post(app.url("/v1/discrepancy"))
        .json(
            &json!({"files": [{"name": "ramp.txt", "text": ramp()}], "mesh_size": 1.0,
                      "substrate_element": 3.0}),
        )
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 202);
    let v: Value = r.json().await.unwrap();
    let id = v["id"].as_i64().unwrap();
    let t = Instant::now();
    let done = loop {
        let v = app.get_json(&format!("/v1/discrepancy/{id}")).await;
        if v["state"] == "succeeded" || v["state"] == "failed" {
            break v;
        }
        if t.elapsed() < Duration::from_secs(900) {
            let early = app.get(&format!("/v1/discrepancy/{id}/report.json")).await;
            assert_eq!(early.status(), 409);
        }
        assert!(
            t.elapsed() < Duration::from_secs(1200),
            "still running: {v}"
        );
        tokio::time::sleep(Duration::from_secs(2)).await;
    };
    eprintln!(
        "discrepancy over HTTP: {done} in {:.0} s",
        t.elapsed().as_secs_f64()
    );
    assert_eq!(done["state"], "succeeded", "{done}");
    let report = app
        .get_json(&format!("/v1/discrepancy/{id}/report.json"))
        .await;
    let verdicts = [
        "adhesion",
        "interfacial_shear_strength",
        "tip_substrate_contact",
        "none",
    ];
    assert!(verdicts.contains(&report["verdict"].as_str().unwrap()));
    assert!(report["gap_before"].as_f64().unwrap() > 0.0);
    assert_eq!(report["configurations"].as_array().unwrap().len(), 1);
    let md = app.get(&format!("/v1/discrepancy/{id}/report.md")).await;
    assert_eq!(md.status(), 200);
    assert!(md.text().await.unwrap().starts_with("# Discrepancy report"));
    // The simulations went through the queue as sweeps.
    let sweeps = app.get_json("/v1/sweeps").await;
    assert!(
        sweeps.to_string().contains(&format!("discrepancy-{id}")),
        "{sweeps}"
    );
}
