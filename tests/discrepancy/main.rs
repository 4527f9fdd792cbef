//! Acceptance of the discrepancy workflow (issue 5): measured-like data
//! from `spp synth` with a hidden effect (or none), then
//! `spp discrepancy --measured DIR --out DIR`, which gets the data folder
//! and nothing else (its own, fresh data directory for its simulations).
//! Coarse meshes (s = 0.75 mm, substrate elements up to 2 mm), the
//! quasi-static part only (the runs stop at the snap's onset), 2 cores.
//!
//! Status, 14 Dec 2026 (session 4): with the ~2x faster solver the null
//! case's workflow did 86 of its 100 jobs in 22 min before it was stopped:
//! its tau0 = 0.008 MPa candidate runs crawled (870 increments for one),
//! because the shear strength stepped from 0 to tau0 at p = 0+. The law now
//! ramps tau0 in over p < 1e-3 MPa (`contact::law::SHEAR_STRENGTH_RAMP`;
//! the same coarse run: 575 increments in 60 s -> 6 increments in 1 s). The
//! baseline's refinement had moved to mu 0.3875 / 0.41 (near the true 0.4).
//! After that fix the null case PASSES: verdict none, mu = 0.387 +- 0.002
//! (true 0.4, bound 0.03), gap 0.0223, 100 jobs, workflow 906 s, test 933 s
//! (2 cores, partly shared with a compile) - too slow to join CI alone
//! (the bound is 20 min for all three). The hidden tip contact case, rerun
//! the same day: 288 s, FAILS with verdict none; its l_x = 1, H_c = 2.8 run
//! (l_z 0.58, untouched by the hidden effect) misfits most (gap 0.235, own
//! best mu at the lowest node 0.3). Hidden adhesion was not rerun.
//!
//! Earlier status (measured on the shared 2-core machine, load about 9): the null
//! case takes 470 s for the workflow (42 jobs) plus 33 s for synth, and
//! FAILS today: mu is recovered as 0.30, not 0.4 +- 0.03. The coarse SPP
//! response is not smooth in mu at l_x = 1, H_c = 2.8: mu = 0.4 follows one
//! branch (F_n = 0.081 -> 0.107 N from u = 1.05 to 1.25 mm) while mu = 0.3,
//! 0.375, 0.45 and 0.5 follow another with a kink there (0.091 -> 0.128 N
//! at mu = 0.45), so no interpolation over mu nodes reaches the data made
//! at 0.4. The tau0 candidate cannot be evaluated: its run at l_x = 0.75,
//! H_c = 2.8, mu = 0.7, tau0 = 0.004 MPa fails at u = 0.37 mm ("line
//! search found no decrease from 1.283e-9 N", below the absolute force
//! floor). The hidden tip-substrate contact case (15 s synth, 419 s and 46
//! jobs for the workflow, load about 5) names `tip_substrate_contact`
//! (gap 0.102 -> 0.077 confirmed) but FAILS the location check: the largest
//! structural misfit is the l_x = 1, H_c = 2.8 run (the branch above), not
//! the l_z = 1 run. The hidden-adhesion case (W = 1 J/m^2, u to 3 mm):
//! synth 128 s; the workflow was stopped after 20 min with its baseline (24
//! jobs) and adhesion nodes (48 jobs) done, because tau0 candidate runs
//! crawl (l_x = 1, H_c = 1.8, mu = 0.5, tau0 = 0.004 MPa: 1443 increments
//! to u = 0.77 mm). Hence ignored; run them with
//! `cargo test --test discrepancy -- --ignored --nocapture`.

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

#[test]
#[ignore = "slow (about 130 coarse jobs), not yet run to the end: see the module docs"]
fn hidden_adhesion_is_named_with_mu_and_w_recovered() {
    let dir = tempfile::tempdir().unwrap();
    let r = workflow(
        dir.path(),
        &["--adhesion-work", "1", "--mu", "0.4", "--seed", "3"],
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
    assert!((w / 1.0 - 1.0).abs() < 0.3, "W {w}");
    let (before, after) = (
        r["gap_before"].as_f64().unwrap(),
        r["gap_after"].as_f64().unwrap(),
    );
    assert!(after <= 0.5 * before, "gap {before} -> {after}");
}

#[test]
#[ignore = "435 s on the shared machine, fails today (located at l_x = 1, H_c = 2.8): see the module docs"]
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
}

#[test]
#[ignore = "passes since the shear-strength ramp, but takes 933 s (14 Dec): see the module docs"]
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
}
