//! Tip-substrate contact (SPEC 6): each pillar tip against the opposite
//! substrate face, a switch of the SPP run. At l_z = H_c / L <= 0.9 the
//! tips stay at least 0.1 L = 0.48 mm above the opposite substrate over the
//! first millimetres of sliding, so the switch must change nothing; at
//! l_z = 1 the tips start on the opposite substrate and, as the pillars
//! bend, their ends rotate into it: the switch must add force.
//!
//! Coarse SPP runs (s = 0.75 mm, substrate elements up to 2 mm), l_x = 1,
//! mu = 0.4, driver to u = U_MAX (before B, long before the snap).

use std::time::Instant;

use spp_solver::contact::resultants;
use spp_solver::mesh::SppGeometry;
use spp_solver::nonlinear::Control;
use spp_solver::spp::{run_spp, SppParams};

/// Driver travel (mm): the pillars touch at u = 0.1 mm; at l_z = 1 the
/// tip-substrate contact adds the most normal force near u = 1 mm
/// (measured to 3 mm: F_n +120% at u = 0.65, +90% at 1.05, +14% at 3).
const U_MAX: f64 = 2.0;

/// Per increment: (u, shear force, normal force, tip-substrate contact
/// points, tip-substrate normal force).
fn run(hc: f64, tip_contact: bool) -> Vec<(f64, f64, f64, usize, f64)> {
    let params = SppParams {
        geometry: SppGeometry {
            lateral_overlap: 1.0,
            height_of_contact: hc,
            mesh_size: 0.75,
            max_substrate_element: 2.0,
            ..SppGeometry::default()
        },
        friction_coefficient: 0.4,
        u_max: Some(U_MAX),
        tip_contact,
        ..SppParams::default()
    };
    let mut rows = Vec::new();
    run_spp(&params, |r, p, _| {
        let c = p.contact.as_ref().unwrap();
        // Pairs beyond the first two are the tip-substrate pairs.
        let (mut points, mut force) = (0, 0.0);
        for ps in &c.pairs[2..] {
            let res = resultants(&ps.pair, &ps.assembly, ps.pair.slave_body);
            points += res.active_points;
            force += res.contact_normal_force();
        }
        rows.push((r.u, r.shear_force(), r.normal_force(), points, force));
        // Finish at U_MAX: the driver would otherwise try a last step of the
        // round-off left in the load factor (1 - 1e-16), which fails at
        // l_z = 1 with tip contact (inertia over a 1e-9 step).
        if r.u >= U_MAX - 1e-9 {
            Control::Finish
        } else {
            Control::Continue
        }
    })
    .expect("the run converges");
    rows
}

/// `b`'s column `k` at driver displacement `u` (linear between increments).
fn at(b: &[(f64, f64, f64, usize, f64)], u: f64, k: usize) -> f64 {
    let col = |r: &(f64, f64, f64, usize, f64)| if k == 1 { r.1 } else { r.2 };
    let i = b.partition_point(|r| r.0 < u).clamp(1, b.len() - 1);
    let (lo, hi) = (&b[i - 1], &b[i]);
    let f = ((u - lo.0) / (hi.0 - lo.0)).clamp(0.0, 1.0);
    col(lo) + f * (col(hi) - col(lo))
}

/// Largest |a - b| of the shear and normal force at a's increments (b
/// interpolated), over the peak |force| of `a`.
fn largest_difference(
    a: &[(f64, f64, f64, usize, f64)],
    b: &[(f64, f64, f64, usize, f64)],
) -> (f64, f64) {
    let scale = a
        .iter()
        .map(|r| r.1.abs().max(r.2.abs()))
        .fold(0.0, f64::max);
    a.iter().fold((0.0, 0.0), |d: (f64, f64), x| {
        (
            d.0.max((x.1 - at(b, x.0, 1)).abs() / scale),
            d.1.max((x.2 - at(b, x.0, 2)).abs() / scale),
        )
    })
}

#[test]
fn tip_substrate_contact_changes_nothing_below_lz_09_and_adds_force_at_lz_1() {
    let t = Instant::now();
    let l = SppGeometry::default().pillar_height;
    let low_off = run(0.9 * l, false);
    let low_on = run(0.9 * l, true);
    let (ds, dn) = largest_difference(&low_off, &low_on);
    let low_points = low_on.iter().map(|r| r.3).max().unwrap_or(0);
    eprintln!(
        "tip contact, l_z = 0.9: {} increments each; largest change of F_s {ds:.2e}, of F_n \
         {dn:.2e} (of the peak force); tip-substrate points in contact: {low_points}",
        low_on.len()
    );
    let high_off = run(l, false);
    let high_on = run(l, true);
    let peak_normal = high_off.iter().map(|r| r.2).fold(0.0, f64::max);
    // Largest added normal force (at equal u, interpolated) over the peak
    // normal force without tip contact, and where.
    let (u_added, added) = high_on
        .iter()
        .map(|r| (r.0, (r.2 - at(&high_off, r.0, 2)) / peak_normal))
        .fold((0.0, f64::MIN), |a, b| if b.1 > a.1 { b } else { a });
    let most_points = high_on.iter().map(|r| r.3).max().unwrap_or(0);
    for (a, b) in high_off.iter().zip(&high_on) {
        eprintln!(
            "  l_z = 1: u {:.3} F_s {:.4e} / {:.4e} N, F_n {:.4e} / {:.4e} N (off / on), tip \
             points {}, tip normal force {:.3e} N",
            a.0, a.1, b.1, a.2, b.2, b.3, b.4
        );
    }
    eprintln!(
        "tip contact, l_z = 1: largest added F_n {:.1}% of the peak F_n ({peak_normal:.4e} N) at \
         u = {u_added:.2} mm; at most {most_points} tip-substrate points in contact; {:.1} s",
        100.0 * added,
        t.elapsed().as_secs_f64()
    );
    // No tip-substrate point ever presses at l_z = 0.9; the pillar forces
    // are the same to the Newton tolerance (1e-7 of the force scale, and
    // the inexact GMRES solves' 1e-4 of the correction): 1e-4 of the peak.
    assert_eq!(low_points, 0);
    assert!(ds < 1e-4 && dn < 1e-4, "l_z = 0.9 changed: {ds}, {dn}");
    // At l_z = 1 the tips press on the substrates and the substrates are
    // pushed apart harder: the normal force grows by more than 5% of its
    // peak (measured: 40% of the peak F_n at u = 1.4 mm; 32 s for the four
    // runs).
    assert!(most_points > 0, "no tip-substrate contact at l_z = 1");
    assert!(
        added > 0.05,
        "tip contact added only {added} of the peak normal force"
    );
}
