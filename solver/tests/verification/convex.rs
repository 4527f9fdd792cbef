//! Full slip over a convex, faceted surface: a block pressed onto a
//! cylinder's lateral face and carried round it, so that its contact
//! points pass from facet to facet of the master surface (the situation of
//! the SPP pillars' lateral faces sliding past each other) while all of
//! them slip. Coulomb's law then gives CS = mu CN at every increment: the
//! slip direction turns with the surface, and the tractions of the points
//! turn with it (the normal and tangential resultants of a patch whose
//! normals spread reduce by the same cosines). What a facet change could
//! break: a point whose anchor is re-expressed on the next facet entering
//! with a stick traction, a normal or a gap that jumps with the facet, the
//! edge fade losing weight at a convex edge. Each shows as a CS/CN below mu
//! or a step in the forces in the increment where a row of points crosses
//! an edge.
//!
//! Cylinder: radius 1 mm, 32 facets around (n_core 8), ends fixed. Block
//! 0.3 x 0.4 x 0.4 mm (0.1 mm elements), its outer face pressed 0.03 mm
//! toward the axis (the facets' sagitta is 0.005 mm) and then turned about
//! the axis by 24 degrees in stages of 1.5 degrees (each stage a straight
//! segment of the turn, 0.02 % off the circle): the block's face crosses
//! two facet edges of the cylinder, its rows of points each of them.
//!
//! Measured: CS/CN/mu from 0.99973 to 1.00088 over the 22 full-slip
//! increments; with anchors not re-expressed on the facet a point moves to
//! (kept in the old facet's natural coordinates) it falls to 0.02.

use super::common::{body_block, coulomb, solve_lu};
use spp_solver::contact::surface::ContactSurface;
use spp_solver::contact::{ContactPair, Integration};
use spp_solver::element::solid::Formulation;
use spp_solver::material::NeoHooke;
use spp_solver::mesh::cylinder;
use spp_solver::nonlinear::{Control, IncrementReport, IncrementSettings, NewtonSettings};
use spp_solver::problem::{prescribe, ContactSet, Prescribed, Problem};

const RADIUS: f64 = 1.0;
const PRESS: f64 = 0.03;
const STAGE_DEGREES: f64 = 1.5;
const STAGES: usize = 16;
const MU: f64 = 0.4;

/// Per converged increment of the turn: (angle in degrees, CN, CS, points
/// in stick).
type Row = (f64, f64, f64, usize);

