//! Hertz contact of crossed cylinders (SPEC 7): two equal cylinders of
//! radius R = 1.5 mm at right angles touch like a sphere of radius R on a
//! flat. Frictionless, two bodies of the same neo-Hookean material with the
//! small-strain E and nu: 1/E* = 2 (1 - nu^2) / E, a^3 = 3 N R / (4 E*),
//! approach delta = a^2 / R, peak pressure p0 = 3 N / (2 pi a^2).
//!
//! Model: a quarter of the pair (x >= 0, y >= 0, rollers on x = 0 and
//! y = 0), each segment 1.25 mm (about 4a) from the contact point in both
//! directions of its footprint and d = 1.5 mm (5a) deep, elements of about
//! 0.04 mm at the contact point graded 1.3 outwards. Bottom base clamped,
//! top base pushed down by 0.05 mm (a/R about 0.19).
//!
//! Contact: one pass (body 1 slave, weight 1) with ONE point per slave
//! facet, penalty 50 E / h, no augmentation; the penetration it leaves is
//! asserted below 1% of the approach (measured 0.11%). Finding: with the
//! two-half-pass pairs and 2 x 2 points per facet (8 gap constraints per
//! pair of facing facets, for about one normal dof per node) the stiff
//! penalty locks: the point pressures become a checkerboard (39 of the
//! quarter's points pressed, peak 0.46 MPa against Hertz's 0.16, a 22% low
//! from the pressed area), and Uzawa augmentation on that pair does not
//! settle (the largest multiplier change still 0.035 MPa after six
//! updates). A softer penalty, 5 E / h, removes most of it (a -0.4%, peak
//! +17%) but leaves 1.3% penetration. One point per slave facet is one
//! constraint per node: no locking, peak pressure within 4% of Hertz.
//!
//! Measured figures (from the total normal force N = 4 x the quarter's
//! reaction on the top base):
//! - contact radius a = sqrt(A / pi), A = 4 x the summed weights (current
//!   facet areas) of the points with pressure. Each point is its facet's
//!   centre and stands for the whole facet, so facets cut by the edge
//!   count fully when their centre presses and not at all otherwise: the
//!   errors have either sign and cancel along the perimeter (about 4
//!   facets across a in each direction, 15 in the quarter), leaving no
//!   bias. The penalty widens the patch only where the exact gap is below
//!   the penetration (microns of radius: the gap opens as (r - a)^(3/2)).
//!   The outermost pressed point (biased low by up to half a facet) and a
//!   least-squares fit of p^2 = p0^2 (1 - r^2 / a^2) are printed beside it.
//! - approach = base-to-base displacement + 2 u_B(d): the blocks are cut at
//!   depth d, where a half-space would still move by the Boussinesq
//!   displacement on the axis u_B(d) = N (1 + nu)(3 - 2 nu) / (2 pi E d) per
//!   body (16% of the approach here); the measured base motion misses that
//!   part. The on-axis value overstates the correction: the clamped base
//!   holds the whole plane z = -d, which in the half-space moves less away
//!   from the axis (weighted by the base pressure of a point load, about
//!   0.6 of the on-axis value counting normal components only), so the
//!   corrected approach comes out high (+8%) as the bases alone come out
//!   low (-8%).

use std::f64::consts::PI;
use std::time::Instant;

use super::common::{
    accept_all, contact_newton, coulomb, nodes_on_plane, solve_lu, two_half_passes,
};
use spp_solver::contact::law::ContactState;
use spp_solver::contact::Integration;
use spp_solver::element::solid::Formulation;
use spp_solver::material::NeoHooke;
use spp_solver::mesh::{crossed_cylinders, CylinderSegment, Symmetry};
use spp_solver::nonlinear::{IncrementSettings, NewtonSettings};
use spp_solver::problem::{prescribe, ContactSet, Prescribed, Problem};

/// Cylinder radius (mm).
pub const RADIUS: f64 = 1.5;
/// Element size at the contact point (mm), for the penalty.
const H: f64 = 0.04;
/// Half angle of every segment: 1.25 mm to either side of the contact
/// point around the cylinder (farther, the surface falls away steeply).
pub fn half_angle() -> f64 {
    (1.25 / RADIUS).asin()
}

/// A pressed pair: the problem after the press, its free displacements,
/// and the top base's nodes.
pub struct Pressed {
    pub problem: Problem<NeoHooke>,
    pub u: Vec<f64>,
    pub top_base: Vec<usize>,
}

