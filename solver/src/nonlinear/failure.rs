//! Why a solve failed, as data: the kind of failure with its numbers
//! (residuals in N, load factors and steps as fractions of the loading),
//! so that the driver can choose its retry by the kind, and a caller can
//! report a machine-readable code ([`ConvergenceFailure::code`],
//! [`SolveError::code`]) next to the sentence.

use super::EvaluationError;
use crate::linalg::LinearSolverError;

/// Why one attempt at an increment failed: a Newton solve, or the driver's
/// active-set check after it.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ConvergenceFailure {
    /// The system could not be evaluated at the start state (the predictor).
    #[error("at the predictor: {0}")]
    Predictor(EvaluationError),
    /// The residual became non-finite or grew past `divergence_factor`.
    #[error("diverged: residual {residual:.3e} N")]
    Diverged { residual: f64 },
    /// The residual stopped halving (over four iterations) above the bound.
    #[error(
        "stagnated after {iterations} iterations at residual {residual:.3e} N > {bound:.3e} N"
    )]
    Stagnated {
        iterations: usize,
        residual: f64,
        bound: f64,
    },
    /// `max_iterations` spent above the bound.
    #[error("{iterations} iterations, residual {residual:.3e} N > {bound:.3e} N")]
    IterationLimit {
        iterations: usize,
        residual: f64,
        bound: f64,
    },
    /// No step along the Newton direction lowered the residual.
    #[error("line search found no decrease from {residual:.3e} N")]
    LineSearch { residual: f64 },
    /// The system could not be evaluated at a line-search state (other than
    /// an inverted element, which only shortens the step).
    #[error("{0}")]
    Evaluation(EvaluationError),
    /// The Newton system could not be factored or solved.
    #[error("{0}")]
    LinearSolver(LinearSolverError),
    /// The driver's check: an increment longer than `pending_step_limit`
    /// ended its active-set passes with changes still pending.
    #[error("{pending} active-set changes still pending after {passes} passes")]
    ActiveSetPending { pending: usize, passes: usize },
}

impl ConvergenceFailure {
    /// The kind as a machine-readable code (snake case).
    pub fn code(&self) -> &'static str {
        match self {
            ConvergenceFailure::Predictor(_) | ConvergenceFailure::Evaluation(_) => "evaluation",
            ConvergenceFailure::Diverged { .. } => "diverged",
            ConvergenceFailure::Stagnated { .. } => "stagnated",
            ConvergenceFailure::IterationLimit { .. } => "iteration_limit",
            ConvergenceFailure::LineSearch { .. } => "line_search",
            ConvergenceFailure::LinearSolver(_) => "linear_solver",
            ConvergenceFailure::ActiveSetPending { .. } => "active_set_pending",
        }
    }

    /// A failure that no shorter step or other start state can mend: the
    /// linear solver ran out of memory or of its index range, or its
    /// ordering failed. The driver stops the run on it at once.
    pub fn is_fatal(&self) -> bool {
        matches!(self, ConvergenceFailure::LinearSolver(e) if !e.is_numerical())
    }
}

/// Why a solve stopped without reaching lambda = 1.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SolveError {
    #[error("no convergence at load factor {load_factor:.6} with the smallest step {step:.3e}: {failure}")]
    NoConvergence {
        load_factor: f64,
        step: f64,
        /// Why the last attempt failed.
        failure: ConvergenceFailure,
        /// Why each attempt at the last increment failed (for diagnosis:
        /// not part of the message).
        attempts: Vec<String>,
    },
    #[error("no convergence at load factor {load_factor:.6} with the smallest step {step:.3e}: {increments} increments reached")]
    IncrementLimit {
        load_factor: f64,
        step: f64,
        increments: usize,
    },
    #[error("cancelled by the observer at load factor {load_factor:.6}")]
    Cancelled { load_factor: f64 },
    #[error("linear solver at load factor {load_factor:.6}: {error}")]
    Linear {
        load_factor: f64,
        error: LinearSolverError,
    },
}

impl SolveError {
    /// The kind as a machine-readable code: that of the last attempt's
    /// failure, or `increment_limit`, `cancelled`, `linear_solver`.
    pub fn code(&self) -> &'static str {
        match self {
            SolveError::NoConvergence { failure, .. } => failure.code(),
            SolveError::IncrementLimit { .. } => "increment_limit",
            SolveError::Cancelled { .. } => "cancelled",
            SolveError::Linear { .. } => "linear_solver",
        }
    }
}
