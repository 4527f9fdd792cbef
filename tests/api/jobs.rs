//! Running jobs: submit, poll, download and open the results; content-hash
//! reuse; cancellation.

use crate::helpers::{files_in, spawn_app, temp_dir, tiny};
use hdf5::types::VarLenUnicode;
use serde_json::{json, Value};
use spp::results::reader::read_history;
use std::time::{Duration, Instant};

#[tokio::test]
async fn submit_poll_download_and_open_the_hdf5() {
    let root = temp_dir();
    let app = spawn_app(root.path(), 2).await;
    let (sweep, jobs) = app
        .submit(
            &json!({"name": "one", "base": tiny(), "zip": {"hc": [2.8, 1.8], "mu": [0.4, 0.5]}}),
        )
        .await;
    assert_eq!(jobs.len(), 2);
    // Until it has succeeded a job has no result: 409 with a sentence.
    let r = app.get(&format!("/v1/jobs/{}/result.h5", jobs[0])).await;
    if r.status() != 200 {
        assert_eq!(r.status(), 409);
        let v: Value = r.json().await.unwrap();
        assert_eq!(v["code"], "result_not_ready");
        assert!(
            v["message"]
                .as_str()
                .unwrap()
                .contains(&format!("job {}", jobs[0])),
            "{v}"
        );
    }
    let start = Instant::now();
    let done = app.wait_done(sweep, Duration::from_secs(120)).await;
    println!(
        "2 tiny jobs on 2 cores: {:.1} s",
        start.elapsed().as_secs_f64()
    );
    assert_eq!(done["counts"]["succeeded"], 2, "{done}");
    assert_eq!(done["progress"], 1.0);
    let job = app.get_json(&format!("/v1/jobs/{}", jobs[1])).await;
    assert_eq!(job["state"], "succeeded");
    assert_eq!(job["attempts"], 1);
    assert_eq!(job["params"]["hc"], 1.8);
    assert_eq!(job["params"]["mu"], 0.5);
    assert!(
        job["timings"]["solve_seconds"].as_f64().unwrap() > 0.0,
        "{job}"
    );
    assert_eq!(job["progress"]["u"], 0.02);

    let r = app.get(&format!("/v1/jobs/{}/result.h5", jobs[0])).await;
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["content-type"], "application/x-hdf5");
    let disposition = r.headers()["content-disposition"]
        .to_str()
        .unwrap()
        .to_string();
    assert!(
        disposition.contains(&format!("spp-job-{}.h5", jobs[0])),
        "{disposition}"
    );
    let etag = r.headers()["etag"].to_str().unwrap().to_string();
    let bytes = r.bytes().await.unwrap();
    let path = root.path().join("download.h5");
    std::fs::write(&path, &bytes).unwrap();
    let history = read_history(&path).unwrap();
    assert!(history.n_increments() >= 1);
    assert_eq!(*history.column("u").unwrap().last().unwrap(), 0.02);
    let r = app
        .client
        .get(app.url(&format!("/v1/jobs/{}/result.h5", jobs[0])))
        .header("If-None-Match", &etag)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 304);

    let csv = app
        .get(&format!("/v1/jobs/{}/history.csv", jobs[0]))
        .await
        .text()
        .await
        .unwrap();
    assert!(csv.starts_with("time (s),u (mm),"), "{csv}");
    assert_eq!(csv.lines().count(), 1 + history.n_increments());
    // Every /history dataset, each value reading back exactly.
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let last: Vec<&str> = csv.lines().last().unwrap().split(',').collect();
    let n = history.n_increments() - 1;
    let cell = |name: &str| {
        let k = header
            .iter()
            .position(|h| h.starts_with(&format!("{name} (")));
        last[k.unwrap_or_else(|| panic!("no column {name} in {header:?}"))]
    };
    for c in &history.columns {
        let v: f64 = cell(&c.name).parse().unwrap();
        assert!(v.to_bits() == c.values[n].to_bits() || v.is_nan() && c.values[n].is_nan());
    }
    assert_eq!(cell("n_contact"), history.n_contact[n].to_string());
    assert_eq!(
        cell("newton_iterations"),
        history.newton_iterations[n].to_string()
    );
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        let v: f64 = cell(&format!("reaction_{axis}")).parse().unwrap();
        assert_eq!(v.to_bits(), history.reaction[n][k].to_bits());
    }
    assert_eq!(cell("u"), "0.02");
    let svg = app
        .get(&format!("/v1/jobs/{}/plot.svg", jobs[0]))
        .await
        .text()
        .await
        .unwrap();
    assert!(
        svg.starts_with("<svg") && svg.contains("shear force"),
        "{svg}"
    );
    let svg = app
        .get(&format!("/v1/sweeps/{sweep}/plot.svg"))
        .await
        .text()
        .await
        .unwrap();
    assert!(svg.contains(&format!("job {}", jobs[1])), "{svg}");

    // The sweep file: one group per job, with its parameters.
    let r = app.get(&format!("/v1/sweeps/{sweep}/results.h5")).await;
    assert_eq!(r.status(), 200);
    let path = root.path().join("sweep.h5");
    std::fs::write(&path, r.bytes().await.unwrap()).unwrap();
    let file = hdf5::File::open(&path).unwrap();
    let spec = file
        .attr("spec")
        .unwrap()
        .read_scalar::<VarLenUnicode>()
        .unwrap();
    let spec: Value = serde_json::from_str(spec.as_str()).unwrap();
    assert_eq!(spec["zip"]["hc"], json!([2.8, 1.8]), "{spec}");
    let version = file.attr("solver_version").unwrap();
    assert!(!version.read_scalar::<VarLenUnicode>().unwrap().is_empty());
    let job_file = hdf5::File::open(root.path().join("download.h5")).unwrap();
    let mut expected = job_file.group("history").unwrap().member_names().unwrap();
    expected.sort();
    for (id, hc) in [(jobs[0], 2.8), (jobs[1], 1.8)] {
        let g = file.group(&format!("jobs/{id}")).unwrap();
        assert_eq!(g.attr("hc").unwrap().read_scalar::<f64>().unwrap(), hc);
        let u = g.dataset("u").unwrap().read_raw::<f64>().unwrap();
        assert_eq!(u, history.column("u").unwrap());
        let mut names = g.member_names().unwrap();
        names.sort();
        assert_eq!(names, expected);
    }
    let g = file.group(&format!("jobs/{}", jobs[0])).unwrap();
    let reaction = g.dataset("reaction").unwrap().read_2d::<f64>().unwrap();
    assert_eq!(reaction.row(n).to_vec(), history.reaction[n]);
    let n_contact = g.dataset("n_contact").unwrap().read_raw::<u32>().unwrap();
    assert_eq!(n_contact, history.n_contact);

    // Content-hash reuse: the same parameters again are not solved again.
    let (sweep2, again) = app
        .submit(&json!({"name": "again", "base": tiny(), "cases": [{"hc": 2.8, "mu": 0.4}]}))
        .await;
    let job = app.get_json(&format!("/v1/jobs/{}", again[0])).await;
    assert_eq!(job["state"], "succeeded", "{job}");
    assert_eq!(job["reused_from"], jobs[0]);
    assert_eq!(job["attempts"], 0);
    assert_eq!(
        app.get_json(&format!("/v1/sweeps/{sweep2}")).await["done"],
        true
    );
    let r = app.get(&format!("/v1/jobs/{}/result.h5", again[0])).await;
    assert_eq!(r.status(), 200);
    assert_eq!(r.bytes().await.unwrap(), bytes);
    let metrics = app.get("/metrics").await.text().await.unwrap();
    assert!(metrics.contains("spp_solve_seconds_count 2\n"), "{metrics}");
    assert!(
        metrics.contains("spp_jobs{state=\"succeeded\"} 3\n"),
        "{metrics}"
    );
    assert!(metrics.contains("spp_queue_depth 0\n"), "{metrics}");
    assert_eq!(
        files_in(&app.results_dir()),
        [format!("{}.h5", jobs[0]), format!("{}.h5", jobs[1])]
    );
}

