//! What a web page or a careless client can send: cross-site requests
//! (content types a page may send without asking, foreign Origin and Host)
//! are refused and create nothing; every error answer of every route and
//! method is `{code, message}` JSON; malformed bodies, ids and names get
//! 4xx; equal values reuse results; weak and list ETags match.

use crate::helpers::{spawn_app, spawn_app_in, temp_dir, tiny};
use serde_json::{json, Value};
use std::time::{Duration, Instant};

fn post(path: &str, content_type: Option<&str>, extra: &str, body: &str) -> String {
    let ct = content_type.map_or(String::new(), |c| format!("Content-Type: {c}\r\n"));
    format!(
        "POST {path} HTTP/1.1\r\nHost: {{host}}\r\n{ct}{extra}Content-Length: {}\r\n\
         Connection: close\r\n\r\n{body}",
        body.len()
    )
}

fn assert_json_error(status: u16, body: &str, what: &str) -> Value {
    let v: Value = serde_json::from_str(body).unwrap_or_else(|e| {
        panic!("{what}: {status} with a body that is not JSON ({e}): {body:?}")
    });
    assert!(
        v["code"].is_string() && v["message"].is_string(),
        "{what}: {status} {v}"
    );
    v
}

#[tokio::test]
async fn cross_site_requests_are_refused_and_create_nothing() {
    let root = temp_dir();
    let app = spawn_app(root.path(), 0).await;
    let spec = json!({"name": "x", "base": tiny()}).to_string();
    let cases: [(&str, Option<&str>, String, u16, &str); 9] = [
        (
            "/v1/sweeps",
            Some("text/plain"),
            String::new(),
            415,
            "unsupported_media_type",
        ),
        (
            "/v1/sweeps",
            None,
            String::new(),
            415,
            "unsupported_media_type",
        ),
        (
            "/v1/sweeps",
            Some("application/x-www-form-urlencoded"),
            String::new(),
            415,
            "unsupported_media_type",
        ),
        (
            "/v1/discrepancy",
            Some("text/plain"),
            String::new(),
            415,
            "unsupported_media_type",
        ),
        (
            "/v1/sweeps",
            Some("application/json"),
            "Origin: http://evil.example\r\n".into(),
            403,
            "foreign_origin",
        ),
        (
            "/v1/sweeps",
            Some("application/json"),
            "Origin: null\r\n".into(),
            403,
            "foreign_origin",
        ),
        (
            "/v1/sweeps",
            Some("application/json"),
            format!(
                "Origin: http://127.0.0.1:1{}\r\n",
                app.authority().rsplit(':').next().unwrap()
            ),
            403,
            "foreign_origin",
        ),
        (
            "/v1/sweeps/1/cancel",
            None,
            String::new(),
            415,
            "unsupported_media_type",
        ),
        (
            "/v1/sweeps/1/cancel",
            Some("text/plain"),
            String::new(),
            415,
            "unsupported_media_type",
        ),
    ];
    for (path, ct, extra, want, code) in cases {
        let (status, _, body) = app.raw(&post(path, ct, &extra, &spec)).await;
        let v = assert_json_error(status, &body, path);
        assert_eq!(
            (status, v["code"].as_str()),
            (want, Some(code)),
            "{path} {ct:?} {extra}"
        );
    }
    // DNS rebinding: a foreign name for this server's address.
    let foreign = post("/v1/sweeps", Some("application/json"), "", &spec).replace(
        "Host: {host}",
        &format!(
            "Host: rebound.example:{}",
            app.authority().rsplit(':').next().unwrap()
        ),
    );
    let (status, _, body) = app.raw(&foreign).await;
    let v = assert_json_error(status, &body, "foreign Host");
    assert_eq!((status, v["code"].as_str()), (421, Some("foreign_host")));
    let get = "GET /v1/sweeps HTTP/1.1\r\nHost: evil.example\r\nConnection: close\r\n\r\n";
    assert_eq!(app.raw(get).await.0, 421, "reads are refused too");
    let list = app.get_json("/v1/sweeps").await;
    assert_eq!(list["sweeps"], json!([]), "nothing was created: {list}");
    // No CORS: a preflight gets no Access-Control-Allow-Origin.
    let preflight =
        "OPTIONS /v1/sweeps HTTP/1.1\r\nHost: {host}\r\nOrigin: http://evil.example\r\n\
                     Access-Control-Request-Method: POST\r\nConnection: close\r\n\r\n";
    let (status, headers, _) = app.raw(preflight).await;
    assert!(status >= 400, "{status}");
    assert!(
        !headers.keys().any(|k| k.starts_with("access-control-")),
        "{headers:?}"
    );
    // This server's own origin, and localhost, pass.
    let own = format!("Origin: {}\r\n", app.base);
    let (status, _, body) = app
        .raw(&post("/v1/sweeps", Some("application/json"), &own, &spec))
        .await;
    assert_eq!(status, 201, "{body}");
    let local = post(
        "/v1/sweeps/1/cancel",
        Some("application/json; charset=utf-8"),
        "",
        "{}",
    )
    .replace(
        "Host: {host}",
        &format!(
            "Host: localhost:{}",
            app.authority().rsplit(':').next().unwrap()
        ),
    );
    let (status, _, body) = app.raw(&local).await;
    assert_eq!(status, 200, "{body}");
}

