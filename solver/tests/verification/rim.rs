//! A convex rim of the master surface against a flat face: the contact force
//! acts along the normal of the surface that is pressed, never along the
//! rim's other face.
//!
//! A block (body 1) is pressed flat against a wall (body 0), frictionless.
//! The block's contact surface is its front face AND its bottom face, so
//! its lower front edge is a 90-degree rim of the surface, as the pillar's
//! tip rim is in the SPP run (lateral and tip faces in one surface). The
//! block's bottom lies a little below a row of the wall's integration
//! points, closer to that row than the penalty's penetration: those points
//! are nearer the block's bottom face than its front face. The exact
//! frictionless force on the wall is along the wall's normal (y); its
//! vertical part comes only from the wall's slight indentation.
//!
//! A search that accepts master facets perpendicular to the slave surface
//! (n_s . n_m = 0) assigns that row to the bottom face and pushes it down:
//! the mechanism that put 10% of spurious vertical force into the SPP
//! run's normal force at the pillars' tip rims. Measured: with the facing
//! rule (opposed within 60 degrees) F_z / F_y = 2.9e-4, with perpendicular
//! facets accepted (n_s . n_m <= 0.3) 1.3e-2.

use super::common::{accept_all, coulomb, solve_lu, two_blocks};
use spp_solver::contact::surface::ContactSurface;
use spp_solver::contact::ContactPair;
use spp_solver::element::solid::Formulation;
use spp_solver::material::NeoHooke;
use spp_solver::nonlinear::{IncrementSettings, NewtonSettings};
use spp_solver::problem::{prescribe, ContactSet, Prescribed, Problem};

/// Height of the wall's integration-point row above the block's bottom
/// (mm): below the penetration the penalty leaves (about 4e-3 mm).
const ROW_ABOVE_EDGE: f64 = 1e-3;

#[test]
fn a_rim_pressed_on_a_wall_pushes_along_the_walls_normal() {
    // Wall facets 0.2 mm tall from z = -0.3: Gauss rows at z_c -+ 0.1 /
    // sqrt 3; the block's bottom sits ROW_ABOVE_EDGE below the upper row of
    // the facet centred at z = 0.
    let row = 0.1 / 3f64.sqrt();
    let z0 = row - ROW_ABOVE_EDGE;
    let mesh = two_blocks(
        ([-0.5, 0.0, -0.3], [1.0, 0.6, 1.2], [5, 3, 6]),
        ([-0.3, -0.6, z0], [0.6, 0.6, 0.6], [4, 4, 4]),
    );
    let m = NeoHooke::PDMS;
    let mut bc: Vec<Prescribed> = (0..3)
        .flat_map(|c| prescribe(&mesh.node_sets["ymax0"], c, 0.0))
        .collect();
    let back = &mesh.node_sets["ymin1"];
    bc.extend(prescribe(back, 0, 0.0));
    bc.extend(prescribe(back, 1, 0.02));
    bc.extend(prescribe(back, 2, 0.0));
    bc.sort_by_key(|p| p.dof);
    let wall = ContactSurface::from_faces(&mesh.face_sets["ymin0"]);
    let block_faces: Vec<_> = ["ymax1", "zmin1"]
        .iter()
        .flat_map(|s| mesh.face_sets[*s].iter().copied())
        .collect();
    let block = ContactSurface::from_faces(&block_faces);
    // A soft penalty (3 E per mm): penetration about 4e-3 mm under the
    // press, several times ROW_ABOVE_EDGE, as at the SPP run's rims.
    let eps = 3.0 * m.youngs_modulus();
    let contact = ContactSet::new(
        coulomb(eps, eps, 0.0),
        vec![
            ContactPair::new(wall.clone(), block.clone(), 0.5, 0, 1),
            ContactPair::new(block, wall, 0.5, 1, 0),
        ],
    );
    let mut p = Problem::new(mesh, m, Formulation::MeanDilatation, bc, &[]).with_contact(contact);
    let n = p.dofs().n_free();
    let newton = NewtonSettings {
        force_tolerance: 1e-10,
        energy_tolerance: 1.0,
        max_iterations: 30,
        ..NewtonSettings::default()
    };
    let inc = IncrementSettings {
        initial_step: 0.5,
        ..Default::default()
    };
    solve_lu(&mut p, vec![0.0; n], newton, inc, &mut accept_all);
    let c = p.contact.as_ref().unwrap();
    let f = c.resultants_on(0).normal_force;
    let penetration = c.max_penetration();
    let ratio = f[2].abs() / f[1].abs();
    eprintln!(
        "rim on a wall: F = ({:.3e}, {:.5e}, {:.3e}) N, F_z / F_y = {ratio:.2e}, penetration {penetration:.2e} mm",
        f[0], f[1], f[2]
    );
    assert!(
        penetration > 2.0 * ROW_ABOVE_EDGE,
        "the row must lie inside the penetration: {penetration:.2e} mm"
    );
    // The wall's indentation tilts its normal near the block's edges, in
    // opposite senses at the two edges; what is left is below 3e-4, and one
    // row of points pushed along the bottom face gives 1.3e-2: 2e-3 between.
    assert!(
        ratio < 2e-3,
        "vertical force on the wall: {ratio:.3e} of F_y"
    );
}
