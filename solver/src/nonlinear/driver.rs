//! Automatic load incrementation: lambda goes from 0 to 1 in steps that are
//! cut back when Newton fails and grow when it converges easily. Each
//! increment starts from a secant predictor (linear extrapolation of the last
//! two converged states), falling back to the last state if that fails.
//!
//! Within an increment the discrete state (the contact facets) is fixed
//! during Newton and checked once Newton has converged; if it changed, the
//! increment is solved again (an active-set pass), every pass to the full
//! tolerance.

use super::newton::{newton_solve, NewtonSettings};
use super::{Control, IncrementReport, IncrementalSystem, Observer, SolveError, Timings};
use crate::linalg::LinearSolver;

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
    /// predictor) only when Newton failed within this many iterations.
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
    let mut tangent = system.new_tangent();
    let mut u = u0;
    let mut u_prev: Option<(Vec<f64>, f64)> = None; // state and lambda of the increment before
    let mut lambda = 0.0;
    let mut step = settings.initial_step.min(settings.max_step);
    let mut reports = Vec::new();
    let mut total = Timings::default();
    let mut trial = vec![0.0; n];
    let mut converged = vec![0.0; n];
    let mut cutbacks = 0;
    let mut failures = Vec::new();
    let mut failed_iterations = 0;
    let mut kept_states = Vec::new();
    while lambda < 1.0 {
        if reports.len() >= settings.max_increments {
            return Err(SolveError::NoConvergence {
                load_factor: lambda,
                step,
                reason: format!("{} increments reached", settings.max_increments),
                attempts: Vec::new(),
            });
        }
        let target = (lambda + step).min(1.0);
        let h = target - lambda;
        // Secant predictor, then the plain previous state.
        let mut attempts: Vec<bool> = vec![u_prev.is_some(), false];
        attempts.dedup();
        let mut outcome = None;
        let mut last_failure = String::new();
        for use_secant in attempts {
            trial.copy_from_slice(&u);
            if let (true, Some((up, lp))) = (use_secant, &u_prev) {
                let s = h / (lambda - lp);
                for i in 0..n {
                    trial[i] += s * (u[i] - up[i]);
                }
            }
            let mut o = newton_solve(system, linear, &mut tangent, target, &mut trial, newton);
            total += o.timings;
            // Active-set loop: re-solve while the discrete state changes.
            let (mut passes, mut pending) = (0, 0);
            // Iterations of passes whose result was discarded (the state
            // before them kept): reported, but not held against the step.
            let mut discarded = 0;
            while o.converged {
                let before = pending;
                pending = system.update_active_set(target, &trial);
                // Stop when the set no longer settles (points cycling between
                // facets) or the passes ran out.
                let cycling = passes >= 2 && pending >= before;
                if pending == 0 || passes == settings.active_set_passes || cycling {
                    break;
                }
                passes += 1;
                converged.copy_from_slice(&trial);
                let again = newton_solve(system, linear, &mut tangent, target, &mut trial, newton);
                total += again.timings;
                if !again.converged && settings.keep_state_on_failed_pass {
                    system.revert_active_set();
                    trial.copy_from_slice(&converged);
                    // The last evaluation must be the kept state's: commit
                    // and the observer read it.
                    let mut r = vec![0.0; n];
                    let t = std::time::Instant::now();
                    if system.evaluate(target, &trial, &mut r, None).is_ok() {
                        total.assembly += t.elapsed();
                        o.iterations += again.iterations;
                        discarded += again.iterations;
                        o.timings += again.timings;
                        kept_states.push(format!(
                            "lambda {target:.9}: active-set pass failed ({}), kept the state before it",
                            again.failure.as_deref().unwrap_or("no convergence")
                        ));
                        break;
                    }
                }
                o.absorb(again);
            }
            // (The step is compared with a margin: lambda + step - lambda need not
            // be the step exactly, and the step may have been capped to the limit.)
            if o.converged && pending > 0 && h > settings.pending_step_limit * (1.0 + 1e-9) {
                o.converged = false;
                o.failure = Some(format!(
                    "{pending} active-set changes still pending after {passes} passes"
                ));
            }
            if o.converged {
                outcome = Some((o, passes, pending, discarded));
                break;
            }
            system.rollback();
            // A predictor that led Newton far (many iterations) before it
            // failed was not the problem: the step is too long.
            let early = o.iterations <= settings.retry_below_iterations;
            let t = &o.timings;
            failed_iterations += o.iterations;
            failures.push(format!(
                "lambda {target:.9}: {} ({} iterations; assembly {:.2}s factor {:.2}s solve {:.2}s)",
                o.failure.as_deref().unwrap_or("no convergence"),
                o.iterations,
                t.assembly.as_secs_f64(),
                t.factorization.as_secs_f64(),
                t.solve.as_secs_f64(),
            ));
            last_failure = o.failure.unwrap_or_default();
            if !early {
                break;
            }
        }
        let Some((o, active_set_passes, active_set_pending, discarded)) = outcome else {
            cutbacks += 1;
            step *= settings.cutback;
            if step < settings.min_step {
                return Err(SolveError::NoConvergence {
                    load_factor: lambda,
                    step,
                    reason: last_failure,
                    attempts: failures,
                });
            }
            continue;
        };
        system.commit(target, &trial);
        u_prev = Some((std::mem::replace(&mut u, trial.clone()), lambda));
        lambda = if target >= 1.0 { 1.0 } else { target };
        let report = IncrementReport {
            increment: reports.len() + 1,
            load_factor: lambda,
            step: h,
            iterations: o.iterations,
            residual_history: o.residual_history,
            energy_history: o.energy_history,
            cutbacks,
            active_set_passes,
            active_set_pending,
            failures: std::mem::take(&mut failures),
            failed_iterations: std::mem::take(&mut failed_iterations),
            kept_states: std::mem::take(&mut kept_states),
            timings: o.timings,
        };
        cutbacks = 0;
        if o.iterations - discarded <= settings.easy_iterations {
            step = (step * settings.growth).min(settings.max_step);
        }
        if active_set_pending > 0 {
            step = step.min(settings.pending_step_limit);
        }
        let control = observer.increment(system, &u, &report);
        reports.push(report);
        match control {
            Control::Cancel => {
                return Err(SolveError::Cancelled {
                    load_factor: lambda,
                })
            }
            Control::Finish => break,
            Control::Continue => {}
        }
    }
    Ok(StaticSolution {
        u,
        load_factor: lambda,
        increments: reports,
        timings: total,
    })
}
