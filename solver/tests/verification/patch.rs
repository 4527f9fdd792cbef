//! Contact patch test (SPEC 7): two blocks pressed together by 0.01 mm with
//! rollers on every lateral face, so the exact stress is a uniform uniaxial
//! strain and the contact pressure must be uniform.
//!
//! Finding: with non-matching meshes in general position (4 x 4 facets below
//! against 5 x 3 above, node lines meeting only on the boundary) the
//! Gauss-point-to-surface integration does not pass: the master nodal forces
//! sum N_b(xi_m) w p over slave Gauss points, which do not integrate the
//! master's kinked shape functions exactly, and the soft bodies take up the
//! inconsistency as a non-uniform pressure. Measured max deviation from the
//! mean: 24% (two half passes, 2 x 2 points), 7% (4 x 4 points), 3.5% with
//! 4 x 4 points and eps_N = 10 E / h. Passing needs mortar (segment-wise)
//! integration. With a nested mesh (every slave facet inside one master
//! facet) a single pass with the finer side as slave is exact.

use std::time::Instant;

use super::common::{accept_all, contact_newton, coulomb, solve_lu, two_blocks, two_half_passes};
use spp_solver::contact::Integration;
use spp_solver::element::solid::Formulation;
use spp_solver::material::NeoHooke;
use spp_solver::nonlinear::IncrementSettings;
use spp_solver::problem::{prescribe, ContactSet, Prescribed, Problem};

/// Max relative deviation of the pressure from its mean over the points in
/// contact, for a bottom block of 4 x 4 facets and a top block of
/// `top_facets`; `single_pass`: the top surface alone as slave.
fn patch(top_facets: [usize; 2], single_pass: bool, gauss_order: usize, segments: bool) -> f64 {
    let t = Instant::now();
    let mesh = two_blocks(
        ([0.0, 0.0, -0.5], [1.0, 1.0, 0.5], [4, 4, 2]),
        (
            [0.0, 0.0, 0.0],
            [1.0, 1.0, 0.5],
            [top_facets[0], top_facets[1], 2],
        ),
    );
    let m = NeoHooke::PDMS;
    let mut bc: Vec<Prescribed> = Vec::new();
    for b in 0..2 {
        for (set, c) in [("xmin", 0), ("xmax", 0), ("ymin", 1), ("ymax", 1)] {
            bc.extend(prescribe(&mesh.node_sets[&format!("{set}{b}")], c, 0.0));
        }
    }
    bc.extend(prescribe(&mesh.node_sets["zmin0"], 2, 0.0));
    bc.extend(prescribe(&mesh.node_sets["zmax1"], 2, -0.01));
    bc.sort_by_key(|p| p.dof);
    bc.dedup_by_key(|p| p.dof);
    // Penalty 50 E / h with h = 0.2 mm; mu = 0.4 is inert (no tangential
    // motion under uniaxial strain). The penetration (about 1.3e-3 mm) is
    // uniform in the exact solution and does not affect uniformity.
    let eps = 50.0 * m.youngs_modulus() / 0.2;
    let mut pairs = two_half_passes(&mesh, "zmax0", "zmin1");
    if single_pass {
        pairs.remove(0);
        pairs[0].weight = 1.0;
    }
    pairs.iter_mut().for_each(|p| p.gauss_order = gauss_order);
    let integration = if segments {
        Integration::Segments
    } else {
        Integration::GaussPoints
    };
    pairs = pairs
        .into_iter()
        .map(|p| p.with_integration(integration))
        .collect();
    let contact = ContactSet::new(coulomb(eps, eps, 0.4), pairs);
    let mut p = Problem::new(mesh, m, Formulation::MeanDilatation, bc, &[]).with_contact(contact);
    let n = p.dofs().n_free();
    let inc = IncrementSettings {
        initial_step: 0.5,
        ..Default::default()
    };
    solve_lu(&mut p, vec![0.0; n], contact_newton(), inc, &mut accept_all);
    let c = p.contact.as_ref().unwrap();
    let pressures: Vec<f64> = c
        .pairs
        .iter()
        .flat_map(|ps| ps.assembly.points.iter().map(|r| r.output.pressure))
        .filter(|&q| q > 0.0)
        .collect();
    let total: usize = c.pairs.iter().map(|ps| ps.pair.n_points()).sum::<usize>();
    let mean = pressures.iter().sum::<f64>() / pressures.len() as f64;
    let dev = pressures
        .iter()
        .map(|q| (q - mean).abs())
        .fold(0.0, f64::max)
        / mean;
    eprintln!(
        "patch {top_facets:?} on [4, 4], single pass {single_pass}, Gauss {gauss_order}, segments {segments}: {} of {total} points \
         in contact, mean pressure {mean:.6} MPa, max deviation {dev:.2e}, penetration {:.3e} mm, {:.2} s",
        pressures.len(),
        c.max_penetration(),
        t.elapsed().as_secs_f64()
    );
    assert_eq!(pressures.len(), total, "every point presses");
    dev
}

#[test]
fn non_matching_blocks_pressed_together_transmit_a_uniform_pressure() {
    let dev = patch([5, 3], false, 2, true);
    // Required: uniform within 2% (max deviation from the mean).
    assert!(dev < 0.02, "pressure deviation {dev}");
}

#[test]
fn nested_meshes_with_the_finer_slave_transmit_a_uniform_pressure() {
    let dev = patch([8, 8], true, 2, false);
    // Required: 2%. (Here 2 x 2 Gauss points integrate the master
    // shape functions exactly, so only Newton's 1e-9 is left.)
    assert!(dev < 0.02, "pressure deviation {dev}");
}

// Single pass with segments (either surface as slave) passes as well.
#[test]
fn non_matching_blocks_pass_with_a_single_segment_pass() {
    let dev = patch([5, 3], true, 2, true);
    assert!(dev < 0.02, "pressure deviation {dev}");
}

// The finding that motivates segments: Gauss points alone fail on the same
// non-matching meshes (kept as a regression of the diagnosis: if this ever
// passes, the Gauss-point treatment changed).
#[test]
fn gauss_points_alone_fail_the_non_matching_patch_test() {
    let dev = patch([5, 3], false, 2, false);
    assert!(dev > 0.1, "pressure deviation {dev}");
}
