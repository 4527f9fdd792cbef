//! Submitting sweeps: validation (422 naming field, value and range),
//! unknown fields, 413, idempotency, and the OpenAPI document.

use crate::helpers::{spawn_app, temp_dir, tiny};
use serde_json::{json, Value};

#[tokio::test]
async fn out_of_range_fields_get_422_with_field_value_and_range() {
    let root = temp_dir();
    let app = spawn_app(root.path(), 0).await;
    let r = app
        .post_sweep(&json!({"name": "bad", "base": {"mu": 0.4}, "grid": {"hc": [2.8, 9.0], "lx": [1.0, 0.0]}}))
        .await;
    assert_eq!(r.status(), 422);
    let v: Value = r.json().await.unwrap();
    assert_eq!(v["code"], "invalid_params", "{v}");
    let errors = v["errors"].as_array().unwrap();
    let hc = errors
        .iter()
        .find(|e| e["field"] == "hc")
        .expect("hc named");
    assert_eq!(hc["value"], json!(9.0));
    assert!(hc["allowed"].as_str().unwrap().contains("(0, 4.8]"), "{hc}");
    let lx = errors
        .iter()
        .find(|e| e["field"] == "lx")
        .expect("lx named");
    assert_eq!(lx["value"], json!(0.0));
    assert!(lx["allowed"].as_str().unwrap().contains("(0, 1]"), "{lx}");
    assert!(v["message"].as_str().unwrap().contains("hc = 9"), "{v}");
    // A wrong type names the field too.
    let r = app
        .post_sweep(&json!({"name": "t", "base": {"mesh_size": "fine"}}))
        .await;
    assert_eq!(r.status(), 422);
    let v: Value = r.json().await.unwrap();
    assert_eq!(v["errors"][0]["field"], "mesh_size", "{v}");
    // Nothing was stored.
    let list = app.get_json("/v1/sweeps").await;
    assert_eq!(list["sweeps"].as_array().unwrap().len(), 0);
}

#[tokio::test]
async fn unknown_fields_are_rejected_by_name() {
    let root = temp_dir();
    let app = spawn_app(root.path(), 0).await;
    for (body, field) in [
        (json!({"name": "t", "gird": {"hc": [1.0]}}), "gird"),
        (
            json!({"name": "t", "base": {"height_of_contact": 2.8}}),
            "height_of_contact",
        ),
        (
            json!({"name": "t", "grid": {"friction": [0.4]}}),
            "friction",
        ),
        (
            json!({"name": "t", "cases": [{"hc": 1.0}, {"Hc": 2.0}]}),
            "Hc",
        ),
    ] {
        let r = app.post_sweep(&body).await;
        assert_eq!(r.status(), 422, "{body}");
        let v: Value = r.json().await.unwrap();
        assert_eq!(v["code"], "unknown_field", "{v}");
        assert_eq!(v["field"], field, "{v}");
        assert!(v["message"].as_str().unwrap().contains(field), "{v}");
    }
}

#[tokio::test]
async fn oversized_bodies_and_sweeps_get_413() {
    let root = temp_dir();
    let app = spawn_app(root.path(), 0).await;
    let big = "x".repeat(1_100_000);
    let r = app.post_sweep(&json!({"name": big})).await;
    assert_eq!(r.status(), 413);
    let v: Value = r.json().await.unwrap();
    assert_eq!(v["code"], "body_too_large", "{v}");
    // 40 x 30 = 1200 jobs > 1000.
    let hc: Vec<f64> = (1..=40).map(|i| 0.1 * i as f64).collect();
    let mu: Vec<f64> = (0..30).map(|i| 0.02 * i as f64).collect();
    let r = app
        .post_sweep(&json!({"name": "huge", "grid": {"hc": hc, "mu": mu}}))
        .await;
    assert_eq!(r.status(), 413);
    let v: Value = r.json().await.unwrap();
    assert_eq!(v["code"], "sweep_too_large", "{v}");
    assert!(v["message"].as_str().unwrap().contains("1200"), "{v}");
}