#[tokio::test]
async fn every_error_answer_of_every_route_and_method_is_json() {
    let root = temp_dir();
    let app = spawn_app(root.path(), 0).await;
    let mut checked = 0;
    for (_, route) in spp::http::ROUTES {
        for id in ["999", "abc", "+1", "%FF"] {
            let path = route.replace("{id}", id);
            for method in ["GET", "POST", "PUT", "PATCH", "DELETE"] {
                let body = "{\"name\": ";
                let req = format!(
                    "{method} {path} HTTP/1.1\r\nHost: {{host}}\r\nContent-Type: application/json\r\n\
                     Content-Length: {}\r\nConnection: close\r\n\r\n{body}",
                    body.len()
                );
                let (status, headers, text) = app.raw(&req).await;
                assert!(
                    status != 0 && status < 500,
                    "{method} {path}: {status} {text}"
                );
                if status >= 400 {
                    assert_json_error(status, &text, &format!("{method} {path}"));
                    assert!(
                        headers["content-type"].starts_with("application/json"),
                        "{method} {path}: {headers:?}"
                    );
                    checked += 1;
                }
                if status == 405 {
                    assert!(
                        headers.contains_key("allow"),
                        "{method} {path}: {headers:?}"
                    );
                }
            }
        }
    }
    println!("{checked} error answers checked");
    assert!(checked > 300);
    for path in ["/nope", "/v1/nope/1", "/v1/jobs/1/nope"] {
        let (status, _, text) = app
            .raw(&format!(
                "GET {path} HTTP/1.1\r\nHost: {{host}}\r\nConnection: close\r\n\r\n"
            ))
            .await;
        assert_eq!(status, 404);
        assert_json_error(status, &text, path);
    }
    // A body announced at 5 GB is refused at once, without waiting for it.
    let t = Instant::now();
    let (status, _, text) = app
        .raw(
            "POST /v1/sweeps HTTP/1.1\r\nHost: {host}\r\nContent-Type: application/json\r\n\
             Content-Length: 5000000000\r\nConnection: close\r\n\r\n{",
        )
        .await;
    assert_eq!(status, 413);
    assert_json_error(status, &text, "5 GB");
    assert!(t.elapsed() < Duration::from_secs(5));
}

