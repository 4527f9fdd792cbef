//! `spawn_app`: the real `spp serve` as a child process on port 0 with a
//! fresh data directory, and small HTTP helpers.

use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

pub struct TestApp {
    pub base: String,
    pub client: reqwest::Client,
    pub child: Child,
    pub data_dir: PathBuf,
}

/// A fresh directory; keep the guard alive for the test's length.
pub fn temp_dir() -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix("spp-api-")
        .tempdir()
        .unwrap()
}

/// Starts `spp serve` with a fresh data directory under `root`.
pub async fn spawn_app(root: &Path, cores: usize) -> TestApp {
    spawn_app_in(&root.join("data"), cores, &[]).await
}

/// Starts `spp serve --data-dir dir --cores cores extra...` on port 0; its
/// log goes to `<dir>.log` (appended, across restarts).
pub async fn spawn_app_in(dir: &Path, cores: usize, extra: &[&str]) -> TestApp {
    spawn_app_env(dir, cores, extra, &[]).await
}

/// [`spawn_app_in`] with environment variables for the server.
pub async fn spawn_app_env(
    dir: &Path,
    cores: usize,
    extra: &[&str],
    env: &[(&str, &Path)],
) -> TestApp {
    spawn_with(
        Command::new(env!("CARGO_BIN_EXE_spp")),
        dir,
        cores,
        extra,
        env,
    )
    .await
}

/// As [`spawn_app_in`], started with a soft open-file limit of `nofile`
/// (the hard limit unchanged).
pub async fn spawn_app_nofile(dir: &Path, cores: usize, nofile: u32) -> TestApp {
    let mut sh = Command::new("sh");
    sh.args([
        "-c",
        &format!("ulimit -Sn {nofile} && exec \"$0\" \"$@\""),
        env!("CARGO_BIN_EXE_spp"),
    ]);
    spawn_with(sh, dir, cores, &[], &[]).await
}

async fn spawn_with(
    mut command: Command,
    dir: &Path,
    cores: usize,
    extra: &[&str],
    env: &[(&str, &Path)],
) -> TestApp {
    let log = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(dir.with_extension("log"))
        .unwrap();
    command.args(["serve", "--cores", &cores.to_string()]);
    if !extra.contains(&"--bind") {
        command.args(["--bind", "127.0.0.1:0"]);
    }
    let mut child = command
        .arg("--data-dir")
        .arg(dir)
        .args(extra)
        .envs(env.iter().copied())
        .stdout(Stdio::piped())
        .stderr(log)
        .spawn()
        .expect("starting spp serve");
    let stdout = child.stdout.take().unwrap();
    let line = tokio::task::spawn_blocking(move || {
        let mut line = String::new();
        BufReader::new(stdout).read_line(&mut line).unwrap();
        line
    })
    .await
    .unwrap();
    let base = line
        .trim()
        .strip_prefix("spp serve: listening on ")
        .unwrap_or_else(|| {
            panic!(
                "unexpected first line {line:?}; see {}",
                dir.with_extension("log").display()
            )
        })
        .to_string();
    TestApp {
        base,
        client: reqwest::Client::new(),
        child,
        data_dir: dir.to_path_buf(),
    }
}

impl Drop for TestApp {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A coarse, short job: mesh 1 mm, one increment of 0.02 mm.
pub fn tiny() -> Value {
    json!({"mesh_size": 1.0, "u_max": 0.02})
}

impl TestApp {
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// `host:port` of the server.
    pub fn authority(&self) -> &str {
        self.base.strip_prefix("http://").unwrap()
    }

    /// Sends `request` (a whole HTTP/1.1 request, `{host}` replaced by
    /// the server's authority) on a fresh connection and returns the
    /// status, the lower-cased headers and the body of the answer.
    pub async fn raw(&self, request: &str) -> (u16, BTreeMap<String, String>, String) {
        use tokio::io::{AsyncReadExt, AsyncWriteExt};
        let mut s = tokio::net::TcpStream::connect(self.authority())
            .await
            .unwrap();
        s.write_all(request.replace("{host}", self.authority()).as_bytes())
            .await
            .unwrap();
        let mut out = Vec::new();
        tokio::time::timeout(Duration::from_secs(20), s.read_to_end(&mut out))
            .await
            .expect("the server answers and closes")
            .unwrap();
        let text = String::from_utf8_lossy(&out).into_owned();
        let (head, body) = text.split_once("\r\n\r\n").unwrap_or((&text, ""));
        let mut lines = head.lines();
        let status = lines
            .next()
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|c| c.parse().ok())
            .unwrap_or(0);
        let headers = lines
            .filter_map(|l| l.split_once(':'))
            .map(|(k, v)| (k.trim().to_ascii_lowercase(), v.trim().to_string()))
            .collect();
        (status, headers, body.to_string())
    }

    /// SIGTERM; waits for the exit and returns whether it was clean and
    /// how long it took.
    pub async fn terminate(mut self) -> (bool, Duration) {
        let t = Instant::now();
        let status = Command::new("kill")
            .args(["-TERM", &self.pid().to_string()])
            .status()
            .unwrap();
        assert!(status.success());
        let (ok, app) = tokio::task::spawn_blocking(move || {
            let s = self.child.wait().unwrap();
            (s.success(), self)
        })
        .await
        .unwrap();
        drop(app);
        (ok, t.elapsed())
    }

    pub fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    pub async fn get(&self, path: &str) -> reqwest::Response {
        self.client.get(self.url(path)).send().await.unwrap()
    }

