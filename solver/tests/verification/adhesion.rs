//! Adhesive pull-off of crossed cylinders (SPEC 7): two equal cylinders of
//! radius R at right angles touch like a sphere of radius R on a flat. With
//! a work of adhesion W the largest tensile force on the way apart (the
//! pull-off force) lies between the JKR value 1.5 pi W R (compliant solids,
//! short-range attraction) and the DMT value 2 pi W R (stiff solids, long
//! range); which end depends on the Tabor parameter
//! mu_T = (R W^2 / (E*^2 z0^3))^(1/3), z0 the range (printed below).
//! Measured: 1.60 pi W R at mu_T = 0.66 (z0 = W / sigma_0 = delta / 2), in
//! 12 s; Maugis-Dugdale puts about 1.7 pi W R there. Under displacement
//! control the maximum of the tensile force along the path is the force at
//! which a load-controlled contact would jump off.
//!
//! Model: a quarter of the pair (rollers on x = 0 and y = 0) as in
//! [`super::hertz`], smaller segments (0.6 mm to either side, 0.8 mm deep:
//! the adhesive zone ends near r = 0.2 mm and the pull-off force of a
//! sphere does not depend on E* in either limit), one contact pass with one
//! point per slave facet, frictionless. Stage 1 presses the top base down
//! by 2 microns (contact forms under the adhesive traction), stage 2 pulls
//! it up by 0.03 mm; the run stops once the tensile force has fallen to a
//! fifth of its maximum, or when the static solve fails at the jump.

use std::f64::consts::PI;
use std::time::Instant;

use super::common::{contact_newton, nodes_on_plane, solve_lu, two_half_passes};
use spp_solver::contact::law::{Adhesion, InterfaceLaw};
use spp_solver::contact::search::SearchParams;
use spp_solver::contact::ContactParams;
use spp_solver::element::solid::Formulation;
use spp_solver::linalg::SparseLu;
use spp_solver::material::NeoHooke;
use spp_solver::mesh::{crossed_cylinders, CylinderSegment, Symmetry};
use spp_solver::nonlinear::{solve_incrementally, Control, IncrementReport, IncrementSettings};
use spp_solver::problem::{prescribe, ContactSet, Prescribed, Problem};

const RADIUS: f64 = 1.5;
/// Work of adhesion W = 0.2 J/m^2 (N/mm).
const WORK: f64 = 2e-4;
/// Range delta (mm): sigma_0 = 2 W / delta = 0.04 MPa. A shorter range
/// (a larger Tabor parameter) makes the surfaces jump into contact at the
/// start (the adhesive traction over the zone within range deflects them by
/// more than delta), which a static solve cannot follow: measured with
/// delta = 0.002 mm, no convergence at the first increment.
const RANGE: f64 = 1e-2;
/// Stage 2: pull of the top base (mm).
const PULL: f64 = 0.03;

