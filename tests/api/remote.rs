//! Remote workers over HTTP (no Slurm): the worker token, leases that
//! lapse, the checked upload, a worker killed in the middle of its upload,
//! SIGTERM, the refusal of a non-loopback address without an API token,
//! and result files identical to the local pool's.

use crate::helpers::{files_in, spawn_app, spawn_app_in, temp_dir, TestApp};
use serde_json::{json, Value};
use sha2::{Digest, Sha256};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::Notify;

/// Starts `spp worker` against `server`; its log goes to `log`.
pub fn spawn_worker(server: &str, token_file: &Path, log: &Path, extra: &[&str]) -> Child {
    let log = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(log)
        .unwrap();
    Command::new(env!("CARGO_BIN_EXE_spp"))
        .args(["worker", "--server", server, "--token-file"])
        .arg(token_file)
        .args(extra)
        .stdout(Stdio::null())
        .stderr(log)
        .spawn()
        .expect("starting spp worker")
}

pub fn token(app: &TestApp) -> String {
    std::fs::read_to_string(app.data_dir.join("worker.token"))
        .unwrap()
        .trim()
        .to_string()
}

fn sha256(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The worker API by hand, as a worker would call it.
struct Hand<'a> {
    app: &'a TestApp,
    token: String,
}

impl Hand<'_> {
    async fn post(&self, path: &str, body: Value) -> reqwest::Response {
        self.app
            .client
            .post(self.app.url(&format!("/v1/worker{path}")))
            .bearer_auth(&self.token)
            .json(&body)
            .send()
            .await
            .unwrap()
    }

    async fn claim(&self, worker: &str) -> Value {
        let r = self
            .post(
                "/claim",
                json!({"worker": worker, "solver_version": spp::sweep::SOLVER_VERSION}),
            )
            .await;
        assert_eq!(r.status(), 200);
        r.json().await.unwrap()
    }

    async fn upload(
        &self,
        job: i64,
        worker: &str,
        attempt: i64,
        bytes: Vec<u8>,
        sha: &str,
    ) -> reqwest::Response {
        self.app
            .client
            .put(self.app.url(&format!("/v1/worker/jobs/{job}/result")))
            .bearer_auth(&self.token)
            .query(&[
                ("worker", worker.to_string()),
                ("attempt", attempt.to_string()),
                ("sha256", sha.to_string()),
                ("solve_seconds", "1".into()),
                ("increment", "1".into()),
                ("u", "0.02".into()),
            ])
            .body(bytes)
            .send()
            .await
            .unwrap()
    }
}

async fn code(r: reqwest::Response) -> (u16, String) {
    let status = r.status().as_u16();
    let v: Value = r.json().await.unwrap_or(Value::Null);
    (status, v["code"].as_str().unwrap_or("").to_string())
}

#[tokio::test]
async fn worker_calls_without_the_worker_token_get_401_and_change_nothing() {
    let root = temp_dir();
    let app = spawn_app(root.path(), 0).await;
    let path = app.data_dir.join("worker.token");
    let mode =
        std::os::unix::fs::PermissionsExt::mode(&std::fs::metadata(&path).unwrap().permissions());
    assert_eq!(mode & 0o777, 0o600, "the token file is private");
    assert_eq!(token(&app).len(), 64);
    let (_, jobs) = app
        .submit(&json!({"name": "t", "base": {"mesh_size": 1.0, "u_max": 0.02}}))
        .await;
    let lease = json!({"worker": "w", "attempt": 1});
    let calls: Vec<(&str, String, Value)> = vec![
        ("get", "/v1/worker/config".into(), Value::Null),
        ("post", "/v1/worker/claim".into(), json!({"worker": "w", "solver_version": spp::sweep::SOLVER_VERSION})),
        ("post", format!("/v1/worker/jobs/{}/heartbeat", jobs[0]), lease.clone()),
        ("post", format!("/v1/worker/jobs/{}/progress", jobs[0]), json!({"worker": "w", "attempt": 1, "increment": 1, "u": 0.01})),
        ("put", format!("/v1/worker/jobs/{}/result?worker=w&attempt=1&sha256={}&solve_seconds=1&increment=1&u=0.02", jobs[0], "0".repeat(64)), Value::Null),
        ("post", format!("/v1/worker/jobs/{}/fail", jobs[0]), json!({"worker": "w", "attempt": 1, "reason": "x"})),
        ("post", format!("/v1/worker/jobs/{}/release", jobs[0]), lease),
    ];
    let wrong = "f".repeat(64);
    for (method, path, body) in &calls {
        for auth in [None, Some(wrong.as_str()), Some("Bearer")] {
            let mut req = match *method {
                "get" => app.client.get(app.url(path)),
                "put" => app.client.put(app.url(path)).body(vec![1u8; 100]),
                _ => app.client.post(app.url(path)).json(body),
            };
            if let Some(t) = auth {
                req = req.bearer_auth(t);
            }
            let r = req.send().await.unwrap();
            assert_eq!(r.status(), 401, "{method} {path} with {auth:?}");
            assert_eq!(r.headers()["www-authenticate"], "Bearer");
            let v: Value = r.json().await.unwrap();
            assert_eq!(v["code"], "unauthorized", "{v}");
        }
    }
    let job = app.get_json(&format!("/v1/jobs/{}", jobs[0])).await;
    assert_eq!(
        (job["state"].as_str(), job["attempts"].as_i64()),
        (Some("queued"), Some(0)),
        "{job}"
    );
    assert!(files_in(&app.results_dir()).is_empty());
    // The right token works.
    let r = app
        .client
        .get(app.url("/v1/worker/config"))
        .bearer_auth(token(&app))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let v: Value = r.json().await.unwrap();
    assert_eq!(v["solver_version"], spp::sweep::SOLVER_VERSION);
}