    pub async fn get_json(&self, path: &str) -> Value {
        let r = self.get(path).await;
        assert!(r.status().is_success(), "GET {path}: {}", r.status());
        r.json().await.unwrap()
    }

    /// `POST /v1/sweeps/{sweep}/cancel` with `{}` (the JSON content type
    /// the route needs).
    pub async fn cancel(&self, sweep: i64) -> reqwest::Response {
        self.client
            .post(self.url(&format!("/v1/sweeps/{sweep}/cancel")))
            .json(&json!({}))
            .send()
            .await
            .unwrap()
    }

    pub async fn post_sweep(&self, body: &Value) -> reqwest::Response {
        self.client
            .post(self.url("/v1/sweeps"))
            .json(body)
            .send()
            .await
            .unwrap()
    }

    /// Submits and returns (sweep id, job ids), asserting 201.
    pub async fn submit(&self, body: &Value) -> (i64, Vec<i64>) {
        let r = self.post_sweep(body).await;
        let status = r.status();
        let v: Value = r.json().await.unwrap();
        assert_eq!(status, 201, "{v}");
        let jobs = v["jobs"]
            .as_array()
            .unwrap()
            .iter()
            .map(|j| j.as_i64().unwrap())
            .collect();
        (v["id"].as_i64().unwrap(), jobs)
    }

    /// Polls the sweep until every job is finished, or panics at `timeout`.
    pub async fn wait_done(&self, sweep: i64, timeout: Duration) -> Value {
        let start = Instant::now();
        loop {
            let v = self.get_json(&format!("/v1/sweeps/{sweep}")).await;
            if v["done"] == json!(true) {
                return v;
            }
            assert!(
                start.elapsed() < timeout,
                "sweep {sweep} not done after {timeout:?}: {v}"
            );
            tokio::time::sleep(Duration::from_millis(250)).await;
        }
    }

    /// Polls until `pred` holds for the sweep view, or panics at `timeout`.
    pub async fn wait_for(
        &self,
        sweep: i64,
        timeout: Duration,
        pred: impl Fn(&Value) -> bool,
    ) -> Value {
        let start = Instant::now();
        loop {
            let v = self.get_json(&format!("/v1/sweeps/{sweep}")).await;
            if pred(&v) {
                return v;
            }
            assert!(
                start.elapsed() < timeout,
                "condition not met after {timeout:?}: {v}"
            );
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    }

    pub fn results_dir(&self) -> PathBuf {
        self.data_dir.join("results")
    }
}

/// File names in `dir`, sorted.
pub fn files_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

/// utime + stime of process `pid` in seconds (its own threads, from
/// /proc/<pid>/stat fields 14 and 15, in clock ticks).
pub fn cpu_seconds(pid: u32) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap();
    // The command name (field 2) may hold spaces; fields after its ')'.
    let rest = &stat[stat.rfind(')').unwrap() + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f[11].parse::<f64>().unwrap() + f[12].parse::<f64>().unwrap();
    ticks / clock_ticks_per_second()
}

fn clock_ticks_per_second() -> f64 {
    Command::new("getconf")
        .arg("CLK_TCK")
        .output()
        .ok()
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or(100.0)
}

/// Seconds each thread of process `pid` has been running or runnable
/// (waiting for a core): fields 1 and 2 of /proc/<pid>/task/<tid>/schedstat,
/// in ns. A thread that always wants a core accrues one second per second
/// however loaded the machine is; threads that exited are absent.
pub fn thread_demand(pid: u32) -> BTreeMap<u32, f64> {
    let mut out = BTreeMap::new();
    let Ok(tasks) = std::fs::read_dir(format!("/proc/{pid}/task")) else {
        return out;
    };
    for task in tasks.flatten() {
        let Ok(tid) = task.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        // The thread may exit between the listing and the read.
        let Ok(stat) = std::fs::read_to_string(task.path().join("schedstat")) else {
            continue;
        };
        let f: Vec<f64> = stat
            .split_whitespace()
            .take(2)
            .filter_map(|x| x.parse().ok())
            .collect();
        if f.len() == 2 {
            out.insert(tid, (f[0] + f[1]) * 1e-9);
        }
    }
    out
}

/// How many cores a process asks for on average: the summed growth of
/// [`thread_demand`] over the threads alive at consecutive samples, over
/// the time between them. Unlike CPU time over wall time, which a machine
/// with N cores caps at N (and other work on the machine lowers), this
/// shows a process that runs more threads than its budget even on a small
/// or busy machine. Time of a thread between its last sample and its exit
/// is missed, so sample often (every few hundred ms).
pub struct DemandMeter {
    pid: u32,
    last: BTreeMap<u32, f64>,
    at: Instant,
    demand: f64,
    wall: f64,
}

impl DemandMeter {
    pub fn start(pid: u32) -> DemandMeter {
        DemandMeter {
            pid,
            last: thread_demand(pid),
            at: Instant::now(),
            demand: 0.0,
            wall: 0.0,
        }
    }

    pub fn sample(&mut self) {
        let now = thread_demand(self.pid);
        let at = Instant::now();
        for (tid, d) in &now {
            if let Some(before) = self.last.get(tid) {
                self.demand += (d - before).max(0.0);
            }
        }
        self.wall += (at - self.at).as_secs_f64();
        self.last = now;
        self.at = at;
    }

    /// Mean number of the process's threads running or runnable so far.
    pub fn cores(&self) -> f64 {
        if self.wall > 0.0 {
            self.demand / self.wall
        } else {
            0.0
        }
    }
}
