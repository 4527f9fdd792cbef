//! The API against its OpenAPI document: one run through every route, as a
//! user and as a remote worker, with answers that succeed and answers that
//! fail; each exchange (route, request body, status, content type, JSON
//! answer) is then checked against the served document by
//! tests/py/check_openapi.py (openapi-spec-validator, JSON Schema 2020-12),
//! which also shows that it notices a route, a request field, a response
//! field or an error code missing from the document.

use crate::helpers::{spawn_app, temp_dir, TestApp};
use serde_json::{json, Value};
use spp::params::JobParams;
use std::path::Path;
use std::process::Command;
use std::time::Duration;

/// What a call sends: a JSON body, raw bytes, headers.
#[derive(Default)]
struct Request<'a> {
    json: Option<Value>,
    bytes: Option<Vec<u8>>,
    headers: Vec<(&'a str, String)>,
}

fn with_json<'a>(body: Value) -> Request<'a> {
    Request {
        json: Some(body),
        ..Request::default()
    }
}

/// The test's client: every call is recorded for the check.
struct Recorder<'a> {
    app: &'a TestApp,
    worker_token: String,
    exchanges: Vec<Value>,
}

struct Answer {
    headers: reqwest::header::HeaderMap,
    bytes: Vec<u8>,
}

impl Answer {
    fn json(&self) -> Value {
        serde_json::from_slice(&self.bytes).unwrap_or(Value::Null)
    }
}

impl Recorder<'_> {
    /// `method` on `path` (`template` is its route, as the document names
    /// it); asserts the status.
    async fn call(
        &mut self,
        method: &str,
        template: &str,
        path: &str,
        send: Request<'_>,
        expect: u16,
    ) -> Answer {
        let url = self.app.url(path);
        let client = &self.app.client;
        let mut req = match method {
            "get" => client.get(url),
            "post" => client.post(url),
            "put" => client.put(url),
            "delete" => client.delete(url),
            m => panic!("method {m}"),
        };
        if template.starts_with("/v1/worker/") {
            req = req.bearer_auth(&self.worker_token);
        }
        if let Some(body) = &send.json {
            req = req.json(body);
        }
        if let Some(bytes) = send.bytes {
            req = req.body(bytes);
        }
        for (name, value) in &send.headers {
            req = req.header(*name, value);
        }
        let r = req.send().await.unwrap();
        let status = r.status().as_u16();
        let headers = r.headers().clone();
        let bytes = r.bytes().await.unwrap().to_vec();
        let content_type = headers
            .get("content-type")
            .and_then(|v| v.to_str().ok())
            .map(str::to_string);
        let body = content_type
            .as_deref()
            .filter(|t| t.starts_with("application/json"))
            .map(|_| serde_json::from_slice::<Value>(&bytes).unwrap());
        assert_eq!(
            status,
            expect,
            "{method} {path}: {}",
            String::from_utf8_lossy(&bytes[..bytes.len().min(500)])
        );
        self.exchanges.push(json!({
            "method": method, "path": template, "request": send.json, "status": status,
            "content_type": content_type, "body": body,
        }));
        Answer { headers, bytes }
    }

    async fn get(&mut self, template: &str, path: &str, expect: u16) -> Answer {
        self.call("get", template, path, Request::default(), expect)
            .await
    }
}

/// Every field of [`JobParams`], set: a coarse job of one increment.
fn every_param() -> Value {
    let p = JobParams {
        mesh_size: 1.0,
        substrate_element: 2.0,
        u_max: Some(0.02),
        adhesion_work: Some(0.0),
        stop_at_snap: true,
        max_increment: 0.1,
        ..JobParams::default()
    };
    let v = serde_json::to_value(&p).unwrap();
    let fields = [
        "lx",
        "tip_contact",
        "stop_at_snap",
        "max_increment",
        "u_max",
        "adhesion_work",
    ];
    assert!(fields.iter().all(|f| !v[f].is_null()), "{v}");
    v
}

/// A result file for a job of `every_param`, made by `spp simulate` as a
/// remote worker would make it.
fn result_file(dir: &Path) -> Vec<u8> {
    let out = dir.join("remote.h5");
    let status = Command::new(env!("CARGO_BIN_EXE_spp"))
        .args(["simulate", "--mesh-size", "1", "--substrate-element", "2"])
        .args(["--u-max", "0.02", "--out"])
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    std::fs::read(out).unwrap()
}

