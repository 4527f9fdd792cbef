//! Quadratic convergence of Newton on a large-deformation step.

use super::common::solve;
use spp_solver::element::solid::Formulation;
use spp_solver::material::NeoHooke;
use spp_solver::mesh::cylinder;
use spp_solver::nonlinear::{IncrementSettings, NewtonSettings};
use spp_solver::problem::{prescribe, Problem};

#[test]
fn newton_converges_quadratically_on_a_large_bending_step() {
    // A pillar (R 1.5, L 4.8) clamped at its base, its tip moved 2 mm
    // sideways and 0.5 mm down in four increments: large rotations and
    // strains; the last increment's Newton history is examined.
    let mesh = cylinder(1.5, 4.8, 3, 2, 8);
    let mut bc: Vec<_> = (0..3)
        .flat_map(|c| prescribe(&mesh.node_sets["base"], c, 0.0))
        .collect();
    bc.extend(prescribe(&mesh.node_sets["tip"], 1, 2.0));
    bc.extend(prescribe(&mesh.node_sets["tip"], 2, -0.5));
    bc.sort_by_key(|p| p.dof);
    let mut p = Problem::new(mesh, NeoHooke::PDMS, Formulation::MeanDilatation, bc, &[]);
    let newton = NewtonSettings {
        force_tolerance: 1e-11,
        ..NewtonSettings::default()
    };
    let inc = IncrementSettings {
        initial_step: 0.25,
        max_step: 0.25,
        ..Default::default()
    };
    let sol = solve(&mut p, newton, inc);
    let last = sol.increments.last().unwrap();
    assert_eq!(last.load_factor, 1.0);
    let h = &last.residual_history;
    let digits: Vec<f64> = h.iter().map(|r| -(r / h[0]).log10()).collect();
    eprintln!("residual history {h:?}\ncorrect digits {digits:.2?}");
    // Quadratic convergence, judged on the iterations whose result is above
    // round-off (residual above 1e-12 of the first): in the last of them the
    // number of correct digits at least doubles, and each of the two before
    // gains at least half as many again (superlinear on the way in).
    let above: Vec<usize> = (1..h.len() - 1)
        .filter(|&k| digits[k] >= 1.0 && h[k + 1] > 1e-12 * h[0])
        .collect();
    let &last_k = above.last().expect("asymptotic iterations");
    assert!(
        digits[last_k + 1] >= 2.0 * digits[last_k],
        "last: {} -> {} digits",
        digits[last_k],
        digits[last_k + 1]
    );
    for &k in above.iter().rev().take(3) {
        assert!(
            digits[k + 1] >= 1.5 * digits[k],
            "iteration {k}: {} -> {} digits",
            digits[k],
            digits[k + 1]
        );
    }
    assert!(last.iterations <= 12);
}