#[tokio::test]
async fn an_idempotency_key_returns_the_same_sweep() {
    let root = temp_dir();
    let app = spawn_app(root.path(), 0).await;
    let body = json!({"name": "once", "base": tiny(), "grid": {"hc": [1.8, 2.8]}});
    let post = |body: Value, key: &'static str| {
        let req = app
            .client
            .post(app.url("/v1/sweeps"))
            .header("Idempotency-Key", key)
            .json(&body);
        async move { req.send().await.unwrap() }
    };
    let first = post(body.clone(), "k-1").await;
    assert_eq!(first.status(), 201);
    assert!(first.headers().get("idempotent-replayed").is_none());
    let first: Value = first.json().await.unwrap();
    let again = post(body.clone(), "k-1").await;
    assert_eq!(again.status(), 201);
    assert_eq!(again.headers()["idempotent-replayed"], "true");
    let again: Value = again.json().await.unwrap();
    assert_eq!(first, again);
    // The same key with another body is refused; no key makes a new sweep.
    let other = post(json!({"name": "other", "base": tiny()}), "k-1").await;
    assert_eq!(other.status(), 422);
    let v: Value = other.json().await.unwrap();
    assert_eq!(v["code"], "idempotency_key_reused", "{v}");
    let (id3, _) = app.submit(&body).await;
    assert_ne!(json!(id3), first["id"]);
    let list = app.get_json("/v1/sweeps").await;
    assert_eq!(list["sweeps"].as_array().unwrap().len(), 2, "{list}");
}

#[tokio::test]
async fn the_openapi_document_covers_every_route() {
    let root = temp_dir();
    let app = spawn_app(root.path(), 0).await;
    let doc = app.get_json("/v1/openapi.json").await;
    assert!(doc["openapi"].as_str().unwrap().starts_with("3."));
    // Exactly the routes of ROUTES, each with its own operationId.
    let mut documented = Vec::new();
    let mut ids = std::collections::BTreeSet::new();
    for (path, item) in doc["paths"].as_object().unwrap() {
        for (method, op) in item.as_object().unwrap() {
            documented.push((method.clone(), path.clone()));
            let id = op["operationId"].as_str().unwrap_or("");
            assert!(
                !id.is_empty() && ids.insert(id.to_string()),
                "{method} {path}: {id:?}"
            );
            assert!(op["responses"]["default"].is_object(), "{method} {path}");
        }
    }
    documented.sort();
    let mut expected: Vec<(String, String)> = spp::http::ROUTES
        .iter()
        .map(|(m, p)| (m.to_string(), p.to_string()))
        .collect();
    expected.sort();
    assert_eq!(documented, expected);
    // The fields of the request types, with the required ones.
    let schemas = &doc["components"]["schemas"];
    assert_eq!(schemas["SweepSpec"]["required"], json!(["name"]));
    assert_eq!(schemas["SweepSpec"]["additionalProperties"], false);
    // (The fields written only off their defaults set off them.)
    let every = serde_json::to_value(spp::params::JobParams {
        stop_at_snap: true,
        max_increment: 0.1,
        ..Default::default()
    })
    .unwrap();
    let mut fields: Vec<&String> = every.as_object().unwrap().keys().collect();
    fields.sort();
    let mut documented: Vec<&String> = schemas["JobParams"]["properties"]
        .as_object()
        .unwrap()
        .keys()
        .collect();
    documented.sort();
    assert_eq!(documented, fields);
    assert_eq!(
        schemas["ClaimRequest"]["required"],
        json!(["worker", "solver_version"])
    );
    // grid and zip take exactly the names of JobParams, and the server
    // takes every one of them there.
    let spec = &doc["components"]["schemas"]["SweepSpec"]["properties"];
    let mut params: Vec<&String> = doc["components"]["schemas"]["JobParams"]["properties"]
        .as_object()
        .unwrap()
        .keys()
        .collect();
    params.sort();
    for varied in ["grid", "zip"] {
        let mut names: Vec<&str> = spec[varied]["propertyNames"]["enum"]
            .as_array()
            .unwrap_or_else(|| panic!("{varied} has no propertyNames"))
            .iter()
            .map(|v| v.as_str().unwrap())
            .collect();
        names.sort();
        assert_eq!(names, params, "{varied}");
    }
    let (_, jobs) = app
        .submit(&json!({"name": "s", "base": tiny(), "grid": {"substrate_element": [2.0, 1.5]}}))
        .await;
    assert_eq!(jobs.len(), 2);
    let health = app.get_json("/v1/health").await;
    assert_eq!(health["status"], "ok");
    let r = app.get("/v1/nope").await;
    assert_eq!(r.status(), 404);
    let r = app.get("/v1/jobs/abc").await;
    assert_eq!(r.status(), 404);
    let v: Value = r.json().await.unwrap();
    assert!(v["message"].as_str().unwrap().contains("abc"), "{v}");
}