fn sha256(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The exchanges' findings by tests/py/check_openapi.py (empty: all match).
fn check(dir: &Path, doc: &[u8], exchanges: &[Value]) -> (bool, String) {
    let python = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/python-tests/bin/python");
    assert!(python.exists(), "run scripts/setup-python.sh");
    let doc_path = dir.join("openapi.json");
    let log_path = dir.join("exchanges.jsonl");
    std::fs::write(&doc_path, doc).unwrap();
    let lines: Vec<String> = exchanges.iter().map(Value::to_string).collect();
    std::fs::write(&log_path, lines.join("\n")).unwrap();
    let out = Command::new(python)
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/py/check_openapi.py"
        ))
        .arg(&doc_path)
        .arg(&log_path)
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    (out.status.success(), text)
}

/// The user's side: the service routes, a sweep, its jobs and files, and
/// the error answers of each kind of request.
async fn as_a_user(c: &mut Recorder<'_>) -> (i64, Vec<i64>) {
    c.get("/", "/", 200).await;
    c.get("/v1/health", "/v1/health", 200).await;
    c.get("/metrics", "/metrics", 200).await;
    c.get("/v1/openapi.json", "/v1/openapi.json", 200).await;
    let spec = json!({"name": "contract", "base": every_param(), "grid": {"hc": [2.8, 1.8]},
                      "zip": {"mu": [0.4]}, "cases": [{"speed": 0.2}]});
    let mut send = with_json(spec.clone());
    send.headers.push(("Idempotency-Key", "contract-1".into()));
    let created = c
        .call("post", "/v1/sweeps", "/v1/sweeps", send, 201)
        .await
        .json();
    let sweep = created["id"].as_i64().unwrap();
    let jobs: Vec<i64> = serde_json::from_value(created["jobs"].clone()).unwrap();
    let bad = [
        (json!({"name": "b", "base": {"lx": 7}}), 422),
        (json!({"name": "b", "grid": {"nope": [1]}}), 422),
        (json!({"name": "b", "grid": {"hc": []}}), 422),
        (json!({"name": "b", "zip": {"hc": [1, 2], "lx": [1]}}), 422),
        (json!({"name": "", "base": {}}), 422),
        (
            json!({"name": "b", "grid": {"hc": [1]}, "cases": [{"hc": 2}]}),
            422,
        ),
        (json!({"name": "b", "unknown": 1}), 422),
        (
            json!({"name": "b", "grid": {"hc": vec![1.0; 300], "lx": vec![1.0; 300]}}),
            413,
        ),
        (json!(["not", "an", "object"]), 422),
    ];
    for (body, status) in bad {
        c.call("post", "/v1/sweeps", "/v1/sweeps", with_json(body), status)
            .await;
    }
    let mut send = with_json(json!({"name": "other", "base": {}}));
    send.headers.push(("Idempotency-Key", "contract-1".into()));
    c.call("post", "/v1/sweeps", "/v1/sweeps", send, 422).await;
    let mut send = with_json(spec);
    send.headers.push(("Idempotency-Key", String::new()));
    c.call("post", "/v1/sweeps", "/v1/sweeps", send, 400).await;
    let send = Request {
        bytes: Some(b"{}".to_vec()),
        headers: vec![("content-type", "text/plain".into())],
        ..Request::default()
    };
    c.call("post", "/v1/sweeps", "/v1/sweeps", send, 415).await;
    c.call(
        "delete",
        "/v1/sweeps",
        "/v1/sweeps",
        Request::default(),
        405,
    )
    .await;
    c.get("/v1/sweeps", "/v1/sweeps?limit=5", 200).await;
    c.get("/v1/sweeps", "/v1/sweeps?limit=0", 422).await;
    c.get("/v1/sweeps/{id}", &format!("/v1/sweeps/{sweep}"), 200)
        .await;
    c.get("/v1/sweeps/{id}", "/v1/sweeps/999", 404).await;
    c.get("/v1/sweeps/{id}", "/v1/sweeps/abc", 404).await;
    c.get(
        "/v1/sweeps/{id}/jobs",
        &format!("/v1/sweeps/{sweep}/jobs"),
        200,
    )
    .await;
    c.get("/v1/jobs/{id}", &format!("/v1/jobs/{}", jobs[0]), 200)
        .await;
    c.get("/v1/jobs/{id}", "/v1/jobs/0123", 404).await;
    c.get(
        "/v1/jobs/{id}/result.h5",
        &format!("/v1/jobs/{}/result.h5", jobs[0]),
        409,
    )
    .await;
    c.get(
        "/v1/sweeps/{id}/plot.svg",
        &format!("/v1/sweeps/{sweep}/plot.svg"),
        409,
    )
    .await;
    let model = "/v1/jobs/{id}/model.inp";
    c.get(
        model,
        &format!("/v1/jobs/{}/model.inp?element=C3D8R", jobs[0]),
        200,
    )
    .await;
    c.get(
        model,
        &format!("/v1/jobs/{}/model.inp?element=Q4", jobs[0]),
        422,
    )
    .await;
    c.get("/v1/nope", "/v1/nope", 404).await;
    (sweep, jobs)
}