#[test]
fn crossed_cylinders_pull_off_between_jkr_and_dmt() {
    let t = Instant::now();
    let seg = CylinderSegment {
        half_angle: (0.6 / RADIUS).asin(),
        axial_length: 1.2,
        depth: 0.8,
        n_theta: 16,
        n_axial: 16,
        n_depth: 7,
        grading: 1.2,
        symmetry: Symmetry::Quarter,
    };
    let mesh = crossed_cylinders(RADIUS, 0.0, &seg);
    let m = NeoHooke::PDMS;
    let (e, nu) = (m.youngs_modulus(), m.poisson_ratio());
    let e_star = e / (2.0 * (1.0 - nu * nu));
    let (bottom, top) = (
        mesh.node_sets["base0"].clone(),
        mesh.node_sets["base1"].clone(),
    );
    let mut bc: Vec<Prescribed> = (0..3).flat_map(|c| prescribe(&bottom, c, 0.0)).collect();
    bc.extend(prescribe(&top, 0, 0.0));
    bc.extend(prescribe(&top, 1, 0.0));
    bc.extend(prescribe(&top, 2, -0.002));
    bc.extend(prescribe(&nodes_on_plane(&mesh, 0), 0, 0.0));
    bc.extend(prescribe(&nodes_on_plane(&mesh, 1), 1, 0.0));
    bc.sort_by_key(|p| p.dof);
    bc.dedup_by_key(|p| p.dof);
    // Elements of about 0.03 mm at the contact point; penalty 50 E / h as in
    // the Hertz test: sigma_0 / eps_N = 1e-5 mm, 0.1% of the range.
    let eps = 50.0 * e / 0.03;
    let law = InterfaceLaw {
        penalty_normal: eps,
        penalty_tangential: eps,
        friction_coefficient: 0.0,
        shear_strength: 0.0,
        adhesion: Some(Adhesion {
            work: WORK,
            range: RANGE,
        }),
    };
    let mut pairs = two_half_passes(&mesh, "contact0", "contact1");
    pairs.remove(0);
    pairs[0].weight = 1.0;
    pairs[0].gauss_order = 1;
    let contact = ContactSet::new(
        ContactParams {
            law,
            search: SearchParams::default(),
        },
        pairs,
    );
    let mut p = Problem::new(mesh, m, Formulation::MeanDilatation, bc, &[]).with_contact(contact);
    let n_free = p.dofs().n_free();
    let press = IncrementSettings {
        initial_step: 0.25,
        ..Default::default()
    };
    let u = solve_lu(
        &mut p,
        vec![0.0; n_free],
        contact_newton(),
        press,
        &mut super::common::accept_all,
    )
    .u;
    let pressed = 4.0 * p.resultant(&top)[2];
    p.begin_stage(&prescribe(&top, 2, PULL + 0.002).collect::<Vec<_>>());
    // (lift of the base from the touching position, tensile force), with the
    // tensile force positive: the driver pulls the top body up.
    let mut rows: Vec<(f64, f64)> = Vec::new();
    let mut largest: f64 = 0.0;
    let mut obs = |p: &Problem<NeoHooke>, _: &[f64], r: &IncrementReport| {
        let tensile = 4.0 * p.resultant(&top)[2];
        rows.push(((PULL + 0.002) * r.load_factor - 0.002, tensile));
        largest = largest.max(tensile);
        if largest > 0.0 && tensile < 0.2 * largest {
            Control::Finish
        } else {
            Control::Continue
        }
    };
    let inc = IncrementSettings {
        initial_step: 0.01,
        max_step: 0.02,
        easy_iterations: 8,
        ..Default::default()
    };
    let mut lu = SparseLu::new(2);
    // A failure of the static solve at the jump-off ends the curve; the
    // increments before it are in `rows`.
    let end = solve_incrementally(&mut p, &mut lu, u, &contact_newton(), &inc, &mut obs);
    let jump = end.as_ref().err().map(ToString::to_string);
    let pull_off = rows.iter().map(|r| r.1).fold(f64::MIN, f64::max);
    let k = rows.iter().position(|r| r.1 == pull_off).unwrap();
    let (jkr, dmt) = (1.5 * PI * WORK * RADIUS, 2.0 * PI * WORK * RADIUS);
    // Tabor parameter with the law's effective range W / sigma_0 = delta / 2
    // (the range a Dugdale law of the same peak traction and work would have).
    let z0 = 0.5 * RANGE;
    let tabor = (RADIUS * WORK * WORK / (e_star * e_star * z0.powi(3))).cbrt();
    let a0 = (9.0 * PI * WORK * RADIUS * RADIUS / (2.0 * e_star)).cbrt();
    for (lift, f) in &rows {
        eprintln!("adhesion: lift {lift:+.5} mm, tensile force {f:+.4e} N");
    }
    eprintln!(
        "adhesion: {n_free} dofs; press -0.002 mm holds {:+.4e} N; pull-off {pull_off:.4e} N at \
         lift {:+.5} mm = {:.3} pi W R (JKR 1.5, DMT 2.0); Tabor mu_T = {tabor:.2}, JKR a0 = \
         {a0:.3} mm; ended: {}; {:.1} s",
        pressed,
        rows[k].0,
        pull_off / (PI * WORK * RADIUS),
        jump.as_deref()
            .unwrap_or("force fell below a fifth of its maximum"),
        t.elapsed().as_secs_f64()
    );
    // The maximum must be interior: the tensile force rose to it and fell.
    assert!(k + 1 < rows.len() || jump.is_some(), "no maximum reached");
    // The two limits bound every intermediate Tabor parameter; 3% either
    // side for the discrete patch (points on 0.03 mm facets over an adhesive
    // zone about 0.2 mm wide) and the finite strain at a/R of 0.1.
    assert!(
        pull_off > 0.97 * jkr && pull_off < 1.03 * dmt,
        "pull-off {pull_off} N outside [{jkr}, {dmt}] N"
    );
}
