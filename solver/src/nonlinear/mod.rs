//! Nonlinear static solution by Newton-Raphson under a load factor lambda in
//! [0, 1], with automatic increments (cut back on failure, grow on easy
//! convergence), a residual-norm line search, and an observer that receives
//! a report per increment and may cancel.
//!
//! The solver sees only an [`IncrementalSystem`] (residual, tangent, commit)
//! and a [`LinearSolver`](crate::linalg::LinearSolver): it knows nothing of
//! elements, contact or meshes.

mod driver;
#[cfg(test)]
mod driver_tests;
mod failure;
mod newton;

pub use driver::{solve_incrementally, IncrementSettings, StaticSolution};
pub use failure::{ConvergenceFailure, SolveError};
pub use newton::{newton_solve, NewtonOutcome, NewtonSettings};

use crate::linalg::CscMatrix;
use std::time::Duration;

/// Why evaluating the system failed at a trial state (the step is retried
/// with a smaller increment or a shorter line-search step).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EvaluationError {
    #[error("element {element} inverted (Jacobian {det:.3e})")]
    InvertedElement { element: usize, det: f64 },
    #[error("{0}")]
    Other(String),
}

/// A discretized problem driven by a load factor.
pub trait IncrementalSystem {
    /// Number of unknowns (free dofs).
    fn n_free(&self) -> usize;

    /// Residual r(u, lambda) = f_int - lambda f_ext over free dofs at the free
    /// displacements `u` with prescribed dofs at their values for `lambda`;
    /// with `tangent`, also dr/du. The system may give the tangent a new
    /// pattern (for example when contact pairs change).
    fn evaluate(
        &mut self,
        lambda: f64,
        u: &[f64],
        residual: &mut [f64],
        tangent: Option<&mut CscMatrix>,
    ) -> Result<(), EvaluationError>;

    /// A matrix with the system's current pattern, for the first tangent.
    fn new_tangent(&self) -> CscMatrix;

    /// A force scale (N) for relative convergence tests at the state last
    /// evaluated: the largest of external loads and reactions.
    fn force_scale(&self) -> f64;

    /// The residual norm (N) below which round-off makes further iterations
    /// meaningless at the state last evaluated.
    fn round_off_force(&self) -> f64 {
        0.0
    }

    /// Called when Newton converged at (lambda, u): update discrete choices
    /// such as the contact active set. Returns how many changed in a way
    /// that needs the increment solved again (0: accept).
    fn update_active_set(&mut self, _lambda: f64, _u: &[f64]) -> usize {
        0
    }

    /// Undoes the last `update_active_set` (its re-solve failed and the
    /// state converged before it is kept).
    fn revert_active_set(&mut self) {}

    /// Called when an increment attempt is abandoned (before a cutback).
    fn rollback(&mut self) {}

    /// Called once an increment converged at (lambda, u): update history.
    fn commit(&mut self, _lambda: f64, _u: &[f64]) {}
}

/// Observer verdict.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Control {
    Continue,
    /// The run is complete before lambda = 1 (for example a margin after the
    /// pillars separated): stop and return the solution.
    Finish,
    /// Stop and return [`SolveError::Cancelled`].
    Cancel,
}

/// Wall time spent in each phase of the solution.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Timings {
    pub assembly: Duration,
    pub factorization: Duration,
    pub solve: Duration,
}

impl std::ops::AddAssign for Timings {
    fn add_assign(&mut self, o: Self) {
        self.assembly += o.assembly;
        self.factorization += o.factorization;
        self.solve += o.solve;
    }
}

/// What happened in one (accepted) increment.
#[derive(Clone, Debug, PartialEq)]
pub struct IncrementReport {
    /// 1-based number of the accepted increment.
    pub increment: usize,
    pub load_factor: f64,
    pub step: f64,
    pub iterations: usize,
    /// Residual norm (N) before each iteration's update, and the final one.
    pub residual_history: Vec<f64>,
    /// |du . r| (N mm) of each iteration.
    pub energy_history: Vec<f64>,
    /// Failed attempts (cutbacks) before this increment converged.
    pub cutbacks: usize,
    /// Active-set passes (Newton solves after the first) of this increment.
    pub active_set_passes: usize,
    /// Points whose active-set change was still pending when the passes ran
    /// out (0 when the active set converged).
    pub active_set_pending: usize,
    /// Why each failed attempt before this increment failed.
    pub failures: Vec<String>,
    /// Newton iterations of those failed attempts (not in `iterations`).
    pub failed_iterations: usize,
    /// Active-set re-solves that failed while the state converged before
    /// them was kept (`IncrementSettings::keep_state_on_failed_pass`).
    pub kept_states: Vec<String>,
    pub timings: Timings,
}

/// Receives increment reports; returning [`Control::Cancel`] stops the solve.
pub trait Observer<S: ?Sized> {
    fn increment(&mut self, system: &S, u: &[f64], report: &IncrementReport) -> Control;
}

impl<S: ?Sized, F: FnMut(&S, &[f64], &IncrementReport) -> Control> Observer<S> for F {
    fn increment(&mut self, system: &S, u: &[f64], report: &IncrementReport) -> Control {
        self(system, u, report)
    }
}