/// The worker's side: claim, heartbeat, progress, upload, release, fail,
/// and the answers to stale leases and bad bodies.
async fn as_a_worker(c: &mut Recorder<'_>, jobs: &[i64], result: Vec<u8>) {
    c.get("/v1/worker/config", "/v1/worker/config", 200).await;
    let claim = |worker: &str| {
        with_json(
            json!({"worker": worker, "solver_version": spp::sweep::SOLVER_VERSION,
                         "slurm_job_id": "77_1"}),
        )
    };
    c.call(
        "post",
        "/v1/worker/claim",
        "/v1/worker/claim",
        claim("local:x"),
        422,
    )
    .await;
    let first = c
        .call(
            "post",
            "/v1/worker/claim",
            "/v1/worker/claim",
            claim("w"),
            200,
        )
        .await
        .json();
    assert_eq!(first["job_id"].as_i64(), Some(jobs[0]), "{first}");
    let job = |verb: &str| format!("/v1/worker/jobs/{{id}}/{verb}");
    let at = |id: i64, verb: &str| format!("/v1/worker/jobs/{id}/{verb}");
    let lease = json!({"worker": "w", "attempt": 1});
    c.call(
        "post",
        &job("heartbeat"),
        &at(jobs[0], "heartbeat"),
        with_json(lease.clone()),
        204,
    )
    .await;
    let stale = json!({"worker": "w", "attempt": 9});
    c.call(
        "post",
        &job("heartbeat"),
        &at(jobs[0], "heartbeat"),
        with_json(stale),
        409,
    )
    .await;
    c.call(
        "post",
        &job("heartbeat"),
        "/v1/worker/jobs/x/heartbeat",
        with_json(lease.clone()),
        404,
    )
    .await;
    c.call(
        "post",
        &job("heartbeat"),
        &at(jobs[0], "heartbeat"),
        with_json(json!({"worker": "w"})),
        422,
    )
    .await;
    let progress = json!({"worker": "w", "attempt": 1, "increment": 1, "u": 0.01});
    c.call(
        "post",
        &job("progress"),
        &at(jobs[0], "progress"),
        with_json(progress),
        204,
    )
    .await;
    let backwards = json!({"worker": "w", "attempt": 1, "increment": -1, "u": 0.01});
    c.call(
        "post",
        &job("progress"),
        &at(jobs[0], "progress"),
        with_json(backwards),
        422,
    )
    .await;
    let upload = |sha: &str| {
        format!(
            "/v1/worker/jobs/{}/result?worker=w&attempt=1&sha256={sha}&solve_seconds=1&increment=1&u=0.02",
            jobs[0]
        )
    };
    let put = |bytes: Vec<u8>| Request {
        bytes: Some(bytes),
        ..Request::default()
    };
    c.call(
        "put",
        &job("result"),
        &upload("xyz"),
        put(result.clone()),
        422,
    )
    .await;
    c.call(
        "put",
        &job("result"),
        &upload(&"0".repeat(64)),
        put(result.clone()),
        422,
    )
    .await;
    let sha = sha256(&result);
    c.call("put", &job("result"), &upload(&sha), put(result), 204)
        .await;
    c.call(
        "post",
        "/v1/worker/claim",
        "/v1/worker/claim",
        claim("w"),
        200,
    )
    .await;
    c.call(
        "post",
        &job("release"),
        &at(jobs[1], "release"),
        with_json(lease),
        204,
    )
    .await;
    let again = c
        .call(
            "post",
            "/v1/worker/claim",
            "/v1/worker/claim",
            claim("w"),
            200,
        )
        .await
        .json();
    let attempt = again["attempt"].as_i64().unwrap();
    let fail = |code: &str| {
        with_json(json!({"worker": "w", "attempt": attempt, "reason": "given up", "code": code}))
    };
    c.call(
        "post",
        &job("fail"),
        &at(jobs[1], "fail"),
        fail("Not A Code"),
        422,
    )
    .await;
    c.call(
        "post",
        &job("fail"),
        &at(jobs[1], "fail"),
        fail("diverged"),
        204,
    )
    .await;
    c.call(
        "post",
        "/v1/worker/claim",
        "/v1/worker/claim",
        claim("w"),
        204,
    )
    .await;
}

