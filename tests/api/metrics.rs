//! `/metrics` read by the Prometheus project's own parser (its Python
//! client's strict OpenMetrics parser, tests/py/parse_metrics.py): the
//! exposition parses, and the counters, histogram, gauges and build info
//! say what the service did.

use crate::helpers::{spawn_app, temp_dir, tiny};
use serde_json::{json, Value};
use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

/// The families of an exposition, as the Prometheus parser reads them.
fn parse(exposition: &str) -> Value {
    let python = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/python-tests/bin/python");
    assert!(python.exists(), "run scripts/setup-python.sh");
    let mut child = Command::new(python)
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/py/parse_metrics.py"
        ))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(exposition.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "the parser rejects the exposition: {}\n{exposition}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The value of the sample `name` whose labels include `labels`.
fn sample(families: &Value, family: &str, name: &str, labels: &Value) -> f64 {
    let f = &families[family];
    f["samples"]
        .as_array()
        .unwrap_or_else(|| panic!("no family {family}: {families}"))
        .iter()
        .find(|s| {
            s[0] == name
                && labels
                    .as_object()
                    .unwrap()
                    .iter()
                    .all(|(k, v)| &s[1][k] == v)
        })
        .unwrap_or_else(|| panic!("no sample {name} {labels} in {f}"))[2]
        .as_f64()
        .unwrap()
}

#[tokio::test]
async fn metrics_parse_as_openmetrics_and_count_what_the_service_did() {
    let root = temp_dir();
    let app = spawn_app(root.path(), 1).await;
    let (sweep, _) = app
        .submit(&json!({"name": "m", "base": tiny(), "cases": [{"hc": 2.8}, {"hc": 3.8}]}))
        .await;
    let done = app.wait_done(sweep, Duration::from_secs(120)).await;
    assert_eq!(done["counts"]["succeeded"], 2, "{done}");
    // A twin: reused, not solved again.
    let (twin, _) = app
        .submit(&json!({"name": "m2", "base": tiny(), "cases": [{"hc": 2.8}]}))
        .await;
    app.wait_done(twin, Duration::from_secs(60)).await;
    assert_eq!(app.get("/v1/no-such-route").await.status(), 404);
    let r = app.get("/metrics").await;
    assert!(r.headers()["content-type"]
        .to_str()
        .unwrap()
        .starts_with("application/openmetrics-text"));
    let f = parse(&r.text().await.unwrap());

    assert_eq!(f["spp_jobs_finished"]["type"], "counter");
    let finished = |outcome: &str| {
        sample(
            &f,
            "spp_jobs_finished",
            "spp_jobs_finished_total",
            &json!({"outcome": outcome}),
        )
    };
    assert_eq!(finished("solved"), 2.0);
    assert_eq!(finished("reused"), 1.0);
    assert_eq!(finished("failed"), 0.0);

    assert_eq!(f["spp_solve_seconds"]["type"], "histogram");
    let count = sample(
        &f,
        "spp_solve_seconds",
        "spp_solve_seconds_count",
        &json!({}),
    );
    let inf = sample(
        &f,
        "spp_solve_seconds",
        "spp_solve_seconds_bucket",
        &json!({"le": "+Inf"}),
    );
    let sum = sample(&f, "spp_solve_seconds", "spp_solve_seconds_sum", &json!({}));
    assert_eq!((count, inf), (2.0, 2.0));
    assert!(sum > 0.0 && sum < 120.0, "{sum}");

    assert_eq!(f["spp_queue_depth"]["type"], "gauge");
    assert_eq!(
        sample(&f, "spp_queue_depth", "spp_queue_depth", &json!({})),
        0.0
    );
    let succeeded = sample(&f, "spp_jobs", "spp_jobs", &json!({"state": "succeeded"}));
    assert_eq!(succeeded, 3.0);

    assert_eq!(f["spp_build"]["type"], "info");
    let version = json!({"version": env!("CARGO_PKG_VERSION")});
    assert_eq!(sample(&f, "spp_build", "spp_build_info", &version), 1.0);

    assert_eq!(f["spp_http_requests"]["type"], "counter");
    let requests =
        |labels: Value| sample(&f, "spp_http_requests", "spp_http_requests_total", &labels);
    let posted = json!({"method": "POST", "route": "/v1/sweeps", "status": "201"});
    assert_eq!(requests(posted), 2.0);
    let unmatched = json!({"method": "GET", "route": "unmatched", "status": "404"});
    assert_eq!(requests(unmatched), 1.0);
    let polled = json!({"method": "GET", "route": "/v1/sweeps/{id}", "status": "200"});
    assert!(requests(polled) >= 2.0);
}