fn turn_the_block() -> Vec<Row> {
    let mut mesh = cylinder(RADIUS, 0.6, 8, 2, 3);
    mesh.append(body_block(
        [RADIUS, -0.2, 0.1],
        [0.3, 0.4, 0.4],
        [3, 4, 4],
        1,
    ));
    let outer = mesh.node_sets["xmax1"].clone();
    let inner = mesh.face_sets["xmin1"].clone();
    let outer_x: Vec<[f64; 3]> = outer.iter().map(|&n| mesh.nodes[n]).collect();

    let mut ends = mesh.node_sets["base"].clone();
    ends.extend(&mesh.node_sets["tip"]);
    let mut bc: Vec<Prescribed> = (0..3).flat_map(|c| prescribe(&ends, c, 0.0)).collect();
    bc.extend(prescribe(&outer, 0, -PRESS));
    bc.extend(prescribe(&outer, 1, 0.0));
    bc.extend(prescribe(&outer, 2, 0.0));
    bc.sort_by_key(|p| p.dof);

    let cyl = ContactSurface::from_faces(&mesh.face_sets["lateral"]);
    let pad_surface = ContactSurface::from_faces(&inner);
    let m = NeoHooke::PDMS;
    let eps = 50.0 * m.youngs_modulus() / 0.1;
    let contact = ContactSet::new(
        coulomb(eps, eps, MU),
        vec![
            ContactPair::new(cyl.clone(), pad_surface.clone(), 0.5, 0, 1)
                .with_integration(Integration::Segments),
            ContactPair::new(pad_surface, cyl, 0.5, 1, 0).with_integration(Integration::Segments),
        ],
    );
    let mut p = Problem::new(mesh, m, Formulation::MeanDilatation, bc, &[]).with_contact(contact);
    let newton = NewtonSettings {
        force_tolerance: 1e-9,
        energy_tolerance: 1.0,
        absolute_force_tolerance: 1e-8,
        max_iterations: 25,
        ..NewtonSettings::default()
    };
    let n = p.dofs().n_free();
    let mut u = vec![0.0; n];
    let press = IncrementSettings {
        initial_step: 0.5,
        ..Default::default()
    };
    u = solve_lu(
        &mut p,
        u,
        newton,
        press,
        &mut |_: &Problem<NeoHooke>, _: &[f64], _: &IncrementReport| Control::Continue,
    )
    .u;

    // The pressed outer face, turned by theta about the z axis.
    let at = |theta: f64| -> Vec<[f64; 2]> {
        let (s, c) = theta.sin_cos();
        outer_x
            .iter()
            .map(|x| {
                let (px, py) = (x[0] - PRESS, x[1]);
                [c * px - s * py - x[0], s * px + c * py - x[1]]
            })
            .collect()
    };
    let mut rows = Vec::new();
    let turn = IncrementSettings {
        initial_step: 0.5,
        max_step: 0.5,
        ..Default::default()
    };
    for k in 0..STAGES {
        let (a, b) = (
            (k as f64 * STAGE_DEGREES).to_radians(),
            ((k + 1) as f64 * STAGE_DEGREES).to_radians(),
        );
        let (from, to) = (at(a), at(b));
        let mut stage = Vec::new();
        for (i, &node) in outer.iter().enumerate() {
            for c in 0..2 {
                stage.push(Prescribed {
                    dof: 3 * node + c,
                    value: to[i][c] - from[i][c],
                });
            }
        }
        p.begin_stage(&stage);
        let mut obs = |p: &Problem<NeoHooke>, _: &[f64], r: &IncrementReport| {
            let res = p.contact.as_ref().unwrap().resultants_on(1);
            rows.push((
                (k as f64 + r.load_factor) * STAGE_DEGREES,
                res.contact_normal_force(),
                res.contact_shear_force(),
                res.stick_points,
            ));
            Control::Continue
        };
        u = solve_lu(&mut p, u, newton, turn, &mut obs).u;
    }
    rows
}

/// Turn (degrees) from which every point slips: the stick limit is a few
/// microns of travel, 0.05 degrees; the blocks' shear settles by 3.5 degrees.
const FULL_SLIP_FROM: f64 = 3.5;

#[test]
fn a_block_carried_round_a_faceted_cylinder_slips_with_cs_mu_cn_across_its_edges() {
    let rows = turn_the_block();
    for (deg, cn, cs, stick) in &rows {
        eprintln!(
            "  turn {deg:6.3} deg: CN {cn:.6e} N, CS {cs:.6e} N, CS/CN/mu {:.6}, stick points {stick}",
            cs / cn / MU
        );
    }
    let slipping: Vec<_> = rows.iter().filter(|r| r.0 >= FULL_SLIP_FROM).collect();
    assert!(slipping.len() >= 20, "{} increments", slipping.len());
    let (lo, hi) = slipping
        .iter()
        .map(|r| r.2 / r.1 / MU)
        .fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(x), b.max(x)));
    let largest_step = slipping
        .windows(2)
        .map(|w| (w[1].1 - w[0].1).abs() / w[0].1)
        .fold(0.0, f64::max);
    eprintln!(
        "convex full slip: CS/CN/mu in [{lo:.6}, {hi:.6}], largest CN change between increments {:.2}%",
        100.0 * largest_step
    );
    // Required: every point slips, and CS/CN = mu within 0.3% at every
    // increment (measured: 1.0006 to 1.0009; the patch's spread of normals
    // and slip directions over 23 degrees of arc leaves the 1e-3).
    assert!(
        slipping.iter().all(|r| r.3 == 0),
        "points stick in the slide"
    );
    assert!(lo > 0.997 && hi < 1.003, "CS/CN/mu in [{lo}, {hi}]");
    // Guard, not the aim: CN steps by up to 6.2% in one increment (0.75
    // degrees) where a Gauss point of the cylinder (0.005 mm^2, its facets
    // twice the block's) passes out under the block's trailing edge, where
    // a flat block's pressure peaks; the step stays one increment wide at
    // 0.125 degrees. A finer master or a mortar treatment would spread it.
    assert!(largest_step < 0.08, "CN steps by {largest_step:.3}");
}
