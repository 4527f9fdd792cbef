//! The SPP run on a coarse mesh against the paper's qualitative findings
//! (SPEC section 5) and its trends. One test binary; coarse meshes only
//! (s = 0.75 mm in the pillars, substrate elements up to 2 mm).

mod energy;

use spp_solver::mesh::SppGeometry;
use spp_solver::nonlinear::Control;
use spp_solver::spp::record::{IncrementRecord, PointState};
use spp_solver::spp::{run_spp, SppParams, SppRun};

/// Kinetic energy (N mm) below which an increment counts as quasi-static:
/// the driver's own kinetic energy at 0.2 mm/s is ~1e-12 N mm, a snap's ~1.
const QUASI_STATIC: f64 = 1e-6;

fn coarse(lx: f64, hc: f64, mu: f64, u_max: Option<f64>) -> SppParams {
    SppParams {
        geometry: SppGeometry {
            lateral_overlap: lx,
            height_of_contact: hc,
            mesh_size: 0.75,
            max_substrate_element: 2.0,
            ..SppGeometry::default()
        },
        friction_coefficient: mu,
        u_max,
        ..SppParams::default()
    }
}

fn run(params: &SppParams) -> SppRun {
    run_spp(params, |_, _, _| Control::Continue).expect("the run converges")
}

/// A run stopped once, in contact, the shear force has fallen 20% below its
/// maximum so far (well past B, before the slow snap).
fn run_past_peak(params: &SppParams) -> SppRun {
    let mut max: f64 = 0.0;
    run_spp(params, |r, _, _| {
        max = max.max(r.shear_force());
        if r.n_contact > 0 && max > 1e-2 && r.shear_force() < 0.8 * max {
            Control::Finish
        } else {
            Control::Continue
        }
    })
    .expect("the run converges")
}

/// Largest quasi-static shear force and its record index.
fn peak_shear(records: &[IncrementRecord]) -> (usize, f64) {
    records
        .iter()
        .enumerate()
        .filter(|(_, r)| r.kinetic_energy < QUASI_STATIC)
        .map(|(i, r)| (i, r.shear_force()))
        .fold((0, f64::MIN), |a, b| if b.1 > a.1 { b } else { a })
}

/// Pressure-weighted agreement of the slip directions of the pressed lower-pillar
/// points: |sum p s/|s|| / sum p, 1 when all slip along one direction.
fn slip_coherence(r: &IncrementRecord) -> f64 {
    let (mut sum, mut weight) = ([0.0; 3], 0.0);
    for p in r.patch.iter().filter(|p| p.pillar == 0 && p.pressure > 0.0) {
        let n = p.slip.iter().map(|v| v * v).sum::<f64>().sqrt();
        if n > 0.0 {
            for (total, slip) in sum.iter_mut().zip(p.slip) {
                *total += p.pressure * slip / n;
            }
            weight += p.pressure;
        }
    }
    sum.iter().map(|v| v * v).sum::<f64>().sqrt() / weight.max(f64::MIN_POSITIVE)
}

/// Mean z of the slip increments of slipping points (top relative to bottom).
fn mean_slip_z(r: &IncrementRecord) -> Option<f64> {
    let z: Vec<f64> = r
        .patch
        .iter()
        .filter(|p| p.pillar == 0 && p.state == PointState::Slip)
        .map(|p| p.slip[2])
        .collect();
    (!z.is_empty()).then(|| z.iter().sum::<f64>() / z.len() as f64)
}

