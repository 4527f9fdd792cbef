//! Shared set-up for the verification problems.

#![allow(dead_code)]

use spp_solver::contact::law::InterfaceLaw;
use spp_solver::contact::search::SearchParams;
use spp_solver::contact::surface::ContactSurface;
use spp_solver::contact::{ContactPair, ContactParams};
use spp_solver::element::solid::Formulation;
use spp_solver::linalg::{SparseCholesky, SparseLu};
use spp_solver::material::NeoHooke;
use spp_solver::mesh::{block, Mesh};
use spp_solver::nonlinear::{
    newton_solve, solve_incrementally, Control, IncrementReport, IncrementSettings,
    IncrementalSystem, NewtonSettings, Observer, StaticSolution,
};
use spp_solver::problem::{prescribe, ContactSet, Prescribed, Problem};

/// Solves a solid problem with LDL^T, collecting the increment reports.
pub fn solve(
    problem: &mut Problem<NeoHooke>,
    newton: NewtonSettings,
    increments: IncrementSettings,
) -> StaticSolution {
    let mut ldlt = SparseCholesky::new(1);
    let n = problem.dofs().n_free();
    let mut obs = |_: &Problem<NeoHooke>, _: &[f64], _: &IncrementReport| Control::Continue;
    solve_incrementally(
        problem,
        &mut ldlt,
        vec![0.0; n],
        &newton,
        &increments,
        &mut obs,
    )
    .expect("solve converges")
}

/// Tight Newton settings for comparisons at 1e-6 and better.
pub fn tight() -> NewtonSettings {
    NewtonSettings {
        force_tolerance: 1e-11,
        energy_tolerance: 1e-24,
        ..NewtonSettings::default()
    }
}

/// Solves a (contact) problem from `u0` with sparse LU (friction makes the
/// tangent unsymmetric), passing each increment to `observer`.
pub fn solve_lu<O: Observer<Problem<NeoHooke>>>(
    problem: &mut Problem<NeoHooke>,
    u0: Vec<f64>,
    newton: NewtonSettings,
    increments: IncrementSettings,
    observer: &mut O,
) -> StaticSolution {
    let mut lu = SparseLu::new(2);
    solve_incrementally(problem, &mut lu, u0, &newton, &increments, observer)
        .expect("solve converges")
}

/// Newton settings for contact: 1e-9 of the force scale, no energy test
/// (the friction return map is not a potential).
pub fn contact_newton() -> NewtonSettings {
    NewtonSettings {
        force_tolerance: 1e-9,
        energy_tolerance: 1.0,
        max_iterations: 30,
        ..NewtonSettings::default()
    }
}

/// Two-half-pass pairs between surfaces `s0` of body 0 and `s1` of body 1:
/// each surface once as slave, each pass with weight 1/2.
pub fn two_half_passes(mesh: &Mesh, s0: &str, s1: &str) -> Vec<ContactPair> {
    let surface = |name: &str| ContactSurface::from_faces(&mesh.face_sets[name]);
    vec![
        ContactPair::new(surface(s0), surface(s1), 0.5, 0, 1),
        ContactPair::new(surface(s1), surface(s0), 0.5, 1, 0),
    ]
}

/// Coulomb contact with penalties (MPa/mm) and default search.
pub fn coulomb(penalty_normal: f64, penalty_tangential: f64, mu: f64) -> ContactParams {
    ContactParams {
        law: InterfaceLaw {
            penalty_normal,
            penalty_tangential,
            friction_coefficient: mu,
            shear_strength: 0.0,
            adhesion: None,
        },
        search: SearchParams::default(),
    }
}