#[tokio::test]
async fn cancelling_a_sweep_stops_its_running_job_and_drops_the_queued_ones() {
    let root = temp_dir();
    let app = spawn_app(root.path(), 1).await;
    let (sweep, jobs) = app
        .submit(&json!({"name": "long", "base": {"mesh_size": 1.0, "u_max": 1.0}, "grid": {"hc": [1.8, 2.8, 3.8]}}))
        .await;
    app.wait_for(sweep, Duration::from_secs(60), |v| {
        v["counts"]["running"] == 1
    })
    .await;
    let r = app.cancel(sweep).await;
    assert_eq!(r.status(), 200);
    let v: Value = r.json().await.unwrap();
    assert_eq!(v["cancelled"], 3, "{v}");
    let start = Instant::now();
    let view = app.get_json(&format!("/v1/sweeps/{sweep}")).await;
    assert_eq!(view["counts"]["cancelled"], 3, "{view}");
    assert!(view["cancelled_at"].is_string());
    // The solve stops at its next increment after the next heartbeat.
    loop {
        let health = app.get_json("/v1/health").await;
        if health["busy"] == 0 {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the cancelled solve still runs"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    println!(
        "cancelled solve stopped after {:.1} s",
        start.elapsed().as_secs_f64()
    );
    for id in &jobs {
        let job = app.get_json(&format!("/v1/jobs/{id}")).await;
        assert_eq!(job["state"], "cancelled");
        let r = app.get(&format!("/v1/jobs/{id}/result.h5")).await;
        assert_eq!(r.status(), 409);
    }
    assert!(
        files_in(&app.results_dir()).is_empty(),
        "{:?}",
        files_in(&app.results_dir())
    );
    // Cancelling again changes nothing; an unknown sweep is 404.
    let v: Value = app.cancel(sweep).await.json().await.unwrap();
    assert_eq!(v["cancelled"], 0);
    let r = app
        .client
        .post(app.url("/v1/sweeps/999/cancel"))
        .json(&json!({}))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 404);
}

