//! Downloaded results in the tools researchers open them with: a result
//! file in VTK's vtkHDFReader (ParaView's reader) and PyVista, each showing
//! every stored displacement frame at its time (tests/py/read_result.py),
//! and a sweep file in examples/fig4.py; run with the packages of
//! scripts/setup-python.sh.

use crate::helpers::{spawn_app, temp_dir};
use serde_json::json;
use std::path::Path;
use std::process::Command;
use std::time::Duration;

/// The tests' Python, with vtk, pyvista and h5py (scripts/setup-python.sh).
fn python() -> std::path::PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/python-tests/bin/python");
    assert!(
        p.exists(),
        "{} is missing: run scripts/setup-python.sh (make test and make check do)",
        p.display()
    );
    p
}

#[tokio::test]
async fn a_downloaded_result_opens_in_vtk_and_pyvista_with_every_frame() {
    let root = temp_dir();
    let app = spawn_app(root.path(), 1).await;
    // 13 increments: frames at the 10th (the stride) and the last.
    let (sweep, jobs) = app
        .submit(&json!({"name": "frames", "base": {"mesh_size": 1.0, "u_max": 2.1}}))
        .await;
    let done = app.wait_done(sweep, Duration::from_secs(120)).await;
    assert_eq!(done["counts"]["succeeded"], 1, "{done}");
    let job = app.get_json(&format!("/v1/jobs/{}", jobs[0])).await;
    assert_eq!(
        job["links"]["vtkhdf"],
        format!("/v1/jobs/{}/result.vtkhdf", jobs[0])
    );
    let mut paths = Vec::new();
    for (route, name) in [("result.h5", "job.h5"), ("result.vtkhdf", "job.vtkhdf")] {
        let r = app.get(&format!("/v1/jobs/{}/{route}", jobs[0])).await;
        assert_eq!(r.status(), 200);
        let disposition = r.headers()["content-disposition"].to_str().unwrap();
        let ext = route.rsplit('.').next().unwrap();
        assert!(
            disposition.contains(&format!("spp-job-{}.{ext}", jobs[0])),
            "{disposition}"
        );
        let path = root.path().join(name);
        std::fs::write(&path, r.bytes().await.unwrap()).unwrap();
        paths.push(path);
    }
    assert_eq!(
        std::fs::read(&paths[0]).unwrap(),
        std::fs::read(&paths[1]).unwrap()
    );
    let out = Command::new(python())
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/py/read_result.py"
        ))
        .args(&paths)
        .output()
        .unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    println!("{stdout}");
    assert!(out.status.success(), "{stdout}\n{stderr}");
    assert!(stdout.contains("2 frames"), "{stdout}");
}

#[tokio::test]
async fn examples_fig4_plots_a_downloaded_sweep_file() {
    let root = temp_dir();
    let app = spawn_app(root.path(), 2).await;
    let spec = json!({"name": "fig4", "base": {"lx": 1.0, "mesh_size": 1.0, "u_max": 0.02},
                      "grid": {"hc": [4.8, 3.8, 2.8, 1.8, 0.8]}});
    let (sweep, _) = app.submit(&spec).await;
    let done = app.wait_done(sweep, Duration::from_secs(120)).await;
    assert_eq!(done["counts"]["succeeded"], 5, "{done}");
    let r = app.get(&format!("/v1/sweeps/{sweep}/results.h5")).await;
    assert_eq!(r.status(), 200);
    let (file, png) = (root.path().join("sweep.h5"), root.path().join("fig4.png"));
    std::fs::write(&file, r.bytes().await.unwrap()).unwrap();
    let out = Command::new(python())
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/fig4.py"))
        .args([&file, &png])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("5 heights of contact, H_c = [4.8, 3.8, 2.8, 1.8, 0.8] mm"),
        "{stdout}"
    );
    let bytes = std::fs::read(&png).unwrap();
    assert!(
        bytes.starts_with(b"\x89PNG") && bytes.len() > 10_000,
        "{} bytes",
        bytes.len()
    );
}