/// Uzawa augmentation at the converged state of the last stage: update the
/// multipliers, re-solve at the same load factor (Newton, then commit) until
/// the largest multiplier change is below `tolerance` (MPa). Returns the
/// number of re-solves.
pub fn augment(
    problem: &mut Problem<NeoHooke>,
    u: &mut [f64],
    tolerance: f64,
    max_updates: usize,
) -> usize {
    let mut lu = SparseLu::new(2);
    let mut tangent = problem.new_tangent();
    let lambda = problem.load_factor();
    for k in 0..max_updates {
        let change = problem.contact.as_mut().expect("contact").augment();
        if change < tolerance {
            return k;
        }
        let o = newton_solve(problem, &mut lu, &mut tangent, lambda, u, &contact_newton());
        assert!(o.converged(), "augmented solve: {:?}", o.failure);
        problem.commit(lambda, u);
    }
    panic!("augmentation did not converge in {max_updates} updates");
}

/// Accepts every increment.
pub fn accept_all(_: &Problem<NeoHooke>, _: &[f64], _: &IncrementReport) -> Control {
    Control::Continue
}

/// Nodes whose reference coordinate `axis` is 0 (a symmetry plane).
pub fn nodes_on_plane(mesh: &Mesh, axis: usize) -> Vec<usize> {
    (0..mesh.n_nodes())
        .filter(|&n| mesh.nodes[n][axis].abs() < 1e-12)
        .collect()
}

/// A block of body `body` with its face and node sets suffixed by the body
/// number (`zmax0`, `zmin1`, ...).
pub fn body_block(origin: [f64; 3], size: [f64; 3], divisions: [usize; 3], body: u8) -> Mesh {
    let mut m = block(origin, size, divisions);
    m.element_body.iter_mut().for_each(|b| *b = body);
    m.face_sets = std::mem::take(&mut m.face_sets)
        .into_iter()
        .map(|(k, v)| (format!("{k}{body}"), v))
        .collect();
    m.node_sets = std::mem::take(&mut m.node_sets)
        .into_iter()
        .map(|(k, v)| (format!("{k}{body}"), v))
        .collect();
    m
}

/// Two blocks in one mesh: `bottom` becomes body 0, `top` body 1.
pub fn two_blocks(
    bottom: ([f64; 3], [f64; 3], [usize; 3]),
    top: ([f64; 3], [f64; 3], [usize; 3]),
) -> Mesh {
    let mut m = body_block(bottom.0, bottom.1, bottom.2, 0);
    m.append(body_block(top.0, top.1, top.2, 1));
    m
}

/// The block-on-flat sliding set-up of the Coulomb and shear-strength tests:
/// a 0.6 x 0.6 x 0.3 mm block (0.12 mm elements) pressed 0.01 mm into a
/// 1.0 x 1.5 x 0.3 mm flat (0.125 mm elements; the surfaces' meshes do not
/// match), two half passes with `law`, penalties 50 E / h (h = 0.12 mm).
/// Solves the press and begins the slide stage (top face `slide` mm along
/// y). Returns the problem, the pressed state and the top face's nodes.
pub fn pressed_block_on_flat(
    law: impl FnOnce(f64) -> InterfaceLaw,
    slide: f64,
) -> (Problem<NeoHooke>, Vec<f64>, Vec<usize>) {
    let mesh = two_blocks(
        ([-0.5, -0.45, -0.3], [1.0, 1.5, 0.3], [8, 12, 3]),
        ([-0.3, -0.3, 0.0], [0.6, 0.6, 0.3], [5, 5, 2]),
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
    let contact = ContactSet::new(
        ContactParams {
            law: law(50.0 * m.youngs_modulus() / 0.12),
            search: SearchParams::default(),
        },
        two_half_passes(&mesh, "zmax0", "zmin1"),
    );
    let mut p = Problem::new(mesh, m, Formulation::MeanDilatation, bc, &[]).with_contact(contact);
    let n = p.dofs().n_free();
    let press = IncrementSettings {
        initial_step: 0.5,
        ..Default::default()
    };
    let u = solve_lu(
        &mut p,
        vec![0.0; n],
        contact_newton(),
        press,
        &mut accept_all,
    )
    .u;
    p.begin_stage(&prescribe(&top, 1, slide).collect::<Vec<_>>());
    (p, u, top)
}
