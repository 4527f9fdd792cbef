//! Automatic load incrementation: lambda goes from 0 to 1 in steps that are
//! cut back when Newton fails and grow when it converges easily. Each
//! increment starts from a secant predictor (linear extrapolation of the last
//! two converged states), falling back to the last state if that fails.
//!
//! Within an increment the discrete state (the contact facets) is fixed
//! during Newton and checked once Newton has converged; if it changed, the
//! increment is solved again (an active-set pass), every pass to the full
//! tolerance.

use super::newton::{newton_solve, NewtonOutcome, NewtonSettings};
use super::{
    Control, ConvergenceFailure, IncrementReport, IncrementalSystem, Observer, SolveError, Timings,
};
use crate::linalg::{CscMatrix, LinearSolver, LinearSolverError};

/// Increment control (plain data). Steps are fractions of the load factor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IncrementSettings {
    pub initial_step: f64,
    pub min_step: f64,
    pub max_step: f64,
    /// Grow the step after an increment that took at most this many
    /// iterations (not counting those of an active-set pass whose result
    /// was discarded, see `keep_state_on_failed_pass`).
    pub easy_iterations: usize,
    pub growth: f64,
    pub cutback: f64,
    pub max_increments: usize,
    /// Newton solves after the first when the active set changes.
    pub active_set_passes: usize,
    /// Retry an increment from the previous state (instead of the secant
    /// predictor) only when Newton failed within this many iterations, and
    /// not after a stagnation or the iteration limit (`retry_from_last_state`).
    pub retry_below_iterations: usize,
    /// When the re-solve after an active-set change fails, keep the state
    /// that converged before the change (the change waits for the next
    /// increment) instead of cutting the step back.
    pub keep_state_on_failed_pass: bool,
    /// An increment whose active-set passes end with changes still pending
    /// (points cycling between facets, or the passes ran out) is accepted
    /// only if its step is at most this; a longer one is cut back, and the
    /// increment after an accepted one with changes pending is no longer.
    pub pending_step_limit: f64,
}

impl Default for IncrementSettings {
    fn default() -> Self {
        IncrementSettings {
            initial_step: 0.1,
            min_step: 1e-6,
            max_step: 1.0,
            easy_iterations: 5,
            growth: 1.5,
            cutback: 0.25,
            max_increments: 100_000,
            active_set_passes: 5,
            retry_below_iterations: usize::MAX,
            keep_state_on_failed_pass: false,
            pending_step_limit: f64::INFINITY,
        }
    }
}

/// Converged end state of a solve.
#[derive(Clone, Debug, PartialEq)]
pub struct StaticSolution {
    /// Free displacements at the final load factor.
    pub u: Vec<f64>,
    pub load_factor: f64,
    pub increments: Vec<IncrementReport>,
    pub timings: Timings,
}

/// The retry rule after an attempt from the secant predictor failed: start
/// again from the last converged state only if the failure may be the
/// predictor's. A solve that stagnated or ran out of iterations went far
/// from its predictor before it failed, so the step is too long: cut it
/// back. Any other failure (an evaluation, a divergence, a line search
/// without decrease, a singular matrix, changes still pending) may come
/// from a poor start, if it came within `retry_below_iterations`.
fn retry_from_last_state(
    failure: &ConvergenceFailure,
    iterations: usize,
    settings: &IncrementSettings,
) -> bool {
    match failure {
        ConvergenceFailure::Stagnated { .. } | ConvergenceFailure::IterationLimit { .. } => false,
        _ => iterations <= settings.retry_below_iterations,
    }
}

/// One increment solved at its target: Newton, then the active-set passes.
struct Solved {
    newton: NewtonOutcome,
    /// Active-set passes after the first solve.
    passes: usize,
    /// Changes still pending when the passes ended (0: the set settled).
    pending: usize,
    /// Iterations of passes whose result was discarded (the state before
    /// them kept): reported, but not held against the step.
    discarded: usize,
}

/// The failed attempts since the last accepted increment.
#[derive(Default)]
struct Failures {
    /// Why each failed, with its iterations and times.
    reasons: Vec<String>,
    iterations: usize,
    /// The last one's failure.
    last: Option<ConvergenceFailure>,
}

/// What became of an increment's attempts.
enum Attempts {
    Solved(Solved),
    /// Every attempt failed: cut the step back.
    Failed,
    /// The linear solver failed in a way no shorter step or other start
    /// state can mend ([`ConvergenceFailure::is_fatal`]): stop the run.
    Fatal(LinearSolverError),
}

