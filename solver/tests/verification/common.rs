//! Shared set-up for the verification problems.

use spp_solver::linalg::SparseCholesky;
use spp_solver::nonlinear::{
    solve_incrementally, Control, IncrementReport, IncrementSettings, NewtonSettings, StaticSolution,
};
use spp_solver::problem::Problem;
use spp_solver::material::NeoHooke;

/// Solves a solid problem with LDL^T, collecting the increment reports.
pub fn solve(
    problem: &mut Problem<NeoHooke>,
    newton: NewtonSettings,
    increments: IncrementSettings,
) -> StaticSolution {
    let mut ldlt = SparseCholesky::new(1);
    let n = problem.dofs().n_free();
    let mut obs = |_: &Problem<NeoHooke>, _: &[f64], _: &IncrementReport| Control::Continue;
    solve_incrementally(problem, &mut ldlt, vec![0.0; n], &newton, &increments, &mut obs).expect("solve converges")
}

/// Tight Newton settings for comparisons at 1e-6 and better.
pub fn tight() -> NewtonSettings {
    NewtonSettings {
        force_tolerance: 1e-11,
        energy_tolerance: 1e-24,
        ..NewtonSettings::default()
    }
}
