//! Cattaneo-Mindlin partial slip (SPEC 7): the crossed cylinders of
//! [`super::hertz`] pressed by N (stage 1, top base down 0.05 mm), then the
//! top base slid along y with its height held (stage 2, displacement
//! control). Two bodies of the same material: the tangential load does not
//! change the pressure (Dundurs beta = 0), and under Q < mu N a disc of
//! radius c = a (1 - Q / (mu N))^(1/3) sticks while the annulus slips.
//!
//! Model: half of the pair (x >= 0, rollers on x = 0, the plane that the
//! sliding direction y lies in), the Hertz test's segments with 8 instead
//! of 9 elements per half-extent (about 0.05-0.06 mm at the contact point)
//! and the same contact (one pass, one point per facet, 50 E / h normal
//! and tangential penalties; see [`super::hertz`]).
//!
//! Measured, at every increment of stage 2: Q / (mu N) from the contact
//! resultants (CS / (mu CN)); the contact radius a = sqrt(A / pi) and the
//! stick radius c = sqrt(A_stick / pi), A and A_stick twice the half
//! model's summed weights of the Gauss points with pressure, and with
//! pressure in stick. Both are interpolated linearly to the increment
//! where Q = 0.5 mu N and c is compared with a (1 - 0.5)^(1/3) for the
//! measured a.

use std::f64::consts::PI;
use std::time::Instant;

use super::common::solve_lu;
use super::hertz::{half_angle, newton, patch, press};
use spp_solver::contact::law::ContactState;
use spp_solver::material::NeoHooke;
use spp_solver::mesh::{CylinderSegment, Symmetry};
use spp_solver::nonlinear::{Control, IncrementReport, IncrementSettings};
use spp_solver::problem::{prescribe, Problem};

/// Coulomb coefficient (the paper's mu for l_x = 1).
const MU: f64 = 0.4;
/// Largest slide of the top base (mm): Q reaches mu N at about 0.04 mm
/// (Mindlin: 3 mu N (2 - nu) / (8 G a) plus the blocks' shear).
const SLIDE: f64 = 0.04;
/// Target load ratio Q / (mu N).
const RATIO: f64 = 0.5;

#[test]
fn crossed_cylinders_under_half_the_friction_limit_stick_in_the_mindlin_disc() {
    let t = Instant::now();
    // 1.5 mm deep (5 a), 1.25 mm to either side in both directions, grading
    // 1.3 from about 0.052 (axial) x 0.062 (around) x 0.063 mm (depth).
    let seg = CylinderSegment {
        half_angle: half_angle(),
        axial_length: 2.5,
        depth: 1.5,
        n_theta: 16,
        n_axial: 16,
        n_depth: 8,
        grading: 1.3,
        symmetry: Symmetry::Half,
    };
    let pr = press(&seg, MU, 0.05);
    let (mut p, top) = (pr.problem, pr.top_base);
    p.begin_stage(&prescribe(&top, 1, SLIDE).collect::<Vec<_>>());
    // (slide, Q / (mu N), N, a, c) per increment.
    let mut rows: Vec<(f64, f64, f64, f64, f64)> = Vec::new();
    let mut penetration: f64 = 0.0;
    let mut obs = |p: &Problem<NeoHooke>, _: &[f64], r: &IncrementReport| {
        let c = p.contact.as_ref().unwrap();
        let res = c.resultants_on(0);
        let n = 2.0 * res.contact_normal_force();
        let ratio = res.contact_shear_force() / (MU * res.contact_normal_force());
        let (area, ..) = patch(p, None);
        let (stick, ..) = patch(p, Some(ContactState::Stick));
        penetration = penetration.max(c.max_penetration());
        rows.push((
            SLIDE * r.load_factor,
            ratio,
            n,
            (2.0 * area / PI).sqrt(),
            (2.0 * stick / PI).sqrt(),
        ));
        if ratio > 0.65 {
            Control::Finish
        } else {
            Control::Continue
        }
    };
    let inc = IncrementSettings {
        initial_step: 0.05,
        max_step: 0.05,
        ..Default::default()
    };
    solve_lu(&mut p, pr.u, newton(), inc, &mut obs);
    for (s, ratio, n, a, c) in &rows {
        eprintln!(
            "mindlin: slide {s:.4} mm, Q / (mu N) = {ratio:.4}, N = {n:.5} N, a = {a:.4} mm, \
             c = {c:.4} mm, Mindlin c = {:.4} mm",
            a * (1.0 - ratio).max(0.0).cbrt()
        );
    }
    let k = rows
        .iter()
        .position(|r| r.1 >= RATIO)
        .expect("Q reaches half the friction limit");
    assert!(k > 0, "first increment already beyond Q = 0.5 mu N");
    let (lo, hi) = (rows[k - 1], rows[k]);
    let f = (RATIO - lo.1) / (hi.1 - lo.1);
    let lerp = |x: f64, y: f64| x + f * (y - x);
    let (a, c) = (lerp(lo.3, hi.3), lerp(lo.4, hi.4));
    let c_mindlin = a * (1.0 - RATIO).cbrt();
    eprintln!(
        "mindlin: at Q = 0.5 mu N (slide {:.4} mm): a = {a:.4} mm, stick radius c = {c:.4} mm vs \
         Mindlin {c_mindlin:.4} mm: {:+.1}%; penetration {penetration:.2e} mm; {:.1} s",
        lerp(lo.0, hi.0),
        100.0 * (c / c_mindlin - 1.0),
        t.elapsed().as_secs_f64()
    );
    // Required: 20% (the stick edge is read from discrete point
    // states at about 0.03 mm spacing, c about 0.24 mm; finite strain and the
    // tangential penalty's elastic slip shift it a little).
    assert!(
        (c / c_mindlin - 1.0).abs() < 0.2,
        "c = {c}, Mindlin {c_mindlin}"
    );
}