/// The driver's state between increments, and its work space.
struct Driver<'a, S> {
    system: &'a mut S,
    linear: &'a mut dyn LinearSolver,
    newton: &'a NewtonSettings,
    settings: &'a IncrementSettings,
    tangent: CscMatrix,
    /// The converged state and load factor, and those of the increment
    /// before (for the secant predictor).
    u: Vec<f64>,
    lambda: f64,
    u_prev: Option<(Vec<f64>, f64)>,
    step: f64,
    /// The trial state of the increment, and the converged state kept
    /// across an active-set pass.
    trial: Vec<f64>,
    converged: Vec<f64>,
    total: Timings,
    kept_states: Vec<String>,
}

/// Drives `system` from lambda = 0 (state `u0`) to lambda = 1.
pub fn solve_incrementally<S: IncrementalSystem, O: Observer<S>>(
    system: &mut S,
    linear: &mut dyn LinearSolver,
    u0: Vec<f64>,
    newton: &NewtonSettings,
    settings: &IncrementSettings,
    observer: &mut O,
) -> Result<StaticSolution, SolveError> {
    let n = system.n_free();
    assert_eq!(u0.len(), n);
    let mut d = Driver {
        tangent: system.new_tangent(),
        system,
        linear,
        newton,
        settings,
        u: u0,
        lambda: 0.0,
        u_prev: None,
        step: settings.initial_step.min(settings.max_step),
        trial: vec![0.0; n],
        converged: vec![0.0; n],
        total: Timings::default(),
        kept_states: Vec::new(),
    };
    let mut reports = Vec::new();
    let mut cutbacks = 0;
    let mut failures = Failures::default();
    while d.lambda < 1.0 {
        if reports.len() >= settings.max_increments {
            return Err(SolveError::IncrementLimit {
                load_factor: d.lambda,
                step: d.step,
                increments: settings.max_increments,
            });
        }
        let target = (d.lambda + d.step).min(1.0);
        let solved = match d.increment(target, &mut failures) {
            Attempts::Solved(solved) => solved,
            Attempts::Fatal(error) => {
                return Err(SolveError::Linear {
                    load_factor: d.lambda,
                    error,
                })
            }
            Attempts::Failed => {
                cutbacks += 1;
                d.step *= settings.cutback;
                if d.step < settings.min_step {
                    return Err(SolveError::NoConvergence {
                        load_factor: d.lambda,
                        step: d.step,
                        failure: failures.last.expect("a failed attempt names its failure"),
                        attempts: failures.reasons,
                    });
                }
                continue;
            }
        };
        let report = d.accept(target, solved, reports.len() + 1, cutbacks, &mut failures);
        cutbacks = 0;
        let control = observer.increment(d.system, &d.u, &report);
        reports.push(report);
        match control {
            Control::Cancel => {
                return Err(SolveError::Cancelled {
                    load_factor: d.lambda,
                })
            }
            Control::Finish => break,
            Control::Continue => {}
        }
    }
    Ok(StaticSolution {
        u: d.u,
        load_factor: d.lambda,
        increments: reports,
        timings: d.total,
    })
}

