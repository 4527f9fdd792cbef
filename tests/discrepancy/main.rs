//! Acceptance of the discrepancy workflow: measured-like data from
//! `spp synth` with a hidden effect (or none), then
//! `spp discrepancy --measured DIR --out DIR`, which gets the data folder
//! and nothing else (its own, fresh data directory for its simulations).
//! Coarse meshes (s = 0.75 mm, substrate elements up to 2 mm), the
//! quasi-static part only (the runs stop at the snap's onset), 2 cores.
//!
//! The three cases: hidden tip contact (located at l_z = 1 and named),
//! none (the baseline fits to the noise floor: no effect named), and
//! hidden adhesion (named, with its premise, a best-mu trend over l_x).
//! The adhesion case uses W = 1.5 J/m^2, inside the workflow's adhesion
//! nodes (0 to 1.5), because W = 1 leaves no clear mu trend in 2% noise.
//! In every case each true parameter (mu 0.4, G 0.65 MPa, the hidden W)
//! must lie inside its reported 95% interval.
//! Their figures and cost (the slowest binary of `make test`) are in
//! BENCHMARKS.md.

use serde_json::Value;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

fn spp(args: &[&str]) {
    let t = Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_spp"))
        .args(args)
        .output()
        .expect("running spp");
    let stderr = String::from_utf8_lossy(&out.stderr);
    let tail: Vec<&str> = stderr.lines().rev().take(15).collect();
    eprintln!(
        "spp {}: {:.0} s\n{}\n{}",
        args[0],
        t.elapsed().as_secs_f64(),
        tail.into_iter().rev().collect::<Vec<_>>().join("\n"),
        String::from_utf8_lossy(&out.stdout)
    );
    assert!(out.status.success(), "spp {args:?} failed");
}

/// Synthesizes `synth` into a data folder, runs the workflow on it, and
/// returns report.json.
fn workflow(dir: &Path, synth: &[&str]) -> Value {
    let t = Instant::now();
    let (data, report) = (dir.join("measured"), dir.join("report"));
    let synth_dir = dir.join("synth-store");
    let mut args = vec!["synth", "--out", data.to_str().unwrap()];
    args.extend(["--data-dir", synth_dir.to_str().unwrap()]);
    args.extend(synth);
    spp(&args);
    let store = dir.join("workflow-store");
    spp(&[
        "discrepancy",
        "--measured",
        data.to_str().unwrap(),
        "--out",
        report.to_str().unwrap(),
        "--data-dir",
        store.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(report.join("report.json")).expect("report.json");
    let md = std::fs::read_to_string(report.join("report.md")).expect("report.md");
    eprintln!("{md}\ntotal {:.0} s", t.elapsed().as_secs_f64());
    assert!(report.join("best-mu.svg").exists() && report.join("residual-map.svg").exists());
    serde_json::from_str(&text).expect("report.json parses")
}

fn param(r: &Value, name: &str) -> f64 {
    r["parameters"][name]["value"].as_f64().unwrap_or(f64::NAN)
}

/// Whether the reported 95% interval of `name` admits `truth` (inside it,
/// or beyond an end that is the simulated range's), the parameter
/// identifiable.
fn admits(r: &Value, name: &str, truth: f64) -> bool {
    let p = &r["parameters"][name];
    let i = &p["interval"];
    let (lo, hi) = (i["lower"].as_f64().unwrap(), i["upper"].as_f64().unwrap());
    let open = |k: &str| i[k].as_bool().unwrap();
    eprintln!("{name}: {} in [{lo}, {hi}], truth {truth}", p["value"]);
    p["identifiable"] == true
        && (lo <= truth || open("lower_open"))
        && (truth <= hi || open("upper_open"))
}

#[test]
fn hidden_adhesion_is_named_with_mu_and_w_recovered() {
    let dir = tempfile::tempdir().unwrap();
    let r = workflow(
        dir.path(),
        &["--adhesion-work", "1.5", "--mu", "0.4", "--seed", "3"],
    );
    let trend = &r["locate"]["signatures"][0];
    // The premise: baseline-only fits need mu rising as l_x falls.
    assert_eq!(trend["present"], true, "{trend}");
    assert_eq!(r["verdict"], "adhesion");
    assert!(
        (param(&r, "mu") - 0.4).abs() < 0.05,
        "mu {}",
        param(&r, "mu")
    );
    let w = param(&r, "adhesion_work");
    assert!((w / 1.5 - 1.0).abs() < 0.15, "W {w}");
    assert!(admits(&r, "adhesion_work", 1.5) && admits(&r, "mu", 0.4));
    assert!(admits(&r, "shear_modulus", 0.65));
    let (before, after) = (
        r["gap_before"].as_f64().unwrap(),
        r["gap_after"].as_f64().unwrap(),
    );
    assert!(after <= 0.5 * before, "gap {before} -> {after}");
}

#[test]
fn hidden_tip_contact_is_located_at_lz_1_and_named() {
    let dir = tempfile::tempdir().unwrap();
    let r = workflow(
        dir.path(),
        &[
            "--tip-contact",
            "--configs",
            "1:4.8,1:2.8,0.75:2.8",
            "--u-max",
            "3",
            "--seed",
            "5",
        ],
    );
    let largest = r["locate"]["largest_configuration"].as_str().unwrap();
    let cfg = r["configurations"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == largest)
        .unwrap();
    assert!(cfg["lz"].as_f64().unwrap() > 0.99, "located at {cfg}");
    assert_eq!(r["verdict"], "tip_substrate_contact");
    assert!(admits(&r, "mu", 0.4) && admits(&r, "shear_modulus", 0.65));
}

#[test]
fn null_data_name_no_effect_and_recover_mu() {
    let dir = tempfile::tempdir().unwrap();
    let r = workflow(
        dir.path(),
        &[
            "--configs",
            "1:2.8,0.75:2.8,0.5:2.8,1:1.8",
            "--mu",
            "0.4",
            "--seed",
            "7",
        ],
    );
    assert_eq!(r["verdict"], "none");
    assert!(
        (param(&r, "mu") - 0.4).abs() < 0.03,
        "mu {}",
        param(&r, "mu")
    );
    assert!(admits(&r, "mu", 0.4) && admits(&r, "shear_modulus", 0.65));
}