#[tokio::test]
async fn malformed_bodies_ids_and_names_get_422_or_404() {
    let root = temp_dir();
    let app = spawn_app(root.path(), 0).await;
    let sweep = |body: &str| post("/v1/sweeps", Some("application/json"), "", body);
    let cases = [
        (
            r#"{"name": "a", "name": "b", "base": {}}"#,
            "duplicate key `name`",
        ),
        (
            r#"{"name": "a", "base": {"mu": 0.4, "mu": 0.9}}"#,
            "duplicate key `mu`",
        ),
        (r#"["a", {"mu": 0.4}]"#, "positional"),
        (r#"{"name": "nul\u0000name"}"#, "U+0000"),
        (r#"{"name": "esc\u001b[31m"}"#, "U+001B"),
        (r#"{"name": "t", "base": {"speed": 5e-324}}"#, "speed"),
        (
            r#"{"name": "t", "base": {"shear_modulus": 1e-300}}"#,
            "shear_modulus",
        ),
        (r#"{"name": "t", "base": {"u_max": 1e-300}}"#, "u_max"),
    ];
    for (body, needle) in cases {
        let (status, _, text) = app.raw(&sweep(body)).await;
        let v = assert_json_error(status, &text, body);
        assert_eq!(status, 422, "{body}: {v}");
        assert!(v.to_string().contains(needle), "{body}: {v}");
    }
    let files = r##"{"files": [["a.txt", "# lx = 1"]]}"##;
    let (status, _, text) = app
        .raw(&post(
            "/v1/discrepancy",
            Some("application/json"),
            "",
            files,
        ))
        .await;
    assert_eq!(status, 422, "{text}");
    assert!(text.contains("files[0] must be a JSON object"), "{text}");
    for id in ["+1", "01", "-1", "1.0"] {
        let r = app.get(&format!("/v1/jobs/{id}")).await;
        assert_eq!(r.status(), 404, "{id}");
    }
    assert_eq!(app.get_json("/v1/sweeps").await["sweeps"], json!([]));
}

#[tokio::test]
async fn negative_zero_reuses_the_result_of_zero_and_weak_etags_match() {
    let root = temp_dir();
    let app = spawn_app(root.path(), 1).await;
    let (sweep, jobs) = app
        .submit(&json!({"name": "zero", "base": {"mesh_size": 1.0, "u_max": 0.02, "mu": 0}}))
        .await;
    app.wait_done(sweep, Duration::from_secs(120)).await;
    let body = r#"{"name": "minus zero", "base": {"mesh_size": 1.0, "u_max": 0.02, "mu": -0.0}}"#;
    let (status, _, text) = app
        .raw(&post("/v1/sweeps", Some("application/json"), "", body))
        .await;
    assert_eq!(status, 201, "{text}");
    let id = serde_json::from_str::<Value>(&text).unwrap()["jobs"][0]
        .as_i64()
        .unwrap();
    let job = app.get_json(&format!("/v1/jobs/{id}")).await;
    assert_eq!(job["reused_from"], jobs[0], "{job}");
    let url = app.url(&format!("/v1/jobs/{}/result.h5", jobs[0]));
    let r = app.client.get(&url).send().await.unwrap();
    let etag = r.headers()["etag"].to_str().unwrap().to_string();
    for tag in [
        etag.clone(),
        format!("W/{etag}"),
        format!("\"x\", W/{etag}"),
        "*".into(),
    ] {
        let r = app
            .client
            .get(&url)
            .header("If-None-Match", &tag)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 304, "{tag}");
    }
    let r = app
        .client
        .get(&url)
        .header("If-None-Match", "\"other\"")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
}

#[tokio::test]
async fn a_stale_partial_that_cannot_be_removed_is_skipped_with_its_path() {
    let root = temp_dir();
    let dir = root.path().join("data");
    // A name the server cannot remove with remove_file (a directory): as a
    // read-only results directory does, also for root.
    std::fs::create_dir_all(dir.join("results/7.h5.partial")).unwrap();
    let app = spawn_app_in(&dir, 0, &[]).await;
    assert_eq!(app.get("/v1/health").await.status(), 200);
    let log = std::fs::read_to_string(dir.with_extension("log")).unwrap();
    assert!(
        log.contains("7.h5.partial") && log.contains("cannot remove"),
        "{log}"
    );
}
