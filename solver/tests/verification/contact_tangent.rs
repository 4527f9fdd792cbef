//! Finite-difference check of the GLOBAL tangent of a `Problem` with
//! frictional contact (mu = 0.4, or 1.5 where noted): a 0.6 x 0.6 x 0.3 mm block (2 x 2 x 2)
//! pressed 0.01 mm into a 1 x 1 x 0.3 mm block (3 x 3 x 2), committed, then
//! the top block translated rigidly along y by 5e-6 mm (every point sticks)
//! or 0.05 mm (every point slips). At that state the tangent from
//! `IncrementalSystem::evaluate` is compared with central differences of the
//! residual over all free dofs, with no point changing state.

use std::time::Instant;

use super::common::{accept_all, contact_newton, coulomb, solve_lu, two_blocks, two_half_passes};
use spp_solver::contact::law::ContactState;
use spp_solver::contact::Integration;
use spp_solver::element::solid::Formulation;
use spp_solver::linalg::CscMatrix;
use spp_solver::material::NeoHooke;
use spp_solver::nonlinear::{IncrementSettings, IncrementalSystem};
use spp_solver::problem::{prescribe, ContactSet, Prescribed, Problem};

fn states(p: &Problem<NeoHooke>) -> Vec<ContactState> {
    let c = p.contact.as_ref().unwrap();
    c.pairs
        .iter()
        .flat_map(|ps| ps.assembly.points.iter().map(|r| r.output.state))
        .collect()
}

/// Corner of the top block: centred on the base for Gauss points; for
/// segments off-centre by 0.01 mm in x, since centred, top node lines lie
/// exactly on the base cells' boundaries, where the segment clip (edges
/// parallel and coincident) has a kink.
fn top_origin(integration: Integration) -> [f64; 3] {
    match integration {
        Integration::GaussPoints => [-0.3, -0.3, 0.0],
        Integration::Segments => [-0.29, -0.3, 0.0],
    }
}