#[test]
fn spp_run_to_separation_shows_the_papers_features() {
    let mu = 0.4;
    let params = coarse(1.0, 2.8, mu, None);
    let run = run(&params);
    let r = &run.records;
    let s = &run.summary;
    eprintln!(
        "{} increments, {} Newton iterations, separated {} at u = {:.3} mm, max penetration {:.3e} mm, max kinetic energy {:.3e} N mm",
        s.increments, s.newton_iterations, s.separated, s.final_u, s.max_penetration, s.max_kinetic_energy
    );
    assert!(s.separated, "the run stops by itself after separation");
    energy::check_the_balance(r);

    // B: an interior maximum of the (quasi-static) shear force, then a drop
    // below 10% of it as the pillars slip past and separate.
    let (b, fs_b) = peak_shear(r);
    assert!(b > 0 && b + 1 < r.len());
    let later_min = r[b..]
        .iter()
        .map(|x| x.shear_force())
        .fold(f64::MAX, f64::min);
    eprintln!(
        "B: F_s = {fs_b:.4} N at u = {:.3} mm; later minimum {later_min:.2e} N",
        r[b].u
    );
    assert!(later_min < 0.1 * fs_b);

    // C: the normal force's maximum before B lies strictly before B, and it
    // drops between C and B (SPEC 5: F_n peaks between A and B).
    let (c, fn_c) = r[..b]
        .iter()
        .enumerate()
        .map(|(i, x)| (i, x.normal_force()))
        .fold((0, f64::MIN), |a, x| if x.1 > a.1 { x } else { a });
    eprintln!(
        "C: F_n = {fn_c:.4} N at u = {:.3} mm; F_n(B) = {:.4} N",
        r[c].u,
        r[b].normal_force()
    );
    assert!(c < b && r[b].normal_force() < 0.95 * fn_c);

    // First slip phase: from contact onset until points first stick, every
    // point slips. Where the slip directions agree, CS/CN = mu within 2%
    // (SPEC 5). Once the top pillar's tip rim enters the patch (u = 1.26 mm
    // here, 0.95 mm at s = 0.5) its points slip along +y while the lateral
    // patch slips along -z, so the resultant friction force is shorter than
    // mu CN although every point slips: CS/CN falls to 0.92 mu before the
    // first stick (0.89 mu at s = 0.5, where the increment length does not
    // change it). The paper reports CS/CN = mu up to A; this model matches
    // that only until the rim touches. (With 0.2 mm increments a run can take
    // a spurious branch on which all points slip along one direction: see
    // increment_length_does_not_change_the_path.)
    // The first contact increment is skipped: its points have no friction
    // history yet.
    let onset = r.iter().position(|x| x.n_contact > 0).unwrap();
    let first_stick = r.iter().position(|x| x.stick_fraction > 0.0).unwrap();
    let coherent: Vec<&IncrementRecord> = r[onset + 1..first_stick]
        .iter()
        .filter(|x| slip_coherence(x) > 0.99)
        .collect();
    eprintln!(
        "first slip phase u in [{:.3}, {:.3}] mm, {} increments with a common slip direction",
        r[onset].u,
        r[first_stick].u,
        coherent.len()
    );
    assert!(
        coherent.len() >= 3,
        "a first slip phase of several increments"
    );
    for x in &coherent {
        let ratio = x.cs_over_cn() / mu;
        assert!(
            (ratio - 1.0).abs() < 0.02,
            "u = {:.3}: CS/CN = {:.4} mu",
            x.u,
            ratio
        );
    }
    // Before B an interval of stick where CS/CN < 0.95 mu.
    let sticking: Vec<&IncrementRecord> = r[first_stick..b]
        .iter()
        .filter(|x| x.cs_over_cn() < 0.95 * mu)
        .collect();
    eprintln!(
        "first slip phase u in [{:.3}, {:.3}] mm; {} increments before B with CS/CN < 0.95 mu",
        r[onset].u,
        r[first_stick].u,
        sticking.len()
    );
    assert!(!sticking.is_empty());

    // The top pillar slips downwards (-z) in the first slip phase and upwards
    // (+z) in the slip after the stick phase.
    let early: Vec<f64> = r[onset + 1..first_stick]
        .iter()
        .filter_map(mean_slip_z)
        .collect();
    let after: Vec<f64> = r[first_stick..]
        .iter()
        .filter(|x| x.stick_fraction == 0.0)
        .filter_map(mean_slip_z)
        .collect();
    let (e, a) = (
        early.iter().sum::<f64>() / early.len() as f64,
        after.iter().sum::<f64>() / after.len() as f64,
    );
    eprintln!("mean slip z: first slip phase {e:.3e} mm, after the stick phase {a:.3e} mm");
    assert!(e < 0.0 && a > 0.0);
}

#[test]
fn peak_shear_force_grows_with_height_of_contact_and_falls_with_offset() {
    // Runs stop 20% below the peak, well past B.
    let peak = |lx: f64, hc: f64| {
        let run = run_past_peak(&coarse(lx, hc, 0.4, None));
        let (i, f) = peak_shear(&run.records);
        eprintln!(
            "l_x = {lx}, H_c = {hc}: peak F_s = {f:.4} N at u = {:.3} mm",
            run.records[i].u
        );
        assert!(
            i + 1 < run.records.len(),
            "the peak is interior (u_max far enough)"
        );
        f
    };
    let (h48, h28, h18) = (peak(1.0, 4.8), peak(1.0, 2.8), peak(1.0, 1.8));
    assert!(h48 > h28 && h28 > h18, "H_c trend: {h48} > {h28} > {h18}");
    let (l075, l05) = (peak(0.75, 2.8), peak(0.5, 2.8));
    assert!(
        h28 > l075 && l075 > l05,
        "l_x trend: {h28} > {l075} > {l05}"
    );
}