/// Crossed cylinders of segments `seg` touching at the origin (gap 0),
/// the top base pushed down by `press` (mm), friction coefficient `mu`.
/// Bottom base clamped, top base held in x and y; rollers on x = 0, and on
/// y = 0 for a quarter model. Contact: one pass, body 1 slave, one point
/// per facet (see the module docs).
pub fn press(seg: &CylinderSegment, mu: f64, press: f64) -> Pressed {
    press_with(seg, mu, press, Integration::GaussPoints)
}

/// [`press`] with the given traction integration.
pub fn press_with(seg: &CylinderSegment, mu: f64, press: f64, integration: Integration) -> Pressed {
    let symmetry = seg.symmetry;
    let mesh = crossed_cylinders(RADIUS, 0.0, seg);
    let m = NeoHooke::PDMS;
    let (bottom, top) = (
        mesh.node_sets["base0"].clone(),
        mesh.node_sets["base1"].clone(),
    );
    let mut bc: Vec<Prescribed> = (0..3).flat_map(|c| prescribe(&bottom, c, 0.0)).collect();
    bc.extend(prescribe(&top, 0, 0.0));
    bc.extend(prescribe(&top, 1, 0.0));
    bc.extend(prescribe(&top, 2, -press));
    bc.extend(prescribe(&nodes_on_plane(&mesh, 0), 0, 0.0));
    if symmetry == Symmetry::Quarter {
        bc.extend(prescribe(&nodes_on_plane(&mesh, 1), 1, 0.0));
    }
    bc.sort_by_key(|p| p.dof);
    bc.dedup_by_key(|p| p.dof);
    // Penalties 50 E / h (normal and tangential), as in the Coulomb test:
    // the penetration p / eps_N is about 0.1% of the approach.
    let eps = 50.0 * m.youngs_modulus() / H;
    let mut pairs = two_half_passes(&mesh, "contact0", "contact1");
    pairs.remove(0);
    pairs[0].weight = 1.0;
    pairs[0].gauss_order = 1;
    pairs[0].integration = integration;
    let contact = ContactSet::new(coulomb(eps, eps, mu), pairs);
    let mut p = Problem::new(mesh, m, Formulation::MeanDilatation, bc, &[]).with_contact(contact);
    let n_free = p.dofs().n_free();
    let inc = IncrementSettings {
        initial_step: 0.2,
        easy_iterations: 8,
        ..Default::default()
    };
    let t = Instant::now();
    let sol = solve_lu(&mut p, vec![0.0; n_free], newton(), inc, &mut accept_all);
    let iterations: Vec<usize> = sol.increments.iter().map(|r| r.iterations).collect();
    let cutbacks: usize = sol.increments.iter().map(|r| r.cutbacks).sum();
    eprintln!(
        "press: {n_free} dofs, iterations {iterations:?}, {cutbacks} cutbacks, {} pattern \
         rebuilds, {:?}, {:.1} s",
        p.contact.as_ref().unwrap().pattern_rebuilds,
        sol.timings,
        t.elapsed().as_secs_f64()
    );
    Pressed {
        problem: p,
        u: sol.u,
        top_base: top,
    }
}

/// Contact Newton settings with a relative force tolerance of 1e-8: the
/// figures compared are read to 1e-3 and better.
pub fn newton() -> NewtonSettings {
    NewtonSettings {
        force_tolerance: 1e-8,
        ..contact_newton()
    }
}