impl<S: IncrementalSystem> Driver<'_, S> {
    /// Solves the increment to `target`: from the secant predictor, then
    /// from the last state if the first attempt's failure says the
    /// predictor may be to blame ([`retry_from_last_state`]). Each failed
    /// attempt is logged in `failures` and rolled back.
    fn increment(&mut self, target: f64, failures: &mut Failures) -> Attempts {
        let h = target - self.lambda;
        let mut attempts: Vec<bool> = vec![self.u_prev.is_some(), false];
        attempts.dedup();
        failures.last = None;
        for use_secant in attempts {
            self.trial.copy_from_slice(&self.u);
            if let (true, Some((up, lp))) = (use_secant, &self.u_prev) {
                let s = h / (self.lambda - lp);
                for i in 0..self.u.len() {
                    self.trial[i] += s * (self.u[i] - up[i]);
                }
            }
            let mut solved = self.solve_with_active_set(target);
            let o = &mut solved.newton;
            // (The step is compared with a margin: lambda + step - lambda need not
            // be the step exactly, and the step may have been capped to the limit.)
            if o.converged()
                && solved.pending > 0
                && h > self.settings.pending_step_limit * (1.0 + 1e-9)
            {
                o.failure = Some(ConvergenceFailure::ActiveSetPending {
                    pending: solved.pending,
                    passes: solved.passes,
                });
            }
            let Some(failure) = o.failure.take() else {
                return Attempts::Solved(solved);
            };
            self.system.rollback();
            let t = &o.timings;
            failures.iterations += o.iterations;
            failures.reasons.push(format!(
                "lambda {target:.9}: {failure} ({} iterations; assembly {:.2}s factor {:.2}s solve {:.2}s)",
                o.iterations,
                t.assembly.as_secs_f64(),
                t.factorization.as_secs_f64(),
                t.solve.as_secs_f64(),
            ));
            if let ConvergenceFailure::LinearSolver(e) = failure {
                if failure.is_fatal() {
                    return Attempts::Fatal(e);
                }
            }
            let retry = retry_from_last_state(&failure, o.iterations, self.settings);
            failures.last = Some(failure);
            if !retry {
                break;
            }
        }
        Attempts::Failed
    }

    /// Newton from the trial state at `target`, then the active-set loop:
    /// while the discrete state changes, it is solved again (a pass).
    fn solve_with_active_set(&mut self, target: f64) -> Solved {
        let mut o = self.newton_solve(target);
        let (mut passes, mut pending, mut discarded) = (0, 0, 0);
        while o.converged() {
            let before = pending;
            pending = self.system.update_active_set(target, &self.trial);
            // Stop when the set no longer settles (points cycling between
            // facets) or the passes ran out.
            let cycling = passes >= 2 && pending >= before;
            if pending == 0 || passes == self.settings.active_set_passes || cycling {
                break;
            }
            passes += 1;
            self.converged.copy_from_slice(&self.trial);
            let again = self.newton_solve(target);
            if !again.converged() && self.settings.keep_state_on_failed_pass {
                if let Some(iterations) = self.keep_state_before(target, &mut o, &again) {
                    discarded += iterations;
                    break;
                }
            }
            o.absorb(again);
        }
        Solved {
            newton: o,
            passes,
            pending,
            discarded,
        }
    }

    /// After a failed active-set pass: reverts the change and goes back to
    /// the state converged before it, which `o` then reports with the
    /// pass's iterations and times. Some(the pass's iterations) if the kept
    /// state evaluates; None leaves everything to the failed pass.
    fn keep_state_before(
        &mut self,
        target: f64,
        o: &mut NewtonOutcome,
        again: &NewtonOutcome,
    ) -> Option<usize> {
        self.system.revert_active_set();
        self.trial.copy_from_slice(&self.converged);
        // The last evaluation must be the kept state's: commit and the
        // observer read it.
        let mut r = vec![0.0; self.trial.len()];
        let t = std::time::Instant::now();
        self.system
            .evaluate(target, &self.trial, &mut r, None)
            .ok()?;
        self.total.assembly += t.elapsed();
        o.iterations += again.iterations;
        o.timings += again.timings;
        let why = again.failure.as_ref().map(ToString::to_string);
        self.kept_states.push(format!(
            "lambda {target:.9}: active-set pass failed ({}), kept the state before it",
            why.as_deref().unwrap_or("no convergence")
        ));
        Some(again.iterations)
    }

    /// One Newton solve of the trial state at `target`; its times count.
    fn newton_solve(&mut self, target: f64) -> NewtonOutcome {
        let o = newton_solve(
            self.system,
            self.linear,
            &mut self.tangent,
            target,
            &mut self.trial,
            self.newton,
        );
        self.total += o.timings;
        o
    }

    /// Commits the solved increment, moves the state on, reports it and
    /// sets the next step: longer after an easy increment, at most
    /// `pending_step_limit` after one with changes still pending.
    fn accept(
        &mut self,
        target: f64,
        solved: Solved,
        increment: usize,
        cutbacks: usize,
        failures: &mut Failures,
    ) -> IncrementReport {
        let h = target - self.lambda;
        self.system.commit(target, &self.trial);
        self.u_prev = Some((
            std::mem::replace(&mut self.u, self.trial.clone()),
            self.lambda,
        ));
        self.lambda = if target >= 1.0 { 1.0 } else { target };
        let o = solved.newton;
        let report = IncrementReport {
            increment,
            load_factor: self.lambda,
            step: h,
            iterations: o.iterations,
            residual_history: o.residual_history,
            energy_history: o.energy_history,
            cutbacks,
            active_set_passes: solved.passes,
            active_set_pending: solved.pending,
            failures: std::mem::take(&mut failures.reasons),
            failed_iterations: std::mem::take(&mut failures.iterations),
            kept_states: std::mem::take(&mut self.kept_states),
            timings: o.timings,
        };
        if o.iterations - solved.discarded <= self.settings.easy_iterations {
            self.step = (self.step * self.settings.growth).min(self.settings.max_step);
        }
        if solved.pending > 0 {
            self.step = self.step.min(self.settings.pending_step_limit);
        }
        report
    }
}
