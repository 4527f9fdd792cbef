//! The page at `/` in a real browser: headless Chromium driven through
//! chromedriver (Debian `chromium`, `chromium-driver`, installed by
//! scripts/setup-browser.sh) loads it while a sweep runs, sees the sweep's
//! progress change without a reload, the jobs turn succeeded with their
//! downloads, and the plot render. `SPP_SCREENSHOT=path` saves the page
//! as PNG once two of the four jobs are done (docs/web-page.png is made so).
//!
//! The WebDriver calls are a handful of W3C endpoints over the HTTP client
//! the tests already use, rather than a WebDriver crate and its own HTTP
//! stack in the test build.

use crate::helpers::{spawn_app, temp_dir};
use base64::Engine;
use serde_json::{json, Value};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// chromedriver on a free port, killed on drop.
struct Driver {
    child: Child,
    url: String,
    http: reqwest::Client,
}

impl Driver {
    async fn start() -> Driver {
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let child = Command::new("chromedriver")
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("chromedriver (Debian chromium-driver; scripts/setup-browser.sh installs it)");
        let d = Driver {
            child,
            url: format!("http://127.0.0.1:{port}"),
            http: reqwest::Client::new(),
        };
        let t = Instant::now();
        while t.elapsed() < Duration::from_secs(20) {
            if let Ok(r) = d.http.get(format!("{}/status", d.url)).send().await {
                let v: Value = r.json().await.unwrap_or_default();
                if v["value"]["ready"] == true {
                    return d;
                }
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
        panic!("chromedriver did not start");
    }

    async fn call(&self, method: reqwest::Method, path: &str, body: Value) -> Value {
        let mut request = self
            .http
            .request(method.clone(), format!("{}{path}", self.url));
        if method == reqwest::Method::POST {
            request = request.json(&body);
        }
        let r = request.send().await.unwrap();
        let v: Value = r.json().await.unwrap();
        assert!(v["value"]["error"].is_null(), "WebDriver {path}: {v}");
        v["value"].clone()
    }
}

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// What the page shows of the first sweep: (progress cell, succeeded
/// count, download links of jobs, plot loaded).
const READ_PAGE: &str = r##"
const row = document.querySelector("#sweeps tbody tr");
const img = document.getElementById("plot");
return {
  progress: row ? row.querySelector(".progress").textContent : null,
  succeeded: row ? row.querySelector(".count-succeeded").textContent : null,
  results: document.querySelectorAll('#jobs a[href$="result.h5"]').length,
  plot: !img.hidden && img.complete && img.naturalWidth > 0,
  page_error: document.getElementById("error").textContent,
};
"##;

#[tokio::test]
async fn the_page_follows_a_running_sweep_and_renders_its_plot() {
    let root = temp_dir();
    let app = spawn_app(root.path(), 1).await;
    let driver = Driver::start().await;
    let caps = json!({"capabilities": {"alwaysMatch": {"goog:chromeOptions": {"args": [
        "--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1100,900"
    ]}}}});
    let session = driver.call(reqwest::Method::POST, "/session", caps).await["sessionId"]
        .as_str()
        .unwrap()
        .to_string();
    let s = format!("/session/{session}");
    // Four jobs one after the other on one core: seconds each.
    let cases: Vec<Value> = [4.8, 3.8, 2.8, 1.8]
        .iter()
        .map(|hc| json!({"hc": hc}))
        .collect();
    let (sweep, _) = app
        .submit(
            &json!({"name": "watched", "base": {"mesh_size": 1.0, "u_max": 0.5}, "cases": cases}),
        )
        .await;
    driver
        .call(
            reqwest::Method::POST,
            &format!("{s}/url"),
            json!({"url": app.url("/")}),
        )
        .await;
    let mut seen = Vec::new();
    let mut shot = std::env::var_os("SPP_SCREENSHOT");
    let t = Instant::now();
    let last = loop {
        let v = driver
            .call(
                reqwest::Method::POST,
                &format!("{s}/execute/sync"),
                json!({"script": READ_PAGE, "args": []}),
            )
            .await;
        assert_eq!(v["page_error"], "", "the page reports {v}");
        if let Some(p) = v["progress"].as_str() {
            if seen.last().map(String::as_str) != Some(p) {
                seen.push(p.to_string());
            }
        }
        if v["succeeded"] == "2" && v["plot"] == true {
            if let Some(path) = shot.take() {
                let png = driver
                    .call(
                        reqwest::Method::GET,
                        &format!("{s}/screenshot"),
                        Value::Null,
                    )
                    .await;
                let bytes = base64::engine::general_purpose::STANDARD
                    .decode(png.as_str().unwrap())
                    .unwrap();
                std::fs::write(path, bytes).unwrap();
            }
        }
        if v["succeeded"] == "4" && v["results"] == 4 && v["plot"] == true {
            break v;
        }
        assert!(t.elapsed() < Duration::from_secs(180), "page stuck at {v}");
        tokio::time::sleep(Duration::from_millis(200)).await;
    };
    eprintln!("progress seen on the page: {seen:?}; at the end {last}");
    // Loaded while the sweep ran: it showed the progress move on.
    assert!(seen.len() >= 3, "progress seen: {seen:?}");
    assert_eq!(seen.last().unwrap(), "100%");
    let done = app.get_json(&format!("/v1/sweeps/{sweep}")).await;
    assert_eq!(done["counts"]["succeeded"], 4);
    driver.call(reqwest::Method::DELETE, &s, Value::Null).await;
}