#[tokio::test]
async fn a_lease_that_lapsed_or_was_cancelled_gets_409_and_changes_nothing() {
    let root = temp_dir();
    let app = spawn_app_in(&root.path().join("data"), 0, &["--lease-timeout", "3"]).await;
    let hand = Hand {
        app: &app,
        token: token(&app),
    };
    let (sweep, jobs) = app
        .submit(&json!({"name": "l", "base": {"mesh_size": 1.0, "u_max": 0.02}, "grid": {"hc": [2.8, 1.8]}}))
        .await;
    // A claim hands out the parameters as stored, with the lease.
    let c = hand.claim("remote:a").await;
    assert_eq!(
        (c["job_id"].as_i64(), c["attempt"].as_i64()),
        (Some(jobs[0]), Some(1)),
        "{c}"
    );
    assert_eq!(c["params"]["hc"], 2.8);
    let job = app.get_json(&format!("/v1/jobs/{}", jobs[0])).await;
    assert_eq!(job["worker"], "remote:a");
    // Names of the server's own pool are refused.
    let r = hand
        .post(
            "/claim",
            json!({"worker": "local:1:2", "solver_version": spp::sweep::SOLVER_VERSION}),
        )
        .await;
    assert_eq!(code(r).await, (422, "bad_worker_name".into()));
    let r = hand
        .post(
            "/claim",
            json!({"worker": "remote:b", "solver_version": "0.0.0+other"}),
        )
        .await;
    assert_eq!(code(r).await, (422, "solver_version_mismatch".into()));
    // No heartbeat for 3 s: the reaper (every second) queues it again.
    let start = Instant::now();
    loop {
        let job = app.get_json(&format!("/v1/jobs/{}", jobs[0])).await;
        if job["state"] == "queued" {
            assert!(job["error"].as_str().unwrap().contains("remote:a"), "{job}");
            break;
        }
        assert!(start.elapsed() < Duration::from_secs(20), "{job}");
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
    let again = hand.claim("remote:b").await;
    assert_eq!(
        (again["job_id"].as_i64(), again["attempt"].as_i64()),
        (Some(jobs[0]), Some(2))
    );
    let id = jobs[0];
    let live = json!({"worker": "remote:b", "attempt": 2});
    let stale = json!({"worker": "remote:a", "attempt": 1});
    for (verb, body) in [
        ("heartbeat", stale.clone()),
        (
            "progress",
            json!({"worker": "remote:a", "attempt": 1, "increment": 5, "u": 0.01}),
        ),
        (
            "fail",
            json!({"worker": "remote:a", "attempt": 1, "reason": "stale"}),
        ),
        ("release", stale.clone()),
        // The right worker with an old attempt number is stale too.
        ("heartbeat", json!({"worker": "remote:b", "attempt": 1})),
    ] {
        let r = hand.post(&format!("/jobs/{id}/{verb}"), body).await;
        assert_eq!(code(r).await, (409, "lease_lost".into()), "{verb}");
    }
    let r = hand
        .upload(
            id,
            "remote:a",
            1,
            b"not a file".to_vec(),
            &sha256(b"not a file"),
        )
        .await;
    assert_eq!(code(r).await, (409, "lease_lost".into()));
    let job = app.get_json(&format!("/v1/jobs/{id}")).await;
    assert_eq!(job["state"], "running");
    assert_eq!(job["worker"], "remote:b");
    assert_eq!(job["progress"]["increment"], 0, "{job}");
    assert!(files_in(&app.results_dir()).is_empty());
    // The holder's own calls work; a cancelled sweep takes the lease away.
    let r = hand
        .post(&format!("/jobs/{id}/heartbeat"), live.clone())
        .await;
    assert_eq!(r.status(), 204);
    let r = hand
        .post(
            &format!("/jobs/{id}/progress"),
            json!({"worker": "remote:b", "attempt": 2, "increment": 1, "u": 0.01}),
        )
        .await;
    assert_eq!(r.status(), 204);
    let job = app.get_json(&format!("/v1/jobs/{id}")).await;
    assert_eq!(job["progress"]["increment"], 1, "{job}");
    let r = app.cancel(sweep).await;
    assert_eq!(r.status(), 200);
    let r = hand
        .post(&format!("/jobs/{id}/heartbeat"), live.clone())
        .await;
    assert_eq!(code(r).await, (409, "lease_lost".into()));
    let r = hand.post(&format!("/jobs/{id}/release"), live).await;
    assert_eq!(code(r).await, (409, "lease_lost".into()));
    let job = app.get_json(&format!("/v1/jobs/{id}")).await;
    assert_eq!(job["state"], "cancelled", "{job}");
    // Nothing queued any more: a claim finds nothing.
    let r = hand
        .post(
            "/claim",
            json!({"worker": "remote:c", "solver_version": spp::sweep::SOLVER_VERSION}),
        )
        .await;
    assert_eq!(r.status(), 204);
}

#[tokio::test]
async fn an_upload_with_a_wrong_checksum_or_not_a_result_file_is_refused() {
    let root = temp_dir();
    let app = spawn_app(root.path(), 0).await;
    let hand = Hand {
        app: &app,
        token: token(&app),
    };
    let (_, jobs) = app
        .submit(&json!({"name": "c", "base": {"mesh_size": 1.0, "u_max": 0.02}}))
        .await;
    let c = hand.claim("remote:a").await;
    let id = jobs[0];
    assert_eq!(c["job_id"], id);
    // Larger than the 1 MiB limit of JSON bodies: uploads are not held to it.
    let bytes = vec![7u8; 3_000_000];
    let r = hand
        .upload(id, "remote:a", 1, bytes.clone(), &sha256(b"other"))
        .await;
    let status = r.status();
    let v: Value = r.json().await.unwrap();
    assert_eq!(
        (status.as_u16(), v["code"].as_str()),
        (422, Some("checksum_mismatch")),
        "{v}"
    );
    assert!(
        v["message"].as_str().unwrap().contains("3000000 bytes"),
        "{v}"
    );
    assert!(files_in(&app.results_dir()).is_empty());
    let r = hand
        .upload(id, "remote:a", 1, bytes.clone(), &sha256(&bytes))
        .await;
    assert_eq!(code(r).await, (422, "invalid_result".into()));
    let r = hand.upload(id, "remote:a", 1, bytes, "XYZ").await;
    assert_eq!(code(r).await, (422, "bad_checksum".into()));
    assert!(files_in(&app.results_dir()).is_empty());
    let job = app.get_json(&format!("/v1/jobs/{id}")).await;
    assert_eq!(job["state"], "running", "{job}");
}

/// A relay to `server` that, once it has passed on `keep` bytes of the
/// body of a `PUT .../result`, forwards nothing more of that connection
/// and signals `stalled`; when the client's side closes, it closes the
/// server's side, mid-body.
async fn stalling_relay(server: String, keep: usize) -> (String, Arc<Notify>) {
    let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let stalled = Arc::new(Notify::new());
    let signal = stalled.clone();
    let target = server.trim_start_matches("http://").to_string();
    tokio::spawn(async move {
        loop {
            let Ok((client, _)) = listener.accept().await else {
                return;
            };
            let upstream = TcpStream::connect(&target).await.unwrap();
            let signal = signal.clone();
            tokio::spawn(async move {
                let (mut cr, mut cw) = client.into_split();
                let (mut sr, mut sw) = upstream.into_split();
                tokio::spawn(async move {
                    let _ = tokio::io::copy(&mut sr, &mut cw).await;
                });
                let mut seen: Vec<u8> = Vec::new();
                let mut body_start: Option<usize> = None;
                let mut buf = vec![0u8; 16 << 10];
                loop {
                    let n = match cr.read(&mut buf).await {
                        Ok(0) | Err(_) => return, // drops the server side
                        Ok(n) => n,
                    };
                    let from = seen.len();
                    seen.extend_from_slice(&buf[..n]);
                    if body_start.is_none() {
                        if let Some(p) = find(&seen, b"PUT /v1/worker/jobs/") {
                            if let Some(h) = find(&seen[p..], b"\r\n\r\n") {
                                body_start = Some(p + h + 4);
                            }
                        }
                    }
                    let limit = body_start.map_or(usize::MAX, |b| b + keep);
                    let end = seen.len().min(limit);
                    if end > from && sw.write_all(&seen[from..end]).await.is_err() {
                        return;
                    }
                    if seen.len() >= limit {
                        signal.notify_one();
                        // Swallow the rest until the client goes away.
                        while matches!(cr.read(&mut buf).await, Ok(n) if n > 0) {}
                        return;
                    }
                }
            });
        }
    });
    (format!("http://{addr}"), stalled)
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

async fn wait_job(
    app: &TestApp,
    id: i64,
    timeout: Duration,
    pred: impl Fn(&Value) -> bool,
) -> Value {
    let start = Instant::now();
    loop {
        let job = app.get_json(&format!("/v1/jobs/{id}")).await;
        if pred(&job) {
            return job;
        }
        assert!(start.elapsed() < timeout, "{job}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

#[tokio::test]
async fn a_worker_killed_mid_upload_leaves_no_file_and_its_job_is_retried() {
    let root = temp_dir();
    let app = spawn_app_in(&root.path().join("data"), 0, &["--lease-timeout", "2"]).await;
    let token_file = app.data_dir.join("worker.token");
    let (_, jobs) = app
        .submit(&json!({"name": "k", "base": {"mesh_size": 1.0, "u_max": 0.02}}))
        .await;
    let id = jobs[0];
    let (relay, stalled) = stalling_relay(app.base.clone(), 20_000).await;
    let mut first = spawn_worker(&relay, &token_file, &root.path().join("w1.log"), &[]);
    tokio::time::timeout(Duration::from_secs(120), stalled.notified())
        .await
        .expect("the worker reached its upload");
    // Part of the file has arrived: it is in the .partial file, not the result.
    let partial = format!("{id}.h5.partial");
    let start = Instant::now();
    while !files_in(&app.results_dir()).contains(&partial) {
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "{:?}",
            files_in(&app.results_dir())
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    assert_eq!(files_in(&app.results_dir()), vec![partial]);
    first.kill().unwrap(); // SIGKILL
    first.wait().unwrap();
    let start = Instant::now();
    while !files_in(&app.results_dir()).is_empty() {
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "{:?}",
            files_in(&app.results_dir())
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let r = app.get(&format!("/v1/jobs/{id}/result.h5")).await;
    assert_eq!(r.status(), 409);
    // Its lease lapses; the job is queued again and a second worker does it.
    let job = wait_job(&app, id, Duration::from_secs(30), |j| {
        j["state"] == "queued"
    })
    .await;
    assert_eq!(job["attempts"], 1, "{job}");
    let mut second = spawn_worker(
        &app.base,
        &token_file,
        &root.path().join("w2.log"),
        &["--exit-when-idle", "1"],
    );
    let job = wait_job(&app, id, Duration::from_secs(120), |j| {
        j["state"] == "succeeded"
    })
    .await;
    assert_eq!(job["attempts"], 2, "{job}");
    assert!(job["error"].is_null(), "{job}");
    assert!(
        second.wait().unwrap().success(),
        "the worker exits once idle"
    );
    assert_eq!(files_in(&app.results_dir()), vec![format!("{id}.h5")]);
    let r = app.get(&format!("/v1/jobs/{id}/result.h5")).await;
    assert_eq!(r.status(), 200);
    let path = root.path().join("dl.h5");
    std::fs::write(&path, r.bytes().await.unwrap()).unwrap();
    let h = spp::results::reader::read_history(&path).unwrap();
    assert_eq!(*h.column("u").unwrap().last().unwrap(), 0.02);
}

#[tokio::test]
async fn sigterm_makes_a_worker_give_its_running_job_back() {
    let root = temp_dir();
    let app = spawn_app(root.path(), 0).await;
    let token_file = app.data_dir.join("worker.token");
    let (sweep, jobs) = app
        .submit(&json!({"name": "term", "base": {"mesh_size": 1.0, "u_max": 0.3}, "cases": [{"hc": 2.8}]}))
        .await;
    let mut worker = spawn_worker(&app.base, &token_file, &root.path().join("w.log"), &[]);
    app.wait_for(sweep, Duration::from_secs(60), |v| {
        v["jobs"][0]["fraction"].as_f64().unwrap() > 0.0
    })
    .await;
    let t = Instant::now();
    let ok = Command::new("kill")
        .args(["-TERM", &worker.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
    let status = worker.wait().unwrap();
    println!(
        "worker stopped {:.2} s after SIGTERM",
        t.elapsed().as_secs_f64()
    );
    assert!(status.success(), "{status:?}");
    let job = app.get_json(&format!("/v1/jobs/{}", jobs[0])).await;
    assert_eq!(job["state"], "queued", "{job}");
    assert_eq!(
        job["attempts"], 0,
        "a released attempt does not count: {job}"
    );
    assert!(files_in(&app.results_dir()).is_empty());
}

#[tokio::test]
async fn a_non_loopback_address_needs_an_api_token_which_then_guards_the_api() {
    let root = temp_dir();
    let mut refused = Command::new(env!("CARGO_BIN_EXE_spp"))
        .args(["serve", "--bind", "0.0.0.0:0", "--cores", "0", "--data-dir"])
        .arg(root.path().join("refused"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while refused.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(30) {
            refused.kill().unwrap();
            refused.wait().unwrap();
            panic!("spp serve listened on 0.0.0.0 without an API token");
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let out = refused.wait_with_output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--api-token-file") && err.contains("0.0.0.0"),
        "{err}"
    );
    assert!(
        !root.path().join("refused/spp.sqlite").exists(),
        "refused before anything"
    );
    let token_file = root.path().join("api.token");
    std::fs::write(&token_file, "a-long-enough-api-token-0123456789\n").unwrap();
    std::fs::set_permissions(
        &token_file,
        std::os::unix::fs::PermissionsExt::from_mode(0o600),
    )
    .unwrap();
    let arg = token_file.display().to_string();
    // With the token the same address is accepted (no request is sent to it).
    let mut open = Command::new(env!("CARGO_BIN_EXE_spp"))
        .args([
            "serve",
            "--bind",
            "0.0.0.0:0",
            "--cores",
            "0",
            "--api-token-file",
            &arg,
            "--data-dir",
        ])
        .arg(root.path().join("open"))
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut line = String::new();
    std::io::BufRead::read_line(
        &mut std::io::BufReader::new(open.stdout.take().unwrap()),
        &mut line,
    )
    .unwrap();
    open.kill().unwrap();
    open.wait().unwrap();
    assert!(
        line.starts_with("spp serve: listening on http://0.0.0.0:"),
        "{line}"
    );
    let mut app = spawn_app_in(&root.path().join("data"), 0, &["--api-token-file", &arg]).await;
    // Bound to loopback here; the token guards every user route all the same.
    for path in ["/v1/sweeps", "/v1/health", "/metrics", "/v1/jobs/1"] {
        let r = app.get(path).await;
        assert_eq!(r.status(), 401, "{path}");
    }
    let r = app
        .post_sweep(&json!({"name": "x", "base": {"mesh_size": 1.0}}))
        .await;
    assert_eq!(r.status(), 401);
    app.client = reqwest::Client::builder()
        .default_headers(
            [(
                reqwest::header::AUTHORIZATION,
                "Bearer a-long-enough-api-token-0123456789".parse().unwrap(),
            )]
            .into_iter()
            .collect(),
        )
        .build()
        .unwrap();
    let (_, jobs) = app
        .submit(&json!({"name": "x", "base": {"mesh_size": 1.0, "u_max": 0.02}}))
        .await;
    assert_eq!(jobs.len(), 1);
    // With the token, the server answers to the name other machines reach
    // it by (no Host check: a web page cannot send the token).
    let r = app
        .client
        .get(app.url("/v1/health"))
        .header(reqwest::header::HOST, "login-node.cluster.example:8080")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    // The API token is not the worker token.
    let r = app.get("/v1/worker/config").await;
    assert_eq!(r.status(), 401);
}

#[tokio::test]
async fn a_lease_lost_while_the_file_arrives_stores_nothing() {
    let root = temp_dir();
    let app = spawn_app(root.path(), 0).await;
    let hand = Hand {
        app: &app,
        token: token(&app),
    };
    let (sweep, jobs) = app
        .submit(&json!({"name": "u", "base": {"mesh_size": 1.0, "u_max": 0.02}}))
        .await;
    let id = jobs[0];
    assert_eq!(hand.claim("remote:a").await["job_id"], id);
    // A real result file of the same job, so that only the lease can fail.
    let file = root.path().join("made.h5");
    let out = Command::new(env!("CARGO_BIN_EXE_spp"))
        .args(["simulate", "--mesh-size", "1", "--u-max", "0.02", "--out"])
        .arg(&file)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bytes = std::fs::read(&file).unwrap();
    let half = bytes.len() / 2;
    let (tx, rx) = tokio::sync::mpsc::channel::<Result<Vec<u8>, std::io::Error>>(2);
    let body = reqwest::Body::wrap_stream(futures_util::stream::unfold(rx, |mut rx| async {
        rx.recv().await.map(|chunk| (chunk, rx))
    }));
    let put = app
        .client
        .put(app.url(&format!("/v1/worker/jobs/{id}/result")))
        .bearer_auth(token(&app))
        .query(&[
            ("worker", "remote:a".to_string()),
            ("attempt", "1".into()),
            ("sha256", sha256(&bytes)),
            ("solve_seconds", "1".into()),
            ("increment", "1".into()),
            ("u", "0.02".into()),
        ])
        .header("content-length", bytes.len())
        .body(body)
        .send();
    let response = tokio::spawn(put);
    tx.send(Ok(bytes[..half].to_vec())).await.unwrap();
    let partial = format!("{id}.h5.partial");
    let start = Instant::now();
    while !files_in(&app.results_dir()).contains(&partial) {
        assert!(start.elapsed() < Duration::from_secs(10));
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    // The sweep is cancelled while the rest of the file is on its way.
    let r = app.cancel(sweep).await;
    assert_eq!(r.status(), 200);
    tx.send(Ok(bytes[half..].to_vec())).await.unwrap();
    drop(tx);
    let r = response.await.unwrap().unwrap();
    assert_eq!(code(r).await, (409, "lease_lost".into()));
    assert!(
        files_in(&app.results_dir()).is_empty(),
        "{:?}",
        files_in(&app.results_dir())
    );
    let job = app.get_json(&format!("/v1/jobs/{id}")).await;
    assert_eq!(job["state"], "cancelled", "{job}");
}

// A remote worker's failure is stored with its code, as GET /v1/jobs/{id}
// then shows it; a code that is not one is refused and changes nothing.
#[tokio::test]
async fn a_remote_failure_keeps_its_error_code() {
    let root = temp_dir();
    let app = spawn_app(root.path(), 0).await;
    let hand = Hand {
        app: &app,
        token: token(&app),
    };
    let (_, jobs) = app
        .submit(&json!({"name": "f", "base": {"mesh_size": 1.0, "u_max": 0.02}}))
        .await;
    let c = hand.claim("remote:f").await;
    assert_eq!(c["job_id"].as_i64(), Some(jobs[0]), "{c}");
    let path = format!("/jobs/{}/fail", jobs[0]);
    let lease = |code: &str| json!({"worker": "remote:f", "attempt": 1, "reason": "no convergence: stagnated", "code": code});
    let r = hand.post(&path, lease("Not A Code")).await;
    assert_eq!(code(r).await, (422, "invalid_error_code".into()));
    let job = app.get_json(&format!("/v1/jobs/{}", jobs[0])).await;
    assert_eq!(job["state"], "running", "{job}");
    let r = hand.post(&path, lease("stagnated")).await;
    assert_eq!(r.status(), 204);
    let job = app.get_json(&format!("/v1/jobs/{}", jobs[0])).await;
    assert_eq!(
        (job["state"].as_str(), job["error_code"].as_str()),
        (Some("failed"), Some("stagnated")),
        "{job}"
    );
    assert_eq!(job["error"], "no convergence: stagnated");
}