/// Relative Frobenius error of the tangent and the (stick, slip) counts.
fn tangent_error(slide: f64, mu: f64, integration: Integration) -> (f64, usize, usize) {
    let mesh = two_blocks(
        ([-0.5, -0.5, -0.3], [1.0, 1.0, 0.3], [3, 3, 2]),
        (top_origin(integration), [0.6, 0.6, 0.3], [2, 2, 2]),
    );
    let m = NeoHooke::PDMS;
    let (base, top) = (
        mesh.node_sets["zmin0"].clone(),
        mesh.node_sets["zmax1"].clone(),
    );
    let mut bc: Vec<Prescribed> = (0..3).flat_map(|c| prescribe(&base, c, 0.0)).collect();
    bc.extend(prescribe(&top, 0, 0.0));
    bc.extend(prescribe(&top, 1, 0.0));
    bc.extend(prescribe(&top, 2, -0.01));
    bc.sort_by_key(|p| p.dof);
    // Penalties 50 E / h, h = 0.3 mm.
    let eps = 50.0 * m.youngs_modulus() / 0.3;
    let contact = ContactSet::new(
        coulomb(eps, eps, mu),
        two_half_passes(&mesh, "zmax0", "zmin1")
            .into_iter()
            .map(|p| p.with_integration(integration))
            .collect(),
    );
    let mut p = Problem::new(mesh, m, Formulation::MeanDilatation, bc, &[]).with_contact(contact);
    let n = p.n_free();
    let one = IncrementSettings {
        initial_step: 1.0,
        ..Default::default()
    };
    let u = solve_lu(&mut p, vec![0.0; n], contact_newton(), one, &mut accept_all).u;
    // Not the converged slid state: its commit puts every slipping point
    // exactly on the Coulomb cone, where a perturbation flips it. Instead
    // the top block is translated rigidly by `slide` (its solid strains
    // unchanged), a state with a clear margin to the cone.
    p.begin_stage(&prescribe(&top, 1, slide).collect::<Vec<_>>());
    let n_bottom = p.mesh.element_body.iter().filter(|&&b| b == 0).count();
    let first_top_node = p.mesh.elements[n_bottom].iter().copied().min().unwrap();
    let mut u = u;
    for node in first_top_node..p.mesh.n_nodes() {
        if let Some(e) = p.dofs().equation(3 * node + 1) {
            u[e] += slide;
        }
    }
    let mut r = vec![0.0; n];
    let mut k: CscMatrix = p.new_tangent();
    p.evaluate(1.0, &u, &mut r, Some(&mut k)).unwrap();
    let base_states = states(&p);
    let stick = base_states
        .iter()
        .filter(|s| **s == ContactState::Stick)
        .count();
    let slip = base_states
        .iter()
        .filter(|s| **s == ContactState::Slip)
        .count();
    let mut dense = vec![0.0; n * n];
    let pat = &k.pattern;
    for c in 0..n {
        for q in pat.col_ptr[c]..pat.col_ptr[c + 1] {
            dense[pat.row_idx[q] * n + c] = k.values[q];
        }
    }
    // h = 1e-7 mm against displacements of 1e-2: truncation ~1e-10 and
    // rounding ~1e-16 / 1e-7 relative, far below 1e-6.
    let h = 1e-7;
    let (mut num, mut den) = (0.0, 0.0);
    let (mut rp, mut rm) = (vec![0.0; n], vec![0.0; n]);
    for j in 0..n {
        let mut uj = u.clone();
        uj[j] = u[j] + h;
        p.evaluate(1.0, &uj, &mut rp, None).unwrap();
        assert_eq!(states(&p), base_states, "dof {j}: a point changed state");
        uj[j] = u[j] - h;
        p.evaluate(1.0, &uj, &mut rm, None).unwrap();
        assert_eq!(states(&p), base_states, "dof {j}: a point changed state");
        for i in 0..n {
            let fd = (rp[i] - rm[i]) / (2.0 * h);
            num += (fd - dense[i * n + j]).powi(2);
            den += dense[i * n + j].powi(2);
        }
    }
    ((num / den).sqrt(), stick, slip)
}

#[test]
fn global_tangent_with_contact_matches_finite_differences_in_stick_and_slip() {
    // With segments, points near the edge of the off-centre patch are left
    // slipping by the press at mu = 0.4 (14 of 28); mu = 1.5 keeps most stuck.
    for (slide, mu, regime, integration) in [
        (5e-6, 0.4, ContactState::Stick, Integration::GaussPoints),
        (0.05, 0.4, ContactState::Slip, Integration::GaussPoints),
        (5e-6, 1.5, ContactState::Stick, Integration::Segments),
        (0.05, 0.4, ContactState::Slip, Integration::Segments),
    ] {
        let t = Instant::now();
        let (e, stick, slip) = tangent_error(slide, mu, integration);
        eprintln!(
            "global tangent, {integration:?}, slide {slide} mm: {stick} stick, {slip} slip points, relative error {e:.2e}, {:.2} s",
            t.elapsed().as_secs_f64()
        );
        let wanted = if regime == ContactState::Stick {
            (stick, slip)
        } else {
            (slip, stick)
        };
        // With segments a few points at the patch edge, where the pressure
        // vanishes, slip even at mu = 1.5 (measured 3 of 28): the stick
        // case is then mostly stick.
        let allowed = match (integration, regime) {
            (Integration::Segments, ContactState::Stick) => wanted.0 / 5,
            _ => 0,
        };
        assert!(
            wanted.0 > 0 && wanted.1 <= allowed,
            "{regime:?} case: {stick} stick, {slip} slip"
        );
        // Required: < 1e-6 (exact dual-number tangent; FD error ~1e-9).
        assert!(e < 1e-6, "relative tangent error {e:e}");
    }
}