#[tokio::test]
async fn any_job_exports_as_an_input_deck() {
    let root = temp_dir();
    // No cores: the jobs stay queued; the deck needs only their parameters.
    let app = spawn_app(root.path(), 0).await;
    let (_, jobs) = app
        .submit(&json!({"name": "deck", "base": tiny(),
            "cases": [{"lx": 0.5}, {"adhesion_work": 0.05}]}))
        .await;
    let r = app.get(&format!("/v1/jobs/{}/model.inp", jobs[0])).await;
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["content-type"], "text/plain; charset=utf-8");
    let disposition = r.headers()["content-disposition"].to_str().unwrap();
    assert!(
        disposition.contains(&format!("spp-job-{}.inp", jobs[0])),
        "{disposition}"
    );
    let deck = r.text().await.unwrap();
    assert!(
        deck.starts_with("*HEADING\nspp job lx=0.5"),
        "{}",
        &deck[..200]
    );
    assert!(deck.contains("*ELEMENT, TYPE=C3D8I, ELSET=BODY0"));
    assert!(deck.contains("*CONTACT PAIR, INTERACTION=PILLARS, TYPE=SURFACE TO SURFACE"));
    assert!(deck.contains("*NODE FILE"));

    let r = app
        .get(&format!(
            "/v1/jobs/{}/model.inp?element=C3D8&procedure=dynamic&field_output=false",
            jobs[0]
        ))
        .await;
    assert_eq!(r.status(), 200);
    let deck = r.text().await.unwrap();
    assert!(deck.contains("*ELEMENT, TYPE=C3D8, ELSET=BODY1"));
    assert!(deck.contains("*DYNAMIC") && deck.contains("*DENSITY"));
    assert!(!deck.contains("*NODE FILE"));

    let r = app
        .get(&format!("/v1/jobs/{}/model.inp?element=C3D20", jobs[0]))
        .await;
    assert_eq!(r.status(), 422);
    let v: Value = r.json().await.unwrap();
    assert_eq!(v["code"], "bad_query", "{v}");
    // Adhesion has no standard keyword: refused with the reason.
    let r = app.get(&format!("/v1/jobs/{}/model.inp", jobs[1])).await;
    assert_eq!(r.status(), 422);
    let v: Value = r.json().await.unwrap();
    assert_eq!(v["code"], "not_exportable", "{v}");
    assert!(v["message"].as_str().unwrap().contains("adhesion"), "{v}");
    assert_eq!(app.get("/v1/jobs/999/model.inp").await.status(), 404);
}