/// The files of the finished sweep, the cancel, and the discrepancy
/// workflow's answers.
async fn the_results(c: &mut Recorder<'_>, sweep: i64, jobs: &[i64]) {
    let result = format!("/v1/jobs/{}/result.h5", jobs[0]);
    let etag = c.get("/v1/jobs/{id}/result.h5", &result, 200).await.headers["etag"]
        .to_str()
        .unwrap()
        .to_string();
    let send = Request {
        headers: vec![("If-None-Match", etag)],
        ..Request::default()
    };
    c.call("get", "/v1/jobs/{id}/result.h5", &result, send, 304)
        .await;
    let files = [
        ("/v1/jobs/{id}/result.vtkhdf", "result.vtkhdf"),
        ("/v1/jobs/{id}/history.csv", "history.csv"),
        ("/v1/jobs/{id}/plot.svg", "plot.svg"),
    ];
    for (template, file) in files {
        c.get(template, &format!("/v1/jobs/{}/{file}", jobs[0]), 200)
            .await;
    }
    c.get(
        "/v1/jobs/{id}/history.csv",
        &format!("/v1/jobs/{}/history.csv", jobs[1]),
        409,
    )
    .await;
    c.get(
        "/v1/sweeps/{id}/results.h5",
        &format!("/v1/sweeps/{sweep}/results.h5"),
        200,
    )
    .await;
    c.get(
        "/v1/sweeps/{id}/plot.svg",
        &format!("/v1/sweeps/{sweep}/plot.svg"),
        200,
    )
    .await;
    let cancel = "/v1/sweeps/{id}/cancel";
    let path = format!("/v1/sweeps/{sweep}/cancel");
    c.call("post", cancel, &path, with_json(json!({"x": 1})), 422)
        .await;
    let r = c
        .call("post", cancel, &path, with_json(json!({})), 200)
        .await;
    assert_eq!(r.json()["cancelled"], 0);
    let d = "/v1/discrepancy";
    let file = |text: &str| json!({"files": [{"name": "a.txt", "text": text}]});
    c.call("post", d, d, with_json(file("no header\n")), 422)
        .await;
    c.call("post", d, d, with_json(json!({"files": []})), 422)
        .await;
    let mut text = String::from("# lx = 1\n# hc = 1.8\n# speed = 0.05\n");
    for i in 0..=100 {
        let x = 0.02 * f64::from(i);
        text.push_str(&format!("{x:.3}, {:.4}, {:.4}\n", 0.1 * x, 0.05 * x));
    }
    let mut body = file(&text);
    body["mesh_size"] = json!(1.0);
    body["substrate_element"] = json!(3.0);
    body["final_mesh_size"] = json!(1.0);
    body["final_substrate_element"] = json!(3.0);
    let queued = c.call("post", d, d, with_json(body), 202).await.json();
    let id = queued["id"].as_i64().unwrap();
    c.get(
        "/v1/discrepancy/{id}",
        &format!("/v1/discrepancy/{id}"),
        200,
    )
    .await;
    c.get("/v1/discrepancy/{id}", "/v1/discrepancy/77", 404)
        .await;
    for report in ["report.json", "report.md"] {
        let template = format!("/v1/discrepancy/{{id}}/{report}");
        c.get(&template, &format!("/v1/discrepancy/{id}/{report}"), 409)
            .await;
    }
}

#[tokio::test]
async fn every_answer_matches_the_openapi_document() {
    let root = temp_dir();
    let app = spawn_app(root.path(), 0).await;
    let result = result_file(root.path());
    let mut c = Recorder {
        app: &app,
        worker_token: crate::remote::token(&app),
        exchanges: Vec::new(),
    };
    let (sweep, jobs) = as_a_user(&mut c).await;
    assert_eq!(jobs.len(), 2);
    as_a_worker(&mut c, &jobs, result).await;
    let done = app.wait_done(sweep, Duration::from_secs(30)).await;
    assert_eq!(done["counts"]["succeeded"], 1, "{done}");
    the_results(&mut c, sweep, &jobs).await;
    // Every documented operation was called.
    let doc = app.get("/v1/openapi.json").await.bytes().await.unwrap();
    let parsed: Value = serde_json::from_slice(&doc).unwrap();
    for (method, path) in spp::http::ROUTES {
        assert!(
            c.exchanges
                .iter()
                .any(|e| e["method"] == method && e["path"] == path),
            "{method} {path} was not called"
        );
        assert!(parsed["paths"][path][method].is_object(), "{method} {path}");
    }
    let (ok, report) = check(root.path(), &doc, &c.exchanges);
    assert!(ok, "{report}");
    eprintln!("{}", report.trim());
    // A drifted answer is caught: a job without its state.
    let mut drifted = c.exchanges.clone();
    let job = drifted
        .iter_mut()
        .find(|e| e["path"] == "/v1/jobs/{id}" && e["status"] == 200)
        .unwrap();
    job["body"]["state"] = json!("lost");
    let (ok, report) = check(root.path(), &doc, &drifted);
    assert!(!ok && report.contains("lost"), "{report}");
}