/// Contact statistics of the points with pressure: (area, largest radius
/// from the z axis, fitted Hertz radius, peak pressure), all of the meshed
/// part; `state` restricts to points in that state.
pub fn patch(p: &Problem<NeoHooke>, state: Option<ContactState>) -> (f64, f64, f64, f64) {
    let c = p.contact.as_ref().unwrap();
    let (mut area, mut r_max, mut p_max) = (0.0, 0.0_f64, 0.0_f64);
    // Least squares of p^2 = c0 + c1 r^2 over the pressed points.
    let (mut s1, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for o in c
        .pairs
        .iter()
        .flat_map(|ps| ps.assembly.points.iter().map(|r| r.output))
    {
        if o.pressure <= 0.0 || state.is_some_and(|s| s != o.state) {
            continue;
        }
        let r2 = o.slave_point[0].powi(2) + o.slave_point[1].powi(2);
        area += o.weight;
        r_max = r_max.max(r2.sqrt());
        p_max = p_max.max(o.pressure);
        let y = o.pressure * o.pressure;
        s1 += 1.0;
        sx += r2;
        sy += y;
        sxx += r2 * r2;
        sxy += r2 * y;
    }
    let c1 = (s1 * sxy - sx * sy) / (s1 * sxx - sx * sx);
    let c0 = (sy - c1 * sx) / s1;
    (area, r_max, (-c0 / c1).sqrt(), p_max)
}

/// Hertz contact radius (mm) for total normal force `n` (N).
pub fn hertz_radius(n: f64) -> f64 {
    let m = NeoHooke::PDMS;
    let (e, nu) = (m.youngs_modulus(), m.poisson_ratio());
    let e_star = e / (2.0 * (1.0 - nu * nu));
    (3.0 * n * RADIUS / (4.0 * e_star)).cbrt()
}

#[test]
fn crossed_cylinders_match_hertz_contact_radius_and_approach() {
    hertz(Integration::GaussPoints);
}

// The same with segment integration (segments module): measured a -3.2%,
// approach +7.6%, peak pressure 0.1586 against Hertz's 0.1564 MPa.
#[test]
fn crossed_cylinders_with_segments_match_hertz_contact_radius_and_approach() {
    hertz(Integration::Segments);
}

fn hertz(integration: Integration) {
    let t = Instant::now();
    // 1.5 mm deep (5 a), 1.25 mm to either side in both directions, grading
    // 1.3 from about 0.039 (axial) x 0.046 (around) x 0.047 mm (depth).
    let seg = CylinderSegment {
        half_angle: half_angle(),
        axial_length: 2.5,
        depth: 1.5,
        n_theta: 18,
        n_axial: 18,
        n_depth: 9,
        grading: 1.3,
        symmetry: Symmetry::Quarter,
    };
    let press_depth = 0.05;
    let pr = press_with(&seg, 0.0, press_depth, integration);
    let p = &pr.problem;
    let m = NeoHooke::PDMS;
    let (e, nu) = (m.youngs_modulus(), m.poisson_ratio());
    let n = 4.0 * p.resultant(&pr.top_base)[2].abs();
    let c = p.contact.as_ref().unwrap();
    let cn = 4.0 * c.resultants_on(0).contact_normal_force();
    let penetration = c.max_penetration();
    let (area, r_max, a_fit, p_max) = patch(p, None);
    let a = (4.0 * area / PI).sqrt();
    let a_hertz = hertz_radius(n);
    let boussinesq = n * (1.0 + nu) * (3.0 - 2.0 * nu) / (2.0 * PI * e * seg.depth);
    let approach = press_depth + 2.0 * boussinesq;
    let approach_hertz = a_hertz * a_hertz / RADIUS;
    let p0 = 3.0 * n / (2.0 * PI * a_hertz * a_hertz);
    eprintln!(
        "hertz, {integration:?}: N = {n:.5} N (contact CN {cn:.5} N), {} points pressed in the quarter, \
         penetration {penetration:.2e} mm ({:.2}% of the approach)",
        patch_points(p),
        100.0 * penetration / approach
    );
    eprintln!(
        "hertz: a = {a:.4} mm (outermost point {r_max:.4}, fit {a_fit:.4}) vs Hertz {a_hertz:.4} mm: \
         {:+.2}%; a/R = {:.3}",
        100.0 * (a / a_hertz - 1.0),
        a / RADIUS
    );
    eprintln!(
        "hertz: approach {approach:.5} mm (bases {press_depth} + 2 x Boussinesq {boussinesq:.5}) vs \
         Hertz {approach_hertz:.5} mm: {:+.2}% (bases alone {:+.2}%); peak pressure {p_max:.4} vs \
         {p0:.4} MPa; {:.1} s",
        100.0 * (approach / approach_hertz - 1.0),
        100.0 * (press_depth / approach_hertz - 1.0),
        t.elapsed().as_secs_f64()
    );
    // Required: 10% (finite strain at a/R = 0.2, the truncated
    // segments, and 0.04 mm elements over a of about 0.3 mm).
    assert!((a / a_hertz - 1.0).abs() < 0.1, "a = {a}, Hertz {a_hertz}");
    // Required: 10% (as above, plus the half-space correction at
    // the base depth, which overstates the motion a clamped block misses).
    assert!(
        (approach / approach_hertz - 1.0).abs() < 0.1,
        "approach {approach}, Hertz {approach_hertz}"
    );
    // The stated bound on the penalty: penetration below 1% of the approach.
    assert!(penetration < 0.01 * approach, "penetration {penetration}");
}

/// Number of contact points with pressure.
fn patch_points(p: &Problem<NeoHooke>) -> usize {
    p.contact.as_ref().unwrap().resultants_on(0).active_points
}