#[test]
fn driving_speed_does_not_change_the_peak() {
    let peak = |speed: f64| {
        let params = SppParams {
            speed,
            ..coarse(1.0, 2.8, 0.4, Some(8.0))
        };
        peak_shear(&run(&params).records).1
    };
    let (fast, slow) = (peak(0.2), peak(0.05));
    eprintln!("peak F_s at 0.2 mm/s {fast:.6} N, at 0.05 mm/s {slow:.6} N");
    // Required: within 2%.
    assert!((fast - slow).abs() < 0.02 * fast);
}

/// Forces (shear, normal) at driver displacement `u`, linearly interpolated.
fn forces_at(records: &[IncrementRecord], u: f64) -> (f64, f64) {
    let i = records
        .partition_point(|r| r.u < u)
        .clamp(1, records.len() - 1);
    let (a, b) = (&records[i - 1], &records[i]);
    let t = ((u - a.u) / (b.u - a.u)).clamp(0.0, 1.0);
    let lerp = |x: f64, y: f64| x + t * (y - x);
    (
        lerp(a.shear_force(), b.shear_force()),
        lerp(a.normal_force(), b.normal_force()),
    )
}

// The friction path does not depend on the increment length. Measured
// before the driver's pending-change limit: with 0.2 mm increments an
// increment accepted while 16 points still switched facets put this run on
// another branch (F_n 0.228 N at u = 2 mm against 0.307 N with 0.05 mm
// increments, 26%); after it, 0.3% apart.
#[test]
fn increment_length_does_not_change_the_path() {
    let at = |max_increment: f64| {
        let params = SppParams {
            max_increment,
            ..coarse(1.0, 2.8, 0.4, Some(3.0))
        };
        let records = run(&params).records;
        [2.0, 3.0].map(|u| forces_at(&records, u))
    };
    let (long, short) = (at(0.2), at(0.05));
    for ((s1, n1), (s2, n2)) in long.iter().zip(&short) {
        eprintln!("F_s {s1:.5} / {s2:.5} N, F_n {n1:.5} / {n2:.5} N (0.2 / 0.05 mm increments)");
        assert!((s1 - s2).abs() < 0.01 * s2, "shear {s1} vs {s2}");
        assert!((n1 - n2).abs() < 0.01 * n2, "normal {n1} vs {n2}");
    }
}

/// CN and CS of `r` rebuilt from its patch (docs/results.md): the points of
/// both pillars, s = +1 on the lower and -1 on the upper, force w t.
fn patch_resultants(r: &IncrementRecord) -> (f64, f64) {
    let (mut cn, mut cs) = ([0.0; 3], [0.0; 3]);
    for p in &r.patch {
        let s = if p.pillar == 0 { 1.0 } else { -1.0 };
        for i in 0..3 {
            let normal = p.normal_traction * p.normal[i];
            cn[i] += s * p.weight * normal;
            cs[i] += s * p.weight * (p.traction[i] - normal);
        }
    }
    let norm = |v: [f64; 3]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    (norm(cn), norm(cs))
}

// The patch holds every point that carries a force, on both pillars, with
// its area: CN and CS rebuild from it to 1e-9 (relative to the larger of
// CN and 1e-6 N), with adhesion acting on it.
#[test]
fn the_patch_rebuilds_cn_and_cs_on_both_pillars() {
    let params = SppParams {
        adhesion: Some(spp_solver::contact::law::Adhesion {
            work: 1.5e-3,
            range: 0.05,
        }),
        ..coarse(1.0, 2.8, 0.4, Some(3.0))
    };
    let run = run(&params);
    let (mut pillars, mut open_pulling) = ([0usize; 2], 0usize);
    for r in &run.records {
        let (cn, cs) = patch_resultants(r);
        let scale = r.contact_normal_force.max(1e-6);
        assert!(
            (cn - r.contact_normal_force).abs() <= 1e-9 * scale
                && (cs - r.contact_shear_force).abs() <= 1e-9 * scale,
            "u = {}: CN {} from the patch {cn}, CS {} from the patch {cs}",
            r.u,
            r.contact_normal_force,
            r.contact_shear_force
        );
        let active = r.patch.iter().filter(|p| p.state != PointState::Open);
        assert_eq!(active.count(), r.n_contact as usize);
        for p in &r.patch {
            pillars[p.pillar as usize] += 1;
            open_pulling += usize::from(p.normal_traction < p.pressure);
        }
    }
    eprintln!(
        "patch rows: {pillars:?} on the lower and upper pillar, {open_pulling} pulled by adhesion"
    );
    assert!(pillars[0] > 0 && pillars[1] > 0);
    assert!(open_pulling > 0, "adhesion acts on the patch");
    assert!(run.records.iter().any(|r| r.contact_normal_force > 0.05));
}
